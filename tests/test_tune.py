"""hsavctl tune: the tune file's checks, the normalised coordinates, the cost, and end-to-end tunes of
2-3 generations x 3 candidates x 2 vehicles of 2 s runs: the tune folder, same seed -> same
history.parquet, and resume after SIGKILL giving the uninterrupted result (docs/tuning.md)."""

from __future__ import annotations

import json
import math
import signal
import subprocess
import sys
import time
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from conftest import REPO, run_hsavctl
from typer.testing import CliRunner

from hsavctl.sweep.stats import wilson_interval
from hsavctl.tuning.generation import evaluate, generation_seed
from hsavctl.tuning.plan import from_unit, load_tune, to_unit

BASE = REPO / "scenarios" / "fig1-altitude-step.yaml"

TINY = """\
name: tiny
base: {base}
overrides: [simulation.duration_s=2, outputs.recording=false]
parameters:
  controller.altitude.k1: {{low: 2, high: 50, log: true}}
  controller.altitude.k_h: {{low: 0.05, high: 0.5}}
vehicles:
  per_generation: 2
  seed: 5
  parameters:
    uncertainty.mass: {{uniform: [-0.05, 0.05]}}
objective:
  metrics:
    altitude_tracking_rms_ft: 1.0
    elevator_rate_rms_deg_s: {{weight: 0.1, cap: 1000}}
  criteria:
    elevator_max_abs_after_1s_deg: {{max: 10}}
  failure_penalty: 100
optimizer: {{population: 3, generations: {generations}, sigma0: 0.2, seed: 3}}
validation: {{vehicles: 2, seed: 9, require_pass_rate: 0.5}}
"""


def tiny(tmp_path: Path, generations: int = 2, name: str = "tune.yaml") -> Path:
    path = tmp_path / name
    path.write_text(TINY.format(base=BASE, generations=generations), encoding="utf-8")
    return path


def cli(*args: str):
    from hsavctl.cli.main import app

    return CliRunner().invoke(app, list(args))


def history(tune_dir: Path) -> list[dict]:
    return pq.read_table(tune_dir / "history.parquet").to_pylist()


# ---------------------------------------------------------------- pure parts


def test_normalised_coordinates_linear_and_log():
    assert to_unit(5.0, 0.0, 10.0, False) == 0.5
    assert from_unit(0.25, 0.0, 10.0, False) == 2.5
    # log: the midpoint is the geometric mean
    assert math.isclose(from_unit(0.5, 1.0, 100.0, True), 10.0)
    assert math.isclose(to_unit(10.0, 1.0, 100.0, True), 0.5)
    assert from_unit(1.7, 1.0, 100.0, True) == 100.0 and from_unit(-0.2, 1.0, 100.0, True) == 1.0


def test_cost_is_weighted_means_plus_penalty_on_upper_wilson_bound(tmp_path):
    plan = load_tune(tiny(tmp_path))
    rows = [{"pass": True, "altitude_tracking_rms_ft": 10.0, "elevator_rate_rms_deg_s": 50.0},
            {"pass": False, "altitude_tracking_rms_ft": 30.0, "elevator_rate_rms_deg_s": None},  # diverged
            {"pass": True, "altitude_tracking_rms_ft": None, "elevator_rate_rms_deg_s": 5000.0}]
    e = evaluate(plan, rows)
    # 1 of 3 fails: the upper bound of its Wilson interval (z = 1.96)
    z, n, p = 1.959964, 3, 1 / 3
    upper = (p + z * z / (2 * n) + z * math.sqrt(p * (1 - p) / n + z * z / (4 * n * n))) / (1 + z * z / n)
    assert math.isclose(e.failure_upper, upper, rel_tol=1e-6)
    assert math.isclose(e.failure_upper, 1 - wilson_interval(2, 3)[0])
    # tracking: no cap, the run without it is left out; rate: capped at 1000, missing counts as the cap
    assert e.means == {"altitude_tracking_rms_ft": 20.0, "elevator_rate_rms_deg_s": (50 + 1000 + 1000) / 3}
    assert math.isclose(e.cost, 20.0 + 0.1 * 2050 / 3 + 100 * upper, rel_tol=1e-6)
    assert (e.passed, e.runs) == (2, 3)


def test_generation_seeds_are_distinct_and_reproducible():
    seeds = [generation_seed(5, g) for g in range(50)]
    assert len(set(seeds)) == 50 and seeds == [generation_seed(5, g) for g in range(50)]
    assert generation_seed(6, 0) != seeds[0]


def test_elevator_rate_rms_metric():
    import numpy as np

    from hsavctl.sim.metrics import compute_metrics

    t = np.linspace(0.0, 2.0, 201)
    cols = {k: np.zeros_like(t) for k in ("altitude_ft", "altitude_cmd_ft", "altitude_ref_ft", "velocity_ft_s",
                                          "velocity_cmd_ft_s", "velocity_ref_ft_s", "throttle",
                                          "flight_path_angle_rad")}
    cols["time_s"] = t
    cols["elevator_rad"] = np.where(t < 1.0, 0.01 * t, 0.01 * (2.0 - t))  # +-0.01 rad/s
    m = compute_metrics(cols, elevator_saturated_s=0.25, throttle_saturated_s=0.0, wall_time_s=0.0)
    assert math.isclose(m["elevator_rate_rms_deg_s"], math.degrees(0.01), rel_tol=1e-9)
    assert m["elevator_saturated_s"] == 0.25


# ---------------------------------------------------------------- bad tune files

BAD = [
    ("unknown-key", ("  failure_penalty: 100\n", "  failure_penalty: 100\n  failure_penallty: 3\n"),
     "tune.yaml:19: objective.failure_penallty: unknown key; did you mean 'failure_penalty'?"),
    ("low-above-high", ("{low: 2, high: 50, log: true}", "{low: 60, high: 50, log: true}"),
     "tune.yaml:5: parameters.controller.altitude.k1: low (60.0) must be below high (50.0)"),
    ("base-outside", ("{low: 2, high: 50, log: true}", "{low: 20, high: 50, log: true}"),
     "tune.yaml:5: parameters.controller.altitude.k1: the base scenario's value 10.0 is outside [low, high] "
     "= [20.0, 50.0]; the search starts from it"),
    ("bad-path", ("controller.altitude.k_h:", "controller.altitude.kh:"),
     "tune.yaml:6: controller.altitude.kh: unknown key; did you mean 'k_h'?"),
    ("unknown-metric", ("    elevator_rate_rms_deg_s: {weight", "    elevator_rate_rms_deg: {weight"),
     "tune.yaml:15: objective.metrics.elevator_rate_rms_deg: unknown metric; did you mean 'elevator_rate_rms_deg_s'?"),
    ("drawn-values", ("{uniform: [-0.05, 0.05]}", "{values: [0, 0.05]}"),
     "tune.yaml:11: vehicles.parameters.uncertainty.mass: vehicles are drawn: give 'uniform: [low, high]' "
     "or 'normal: {mean: M, std: S}'"),
    ("no-population", ("population: 3, ", ""), "tune.yaml:19: optimizer.population: required key missing"),
]


@pytest.mark.parametrize(("edit", "message"), [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_tune_file_exits_2_with_file_line_key(tmp_path, monkeypatch, edit, message):
    monkeypatch.chdir(tmp_path)
    path = tiny(tmp_path)
    text = path.read_text()
    assert edit[0] in text
    path.write_text(text.replace(edit[0], edit[1], 1))
    result = cli("tune", "tune.yaml", "--dry-run")
    assert result.exit_code == 2
    assert result.stderr.startswith(f"error: {message}"), result.stderr
    assert not (tmp_path / "results").exists()


def test_dry_run_prints_the_first_generation_and_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    tiny(tmp_path)
    result = cli("tune", "tune.yaml", "--dry-run")
    assert result.exit_code == 0, result.stderr
    assert "runs: 6 per generation, 12 in the search (at most), + 2 x 2 validation runs" in result.stdout
    assert result.stdout.count("controller.altitude.k1=") == 3
    assert not (tmp_path / "results").exists()


# ---------------------------------------------------------------- end to end


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted 3-generation tiny tune (1 worker)."""
    tmp = tmp_path_factory.mktemp("tune-ref")
    tiny(tmp, generations=3)
    result = run_hsavctl("tune", "tune.yaml", "--workers", "1", cwd=tmp)
    assert result.returncode in (0, 1), result.stderr
    return tmp / "results" / "tiny"


def test_tune_folder_holds_history_best_validation_report_and_summary(reference, tmp_path):
    rows = history(reference)
    assert [(r["generation"], r["candidate"]) for r in rows] == [(g, c) for g in range(3) for c in range(3)]
    for col in ("controller.altitude.k1", "controller.altitude.k_h", "cost", "pass_rate", "cma_sigma",
                "cma_mean.controller.altitude.k1", "mean_elevator_rate_rms_deg_s", "vehicles_seed"):
        assert col in rows[0]
    assert all(2 <= r["controller.altitude.k1"] <= 50 and 0.05 <= r["controller.altitude.k_h"] <= 0.5 for r in rows)
    assert rows[0]["cma_sigma"] == 0.2
    summary = json.loads((reference / "tune.json").read_text())
    best = min(rows, key=lambda r: r["cost"])
    assert summary["best"]["cost"] == best["cost"]
    assert summary["counts"]["runs"] == 3 * 3 * 2
    # every candidate of a generation flew the same vehicles; the generations drew others
    for g in range(3):
        gen = pq.read_table(reference / "generations" / f"g{g:04d}" / "summary.parquet").to_pylist()
        masses = [r["uncertainty.mass"] for r in gen]
        assert masses[0:2] == masses[2:4] == masses[4:6]
    assert pq.read_table(reference / "generations" / "g0001" / "summary.parquet").to_pylist()[0][
        "uncertainty.mass"] != masses[0]
    # best.yaml is a complete scenario that hsavctl run accepts, with the best gains
    from hsavctl.config.loader import load_scenario

    scenario = load_scenario(reference / "best.yaml")
    assert scenario.controller.altitude.k1 == best["controller.altitude.k1"]
    assert run_hsavctl("run", str(reference / "best.yaml"), "--out", str(tmp_path), cwd=tmp_path).returncode == 0
    # both validation sweeps ran on the same vehicles
    val = {n: pq.read_table(reference / "validation" / n / "summary.parquet").to_pylist() for n in ("best", "base")}
    assert [r["uncertainty.mass"] for r in val["best"]] == [r["uncertainty.mass"] for r in val["base"]]
    assert summary["validation"]["best"]["runs"] == 2
    assert summary["validation"]["base"]["pass_rate_wilson_95"] == list(wilson_interval(
        sum(r["pass"] for r in val["base"]), 2))
    assert sorted(summary["report"]) == ["report/cost.png", "report/gains.png", "report/validation.png"]
    assert all((reference / p).stat().st_size > 1000 for p in summary["report"])


def test_same_seed_same_history(reference, tmp_path):
    tiny(tmp_path, generations=3)
    result = run_hsavctl("tune", "tune.yaml", "--workers", "2", cwd=tmp_path)
    assert result.returncode in (0, 1), result.stderr
    assert pq.read_table(tmp_path / "results" / "tiny" / "history.parquet").equals(
        pq.read_table(reference / "history.parquet"))


def test_existing_tune_needs_resume_and_the_same_file(reference, tmp_path):
    out = str(reference.parent)
    again = run_hsavctl("tune", str(reference / "tune.yaml"), "--out", out, cwd=tmp_path)
    assert again.returncode == 2 and "pass --resume to continue it" in again.stderr
    other = tiny(tmp_path, generations=4)
    changed = run_hsavctl("tune", str(other), "--out", out, "--resume", cwd=tmp_path)
    assert changed.returncode == 2 and "a resumed tune needs the same tune file" in changed.stderr


def test_resume_after_sigkill_gives_the_uninterrupted_result(reference, tmp_path):
    tiny(tmp_path, generations=3)
    tune_dir = tmp_path / "results" / "tiny"
    proc = subprocess.Popen([sys.executable, "-m", "hsavctl", "tune", "tune.yaml", "--workers", "1"],
                            cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 120
        while not (tune_dir / "history.parquet").exists() and proc.poll() is None \
                and time.monotonic() < deadline:
            time.sleep(0.02)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == -signal.SIGKILL  # killed, not finished
    assert not (tune_dir / "tune.json").exists()
    assert {r["generation"] for r in history(tune_dir)} <= {0, 1}
    time.sleep(1.0)  # the worker follows its parent (PR_SET_PDEATHSIG)
    result = run_hsavctl("tune", "tune.yaml", "--workers", "1", "--resume", cwd=tmp_path)
    assert result.returncode in (0, 1), result.stderr
    summary = json.loads((tune_dir / "tune.json").read_text())
    assert summary["resumed_from_generation"] >= 1
    assert pq.read_table(tune_dir / "history.parquet").equals(pq.read_table(reference / "history.parquet"))
    assert (tune_dir / "best.yaml").read_text() == (reference / "best.yaml").read_text()


def test_dask_executor_gives_the_same_history_as_local(reference, tmp_path):
    """Two generations on a dask LocalCluster, no validation: the first two generations of the
    local reference (the search does not depend on the number of generations still to come)."""
    pytest.importorskip("distributed")
    path = tiny(tmp_path, generations=2)
    path.write_text(path.read_text().replace("validation: {vehicles: 2, seed: 9, require_pass_rate: 0.5}",
                                             "validation: {vehicles: 0}"))
    result = subprocess.run([sys.executable, "-m", "hsavctl", "tune", "tune.yaml", "--executor", "dask",
                             "--workers", "2"], cwd=tmp_path, capture_output=True, text=True, timeout=600)
    assert result.returncode == 0, result.stderr
    tune_dir = tmp_path / "results" / "tiny"
    summary = json.loads((tune_dir / "tune.json").read_text())
    assert summary["executor"]["kind"] == "dask" and summary["validation"] == {}
    assert history(tune_dir) == [r for r in history(reference) if r["generation"] < 2]


def test_fig1_with_the_tuned_gains_meets_the_fig1_criteria(tmp_path):
    """scenarios/fig1-tuned.yaml (the gains of scenarios/tune/dsc-nn-robust.yaml) on the nominal
    vehicle: within 20 ft of the 2000 ft step at 60 s, the elevator within 5 deg after 1 s."""
    from hsavctl.config.loader import load
    from hsavctl.runner import execute

    run = execute(load(REPO / "scenarios" / "fig1-tuned.yaml"), out_root=tmp_path, recording=False, timeseries=False)
    m = run.metrics
    assert run.status == "ok"
    assert m["altitude_final_error_ft"] <= 20.0
    assert m["elevator_max_abs_after_1s_deg"] <= 5.0


def test_python_api_runs_a_tune_from_names(reference, tmp_path):
    """hsavctl.tuning.tune with the executor by name gives the reference's history."""
    from hsavctl.tuning import tune

    outcome = tune(tiny(tmp_path, generations=3), out=tmp_path / "out", executor="local", workers=1)
    assert outcome.tune_dir == tmp_path / "out" / "tiny"
    assert outcome.summary["executor"] == {"kind": "local", "workers": 1, "scheduler": None}
    assert history(outcome.tune_dir) == history(reference)
