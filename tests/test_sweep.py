"""Sweeps: expansion, validation messages, the pass-rate intervals, and end-to-end runs of tiny
sweeps (2-6 runs of 5 s, 2 workers, no recordings) including a crashing worker, a SIGKILL and
resume, and dask against the local executor."""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from conftest import REPO, run_hsavctl
from typer.testing import CliRunner

from hsavctl.sweep.draws import draw_samples, expand_points
from hsavctl.sweep.expand import load_sweep, metric_names
from hsavctl.sweep.schema import Criterion, Sweep
from hsavctl.sweep.stats import clopper_pearson_interval, wilson_interval

BASE = REPO / "scenarios" / "fig1-altitude-step.yaml"

# A tiny sweep; {method}, {samples}, {parameters} and {extra} are filled in per test.
TINY = """\
name: {name}
base: {base}
method: {method}
{samples}seed: {seed}
overrides: [simulation.duration_s=5, outputs.recording=false]
parameters:
{parameters}
{extra}"""

MC_PARAMS = "  uncertainty.mass: {uniform: [-0.05, 0.05]}\n  uncertainty.c_l: {normal: {mean: 0.0, std: 0.02}}"


def sweep_text(*, name="tiny", method="monte-carlo", samples=4, seed=7, parameters=MC_PARAMS, extra=""):
    return TINY.format(name=name, base=BASE, method=method, seed=seed, parameters=parameters, extra=extra,
                       samples="" if samples is None else f"samples: {samples}\n")


def sweep_model(**kw) -> Sweep:
    import yaml

    return Sweep.model_validate(yaml.safe_load(sweep_text(**kw)))


def cli(*args: str):
    """The CLI in this process (fast, for messages); imported here so that collecting this module
    does not register the sweep kind for other modules' tests."""
    from hsavctl.cli.main import app

    return CliRunner().invoke(app, list(args))


def write(tmp_path: Path, text: str, name: str = "sweep.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def sweep_cli(tmp_path: Path, *args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    """The real ``hsavctl sweep`` in tmp_path (2 workers), optionally with extra environment."""
    full = [sys.executable, "-m", "hsavctl", "sweep", *args, "--workers", "2"]
    return subprocess.run(full, cwd=tmp_path, capture_output=True, text=True, timeout=180,
                          env={**os.environ, **(env or {})})


def table(sweep_dir: Path) -> list[dict]:
    return pq.read_table(sweep_dir / "summary.parquet").to_pylist()


# ---------------------------------------------------------------- intervals


# Newcombe (1998), Stat. Med. 17:857, Table I: methods 3 (Wilson score) and 5 (Clopper-Pearson)
NEWCOMBE = [((81, 263), (0.2553, 0.3662), (0.2527, 0.3676)),
            ((15, 148), (0.0624, 0.1605), (0.0578, 0.1617)),
            ((0, 20), (0.0, 0.1611), (0.0, 0.1684)),
            ((1, 29), (0.0061, 0.1718), (0.0009, 0.1776))]


@pytest.mark.parametrize(("kn", "wilson", "exact"), NEWCOMBE)
def test_intervals_match_published_values(kn, wilson, exact):
    assert wilson_interval(*kn) == pytest.approx(wilson, abs=6e-5)
    assert clopper_pearson_interval(*kn) == pytest.approx(exact, abs=6e-5)


def test_intervals_edges_and_nesting():
    assert wilson_interval(10, 10) == pytest.approx((0.7225, 1.0), abs=1e-4)
    assert clopper_pearson_interval(10, 10) == pytest.approx((0.6915, 1.0), abs=1e-4)
    assert wilson_interval(0, 0) == (0.0, 1.0)
    for k in range(0, 31, 5):  # Clopper-Pearson is the wider (conservative) one
        w, c = wilson_interval(k, 30), clopper_pearson_interval(k, 30)
        assert c[0] <= w[0] + 1e-12 and w[1] <= c[1] + 1e-12
    with pytest.raises(ValueError):
        wilson_interval(3, 2)


def test_criterion_null_or_nan_fails():
    c = Criterion(max=40)
    assert c.passes(39.0) and not c.passes(41.0)
    assert not c.passes(None) and not c.passes(math.nan)


# ---------------------------------------------------------------- expansion


@pytest.mark.parametrize("method", ["monte-carlo", "random", "sobol", "latin-hypercube"])
def test_same_seed_same_draws_other_seed_other_draws(method):
    a = draw_samples(sweep_model(method=method, seed=11))
    assert a == draw_samples(sweep_model(method=method, seed=11))
    assert a != draw_samples(sweep_model(method=method, seed=12))
    assert len(a) == 4 and all(-0.05 <= d["uncertainty.mass"] <= 0.05 for d in a)


def test_monte_carlo_draw_of_a_sample_is_independent_of_the_sample_count():
    four = draw_samples(sweep_model(samples=4))
    nine = draw_samples(sweep_model(samples=9))
    assert nine[:4] == four


def test_latin_hypercube_fills_every_stratum_once():
    draws = draw_samples(sweep_model(method="latin-hypercube", samples=16))
    strata = sorted(int((d["uncertainty.mass"] + 0.05) / 0.1 * 16) for d in draws)
    assert strata == list(range(16))


def test_grid_axis_crossed_with_samples():
    params = "  controller.altitude.k1: {values: [5, 20]}\n" + MC_PARAMS
    points = expand_points(sweep_model(samples=3, parameters=params))
    assert [(i, s) for i, s, _ in points] == [(0, 0), (1, 1), (2, 2), (3, 0), (4, 1), (5, 2)]
    assert [v["controller.altitude.k1"] for _, _, v in points] == [5, 5, 5, 20, 20, 20]
    # every grid value sees the same draws
    assert [v["uncertainty.mass"] for _, _, v in points[:3]] == [v["uncertainty.mass"] for _, _, v in points[3:]]
    assert list(points[0][2]) == ["controller.altitude.k1", "uncertainty.mass", "uncertainty.c_l"]


def test_identical_runs_are_deduplicated_and_draws_land_in_the_scenario(tmp_path):
    params = "  controller.altitude.k1: {values: [5, 5.0, 10]}"
    plan = load_sweep(write(tmp_path, sweep_text(method="grid", samples=None, parameters=params)))
    assert plan.requested == 3 and len(plan.runs) == 2
    assert plan.duplicates == {plan.runs[0].run_id: [1]}
    assert [r.scenario.controller.altitude.k1 for r in plan.runs] == [5.0, 10.0]
    mc = load_sweep(write(tmp_path, sweep_text(), "mc.yaml"))
    run = mc.runs[2]
    assert run.scenario.uncertainty.mass == run.values["uncertainty.mass"]
    assert run.scenario.simulation.duration_s == 5.0  # the sweep's overrides


# ---------------------------------------------------------------- bad sweep files


BAD = [
    ("unknown-method", dict(method="montecarlo"),
     "sweep.yaml:3: method: must be one of 'grid', 'random', 'latin-hypercube', 'sobol', 'monte-carlo', "
     "got 'montecarlo'"),
    ("unknown-parameter-path", dict(parameters=MC_PARAMS + "\n  controller.altitude.kk1: {values: [1, 2]}"),
     "sweep.yaml:10: controller.altitude.kk1: unknown key; did you mean 'k1'?"),
    ("unknown-section", dict(parameters="  controler.altitude.k1: {uniform: [1, 2]}"),
     "sweep.yaml:8: controler: unknown key; did you mean 'controller'?"),
    ("unknown-criterion-metric", dict(extra="criteria:\n  altitude_settle_time_s: {max: 40}\n"),
     "sweep.yaml:11: criteria.altitude_settle_time_s: unknown metric; did you mean 'altitude_settling_time_s'? "
     "the metrics are " + ", ".join(metric_names())),
    ("samples-missing", dict(method="sobol", samples=None),
     "sweep.yaml:3: method: sobol draws samples; add 'samples: N' (the number of draws)"),
    ("invalid-value", dict(method="grid", samples=None, parameters="  uncertainty.mass: {values: [0, -1.5]}"),
     "sweep.yaml:7: uncertainty.mass: must be greater than -1, got -1.5"),
    ("distribution-in-grid", dict(method="grid", samples=None),
     "sweep.yaml:7: parameters.uncertainty.mass: method grid needs 'values: [...]', not a uniform "
     "distribution; list the values or use a sampled method"),
]


@pytest.mark.parametrize(("kw", "message"), [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_sweep_file_exits_2_with_message(tmp_path, monkeypatch, kw, message):
    monkeypatch.chdir(tmp_path)
    write(tmp_path, sweep_text(**kw))
    result = cli("sweep", "sweep.yaml", "--dry-run")
    assert result.exit_code == 2
    assert result.stderr == f"error: {message}\n"
    assert not (tmp_path / "results").exists()


def test_validate_routes_sweep_files_and_schema_has_the_kind(tmp_path):
    write(tmp_path, sweep_text(), "good.yaml")
    write(tmp_path, sweep_text(method="sobol", samples=None))
    result = run_hsavctl("validate", "good.yaml", "sweep.yaml", cwd=tmp_path)
    assert result.returncode == 2
    assert result.stdout == "ok  good.yaml\n"
    assert result.stderr == "error: sweep.yaml:3: method: sobol draws samples; add 'samples: N' (the number of draws)\n"
    schema = cli("schema", "--kind", "sweep")
    assert schema.exit_code == 0 and "require_pass_rate" in json.loads(schema.stdout)["properties"]


def test_dry_run_lists_runs_and_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    write(tmp_path, sweep_text(parameters="  controller.altitude.k1: {values: [5, 5.0]}\n" + MC_PARAMS, samples=2))
    result = cli("sweep", "sweep.yaml", "--dry-run")
    assert result.exit_code == 0, result.stderr
    lines = result.stdout.splitlines()
    assert lines[0].startswith("tiny: 2 runs (4 requested, 2 duplicates removed), method monte-carlo, seed 7")
    assert lines[1].split() == ["index", "sample", "run_id", "controller.altitude.k1", "uncertainty.mass",
                                "uncertainty.c_l"]
    assert len(lines) == 4 and lines[2].split()[:2] == ["0", "0"]
    assert sorted(os.listdir(tmp_path)) == ["sweep.yaml"]


# ---------------------------------------------------------------- end to end


DIVERGING = "  uncertainty.c_m_alpha: {values: [0.0, 5.0]}"  # 5: alpha leaves the envelope at ~3.4 s


def test_diverging_member_recorded_and_exit_code_follows_pass_rate(tmp_path):
    write(tmp_path, sweep_text(method="grid", samples=None, parameters=DIVERGING,
                               extra="criteria:\n  elevator_max_abs_after_1s_deg: {max: 15}\nrequire_pass_rate: 0.5\n"))
    result = sweep_cli(tmp_path, "sweep.yaml")
    assert result.returncode == 0, result.stderr
    assert result.stdout.startswith("passed: tiny: 2 runs (1 ok, 1 diverged, 0 failed; 0 reused), pass rate 50.0%")
    sweep_dir = tmp_path / "results" / "tiny"
    rows = table(sweep_dir)
    assert [r["status"] for r in rows] == ["ok", "diverged"]
    assert rows[1]["reason"].startswith("the angle of attack left the envelope at t = ")
    assert [r["pass"] for r in rows] == [True, False]
    assert [r["uncertainty.c_m_alpha"] for r in rows] == [0.0, 5.0]
    expected = (["run_id", "index", "sample", "seed", "status", "reason", "uncertainty.c_m_alpha"]
                + metric_names() + ["pass_elevator_max_abs_after_1s_deg", "pass"])
    assert pq.read_schema(sweep_dir / "summary.parquet").names == expected
    for r in rows:  # each run directory is complete, named by its scenario hash
        summary = json.loads((sweep_dir / "runs" / r["run_id"] / "summary.json").read_text())
        assert summary["scenario_hash"] == r["run_id"] and "recording.rrd" not in summary["files"]
    manifest = json.loads((sweep_dir / "manifest.json").read_text())
    assert manifest["counts"]["runs"] == 2 and manifest["sweep_yaml"] == (tmp_path / "sweep.yaml").read_text()

    # without --resume an existing sweep folder is refused
    again = sweep_cli(tmp_path, "sweep.yaml")
    assert again.returncode == 2
    assert again.stderr == ("error: results/tiny already holds runs of a sweep; pass --resume to continue it, "
                            "or remove the folder (or choose another --out) to start again\n")

    # a stricter pass rate: same runs (reused, not recomputed), exit code 1
    mtimes = {p.name: p.stat().st_mtime_ns for p in (sweep_dir / "runs").iterdir()}
    write(tmp_path, (tmp_path / "sweep.yaml").read_text().replace("require_pass_rate: 0.5", "require_pass_rate: 0.9"))
    strict = sweep_cli(tmp_path, "sweep.yaml", "--resume")
    assert strict.returncode == 1, strict.stderr
    assert strict.stdout.startswith("FAILED: tiny: 2 runs (1 ok, 1 diverged, 0 failed; 2 reused), pass rate 50.0%")
    assert {p.name: p.stat().st_mtime_ns for p in (sweep_dir / "runs").iterdir()} == mtimes

    report = run_hsavctl("summarize", "results/tiny", cwd=tmp_path)
    assert report.returncode == 0, report.stderr
    assert "sweep tiny: 2 runs (1 diverged, 1 ok)" in report.stdout
    assert "pass rate 50.0% (1/2), Wilson 95% CI 9.5% - 90.5%; required 90.0%" in report.stdout
    assert "elevator_max_abs_after_1s_deg" in report.stdout and "worst 2 runs" in report.stdout


def test_a_dying_worker_loses_only_its_run(tmp_path):
    write(tmp_path, sweep_text(samples=4))
    result = sweep_cli(tmp_path, "sweep.yaml", env={"HSAVCTL_TEST_CRASH_RUN": "1"})
    assert result.returncode == 1, result.stderr  # require_pass_rate 1.0 by default
    rows = table(tmp_path / "results" / "tiny")
    assert [r["status"] for r in rows] == ["ok", "failed", "ok", "ok"]
    assert rows[1]["reason"] == "the worker process died while running it (exit code 9)"
    assert all(v is None for k, v in rows[1].items() if k in metric_names())
    runs = sorted(os.listdir(tmp_path / "results" / "tiny" / "runs"))
    assert runs == sorted(r["run_id"] for r in rows if r["status"] == "ok")


def _children(pid: int) -> list[int]:
    out = []
    for task in Path(f"/proc/{pid}/task").glob("*"):
        try:
            out += [int(c) for c in (task / "children").read_text().split()]
        except OSError:
            pass
    return out


def _complete_runs(runs_dir: Path) -> dict[str, int]:
    """Visible run directories with a summary.json -> its mtime."""
    out = {}
    for p in runs_dir.iterdir() if runs_dir.is_dir() else []:
        if not p.name.startswith(".") and (p / "summary.json").is_file():
            out[p.name] = (p / "summary.json").stat().st_mtime_ns
    return out


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="uses /proc to find the workers")
def test_resume_after_sigkill_runs_everything_exactly_once(tmp_path):
    write(tmp_path, sweep_text(samples=12))
    runs_dir = tmp_path / "results" / "tiny" / "runs"
    proc = subprocess.Popen([sys.executable, "-m", "hsavctl", "sweep", "sweep.yaml", "--workers", "2"],
                            cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while len(_complete_runs(runs_dir)) < 2 and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        workers = _children(proc.pid)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    for pid in workers:  # the workers follow their parent (PR_SET_PDEATHSIG) and clean up
        end = time.monotonic() + 15
        while Path(f"/proc/{pid}").exists() and time.monotonic() < end:
            time.sleep(0.05)
    sweep_dir = tmp_path / "results" / "tiny"
    assert not (sweep_dir / "summary.parquet").exists() and not (sweep_dir / "manifest.json").exists()
    before = _complete_runs(runs_dir)
    assert len(before) >= 2

    result = sweep_cli(tmp_path, "sweep.yaml", "--resume")
    assert result.returncode in (0, 1), result.stderr
    rows = table(sweep_dir)
    plan = load_sweep(tmp_path / "sweep.yaml")
    assert [r["run_id"] for r in rows] == [r.run_id for r in plan.runs]  # every run, once
    assert sorted(os.listdir(runs_dir)) == sorted(r.run_id for r in plan.runs)  # no leftovers
    after = _complete_runs(runs_dir)
    assert {k: after[k] for k in before} == before  # finished runs were not recomputed
    manifest = json.loads((sweep_dir / "manifest.json").read_text())
    assert manifest["counts"]["reused"] == len(before)
    assert manifest["counts"]["computed"] == 12 - len(before)


def test_dask_local_cluster_gives_the_same_summary_as_local(tmp_path):
    pytest.importorskip("distributed")
    write(tmp_path, sweep_text(samples=3))
    local = sweep_cli(tmp_path, "sweep.yaml", "--out", "local")
    dask = sweep_cli(tmp_path, "sweep.yaml", "--out", "dask", "--executor", "dask")
    assert local.returncode == dask.returncode, (local.stderr, dask.stderr)

    def content(folder):  # wall_time_s is the only column that depends on the machine's load
        rows = table(tmp_path / folder / "tiny")
        return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in rows]

    assert len(content("local")) == 3
    assert content("local") == content("dask")
    manifest = json.loads((tmp_path / "dask" / "tiny" / "manifest.json").read_text())
    assert manifest["executor"] == {"kind": "dask", "workers": 2, "scheduler": None}
