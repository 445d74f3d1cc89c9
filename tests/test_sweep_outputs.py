"""A sweep's ``outputs`` block (docs/sweeps.md, "What the runs keep: `outputs`"): which runs keep their time
series, its decimation, and what --resume keeps."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from test_sweep import DIVERGING, sweep_cli, sweep_model, sweep_text, table, write

from hsavctl.sweep.outputs import DECIMATE_KEY, OutputPolicy, decimate_columns, policy_of

# the 5 s grid of test_sweep: c_m_alpha 0 flies (ok, passes), 5 diverges at about 3.4 s
GRID = dict(method="grid", samples=None, parameters=DIVERGING)
CRITERIA = "criteria:\n  elevator_max_abs_after_1s_deg: {max: 15}\nrequire_pass_rate: 0.5\n"


def test_default_policy_is_failed_for_sampled_methods_and_all_for_grid():
    for method in ("monte-carlo", "random", "sobol", "latin-hypercube"):
        assert sweep_model(method=method).timeseries_policy == "failed"
    assert sweep_model(**GRID).timeseries_policy == "all"
    assert sweep_model(**GRID, extra="outputs: {timeseries: none}\n").timeseries_policy == "none"
    assert sweep_model(extra="outputs: {timeseries: all, decimate: 5}\n").outputs.decimate == 5


@pytest.mark.parametrize(("extra", "message"), [
    ("outputs: {timeseries: some}\n", "outputs.timeseries: must be one of 'all', 'failed', 'none', got 'some'\n"),
    ("outputs: {decimate: 0}\n", "outputs.decimate: must be at least 1, got 0\n"),
    ("outputs: {keep: all}\n", "outputs.keep: unknown key; allowed keys: timeseries, decimate\n"),
])
def test_bad_outputs_block_exits_2_naming_its_line(tmp_path, extra, message):
    write(tmp_path, sweep_text(extra=extra))
    result = sweep_cli(tmp_path, "sweep.yaml")
    assert result.returncode == 2
    line = sweep_text(extra=extra).splitlines().index(extra.strip()) + 1
    assert result.stderr == f"error: sweep.yaml:{line}: {message}"
    assert not (tmp_path / "results").exists()


def test_policy_keeps_what_it_says():
    crit = {"a": (None, 1.0), "b": (0.0, None)}
    failed = OutputPolicy("failed", 1, crit)
    assert not failed.keeps("ok", {"a": 0.5, "b": 2.0})  # passes: dropped
    assert failed.keeps("ok", {"a": 1.5, "b": 2.0})  # above a's max
    assert failed.keeps("ok", {"a": 0.5, "b": float("nan")})  # NaN fails, as in summary.parquet
    assert failed.keeps("ok", {"a": 0.5})  # a missing metric fails
    assert failed.keeps("diverged", {"a": 0.5, "b": 2.0})
    assert OutputPolicy("all", 1, crit).keeps("ok", {"a": 0.5, "b": 2.0})
    assert not OutputPolicy("none", 1, crit).keeps("failed", {})
    assert policy_of(sweep_model(extra="criteria:\n  altitude_final_error_ft: {max: 20}\n")).criteria == {
        "altitude_final_error_ft": (None, 20.0)}


def test_conforms_asks_for_a_missing_or_differently_decimated_series_only():
    policy = OutputPolicy("failed", 10, {"a": (None, 1.0)})
    failing = {"status": "ok", "metrics": {"a": 2.0}}
    with_ts = {"files": ["summary.json", "timeseries.parquet"], DECIMATE_KEY: 10}
    assert policy.conforms({**failing, **with_ts})
    assert not policy.conforms({**failing, **with_ts, DECIMATE_KEY: 5})
    assert not policy.conforms({**failing, "files": ["summary.json"]})
    assert policy.conforms({**failing, "files": ["summary.json"]}, scenario_writes=False)
    assert policy.conforms({"status": "failed", "metrics": {}, "files": ["summary.json"]})  # no columns
    passing = {"status": "ok", "metrics": {"a": 0.5}}
    assert policy.conforms({**passing, "files": ["summary.json"]})
    assert policy.conforms({**passing, "files": ["timeseries.parquet"]})  # an extra file is not a reason to rerun
    assert not OutputPolicy("all", 1).conforms({**passing, **with_ts})  # decimated 10, asked whole


@pytest.mark.parametrize(("n", "every", "kept"), [
    (1, 3, [0]), (7, 3, [0, 3, 6]), (8, 3, [0, 3, 6, 7]), (5, 1, [0, 1, 2, 3, 4]), (5, 10, [0, 4])])
def test_decimation_keeps_every_nth_sample_and_the_last(n, every, kept):
    out = decimate_columns({"time_s": np.arange(n) * 0.5, "x": np.arange(n) ** 2}, every)
    assert out["time_s"].tolist() == [0.5 * i for i in kept] and out["x"].tolist() == [i * i for i in kept]


def _summary(sweep_dir: Path, run_id: str) -> dict:
    return json.loads((sweep_dir / "runs" / run_id / "summary.json").read_text())


def _mtime(sweep_dir: Path, run_id: str) -> int:
    return (sweep_dir / "runs" / run_id / "summary.json").stat().st_mtime_ns


def _metrics(rows):
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]


def test_failed_policy_end_to_end_with_decimation_and_resume(tmp_path):
    """Only the diverged run keeps a (decimated) series; summary.parquet is the same as with every
    series kept whole; --resume remakes exactly the runs whose folders lack what is asked, and
    still verifies the runs it keeps."""
    failed = sweep_text(**GRID, extra=CRITERIA + "outputs: {timeseries: failed, decimate: 10}\n")
    write(tmp_path, failed)
    assert sweep_cli(tmp_path, "sweep.yaml").returncode == 0
    sweep_dir = tmp_path / "results" / "tiny"
    rows = table(sweep_dir)
    ok, bad = rows[0]["run_id"], rows[1]["run_id"]
    assert [r["status"] for r in rows] == ["ok", "diverged"]
    assert "timeseries.parquet" not in _summary(sweep_dir, ok)["files"]
    assert not (sweep_dir / "runs" / ok / "timeseries.parquet").exists()
    s_bad = _summary(sweep_dir, bad)
    assert "timeseries.parquet" in s_bad["files"] and s_bad[DECIMATE_KEY] == 10
    decimated = pq.read_table(sweep_dir / "runs" / bad / "timeseries.parquet")
    assert pq.read_schema(sweep_dir / "runs" / bad / "timeseries.parquet").metadata[DECIMATE_KEY.encode()] == b"10"
    manifest = json.loads((sweep_dir / "manifest.json").read_text())
    assert manifest["outputs"] == {"timeseries": "failed", "decimate": 10}

    # every series, whole: the ok run is made again, and both diverged ones now have every sample
    write(tmp_path, failed.replace("{timeseries: failed, decimate: 10}", "{timeseries: all}"))
    assert sweep_cli(tmp_path, "sweep.yaml", "--resume").returncode == 0
    assert json.loads((sweep_dir / "manifest.json").read_text())["counts"]["reused"] == 0
    assert _metrics(table(sweep_dir)) == _metrics(rows)  # the metrics do not depend on what is kept
    whole = pq.read_table(sweep_dir / "runs" / bad / "timeseries.parquet")
    n = whole.num_rows
    assert DECIMATE_KEY not in _summary(sweep_dir, bad)
    assert decimated.column("time_s").to_pylist() == [whole.column("time_s")[i].as_py()
                                                      for i in sorted({*range(0, n, 10), n - 1})]

    # back to 'failed' (whole series): nothing is made again, an extra series is no reason to
    write(tmp_path, failed.replace("decimate: 10", "decimate: 1"))
    stamps = {r: _mtime(sweep_dir, r) for r in (ok, bad)}
    assert sweep_cli(tmp_path, "sweep.yaml", "--resume").returncode == 0
    assert {r: _mtime(sweep_dir, r) for r in (ok, bad)} == stamps

    # a kept run without a series is still verified: a changed run.log makes it again
    log = sweep_dir / "runs" / ok / "run.log"
    log.write_text(log.read_text() + "edited\n")
    assert sweep_cli(tmp_path, "sweep.yaml", "--resume").returncode == 0
    assert json.loads((sweep_dir / "manifest.json").read_text())["counts"]["reused"] == 1
    assert "edited" not in log.read_text()
