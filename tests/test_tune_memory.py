"""hsavctl tune refuses, when its file is loaded, a tune whose generation batch, history or validation
sweep cannot fit in memory (hsavctl/tuning/memory.py), as hsavctl sweep refuses a sweep: exit 2,
one line naming the file, the line and the key to lower, nothing written."""

from __future__ import annotations

import gc
import tracemalloc

import pytest
from test_tune import cli, tiny

import hsavctl.tuning.memory as memory
from hsavctl.tuning.plan import load_tune


def _edit(path, *pairs):
    text = path.read_text()
    for old, new in pairs:
        assert old in text, old
        text = text.replace(old, new, 1)
    path.write_text(text)


def _refused(tmp_path, monkeypatch, where: str, *parts: str) -> str:
    monkeypatch.chdir(tmp_path)
    result = cli("tune", "tune.yaml", "--out", "out")
    assert result.exit_code == 2, result.output
    err = result.stderr
    assert err.startswith(f"error: tune.yaml:{where}: the tune needs about "), err
    assert err.count("\n") == 1 and "GiB of memory at once" in err and "Traceback" not in err, err
    for part in parts:
        assert part in err, err
    assert not (tmp_path / "out").exists()
    return err


def test_a_generation_that_cannot_fit_is_refused(tmp_path, monkeypatch):
    _edit(tiny(tmp_path), ("per_generation: 2", "per_generation: 100000"), ("population: 3", "population: 10000"))
    _refused(tmp_path, monkeypatch, "8: vehicles.per_generation",
             "a generation's 1,000,000,000 runs (optimizer.population x vehicles.per_generation)",
             "lower vehicles.per_generation (100,000) or optimizer.population (10,000)")
    monkeypatch.chdir(tmp_path)
    assert cli("tune", "tune.yaml", "--dry-run").exit_code == 2  # a dry run checks the same


def test_a_history_that_cannot_fit_is_refused(tmp_path, monkeypatch):
    _edit(tiny(tmp_path), ("population: 3", "population: 10000"), ("generations: 2", "generations: 100000"))
    _refused(tmp_path, monkeypatch, "19: optimizer.generations",
             "the history's 1,000,000,000 candidates (optimizer.population x optimizer.generations)",
             "lower optimizer.generations (100,000) or optimizer.population (10,000)")


def test_a_validation_sweep_that_cannot_fit_is_refused(tmp_path, monkeypatch):
    _edit(tiny(tmp_path), ("vehicles: 2, seed: 9", "vehicles: 10000, seed: 9"))
    monkeypatch.setattr(memory, "memory_budget_bytes", lambda: 100 * 2**20)  # 10,000 runs need ~0.4 GiB
    _refused(tmp_path, monkeypatch, "20: validation.vehicles", "a validation sweep's 10,000 runs",
             "lower validation.vehicles (10,000)")


def test_a_tune_that_fits_is_not_refused(tmp_path):
    plan = load_tune(tiny(tmp_path))
    parts = memory.estimate_tune_bytes(plan.tune, plan.scenario(plan.start))
    assert memory.tune_memory_problem(plan.tune, plan.scenario(plan.start)) is None
    assert 0 < parts["history"] < parts["validation"] < parts["generation"]  # 6 rows, 2 runs, 6 runs


def test_the_estimate_covers_a_generation_and_the_history_rows(tmp_path):
    """A generation's plan with its tasks, and the history's rows as search() builds them, measured."""
    from hsavctl.sweep.tasks import RunTask
    from hsavctl.tuning.generation import _sweep_plan
    from hsavctl.tuning.search import _new_es, _state_summary

    path = tiny(tmp_path)
    _edit(path, ("per_generation: 2", "per_generation: 40"))
    plan = load_tune(path)
    es = _new_es(plan)
    candidates = [plan.decode(x) for x in es.ask()]
    _sweep_plan(plan, 0, candidates)  # imports and caches outside the measurement
    state = _state_summary(es, plan)
    gc.collect()
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        sweep_plan, ids, _ = _sweep_plan(plan, 1, candidates)
        tasks = [RunTask(r.index, r.run_id, r.scenario.model_dump(mode="json"), {}, "/runs", None)
                 for r in sweep_plan.runs]
        gc.collect()
        batch = tracemalloc.get_traced_memory()[0] - before
        before = tracemalloc.get_traced_memory()[0]
        rows = [{"generation": g, "candidate": c, **{k: v * (1 + g * 1e-9) for k, v in gains.items()},
                 "cost": 1.5 + g + c, "pass_rate": 0.5 / (g + 1), "passed": g, "runs": 40,
                 "failure_upper": 0.1 / (c + 1),
                 **{f"mean_{k}": 2.5 / (g + 1) for k in plan.tune.objective.metrics}, **state,
                 "cma_evaluations": 3 * g + c, "vehicles_seed": 2**62 + g}
                for g in range(200) for c, gains in enumerate(candidates)]
        gc.collect()
        history = tracemalloc.get_traced_memory()[0] - before
    finally:
        tracemalloc.stop()
    assert len(tasks) == len(ids) == 3 * 40
    assert len(rows[0]) == memory._history_columns(plan.tune)  # the columns of history.parquet
    tune = plan.tune.model_copy(update={"optimizer": plan.tune.optimizer.model_copy(update={"generations": 200})})
    parts = memory.estimate_tune_bytes(tune, sweep_plan.runs[0].scenario)
    # the estimate also counts the summaries, summary rows and looked-up rows still to come (~11 kB a run)
    assert batch < parts["generation"] < batch + 120 * 40_000, (batch, parts)
    assert history < parts["history"] < 3 * history, (history, parts)


@pytest.mark.parametrize("vehicles", [0, 2])
def test_no_validation_costs_nothing(tmp_path, vehicles):
    path = tiny(tmp_path)
    _edit(path, ("vehicles: 2, seed: 9", f"vehicles: {vehicles}, seed: 9"))
    plan = load_tune(path)
    assert (memory.estimate_tune_bytes(plan.tune, plan.scenario(plan.start))["validation"] == 0) == (vehicles == 0)


def test_a_dry_run_prints_the_estimate(tmp_path, monkeypatch):
    from hsavctl.cli.inspect import human_size

    plan = load_tune(tiny(tmp_path))
    parts = memory.estimate_tune_bytes(plan.tune, plan.scenario(plan.start))
    monkeypatch.chdir(tmp_path)
    result = cli("tune", "tune.yaml", "--dry-run")
    assert result.exit_code == 0, result.stderr
    assert (f"memory: about {human_size(parts['history'] + parts['generation'])} at once (a generation "
            f"{human_size(parts['generation'])}, the history {human_size(parts['history'])}, a validation sweep "
            f"{human_size(parts['validation'])})") in result.stdout
