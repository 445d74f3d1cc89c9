"""hsavctl falsify: the margin's definition (docs/falsification.md), the falsify file's checks, the
restarts of the search on a margin computed without simulating, and end-to-end searches of 8 + 8
runs of 2 s: the falsify folder, worst.yaml reproducing the recorded margin to the bit, same seed ->
same history.parquet, resume after SIGKILL giving the uninterrupted result, folders hsavctl did not
write left alone."""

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
from conftest import REPO
from typer.testing import CliRunner

from hsavctl.falsification.margin import grade
from hsavctl.falsification.plan import default_population, load_falsify
from hsavctl.sweep.schema import Criterion

BASE = REPO / "scenarios" / "fig1-altitude-step.yaml"

TINY = """\
name: tiny
base: {base}
overrides: [simulation.duration_s=2, outputs.recording=false]
search:
  uncertainty.mass: {{low: -0.05, high: 0.05}}
  uncertainty.c_l: {{low: -0.05, high: 0.05}}
criteria:
  elevator_max_abs_after_1s_deg: {{max: 3}}
  velocity_max_abs_error_ft_s: {{max: 1}}
margin: {{scales: {{velocity_max_abs_error_ft_s: 0.5}}}}
optimizer: {{restarts: ipop, budget: {budget}, population: 4, sigma0: 0.3, seed: 3}}
baseline: {{seed: 4}}
"""


def tiny(folder: Path, budget: int = 8, name: str = "falsify.yaml") -> Path:
    path = folder / name
    path.write_text(TINY.format(base=BASE, budget=budget), encoding="utf-8")
    return path


def cli(*args: str):
    from hsavctl.cli.main import app

    return CliRunner().invoke(app, list(args))


def hsavctl(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "hsavctl", *args], cwd=cwd, capture_output=True, text=True,
                          timeout=600)


def history(folder: Path) -> list[dict]:
    return pq.read_table(folder / "history.parquet").to_pylist()


# ---------------------------------------------------------------- the margin


MAX5 = {"m": Criterion(max=5.0)}


def test_margin_of_a_finished_run_is_the_squashed_smallest_slack():
    ok = {"status": "ok", "stop_time_s": 60.0}
    # slack (5 - 4) / 5 = 0.2 -> 0.2 / 1.2; a miss (5 - 7.5) / 5 = -0.5 -> -0.5 / 1.5
    assert grade({**ok, "metrics": {"m": 4.0}}, MAX5, {"m": 5.0}, 60.0).margin == 0.2 / 1.2
    g = grade({**ok, "metrics": {"m": 7.5}}, MAX5, {"m": 5.0}, 60.0)
    assert (g.margin, g.violated, g.slacks) == (-0.5 / 1.5, "m", {"m": -0.5})
    # the scale divides the slack; a min bound counts from below; two bounds: the nearer one
    assert grade({**ok, "metrics": {"m": 4.0}}, MAX5, {"m": 0.5}, 60.0).slacks == {"m": 2.0}
    both = {"m": Criterion(min=1.0, max=5.0)}
    assert grade({**ok, "metrics": {"m": 1.5}}, both, {"m": 2.0}, 60.0).slacks == {"m": 0.25}
    assert grade({**ok, "metrics": {"m": 4.0}}, both, {"m": 2.0}, 60.0).slacks == {"m": 0.5}
    # the run's margin is its worst criterion's
    two = {"a": Criterion(max=10.0), "b": Criterion(max=1.0)}
    g = grade({**ok, "metrics": {"a": 5.0, "b": 1.2}}, two, {"a": 10.0, "b": 1.0}, 60.0)
    assert g.violated == "b" and g.margin == pytest.approx(-0.2 / 1.2, rel=1e-12)
    # a metric that never settled fails with the margin -1
    g = grade({**ok, "metrics": {"m": None}}, MAX5, {"m": 5.0}, 60.0)
    assert (g.margin, g.violated) == (-1.0, "m")


def test_margin_of_a_run_that_did_not_finish_grows_with_its_stop_time():
    def margin(status, stop):
        return grade({"status": status, "stop_time_s": stop, "metrics": {}}, MAX5, {"m": 5.0}, 60.0)

    assert margin("diverged", 0.0).margin == -2.0
    assert margin("diverged", 15.0).margin == -1.75
    assert margin("diverged", 60.0).margin == -1.0
    assert margin("diverged", 15.0).violated == "diverged"
    assert (margin("failed", None).margin, margin("failed", None).violated) == (-2.0, "failed")


@pytest.mark.parametrize("value", [0.0, 2.5, 4.999999999999999, 5.0, 5.000000000000001, 6.0, 100.0, 1e300])
def test_margin_is_negative_exactly_when_the_run_fails_the_sweep_rule(value):
    from hsavctl.sweep.folder import row_passes

    for scale in (5.0, 1e-300, 1e300):
        g = grade({"status": "ok", "metrics": {"m": value}}, MAX5, {"m": scale}, 60.0)
        row = {"status": "ok", "pass_m": MAX5["m"].passes(value)}
        assert (g.margin < 0) == (not row_passes(row, MAX5)), (value, scale, g)
        assert -1.0 <= g.margin <= 1.0


# ---------------------------------------------------------------- the file


BAD = [
    ("unknown-key", ("sigma0: 0.3,", "sigma0: 0.3, sigmo: 1,"),
     "falsify.yaml:11: optimizer.sigmo: unknown key; did you mean 'sigma0'?"),
    ("low-above-high", ("uncertainty.c_l: {low: -0.05, high: 0.05}", "uncertainty.c_l: {low: 0.06, high: 0.05}"),
     "falsify.yaml:6: search.uncertainty.c_l: low (0.06) must be below high (0.05)"),
    ("bad-path", ("uncertainty.c_l:", "uncertainty.cl:"),
     "falsify.yaml:6: uncertainty.cl: unknown key; did you mean 'c_l'?"),
    ("unknown-metric", ("  velocity_max_abs_error_ft_s: {max: 1}", "  velocity_max_abs_error: {max: 1}"),
     "falsify.yaml:9: criteria.velocity_max_abs_error: unknown metric; did you mean 'velocity_max_abs_error_ft_s'?"),
    ("scale-not-a-criterion", ("scales: {velocity_max_abs_error_ft_s: 0.5}", "scales: {altitude_final_error_ft: 0.5}"),
     "falsify.yaml:10: margin.scales.altitude_final_error_ft: is not a criterion; give the scale of a metric "
     "under 'criteria' (elevator_max_abs_after_1s_deg, velocity_max_abs_error_ft_s)"),
    ("zero-bound-no-scale", ("elevator_max_abs_after_1s_deg: {max: 3}", "elevator_max_abs_after_1s_deg: {max: 0}"),
     "falsify.yaml:8: criteria.elevator_max_abs_after_1s_deg: its bound is 0, which cannot scale its slack; "
     "give 'margin: {scales: {elevator_max_abs_after_1s_deg: S}}' in the metric's unit"),
    ("bad-restarts", ("restarts: ipop", "restarts: lpop"), "falsify.yaml:11: optimizer.restarts: "),
    ("no-budget", ("budget: 8, ", ""), "falsify.yaml:11: optimizer.budget: required key missing"),
]


@pytest.mark.parametrize(("edit", "message"), [b[1:] for b in BAD], ids=[b[0] for b in BAD])
def test_bad_falsify_file_exits_2_with_file_line_key(tmp_path, monkeypatch, edit, message):
    monkeypatch.chdir(tmp_path)
    path = tiny(tmp_path)
    text = path.read_text()
    assert edit[0] in text
    path.write_text(text.replace(edit[0], edit[1], 1))
    result = cli("falsify", "falsify.yaml", "--dry-run")
    assert result.exit_code == 2
    assert result.stderr.startswith(f"error: {message}"), result.stderr
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "results").exists()


def test_dry_run_prints_the_plan_and_writes_nothing(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    tiny(tmp_path)
    result = cli("falsify", "falsify.yaml", "--dry-run")
    assert result.exit_code == 0, result.stderr
    assert "CMA-ES with ipop restarts, budget 8 runs, population 4, sigma0 0.3, seed 3" in result.stdout
    assert "velocity_max_abs_error_ft_s: max 1 (scale 0.5)" in result.stdout
    assert result.stdout.count("uncertainty.mass=") == 4 + 1  # generation 0, baseline sample 0
    assert not (tmp_path / "results").exists()


def test_default_population_is_pycmas():
    from hsavctl.falsification.search import new_es

    for d in (1, 2, 7, 20):
        assert default_population(d) == new_es([0.5] * d, 0.3, None, 1).popsize


# ---------------------------------------------------------------- the restarts, on a margin without simulation


class FakeHistory:
    """Answers every batch with margin = f(u): records what the search asked."""

    def __init__(self, f):
        self.f, self.batches = f, []

    def evaluate(self, method, batch, us, meta):
        self.batches.append((method, batch, [list(map(float, u)) for u in us], list(meta)))
        return [self.f(u) for u in us]


def _plan(tmp_path, **optimizer):
    path = tiny(tmp_path)
    text = path.read_text().replace("optimizer: {restarts: ipop, budget: 8, population: 4, sigma0: 0.3, seed: 3}",
                                    "optimizer: " + json.dumps(optimizer))
    path.write_text(text)
    return load_falsify(path)


def test_ipop_doubles_the_population_and_spends_exactly_the_budget(tmp_path):
    from hsavctl.falsification.search import cma_search

    plan = _plan(tmp_path, restarts="ipop", budget=100, population=4, sigma0=0.3, seed=7)
    fake = FakeHistory(lambda u: 1.0)  # flat: pycma stops each run after a few generations
    stopped = cma_search(plan, fake)
    assert [r["popsize"] for r in stopped.restarts] == [4 * 2 ** k for k in range(len(stopped.restarts))]
    assert len(stopped.restarts) >= 3
    assert sum(len(b[2]) for b in fake.batches) == 100 == sum(r["runs"] for r in stopped.restarts)
    assert [b[1] for b in fake.batches] == list(range(len(fake.batches)))
    assert all(0.0 <= x <= 1.0 for b in fake.batches for u in b[2] for x in u)
    again = FakeHistory(lambda u: 1.0)
    cma_search(plan, again)
    assert again.batches == fake.batches  # reproducible from the seed


def test_bipop_alternates_large_and_small_runs_by_their_budgets(tmp_path):
    from hsavctl.falsification.search import cma_search

    plan = _plan(tmp_path, restarts="bipop", budget=400, population=4, sigma0=0.3, seed=7)
    stopped = cma_search(plan, FakeHistory(lambda u: 1.0))
    runs = stopped.restarts
    assert runs[0]["regime"] == "first" and runs[1]["regime"] == "large" and runs[1]["popsize"] == 8
    small = large = 0
    for r in runs:
        if r["restart"] > 0:  # the rule: small while the small runs have used fewer runs than the large
            assert r["regime"] == ("small" if small < max(1, large) else "large")
        if r["regime"] == "large":
            large += r["runs"]
        else:
            small += r["runs"]
    assert {"small", "large"} <= {r["regime"] for r in runs}
    for r in runs:
        if r["regime"] == "small":
            assert 4 <= r["popsize"] and r["sigma0"] <= 0.3


def test_stop_at_first_ends_the_search_after_the_batch_of_the_first_failure(tmp_path):
    from hsavctl.falsification.search import cma_search

    plan = _plan(tmp_path, restarts="bipop", budget=200, population=4, sigma0=0.3, seed=7, stop_at_first=True)
    fake = FakeHistory(lambda u: u[0] + u[1] - 0.5)  # fails in the corner u < (0.5, 0.5) of the box
    stopped = cma_search(plan, fake)
    margins = [fake.f(u) for b in fake.batches for u in b[2]]
    assert any(m < 0 for m in margins[-4:]) and not any(m < 0 for m in margins[:-4])
    assert stopped.restarts[-1]["stop"] == "first failure"


# ---------------------------------------------------------------- end to end


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """An uninterrupted tiny falsification (1 worker): 8 search runs and 8 baseline runs of 2 s."""
    tmp = tmp_path_factory.mktemp("falsify-ref")
    tiny(tmp)
    result = hsavctl("falsify", "falsify.yaml", "--workers", "1", cwd=tmp)
    assert result.returncode in (0, 1), result.stderr
    return tmp / "results" / "tiny", result


def test_falsify_folder_holds_history_worst_report_and_summary(reference):
    folder, result = reference
    rows = history(folder)
    assert [(r["method"], r["run"]) for r in rows] == [("search", k) for k in range(1, 9)] + [
        ("baseline", k) for k in range(1, 9)]
    assert [r["batch"] for r in rows] == [0] * 4 + [1] * 4 + [0] * 8  # the baseline: one batch
    for r in rows:
        assert -0.05 <= r["uncertainty.mass"] <= 0.05 and -0.05 <= r["uncertainty.c_l"] <= 0.05
        assert r["uncertainty.mass"] == pytest.approx(-0.05 + 0.1 * r["u.uncertainty.mass"], abs=1e-15)
        crit = {"elevator_max_abs_after_1s_deg": 3.0, "velocity_max_abs_error_ft_s": 1.0}
        fails = r["status"] != "ok" or any(r[m] > b for m, b in crit.items())
        assert (r["margin"] < 0) == fails
    summary = json.loads((folder / "falsify.json").read_text())
    for method in ("search", "baseline"):
        rs = [r for r in rows if r["method"] == method]
        best = min(rs, key=lambda r: r["margin"])
        s = summary[method]
        assert (s["smallest_margin"], s["run"], s["runs"]) == (best["margin"], best["run"], 8)
        assert s["vehicle"] == {"uncertainty.mass": best["uncertainty.mass"], "uncertainty.c_l": best["uncertainty.c_l"]}
        assert s["first_failure_run"] == next((r["run"] for r in rs if r["margin"] < 0), None)
    assert summary["falsified"] == any(r["margin"] < 0 for r in rows)
    assert result.returncode == (1 if summary["falsified"] else 0)
    assert summary["worst"]["margin"] == min(r["margin"] for r in rows)
    assert summary["worst"]["rerun_reproduces_margin"] is True
    assert summary["margin_scales"] == {"elevator_max_abs_after_1s_deg": 3.0, "velocity_max_abs_error_ft_s": 0.5}
    assert sorted(summary["report"]) == ["report/margin.png", "report/vehicles.png", "report/worst-response.png"]
    assert all((folder / p).stat().st_size > 1000 for p in summary["report"])
    assert (folder / "worst" / "timeseries.parquet").is_file()


def test_hsavctl_run_worst_yaml_reproduces_the_recorded_margin_to_the_bit(reference, tmp_path):
    folder, _ = reference
    summary = json.loads((folder / "falsify.json").read_text())
    result = hsavctl("run", str(folder / "worst.yaml"), "--out", str(tmp_path), cwd=tmp_path)
    assert result.returncode in (0, 1), result.stderr
    (run_dir,) = [p for p in tmp_path.iterdir() if (p / "summary.json").is_file()]
    run = json.loads((run_dir / "summary.json").read_text())
    plan = load_falsify(folder / "falsify.yaml")
    again = grade(run, plan.falsify.criteria, plan.scales, 2.0)
    assert again.margin == summary["worst"]["margin"]  # the same float, not approximately
    assert math.copysign(1.0, again.margin) == math.copysign(1.0, summary["worst"]["margin"])


def test_same_seed_same_history_on_two_workers(reference, tmp_path):
    folder, _ = reference
    tiny(tmp_path)
    result = hsavctl("falsify", "falsify.yaml", "--workers", "2", cwd=tmp_path)
    assert result.returncode in (0, 1), result.stderr
    assert pq.read_table(tmp_path / "results" / "tiny" / "history.parquet").equals(
        pq.read_table(folder / "history.parquet"))


def test_resume_after_sigkill_gives_the_uninterrupted_result(reference, tmp_path):
    folder, _ = reference
    tiny(tmp_path)
    out = tmp_path / "results" / "tiny"
    proc = subprocess.Popen([sys.executable, "-m", "hsavctl", "falsify", "falsify.yaml", "--workers", "1"],
                            cwd=tmp_path, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        deadline = time.monotonic() + 300
        while not (out / "history.parquet").exists() and proc.poll() is None and time.monotonic() < deadline:
            time.sleep(0.02)
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
    finally:
        if proc.poll() is None:
            proc.kill()
    assert proc.returncode == -signal.SIGKILL  # killed, not finished
    assert not (out / "falsify.json").exists()
    assert len(history(out)) < 16
    time.sleep(1.0)  # the worker follows its parent (PR_SET_PDEATHSIG)
    again = hsavctl("falsify", "falsify.yaml", "--workers", "1", cwd=tmp_path)
    assert again.returncode == 2 and "pass --resume to continue it" in again.stderr
    result = hsavctl("falsify", "falsify.yaml", "--workers", "1", "--resume", cwd=tmp_path)
    assert result.returncode in (0, 1), result.stderr
    summary = json.loads((out / "falsify.json").read_text())
    assert summary["counts"]["runs_replayed"] >= 4
    assert pq.read_table(out / "history.parquet").equals(pq.read_table(folder / "history.parquet"))
    assert (out / "worst.yaml").read_text() == (folder / "worst.yaml").read_text()
    ref = json.loads((folder / "falsify.json").read_text())
    assert {k: summary[k] for k in ("search", "baseline", "worst")} == {k: ref[k] for k in ("search", "baseline", "worst")}


def test_dask_executor_gives_the_same_history_as_local(reference, tmp_path):
    pytest.importorskip("distributed")
    folder, _ = reference
    tiny(tmp_path)
    result = hsavctl("falsify", "falsify.yaml", "--executor", "dask", "--workers", "2", cwd=tmp_path)
    assert result.returncode in (0, 1), result.stderr
    out = tmp_path / "results" / "tiny"
    assert json.loads((out / "falsify.json").read_text())["executor"]["kind"] == "dask"
    assert pq.read_table(out / "history.parquet").equals(pq.read_table(folder / "history.parquet"))


def test_a_resumed_search_needs_the_same_file(reference, tmp_path):
    folder, _ = reference
    other = tiny(tmp_path, budget=12)
    result = hsavctl("falsify", str(other), "--out", str(folder.parent), "--resume", cwd=tmp_path)
    assert result.returncode == 2 and "a resumed search needs the same falsify file" in result.stderr


def test_a_folder_hsavctl_did_not_write_is_left_untouched(tmp_path):
    tiny(tmp_path)
    mine = tmp_path / "results" / "tiny"
    mine.mkdir(parents=True)
    (mine / "notes.txt").write_text("mine")
    result = hsavctl("falsify", "falsify.yaml", "--resume", cwd=tmp_path)
    assert result.returncode == 2
    assert "holds files hsavctl falsify did not write; it is left untouched" in result.stderr
    assert sorted(p.name for p in mine.iterdir()) == ["notes.txt"]


def test_python_api_falsify_is_the_function_whatever_was_imported_first():
    import hsavctl
    import hsavctl.falsification.run  # noqa: F401

    assert callable(hsavctl.falsify) and hsavctl.falsify.__module__ == "hsavctl.falsification"
    assert hsavctl.FalsifyOutcome is hsavctl.falsification.run.FalsifyOutcome
