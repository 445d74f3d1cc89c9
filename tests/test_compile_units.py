"""A run compiles the parts it uses: the right-hand side and the core are compiled per law and per
optional part (command profiles, sensors, actuator dynamics), bound in Python
(sim/rhs.py ``rhs_of``, sim/integrators.py ``_core``; docs/architecture.md)."""

from __future__ import annotations

import numpy as np
import pytest

from hsavctl.control import laws
from hsavctl.control import layout as L
from hsavctl.sim import integrators, rhs
from hsavctl.sim.driver import build_problem, simulate_scenario
from tests_support import make_scenario

SHORT = {"duration_s": 0.5}


def _problem(winged_cone, **sections):
    sections.setdefault("simulation", SHORT)
    return build_problem(make_scenario(**sections), winged_cone)


# <the law's class>[_<the optional parts the run has>]: its variant is law_<class>_<digest>_<k's>_<parts>.
CASES = {
    "DscNn": {},
    "DscNn_sensors": {"sensors": {"delay_s": 0.01}},
    "DscNn_actuators": {"actuators": {"elevator_rate_max_deg_s": 60}},
    "DscNn_profiles_sensors_actuators": {
        "sensors": {"noise": {"altitude_ft": 0.5}, "sample_rate_hz": 50, "seed": 1},
        "actuators": {"elevator_rate_max_deg_s": 60},
        "commands": {"altitude_profile": {"sinusoids": [{"time_s": 0, "amplitude": 100, "frequency_rad_s": 0.3}]}}},
    "Backstepping": {"controller": {"kind": "backstepping"}},
}


@pytest.mark.parametrize("name", CASES)
def test_each_run_names_the_right_hand_side_of_its_law_and_parts(winged_cone, name):
    prob = _problem(winged_cone, **CASES[name])
    law_name = laws.binding(prob.law)[0]
    cls, *parts = name.split("_")
    assert law_name.startswith(f"law_{cls}_") and law_name.count("_") == 3  # law_<class>_<source>_<k's fields>
    assert rhs.variant(prob.law, prob.ctrl) == "_".join([law_name, *parts])
    flags = dict(zip(rhs.PARTS, rhs.parts(prob.law, prob.ctrl)))
    for part in rhs.PARTS:
        assert flags[part] == (part in parts)


def test_the_compiled_right_hand_side_has_its_parts_bound_as_constants(winged_cone):
    plain = _problem(winged_cone)
    sensed = _problem(winged_cone, **CASES["DscNn_sensors"])
    f_plain, f_sensed = rhs.rhs_of(plain.law, plain.ctrl), rhs.rhs_of(sensed.law, sensed.ctrl)
    assert f_plain is not f_sensed
    assert rhs.rhs_of(plain.law, plain.ctrl) is f_plain  # one compiled variant per combination
    g = f_plain.py_func.__globals__
    assert (g["PROFILES"], g["SENSORS"], g["ACTUATORS"]) == (False, False, False)
    name, controls = laws.binding(plain.law)
    assert g["law_controls"] is controls
    assert f_sensed.py_func.__globals__["SENSORS"] is True
    assert f_plain.py_func.__qualname__ == f"_closed_loop_rhs_{name}"
    assert name.startswith("law_DscNn_")  # the law's class, its source's digest, its k's fields


def test_a_run_compiles_the_core_of_its_integrator_and_right_hand_side_only(winged_cone):
    scen = make_scenario(simulation={"duration_s": 0.3, "integrator": "rk4"})
    res = simulate_scenario(scen, winged_cone)
    assert res.status == "ok"
    prob = build_problem(scen, winged_cone)
    name = rhs.variant(prob.law, prob.ctrl)
    assert (integrators.INTEGRATOR_RK4, False, name) in integrators._CORES
    core = integrators._CORES[(integrators.INTEGRATOR_RK4, False, name)]
    assert core.py_func.__globals__["closed_loop_rhs"] is rhs._RHS[name]
    assert len(core.signatures) == 1


def test_the_ideal_actuators_without_dynamics_give_what_the_dynamic_models_give_for_ideal(winged_cone):
    """The ideal-only branch (``actuators.ideal``) equals ``actuators.apply`` for ideal models, bit
    for bit: the right-hand side of a run without actuator dynamics evaluated both ways."""
    prob = _problem(winged_cone)
    y = prob.y0.copy()
    y[L.ELEV_ACT] = 0.3  # ignored by ideal actuators either way
    u = np.zeros(L.N_INPUT)
    u[L.U_H_CMD] = prob.ctrl[L.H_TRIM] + 500.0
    u[L.U_V_CMD] = prob.ctrl[L.V_TRIM]
    out = []
    for flag in (False, True):
        f = rhs._RHS.get(f"probe_{flag}")
        if f is None:
            from numba import njit

            from hsavctl.jit import options
            from hsavctl.numba_cache import specialise
            f = njit(**options("fma", called_from="python", cache=False))(specialise(
                rhs._closed_loop_rhs, f"probe_{flag}", law_controls=laws.binding(prob.law)[1],
                PROFILES=False, SENSORS=False, ACTUATORS=flag))
        dy, aux = np.zeros_like(y), np.zeros(L.N_AUX + prob.law.sizes.law_signals)
        f(prob.law, 0.0, y.copy(), u, prob.plant, prob.ctrl, dy, aux, np.zeros(L.N_SCRATCH))
        out.append((dy, aux))
    np.testing.assert_array_equal(out[0][0], out[1][0])
    np.testing.assert_array_equal(out[0][1], out[1][1])
    assert out[0][0][L.ELEV_ACT] == 0.0
