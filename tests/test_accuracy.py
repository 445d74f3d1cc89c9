"""Accuracy of the integrators on the closed loop (Fig. 1 scenario): observed orders of
convergence, and how far the default settings are from a finer integration.

Where the error lives: the slow plant states (altitude, velocity, flight-path angle) are integrated
to round-off already at the default settings (differences ~1e-9 ft on 112,000 ft); the error of an
explicit integrator sits in the fast states of the DSC filters (1 / tau = 200 1/s) -- z3, the pitch
rate and the elevator, which contains z3'. The order tests therefore measure the pitch-rate trace.

Measured on the development machine (numbers in the asserts' messages when they fail):

- rk4, fixed step h = 0.5, 0.25, 0.125 ms over 1 s: pitch-rate differences 1.0e-8, 5.5e-10,
  3.2e-11 rad/s -> observed order 4.20, 4.08 (elevator 4.46, 4.25: the algebraic elevator reaches
  the asymptotic regime later). Above h ~ 5 ms rk4 is near its stability limit (error jumps 1000x).
- the 5(4) pairs with tolerance 1e-2 (never rejects) and step_s h = 4, 2, 1, 0.5 ms over 1 s: the
  step is then h except for the first few steps after t = 0 (1e-4 s growing by 5x). Pitch-rate
  differences: tsit5 1.2e-7, 2.6e-9, 4.6e-11 rad/s (least-squares slope 5.67); dopri5 2.5e-7,
  6.9e-9, 1.6e-10 (5.29). Both approach 5 from above as h shrinks (the stiff filter modes add
  h^6 lambda terms), until a round-off floor (~3e-12 rad/s in q) below h = 0.5 ms.
- tsit5 (the default) error against a 1e-13 run vs tolerance 1e-6 ... 1e-10, over 5 s: slope 1.05
  (pitch rate), 1.09 (elevator) per decade, i.e. global error ~ tolerance^1.05.
- (b) default (tsit5 with dense output, tolerance 1e-9, step_s 10 ms) vs quarter step: altitude
  1.0e-9 ft.
- (c) default vs half step: largest relative change 2.1e-7 of range (elevator); pitch rate 3.3e-9;
  everything else <= 2e-10. (Without dense output: 1.9e-7; dopri5: 2.8e-7.)
"""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path

import numpy as np
import pytest

from hsavctl.config.loader import load_scenario_and_vehicle
from hsavctl.sim import core, driver
from hsavctl.sim.columns import name_columns

REPO = Path(__file__).resolve().parent.parent
FIG1 = REPO / "scenarios" / "fig1-altitude-step.yaml"

DEFAULT_STEP_S = 0.01  # schema defaults of Simulation (asserted below, so a change is noticed)
DEFAULT_TOLERANCE = 1e-9


@lru_cache(maxsize=None)
def _run(*overrides: str) -> dict[str, np.ndarray]:
    """Fig. 1 with ``--set`` style overrides; named columns plus ``_stats``."""
    scenario, vehicle = load_scenario_and_vehicle(FIG1, list(overrides))
    prob = driver.build_problem(scenario, vehicle)
    rows, code, stats, _ = driver.run_problem(prob)
    assert code == 0, f"run {overrides} diverged: status {code}"
    cols = name_columns(rows, prob.law_columns)
    cols["_stats"] = stats
    return cols


def _orders(traces: list[np.ndarray]) -> list[float]:
    """Observed orders log2(|y_h - y_h/2| / |y_h/2 - y_h/4|) from traces at halving steps."""
    d = [float(np.max(np.abs(a - b))) for a, b in zip(traces, traces[1:])]
    return [math.log2(d[i] / d[i + 1]) for i in range(len(d) - 1)]


def test_defaults_are_what_the_accuracy_statements_refer_to():
    scenario, _ = load_scenario_and_vehicle(FIG1)
    assert scenario.simulation.integrator == "tsit5"
    assert scenario.simulation.step_s == DEFAULT_STEP_S
    assert scenario.simulation.tolerance == DEFAULT_TOLERANCE


def test_rk4_observed_order_is_four():
    steps = [5e-4, 2.5e-4, 1.25e-4]  # divide the 10 ms output interval: no truncated steps
    traces = [_run("simulation.duration_s=1", "simulation.integrator=rk4", f"simulation.step_s={h}")
              for h in steps]
    orders = _orders([t["pitch_rate_rad_s"] for t in traces])
    assert all(abs(p - 4.0) <= 0.3 for p in orders), f"rk4 observed orders {orders}"


@pytest.mark.parametrize("integrator", ["tsit5", "dopri5"])
def test_embedded_pairs_at_fixed_step_observe_order_five(integrator):
    # Tolerance 1e-2 (the schema's loosest): every step is accepted (checked), so the step is
    # step_s except the first few after t = 0. The stiff filter modes (h^6 lambda terms) make the
    # estimate a little above 5 at these steps (tsit5 5.67, dopri5 5.29); an order-4 or order-6
    # method would be outside the bounds. Below h = 0.5 ms the differences reach round-off.
    steps = [4e-3, 2e-3, 1e-3, 5e-4]
    # Every output row a step end (no dense output): the method's own values, not its interpolant.
    traces = [_run("simulation.duration_s=1", f"simulation.integrator={integrator}", "simulation.tolerance=1e-2",
                   "simulation.dense_output=false", f"simulation.step_s={h}") for h in steps]
    assert all(t["_stats"][5] == 0 for t in traces), "a step was rejected: not fixed-step-like"
    d = [float(np.max(np.abs(a["pitch_rate_rad_s"] - b["pitch_rate_rad_s"]))) for a, b in zip(traces, traces[1:])]
    slope = np.polyfit(np.log2(steps[:-1]), np.log2(d), 1)[0]
    assert 4.7 <= slope <= 5.85, f"{integrator} observed order {slope:.2f} (differences {d})"


def test_default_integrator_error_scales_like_the_tolerance():
    ref = _run("simulation.duration_s=5", "simulation.tolerance=1e-13")
    tols = [1e-6, 1e-7, 1e-8, 1e-9, 1e-10]
    for key in ("pitch_rate_rad_s", "elevator_rad"):
        err = [float(np.max(np.abs(_run("simulation.duration_s=5", f"simulation.tolerance={t}")[key] - ref[key])))
               for t in tols]
        slope = np.polyfit(np.log10(tols), np.log10(err), 1)[0]
        assert 0.85 <= slope <= 1.25, f"{key}: error ~ tolerance^{slope:.2f} (errors {err})"


def _order_conditions(a: np.ndarray, b: np.ndarray, c: np.ndarray, order: int, theta: float = 1.0) -> list[float]:
    """Residuals of the Runge-Kutta order conditions (the rooted trees) up to ``order`` (<= 5):
    sum_i b_i Phi_i(tree) = theta^p / gamma(tree); theta < 1 for a continuous extension's b(theta)."""
    ac = a @ c
    trees = [(1, b.sum(), 1.0), (2, b @ c, 1 / 2),
             (3, b @ c**2, 1 / 3), (3, b @ ac, 1 / 6),
             (4, b @ c**3, 1 / 4), (4, (b * c) @ ac, 1 / 8), (4, b @ a @ c**2, 1 / 12), (4, b @ a @ ac, 1 / 24),
             (5, b @ c**4, 1 / 5), (5, (b * c**2) @ ac, 1 / 10), (5, (b * c) @ a @ c**2, 1 / 15),
             (5, (b * c) @ a @ ac, 1 / 30), (5, b @ ac**2, 1 / 20), (5, b @ a @ c**3, 1 / 20),
             (5, b @ a @ (c * ac), 1 / 40), (5, b @ a @ a @ c**2, 1 / 60), (5, b @ a @ a @ ac, 1 / 120)]
    return [got - theta**p * want for p, got, want in trees if p <= order]


@pytest.mark.parametrize("name", ["_TSIT5", "_DOPRI5"])
def test_embedded_pair_coefficients_satisfy_the_order_conditions(name):
    # The tableau as the core reads it: rows 0-6 a_ij (row 6 = b, first same as last), row 7 the
    # error weights e = b - b_hat, row 8 the nodes. Tsitouras' coefficients are given to 16
    # digits (the residuals reach 1e-14 on coefficients near -13); a digit mistyped anywhere in
    # the first 12 breaks a condition by 1e-12 or more.
    from hsavctl.sim import core

    tab = getattr(core, name)
    a, e, c = tab[:7], tab[7], tab[8]
    b = a[6]
    np.testing.assert_allclose(a.sum(axis=1), c, atol=1e-15)
    assert max(abs(r) for r in _order_conditions(a, b, c, 5)) < 1e-13  # the solution: order 5
    b_hat = b - e
    assert max(abs(r) for r in _order_conditions(a, b_hat, c, 4)) < 1e-13  # the estimate: order 4
    assert max(abs(r) for r in _order_conditions(a, b_hat, c, 5)) > 1e-4  # and not order 5


def test_tsit5_continuous_extension_is_order_four_and_ends_on_the_step():
    from hsavctl.sim import core

    tab = core._TSIT5
    a, c = tab[:7], tab[8]
    r = core._TSIT5_DENSE
    for theta in (0.1, 0.37, 0.5, 0.81, 1.0):
        b_theta = r @ theta ** np.arange(1, 5)
        res = _order_conditions(a, b_theta, c, 4, theta)  # a continuous extension of order 4
        assert max(abs(x) for x in res) < 1e-13, (theta, res)
    np.testing.assert_allclose(r.sum(axis=1), a[6], atol=5e-15)  # b_i(1) = b_i: continuous at step ends


def test_dense_output_rows_agree_with_rows_at_step_ends():
    # The same run with every output time a step end: the rows differ by the interpolant's error
    # and by the different step sequence (each run is ~2e-7 of the elevator's range from a run at
    # 1e-12). Measured: elevator 3.7e-7 of its range, altitude 5.1e-10 ft; 11,570 steps with
    # dense output and 14,326 without.
    dense, grid = _default(), _run("simulation.dense_output=false")
    worst = max(float(np.max(np.abs(dense[col] - grid[col]))) / max(float(np.ptp(grid[col])), 1e-300)
                for col in MAIN_OUTPUTS if col != "velocity_ref_ft_s")
    assert worst <= 1e-6, f"dense output rows differ by {worst:.3g} of range"
    assert float(np.max(np.abs(dense["altitude_ft"] - grid["altitude_ft"]))) <= 1e-8
    assert dense["_stats"][2] < 0.9 * grid["_stats"][2], "dense output should save steps at 100 Hz"


@pytest.mark.parametrize("rows", [core.ROW_BLOCK, core.ROW_BLOCK + 1, 2 * core.ROW_BLOCK - 1, 2 * core.ROW_BLOCK])
def test_every_output_row_lands_in_its_place_across_row_blocks(rows):
    # The core gathers rows in blocks of ROW_BLOCK before they go to the column-major output.
    # Without dense output every output time ends a step, so a shorter run takes the same steps
    # as a longer one: its rows, ending inside, at and after a block's end, are the longer run's.
    longer = _run("simulation.duration_s=1", "simulation.dense_output=false")
    shorter = _run(f"simulation.duration_s={(rows - 1) / 100}", "simulation.dense_output=false")
    assert len(shorter["time_s"]) == rows
    for name, col in shorter.items():
        if not name.startswith("_"):
            assert np.array_equal(col, longer[name][:rows]), name


def _default():
    return _run()


def test_default_altitude_within_a_hundredth_of_a_foot_of_a_quarter_step_run():
    # "A quarter of the step" for the adaptive default: a quarter of the largest step and a
    # tolerance 4^5 tighter (the pair's local error ~ h^5, so the adaptive steps shrink ~4x too).
    fine = _run(f"simulation.step_s={DEFAULT_STEP_S / 4}", f"simulation.tolerance={DEFAULT_TOLERANCE / 4**5}")
    diff = float(np.max(np.abs(_default()["altitude_ft"] - fine["altitude_ft"])))
    assert diff <= 0.01, f"altitude differs by {diff:.3g} ft from the quarter-step run"
    # Measured 1.0e-9 ft: a much tighter regression bound, to catch a loss of accuracy in the
    # core's step control long before it reaches the requirement above.
    assert diff <= 1e-8, f"altitude differs by {diff:.3g} ft from the quarter-step run (was 1.0e-9)"


MAIN_OUTPUTS = ("altitude_ft", "velocity_ft_s", "flight_path_angle_rad", "angle_of_attack_rad",
                "pitch_rate_rad_s", "elevator_rad", "throttle", "throttle_cmd", "altitude_ref_ft",
                "velocity_ref_ft_s", "flight_path_angle_ref_rad")


@pytest.mark.parametrize("column", MAIN_OUTPUTS)
def test_halving_the_default_step_changes_main_outputs_by_under_1e_6_of_range(column):
    # Half the largest step and a tolerance 2^5 tighter, over the whole 60 s of Fig. 1.
    half = _run(f"simulation.step_s={DEFAULT_STEP_S / 2}", f"simulation.tolerance={DEFAULT_TOLERANCE / 2**5}")
    base = _default()
    span = float(np.ptp(half[column]))  # 0 for velocity_ref_ft_s in Fig. 1: then it must not move
    diff = float(np.max(np.abs(base[column] - half[column])))
    assert diff <= 1e-6 * span, f"{column}: changed by {diff:.3g} = {diff / span if span else math.inf:.3g} of its range {span:.3g}"
