"""The actuator models (docs/design-choices.md, "Actuator models"): the second- and first-order
step responses against their analytic solutions, the rate and position limits held inside the
actuator, the throttle command channel, and the scenario keys."""

import math

import numpy as np
import pytest
from pydantic import ValidationError

from hsavctl.control import layout as L
from hsavctl.sim.driver import build_problem, simulate_scenario
from tests_support import make_scenario

WN, ZETA = 50.0, 0.7


def _open_loop(winged_cone, actuators, elevator=(), throttle=(), duration_s=1.0, rate_hz=1000.0, max_alpha_deg=20.0):
    controller = {"kind": "open-loop", "elevator": [{"time_s": t, "delta_deg": d} for t, d in elevator],
                  "throttle": [{"time_s": t, "delta": d} for t, d in throttle]}
    sc = make_scenario(controller=controller, actuators=actuators,
                       simulation={"duration_s": duration_s, "output_rate_hz": rate_hz, "tolerance": 1e-9,
                                   "divergence": {"max_abs_angle_of_attack_deg": max_alpha_deg}})
    r = simulate_scenario(sc, winged_cone)
    assert r.status == "ok", r.reason
    return r.columns


def _second_order_step(t: np.ndarray) -> np.ndarray:
    """Unit step response of wn^2 / (s^2 + 2 zeta wn s + wn^2), at rest at t = 0."""
    wd = WN * math.sqrt(1.0 - ZETA**2)
    phi = math.acos(ZETA)
    return 1.0 - np.exp(-ZETA * WN * t) / math.sqrt(1.0 - ZETA**2) * np.sin(wd * t + phi)


def test_second_order_step_response_is_the_analytic_one(winged_cone):
    c = _open_loop(winged_cone, {"elevator_model": "second-order", "elevator_natural_frequency_rad_s": WN,
                                 "elevator_damping": ZETA}, elevator=[(0.2, 1.0)], duration_s=0.5)
    t = c["time_s"]
    el = np.degrees(c["elevator_rad"])
    trim_deg = el[0]
    after = t >= 0.2
    want = trim_deg + 1.0 * _second_order_step(t[after] - 0.2)
    np.testing.assert_allclose(el[after], want, atol=1e-6)
    assert np.all(el[~after] == trim_deg)
    # The linear servo overshoots by exp(-pi zeta / sqrt(1 - zeta^2)) = 4.6 % at zeta 0.7.
    assert el.max() - trim_deg == pytest.approx(math.exp(-math.pi * ZETA / math.sqrt(1 - ZETA**2)) + 1.0, rel=1e-4)
    # The recorded rate is the derivative of the recorded deflection.
    rate = np.degrees(c["elevator_rate_rad_s"])
    want_rate = np.gradient(el, t)
    assert np.max(np.abs(rate[after][5:-5] - want_rate[after][5:-5])) < 1e-2 * np.abs(rate).max()
    np.testing.assert_array_equal(c["elevator_cmd_rad"][t > 0.2], c["elevator_cmd_rad"][-1])


def test_first_order_step_response_is_the_analytic_one(winged_cone):
    tau = 0.02
    c = _open_loop(winged_cone, {"elevator_model": "first-order", "rate_limit_time_constant_s": tau},
                   elevator=[(0.2, 1.0)], duration_s=0.4)
    t = c["time_s"]
    el = np.degrees(c["elevator_rad"])
    after = t >= 0.2
    np.testing.assert_allclose(el[after] - el[0], 1.0 - np.exp(-(t[after] - 0.2) / tau), atol=1e-6)


@pytest.mark.parametrize("model", ["first-order", "second-order"])
def test_rate_limit_is_never_exceeded(winged_cone, model):
    c = _open_loop(winged_cone, {"elevator_model": model, "elevator_rate_max_deg_s": 20.0},
                   elevator=[(0.1, 8.0), (0.8, -8.0)], duration_s=2.0)
    rate = np.degrees(c["elevator_rate_rad_s"])
    el = np.degrees(c["elevator_rad"])
    assert np.abs(rate).max() <= 20.0 * (1 + 1e-12)
    assert np.abs(rate).max() == pytest.approx(20.0)  # the limit is reached
    # The deflection's own finite differences: to the interpolation error of the integrator's
    # dense output across the limit's kink (4e-7 deg in a 1 ms row).
    assert np.abs(np.diff(el) / np.diff(c["time_s"])).max() <= 20.0 * (1 + 1e-4)
    assert el[-1] - el[0] == pytest.approx(-8.0, abs=1e-3)  # and the command reached after all


def test_position_limit_holds_through_the_servo_overshoot(winged_cone):
    # A step to 0.2 deg inside the +20 deg limit: the linear servo would overshoot it by ~0.9 deg.
    r0 = simulate_scenario(make_scenario(controller={"kind": "open-loop"}, simulation={"duration_s": 0.01}),
                           winged_cone)
    trim_deg = math.degrees(r0.trim.elevator_rad)
    c = _open_loop(winged_cone, {"elevator_model": "second-order"}, elevator=[(0.05, 19.8 - trim_deg)],
                   duration_s=0.4)
    el = np.degrees(c["elevator_rad"])
    assert el.max() == 20.0
    assert el[-1] == pytest.approx(19.8, abs=1e-4)
@pytest.mark.parametrize("model", ["first-order", "second-order"])
def test_a_command_beyond_the_limit_holds_the_deflection_at_it(winged_cone, model):
    c = _open_loop(winged_cone, {"elevator_model": model, "elevator_rate_max_deg_s": 60.0},
                   elevator=[(0.05, 30.0), (0.8, -45.0)], duration_s=1.6, max_alpha_deg=89.0)
    el = np.degrees(c["elevator_rad"])
    t = c["time_s"]
    assert el.max() == pytest.approx(20.0, abs=1e-9) and el.max() <= 20.0
    assert el.min() == pytest.approx(-20.0, abs=1e-9) and el.min() >= -20.0
    np.testing.assert_allclose(el[(t > 0.7) & (t <= 0.8)], 20.0, rtol=0, atol=1e-4)  # there, and held
    trim_deg = el[0]
    assert np.degrees(c["elevator_cmd_rad"]).max() == pytest.approx(trim_deg + 30.0)
    assert np.abs(np.degrees(c["elevator_rate_rad_s"])).max() <= 60.0


def test_throttle_channel_has_the_same_models(winged_cone):
    c = _open_loop(winged_cone, {"throttle_model": "second-order", "throttle_rate_max_1_s": 0.5,
                                 "throttle_max": 0.5}, throttle=[(0.1, 1.0)], duration_s=1.5)
    thr = c["throttle_cmd"]
    rate = c["throttle_cmd_rate_1_s"]
    assert np.abs(rate).max() <= 0.5 * (1 + 1e-12)
    assert np.abs(rate).max() == pytest.approx(0.5)
    # Driven against its stop by a command beyond it, the channel holds the limit itself (exact by
    # construction: the delivered value is throttle_max, not a state near it) from the moment it reaches it.
    at = np.flatnonzero(thr == 0.5)
    assert at.size and np.all(thr[at[0]:] == 0.5) and thr.max() == 0.5
    assert c["throttle_cmd_raw"][-1] == pytest.approx(thr[0] + 1.0)
    # Without a rate limit, the analytic step response (a small step, inside the limits).
    c = _open_loop(winged_cone, {"throttle_model": "second-order"}, throttle=[(0.1, 0.01)], duration_s=0.4)
    t = c["time_s"]
    after = t >= 0.1
    np.testing.assert_allclose(c["throttle_cmd"][after] - c["throttle_cmd"][0],
                               0.01 * _second_order_step(t[after] - 0.1), atol=1e-8)


def test_the_ideal_actuator_is_the_clipped_command(winged_cone):
    c = _open_loop(winged_cone, {}, elevator=[(0.1, 30.0)], duration_s=0.3)
    el = c["elevator_rad"]
    np.testing.assert_array_equal(el, np.clip(c["elevator_cmd_rad"], math.radians(-20), math.radians(20)))
    assert np.all(c["elevator_rate_rad_s"] == 0.0)


def test_a_rate_limit_without_a_model_is_the_first_order_actuator():
    sc = make_scenario(actuators={"elevator_rate_max_deg_s": 20.0, "throttle_rate_max_1_s": 1.0})
    assert (sc.actuators.elevator_model, sc.actuators.throttle_model) == ("first-order", "first-order")
    assert make_scenario().actuators.elevator_model == "ideal"
    # The resolved scenario, saved beside the results, loads back to the same actuators.
    again = make_scenario(actuators=sc.actuators.model_dump())
    assert again.actuators == sc.actuators


def test_an_ideal_actuator_with_a_rate_limit_is_refused():
    with pytest.raises(ValidationError, match="elevator_model ideal has no state to rate-limit"):
        make_scenario(actuators={"elevator_model": "ideal", "elevator_rate_max_deg_s": 20.0})
    with pytest.raises(ValidationError, match="throttle_model ideal has no state to rate-limit"):
        make_scenario(actuators={"throttle_model": "ideal", "throttle_rate_max_1_s": 1.0})
    with pytest.raises(ValidationError, match="elevator_model"):
        make_scenario(actuators={"elevator_model": "third-order"})


def test_the_optional_state_block_only_when_used(winged_cone):
    # The ideal and first-order runs keep the fixed state vector (their steps, bit for bit).
    plain = build_problem(make_scenario(), winged_cone)
    first = build_problem(make_scenario(actuators={"elevator_rate_max_deg_s": 20.0}), winged_cone)
    second = build_problem(make_scenario(actuators={"elevator_model": "second-order"}), winged_cone)
    cf = build_problem(make_scenario(controller={"kind": "dsc-nn-cf"}), winged_cone)
    n_law = plain.law.sizes.law_n  # the DSC's own states (hsavctl/law.py): the block LAW, last
    assert plain.y0.size == L.N_FIXED + n_law and plain.law.sizes.law_y == L.N_FIXED
    assert first.y0.size == plain.y0.size and plain.law.sizes.ext == 0 and first.law.sizes.ext == 0
    assert second.y0.size == L.N_FIXED + L.N_EXT + n_law and second.law.sizes.ext == L.N_FIXED
    assert second.law.sizes.law_y == L.N_FIXED + L.N_EXT
    assert np.all(second.y0[L.N_FIXED:L.N_FIXED + L.N_EXT] == 0.0)  # the rates, at rest
    # dsc-nn-cf's xi1..xi3 are states of its own law, not of the optional block.
    assert cf.law.sizes.ext == 0 and cf.law.sizes.law_n == n_law + 3
