"""The batch integrators and ``simulation.accuracy`` (docs/batch-accuracy.md): the tableaux' order
conditions, which states the additive pairs treat implicitly, the preset's defaults, the pairs
against the reference at a tight tolerance, and batch against reference on a few uncertain
vehicles of the robustness study (its criteria; the decision and the headline metrics' bounds that
docs/batch-accuracy.md states)."""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest
import yaml

from hsavctl.config.loader import load_scenario_and_vehicle
from hsavctl.config.schema import BATCH_ACCURACY, Simulation
from hsavctl.control import layout as L
from tests_support import law_slot
from hsavctl.api import simulate
from hsavctl.sim import core, driver
from hsavctl.sim.tableaux import ARK324, ARK436, BS3
from hsavctl.vehicle.layout import H

REPO = Path(__file__).resolve().parent.parent
TUNED = REPO / "scenarios" / "fig1-tuned.yaml"
STUDY = REPO / "scenarios" / "sweeps" / "robustness-fig1-tuned.yaml"


def _conditions(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> dict[int, list[float]]:
    """Residuals of the order conditions of one tableau, by order (up to 4)."""
    return {1: [b.sum() - 1.0], 2: [b @ c - 1 / 2],
            3: [b @ c**2 - 1 / 3, b @ a @ c - 1 / 6],
            4: [b @ c**3 - 1 / 4, b @ (c * (a @ c)) - 1 / 8, b @ a @ c**2 - 1 / 12, b @ a @ a @ c - 1 / 24]}


@pytest.mark.parametrize("tab", [ARK324, ARK436, BS3], ids=["ark324", "ark436", "bs3"])
def test_additive_pairs_satisfy_their_order_conditions(tab):
    embedded = tab.b - tab.b_error
    for a in (tab.a_explicit, tab.a_implicit):
        assert np.allclose(a.sum(axis=1), tab.c, atol=1e-15)
        for p, res in _conditions(a, tab.b, tab.c).items():
            assert (max(map(abs, res)) < 1e-12) == (p <= tab.order), (p, res)
        emb = _conditions(a, embedded, tab.c)
        assert all(abs(r) < 1e-12 for p in range(1, tab.embedded_order + 1) for r in emb[p])
        assert max(abs(r) for r in emb[tab.embedded_order + 1]) > 1e-6  # the estimate is of the next order
    # The coupling conditions of order 3 (both triangles in one term).
    if tab.order >= 3:
        assert abs(tab.b @ tab.a_explicit @ tab.c - 1 / 6) < 1e-12
        assert abs(tab.b @ tab.a_implicit @ tab.c - 1 / 6) < 1e-12
    # An ESDIRK, stiffly accurate: explicit first stage, one gamma on the diagonal, last row = b.
    if tab.gamma:
        assert tab.a_implicit[0, 0] == 0.0
        assert np.all(np.diag(tab.a_implicit)[1:] == tab.gamma)
        assert np.array_equal(tab.a_implicit[-1], tab.b)


def _problem(*overrides: str):
    scenario, vehicle = load_scenario_and_vehicle(TUNED, list(overrides))
    return driver.build_problem(scenario, vehicle)


def test_stiff_states_are_the_dsc_filters_and_the_delay_states():
    prob = _problem()
    idx, rate = core.stiff_rates(prob.law, prob.ctrl)
    filters = [law_slot(prob, "z2_rad"), law_slot(prob, "z3_rad_s")]
    assert idx.tolist() == filters
    altitude = load_scenario_and_vehicle(TUNED, [])[0].controller.altitude
    tau2, tau3 = altitude.tau2_s, altitude.tau3_s
    assert rate.tolist() == [1.0 / tau2, 1.0 / tau3]
    delayed = _problem("sensors.delay_s=0.02")
    idx, rate = core.stiff_rates(delayed.law, delayed.ctrl)
    assert idx.tolist() == filters + [L.DELAY0 + ch for ch in range(L.N_MEAS)]
    assert rate[2:].tolist() == [2.0 / 0.02] * L.N_MEAS
    # dsc-nn-cf limits its filters' rates: a saturated filter's true rate is 0, so it is not split.
    cf = _problem("controller.kind=dsc-nn-cf")
    assert core.stiff_rates(cf.law, cf.ctrl)[0].size == 0


def test_the_batch_preset_sets_only_what_is_not_given():
    ref = Simulation()
    assert (ref.accuracy, ref.integrator, ref.tolerance) == ("reference", "tsit5", 1e-9)
    batch = Simulation(accuracy="batch")
    assert (batch.integrator, batch.tolerance) == (BATCH_ACCURACY["integrator"], BATCH_ACCURACY["tolerance"])
    assert Simulation(accuracy="batch", tolerance=1e-7).tolerance == 1e-7
    assert Simulation(accuracy="batch", integrator="tsit5").integrator == "tsit5"
    # The resolved section (what scenario.yaml saves, and the run id hashes) holds the choice itself,
    # not the preset's name: it reads back as the same integration, and a reference section's dump
    # is what it was before the preset existed.
    assert "accuracy" not in batch.model_dump() and "accuracy" not in ref.model_dump()
    assert Simulation(**batch.model_dump()).model_dump() == batch.model_dump()
    assert Simulation(integrator="bs3", tolerance=1e-5).model_dump() == batch.model_dump()


@lru_cache(maxsize=None)
def _columns(*overrides: str):
    prob = _problem("simulation.duration_s=2", *overrides)
    rows, code, stats, _ = driver.run_problem(prob)
    return code, stats, rows


@pytest.mark.parametrize("integrator", ["ark324", "ark436", "bs3"])
def test_tight_tolerance_runs_agree_with_the_reference(integrator):
    code, _, ref = _columns()
    code_b, _, rows = _columns(f"simulation.integrator={integrator}", "simulation.tolerance=1e-10")
    assert code == code_b == L.OK
    h = core.COL_STATE + core.OUT_STATE.index(H)
    assert np.max(np.abs(rows[h] - ref[h])) < 1e-4  # ft, on a 2000 ft step


VEHICLES = 6


@lru_cache(maxsize=None)
def _study_runs(accuracy: str):
    spec = yaml.safe_load(STUDY.read_text())
    rng = np.random.default_rng(spec["seed"])
    runs = []
    for _ in range(VEHICLES):
        draws = [f"{k}={rng.uniform(*v['uniform'])!r}" for k, v in spec["parameters"].items()]
        scenario, vehicle = load_scenario_and_vehicle(TUNED, [*draws, "simulation.duration_s=30",
                                                              f"simulation.accuracy={accuracy}"])
        runs.append(simulate(scenario, vehicle))
    return spec["criteria"], runs


def _passes(run, criteria) -> bool:
    return run.status.value == "ok" and all(
        math.isfinite(run.metrics[m]) and run.metrics[m] <= bound["max"] for m, bound in criteria.items())


# Bounds of docs/batch-accuracy.md ("Batch against reference").
BOUNDS = {"altitude_final_error_ft": 1e-3, "altitude_overshoot_pct": 1e-3, "elevator_max_abs_after_1s_deg": 0.05,
          "velocity_max_abs_error_ft_s": 1e-2, "altitude_settling_time_s": 0.05, "throttle_max": 1e-4}


def test_batch_decisions_and_headline_metrics_match_the_reference_on_uncertain_vehicles():
    criteria, ref = _study_runs("reference")
    _, batch = _study_runs("batch")
    assert {r.scenario.simulation.integrator for r in batch} == {BATCH_ACCURACY["integrator"]}
    assert [_passes(r, criteria) for r in batch] == [_passes(r, criteria) for r in ref]
    for name, bound in BOUNDS.items():
        diffs = [abs(b.metrics[name] - r.metrics[name]) if math.isfinite(b.metrics[name] + r.metrics[name])
                 else (0.0 if math.isfinite(b.metrics[name]) == math.isfinite(r.metrics[name]) else math.inf)
                 for b, r in zip(batch, ref)]
        assert max(diffs, default=0.0) <= bound, (name, diffs)


def test_a_sweep_override_flies_every_run_at_batch_accuracy(tmp_path):
    from hsavctl.sweep.expand import load_sweep

    spec = yaml.safe_load(STUDY.read_text())
    spec.update(base=str(TUNED), samples=3, overrides=["outputs.recording=false", "simulation.accuracy=batch"])
    path = tmp_path / "batch.yaml"
    path.write_text(yaml.safe_dump(spec))
    runs = load_sweep(path).runs
    assert len(runs) == 3
    assert {(r.scenario.simulation.accuracy, r.scenario.simulation.integrator, r.scenario.simulation.tolerance)
            for r in runs} == {("batch", "bs3", 1e-5)}
