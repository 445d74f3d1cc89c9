"""The plant in open loop against an independent integration of its equations (docs/vehicle-model.md)
(scipy's solve_ivp on a plain-Python right-hand side), at trim points other than the paper's."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hsavctl.sim.driver import simulate_scenario
from hsavctl.vehicle.params import pack
from hsavctl.vehicle.trim import trim
from tests_support import make_scenario, spec_rhs


def _schedule(events, t, trim_value, scale=1.0):
    v = trim_value
    for e_t, e_v in events:
        if t >= e_t:
            v = trim_value + e_v * scale
    return v


@pytest.mark.parametrize("h,V", [(110000.0, 15060.0), (90000.0, 13500.0), (120000.0, 16500.0)])
def test_open_loop_matches_an_independent_integration(winged_cone, h, V):
    elevator = [(1.0, 0.5), (2.0, -0.5), (3.0, 0.0)]  # deg from trim
    throttle = [(5.0, 0.05)]
    scen = make_scenario(
        initial={"altitude_ft": h, "velocity_ft_s": V},
        controller={"kind": "open-loop",
                    "elevator": [{"time_s": t, "delta_deg": d} for t, d in elevator],
                    "throttle": [{"time_s": t, "delta": d} for t, d in throttle]},
        simulation={"duration_s": 10.0, "output_rate_hz": 10.0, "tolerance": 1e-10},
        outputs={"recording": False})
    r = simulate_scenario(scen, winged_cone)
    assert r.status == "ok"
    tr = trim(pack(winged_cone), h, V, 0.0)

    # Independent: integrate piecewise between the input changes with tight tolerances.
    x = np.array([V, 0.0, h, tr.alpha_rad, 0.0, tr.throttle, 0.0])
    knots = [0.0, 1.0, 2.0, 3.0, 5.0, 10.0]
    t_out = r.columns["time_s"]
    h_ref = np.empty_like(t_out)
    for a, b in zip(knots[:-1], knots[1:]):
        de = _schedule(elevator, a, tr.elevator_rad, math.pi / 180.0)
        bc = _schedule(throttle, a, tr.throttle)
        sel = (t_out >= a - 1e-12) & (t_out <= b + 1e-12)
        sol = solve_ivp(lambda t, y: spec_rhs(y, de, bc), (a, b), x, method="DOP853", rtol=1e-12,
                        atol=1e-10, dense_output=True)
        h_ref[sel] = sol.sol(t_out[sel])[2]
        x = sol.y[:, -1]
    err = np.abs(r.columns["altitude_ft"] - h_ref).max()
    assert err < 0.5  # the agreement bound asked of the model; measured ~1e-6 ft
    assert err < 1e-3


def test_open_loop_elevator_step_moves_the_aircraft_the_right_way(winged_cone):
    # Trailing-edge-down elevator (positive) gives a nose-down moment: C_M(delta_e) = c_e (de - alpha) > 0
    # is nose-up in this model's sign convention, so q rises after a positive step.
    scen = make_scenario(controller={"kind": "open-loop", "elevator": [{"time_s": 0.5, "delta_deg": 0.2}]},
                         simulation={"duration_s": 1.0, "output_rate_hz": 100.0}, outputs={"recording": False})
    r = simulate_scenario(scen, winged_cone)
    q = r.columns["pitch_rate_rad_s"]
    assert abs(q[r.columns["time_s"] <= 0.5]).max() < 1e-12
    assert q[-1] > 0
