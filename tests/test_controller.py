"""The controller's parts: networks, initial weights, guidance, DSC filters and update laws,
the PI loop, the command filter and the actuator limits."""

import math

import numpy as np
import pytest
from numba import njit
from scipy import signal

from hsavctl.control import layout as L
from hsavctl.control.rbf import basis_matrix, exp_nonpositive, rbf_eval_update, sobol_centres
from hsavctl.sim import core
from hsavctl.sim.driver import build_problem, simulate_scenario
from hsavctl.vehicle import layout as P
from hsavctl.vehicle.model import strict_feedback_terms
from tests_support import aux_size, law_slot, make_scenario, signal_slot


@njit
def _exp_many(x, out):
    for i in range(x.shape[0]):
        out[i] = exp_nonpositive(x[i])


def test_vectorisable_exp_is_accurate_to_a_few_ulp():
    x = -np.concatenate([np.linspace(0.0, 1.0, 100001), np.linspace(1.0, 700.0, 100001)])
    got = np.empty_like(x)
    _exp_many(x, got)
    np.testing.assert_allclose(got, np.exp(x), rtol=4e-16, atol=0)
    below = np.array([-700.0, -701.0, -1e6, np.nan])  # clamped at exp(-700), as max(x, -700.0); NaN stays NaN
    out = np.empty_like(below)
    _exp_many(below, out)
    assert out[0] == out[1] == out[2] == exp_nonpositive(-700.0) and np.isnan(out[3])


def test_rbf_eval_update_matches_the_gaussian_definition_and_the_update_law():
    rng = np.random.default_rng(1)
    for d in (2, 3):
        centres = sobol_centres(41, d, seed=3)
        w = rng.normal(size=41)
        s = np.array([0.3, -0.2, 0.1])
        eta, gain, sigma, coef = 0.7, 3.0, 0.05, -0.4
        dw = np.empty(41)
        got = rbf_eval_update(w, np.ascontiguousarray(centres.T), 1.0 / eta**2, s[0], s[1], s[2], gain, sigma, coef, dw)
        want_xi = np.exp(-((s[:d] - centres) ** 2).sum(axis=1) / eta**2)
        assert got == pytest.approx(w @ want_xi, rel=1e-13)
        np.testing.assert_allclose(dw, gain * (coef * want_xi - sigma * w), rtol=1e-13, atol=1e-15)
        np.testing.assert_allclose(basis_matrix(centres, eta, s[None, :d])[0], want_xi, rtol=1e-14)


@pytest.fixture(scope="module")
def cruise(winged_cone):
    scen = make_scenario(commands={"altitude": [{"time_s": 0, "step_ft": 2000}]})
    return scen, build_problem(scen, winged_cone)


def _rhs(prob, y, h_cmd=None, v_cmd=None):
    dy = np.zeros_like(y)
    aux = np.zeros(aux_size(prob))
    u = np.zeros(core.N_INPUT)
    u[core.U_H_CMD] = prob.trim.altitude_ft if h_cmd is None else h_cmd
    u[core.U_V_CMD] = prob.trim.velocity_ft_s if v_cmd is None else v_cmd
    core.closed_loop_rhs(prob.law, 0.0, y, u, prob.plant, prob.ctrl, dy, aux, np.zeros(L.N_SCRATCH))
    return dy, aux


def test_nominal_weights_are_exact_at_trim_and_start_the_loop_at_rest(cruise):
    scen, prob = cruise
    k = prob.law.k
    tr = prob.trim
    out = np.empty(4)
    strict_feedback_terms(tr.flight_path_angle_rad, tr.pitch_angle_rad, 0.0, tr.velocity_ft_s, tr.altitude_ft,
                          tr.throttle, prob.nominal, out)
    f1, g1, f3, g3 = out
    for name, target in (("gf1", f1 / g1), ("g1", 1 / g1), ("gf3", f3 / g3), ("g3", 1 / g3)):
        net = getattr(scen.controller.networks, name)
        centres = getattr(k, f"c_{name}").T  # (N, d)
        xi0 = basis_matrix(centres, net.width, np.zeros((1, centres.shape[1])))[0]
        w0 = prob.y0[law_slot(prob, f"{name}_weight"):][:centres.shape[0]]  # the weights' block starts there
        assert xi0 @ w0 == pytest.approx(target, rel=1e-9)
        assert not hasattr(k, f"w0_{name}")  # a start array only: not passed to the law at every evaluation
    dy, aux = _rhs(prob, prob.y0)
    # x2_bar(0) = theta_trim: the DSC filters start at rest and the elevator at its trim value.
    assert aux[signal_slot(prob, "virtual_pitch_angle_rad")] == pytest.approx(tr.pitch_angle_rad, abs=1e-12)
    assert abs(dy[law_slot(prob, "z2_rad")]) < 1e-9 and abs(dy[law_slot(prob, "z3_rad_s")]) < 1e-6
    assert aux[L.A_ELEV] == pytest.approx(tr.elevator_rad, abs=1e-9)
    assert np.abs(dy[: P.N_PLANT]).max() < 1e-9


def test_guidance_sign_and_magnitude(cruise):
    _, prob = cruise
    _, aux = _rhs(prob, _with(prob.y0, {L.H_REF: prob.trim.altitude_ft + 1000.0}))
    k_h = 0.15
    assert aux[signal_slot(prob, "flight_path_angle_ref_rad")] == pytest.approx(math.asin(k_h * 1000.0 / 15060.0),
                                                                               rel=1e-12)  # climb when below


def _with(y, changes):
    y = y.copy()
    for i, v in changes.items():
        y[i] = v
    return y


def test_update_laws_are_the_papers_sigma_modification(cruise):
    scen, prob = cruise
    rng = np.random.default_rng(0)
    y = prob.y0.copy()
    y[P.GAMMA] += 0.002
    y[P.Q] += 0.003
    y[L.H_REF_D1] = 40.0
    o = law_slot(prob, "gf1_weight")
    y[o:] += rng.normal(scale=0.1, size=y.size - o)
    dy, aux = _rhs(prob, y)
    nw = scen.controller.networks
    n1, n2, n3, n4 = (getattr(nw, n).nodes for n in ("gf1", "g1", "gf3", "g3"))
    assert y.size == o + n1 + n2 + n3 + n4  # the weights are the law's last states
    w = np.split(y[o:], np.cumsum([n1, n2, n3]))
    dw = np.split(dy[o:], np.cumsum([n1, n2, n3]))
    # The basis, independently of the core: the networks' inputs (gamma, theta, q) scaled to the box.
    from hsavctl.control.weights import build_networks

    nets = build_networks(nw, prob.nominal, prob.law.trim)
    scaled = (np.array([y[P.GAMMA], y[P.GAMMA] + y[P.ALPHA], y[P.Q]]) - nets.scale_centre) / nets.scale_half
    x = []
    for name in ("gf1", "g1", "gf3", "g3"):
        cen = nets.centres[name]
        x.append(basis_matrix(cen, getattr(nw, name).width, scaled[None, :cen.shape[1]])[0])

    def sig(name):
        return aux[signal_slot(prob, name)]

    s1, s3, yr_dot = sig("s1_rad"), sig("s3_rad_s"), sig("flight_path_angle_ref_rate_rad_s")
    z2, z3 = law_slot(prob, "z2_rad"), law_slot(prob, "z3_rad_s")
    z3_dot = dy[z3]
    np.testing.assert_allclose(dw[0], 50 * (s1 * x[0] - 0.001 * w[0]), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(dw[1], 50 * (-s1 * x[1] * yr_dot - 0.001 * w[1]), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(dw[2], 50 * (s3 * x[2] - 0.001 * w[2]), rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(dw[3], 50 * (-s3 * x[3] * z3_dot - 0.001 * w[3]), rtol=1e-12, atol=1e-15)
    # DSC filters (paper eqs. 20, 24) and surfaces.
    assert dy[z2] == pytest.approx((sig("virtual_pitch_angle_rad") - y[z2]) / 0.005, rel=1e-12)
    assert sig("virtual_pitch_rate_rad_s") == pytest.approx(-3.0 * sig("s2_rad") + dy[z2], rel=1e-12)
    assert sig("s1_rad") == pytest.approx(y[P.GAMMA] - sig("flight_path_angle_ref_rad"), rel=1e-12)


def test_pi_velocity_loop_with_trim_feedforward(cruise):
    _, prob = cruise
    v_int = law_slot(prob, "velocity_error_integral_s")
    y = _with(prob.y0, {L.V_REF: prob.trim.velocity_ft_s + 1.0, v_int: 0.25})
    dy, aux = _rhs(prob, y)
    e = 1.0 / 5.0  # error_scale_ft_s = 5
    assert aux[L.A_THR_CMD] == pytest.approx(prob.trim.throttle + 0.6 * e + 0.8 * 0.25, rel=1e-12)
    assert dy[v_int] == pytest.approx(e, rel=1e-12)


def test_command_filter_is_the_third_order_transfer_function(winged_cone):
    wn, zeta = 0.4, 0.9
    scen = make_scenario(controller={"kind": "open-loop"}, commands={"altitude": [{"time_s": 0, "step_ft": 1000}],
                                                                     "filter": {"natural_frequency_rad_s": wn, "damping": zeta}},
                         simulation={"duration_s": 20.0, "output_rate_hz": 10.0, "tolerance": 1e-11},
                         outputs={"recording": False})
    r = simulate_scenario(scen, winged_cone)
    sys = signal.lti([wn**3], np.polymul([1, wn], [1, 2 * zeta * wn, wn**2]))
    _, y = signal.step(sys, T=r.columns["time_s"])
    np.testing.assert_allclose(r.columns["altitude_ref_ft"] - 110000.0, 1000.0 * y, atol=1e-6)


def test_elevator_limits_apply_and_saturation_time_is_reported(winged_cone):
    scen = make_scenario(controller={"kind": "open-loop", "elevator": [{"time_s": 0.2, "delta_deg": 5.0}]},
                         actuators={"elevator_max_deg": 2.0},
                         simulation={"duration_s": 0.5, "output_rate_hz": 100.0}, outputs={"recording": False})
    r = simulate_scenario(scen, winged_cone)
    assert np.degrees(r.columns["elevator_rad"]).max() == pytest.approx(2.0)
    assert r.elevator_saturated_s == pytest.approx(0.3, abs=1e-9)


def test_divergence_stops_the_run_with_its_reason_and_keeps_the_data(winged_cone):
    scen = make_scenario(controller={"kind": "open-loop", "elevator": [{"time_s": 0.0, "delta_deg": 10.0}]},
                         simulation={"duration_s": 30.0, "output_rate_hz": 100.0,
                                     "divergence": {"max_abs_angle_of_attack_deg": 5.0}},
                         outputs={"recording": False})
    r = simulate_scenario(scen, winged_cone)
    assert r.status == "diverged"
    assert r.reason.startswith("the angle of attack left the envelope at t = ")
    assert 0 < r.stop_time_s < 30.0
    assert r.columns["time_s"][-1] == pytest.approx(r.stop_time_s)
    assert abs(np.degrees(r.columns["angle_of_attack_rad"][-1])) > 5.0
    # Every row up to the stop was written (the core's output starts as NaN; rows go out in blocks).
    assert all(np.isfinite(col).all() for col in r.columns.values())
    assert np.allclose(r.columns["time_s"][:-1], np.arange(len(r.columns["time_s"]) - 1) / 100.0, rtol=0, atol=1e-12)
