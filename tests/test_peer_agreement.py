"""hsavctl agrees with an independent integration of the same closed loop.

The peer (``benchmarks/peers/scipy_peer.py``) is the model and controller written again from the
paper's equations (docs/vehicle-model.md) with numpy and integrated by ``scipy.integrate.solve_ivp`` (RK45); it shares only design data
(trim, network centres and initial weights) with hsavctl. On the first 10 s of Fig. 1, hsavctl's
default integrator (tsit5) at tolerance 1e-12 and the peer at rtol 1e-10 were measured to differ
by at most

    altitude 7.0e-10 ft, velocity 7.3e-11 ft/s, flight-path angle 7.4e-15 rad,
    angle of attack 8.0e-13 rad, pitch rate 1.1e-11 rad/s, throttle 7.2e-12, elevator 6.7e-10 rad

(with dopri5 before it: 1.2e-9 ft, 1.0e-10 ft/s, 1.8e-14, 7.9e-13, 1.0e-11, 1.2e-11, 7.1e-10)

(round-off for the slow states; the elevator difference is the peer's rtol). The bounds below are
10x those. A C_M(alpha) with -0.036617 alpha, or a gammadot without T sin(alpha), moves the same
signals by 1e-2 ft, 1e-6 rad, 2e-3 rad (elevator): seven orders above the bounds (checked below).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))  # benchmarks/ is not an installed package

from benchmarks.peers import scipy_peer  # noqa: E402
from hsavctl.config.loader import load_scenario_and_vehicle  # noqa: E402
from hsavctl.sim import driver  # noqa: E402
from hsavctl.sim.columns import name_columns  # noqa: E402

FIG1 = REPO / "scenarios" / "fig1-altitude-step.yaml"
OVERRIDES = ["simulation.duration_s=10", "simulation.tolerance=1e-12"]

BOUNDS = {  # column: max |hsavctl - peer|, 10x the measured agreement
    "altitude_ft": 1e-8,
    "velocity_ft_s": 1e-9,
    "flight_path_angle_rad": 2e-13,
    "angle_of_attack_rad": 1e-11,
    "pitch_rate_rad_s": 1e-10,
    "throttle": 1e-10,
    "elevator_rad": 1e-8,
    "throttle_cmd": 1e-10,
    "altitude_ref_ft": 1e-8,
    "flight_path_angle_ref_rad": 2e-13,
}


@pytest.fixture(scope="module")
def setup():
    scenario, vehicle = load_scenario_and_vehicle(FIG1, OVERRIDES)
    prob = driver.build_problem(scenario, vehicle)
    rows, code, _, _ = driver.run_problem(prob)
    assert code == 0
    return scenario, vehicle, prob, name_columns(rows, prob.law_columns)


@pytest.fixture(scope="module")
def peer(setup):
    scenario, vehicle, prob, _ = setup
    return scipy_peer.run_peer(scenario, vehicle, rtol=1e-10, prob=prob)


def test_same_output_grid(setup, peer):
    np.testing.assert_allclose(peer["time_s"], setup[3]["time_s"], rtol=0, atol=1e-12)


@pytest.mark.parametrize("column", sorted(BOUNDS))
def test_hsavctl_agrees_with_the_scipy_peer(setup, peer, column):
    diff = float(np.max(np.abs(setup[3][column] - peer[column])))
    assert diff <= BOUNDS[column], f"{column}: |hsavctl - peer| = {diff:.3g} > {BOUNDS[column]:.1g}"


def _wrong_moment_sign(orig):
    def derivatives(self, *args):  # C_M(alpha) with -0.036617 alpha
        saved = self.cma
        self.cma = saved * np.array([1.0, -1.0, 1.0])
        try:
            return orig(self, *args)
        finally:
            self.cma = saved
    return derivatives


def _no_thrust_lift(orig):
    def derivatives(self, V, gamma, h, alpha, q, beta, beta_dot, delta_e, beta_c):  # drops T sin(alpha)
        d = list(orig(self, V, gamma, h, alpha, q, beta, beta_dot, delta_e, beta_c))
        qs = 0.5 * self.rho0 * math.exp(-h / self.hs) * V * V * self.S
        c_t = self.ct_lo[0] + self.ct_lo[1] * beta if beta < 1 else self.ct_hi[0] + self.ct_hi[1] * beta
        t_sin = qs * c_t * math.sin(alpha) / (self.m * V)
        d[1] -= t_sin  # gammadot
        d[3] += t_sin  # alphadot = q - gammadot
        return tuple(d)
    return derivatives


@pytest.mark.parametrize("mutation", [_wrong_moment_sign, _no_thrust_lift], ids=["C_M-sign", "no-T-sin-alpha"])
def test_the_bounds_catch_a_modelling_mistake(setup, monkeypatch, mutation):
    scenario, vehicle, prob, cols = setup
    monkeypatch.setattr(scipy_peer._Plant, "derivatives", mutation(scipy_peer._Plant.derivatives))
    wrong = scipy_peer.run_peer(scenario, vehicle, rtol=1e-8, prob=prob)
    caught = [c for c in ("altitude_ft", "flight_path_angle_rad", "elevator_rad")
              if np.max(np.abs(cols[c] - wrong[c])) > 1e3 * BOUNDS[c]]
    assert caught == ["altitude_ft", "flight_path_angle_rad", "elevator_rad"]
