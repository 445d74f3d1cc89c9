"""Kind dsc-nn-cf, the DSC with command-filtered saturation compensation
(docs/actuators-and-saturation.md): the paper's figures with the ideal elevator, Fig. 1 behind the
second-order, rate-limited elevator of scenarios/fig1-rate-limited.yaml (where dsc-nn diverges),
the lowest rate limit it tolerates, the climbing trim, and anti-windup of the PI loop."""

from pathlib import Path

import numpy as np
import pytest

from hsavctl.config.loader import load_scenario_and_vehicle
from hsavctl.sim.driver import simulate_scenario

REPO = Path(__file__).resolve().parents[1]
XI = ("xi1_rad", "xi2_rad", "xi3_rad_s")
H0, V0 = 110000.0, 15060.0


def _run(scenario: str, *overrides: str):
    scen, veh = load_scenario_and_vehicle(REPO / "scenarios" / scenario, list(overrides))
    return simulate_scenario(scen, veh)


def _after_1s_deg(r, column="elevator_rad"):
    c = r.columns
    return float(np.degrees(np.abs(c[column][c["time_s"] >= 1.0])).max())


def _fig1_criteria(r, h_step=2000.0):
    """The robustness study's criteria (scenarios/sweeps/robustness-dsc-nn-vs-nominal.yaml)."""
    c = r.columns
    dh = c["altitude_ft"] - H0
    assert r.status == "ok", r.reason
    assert c["time_s"][-1] == pytest.approx(60.0)
    assert abs(dh[-1] - h_step) <= 20.0
    assert (dh.max() - h_step) / h_step <= 0.05
    assert _after_1s_deg(r) <= 5.0
    assert np.abs(c["velocity_ft_s"] - V0).max() <= 25.0


@pytest.fixture(scope="module")
def fig1_cf():
    return _run("fig1-altitude-step.yaml", "controller={kind: dsc-nn-cf}")


def test_fig1_ideal_elevator_passes_and_no_limit_acts(fig1_cf):
    _fig1_criteria(fig1_cf)
    for name in XI:  # no limit reached: the compensating signals stay exactly zero
        assert np.all(fig1_cf.columns[name] == 0.0), name
    ref = _run("fig1-altitude-step.yaml")  # dsc-nn: the same law then, but for the integrator's steps
    for name in ("altitude_ft", "elevator_rad", "velocity_ft_s"):
        np.testing.assert_allclose(fig1_cf.columns[name], ref.columns[name], rtol=0, atol=1e-3, err_msg=name)


def test_fig2_ideal_elevator_passes_and_no_limit_acts():
    r = _run("fig2-velocity-step.yaml", "controller={kind: dsc-nn-cf}")
    c = r.columns
    assert r.status == "ok", r.reason
    dv = c["velocity_ft_s"] - V0
    assert dv[-1] == pytest.approx(100.0, abs=2.0)
    assert (dv.max() - 100.0) / 100.0 <= 0.10
    after = c["time_s"] >= 1.0
    assert np.abs(c["altitude_ft"] - H0).max() <= 50.0
    assert np.degrees(np.abs(c["flight_path_angle_rad"][after])).max() <= 0.2
    assert _after_1s_deg(r) <= 5.0
    for name in XI:
        assert np.all(c[name] == 0.0), name


def test_fig1_rate_limited_dsc_nn_diverges():
    # What the paper's controller does behind the 50 rad/s, 0.7, +-20 deg, 60 deg/s elevator: the
    # adaptation of gf3 closes an unstable loop through the servo's lag (docs/actuators-and-saturation.md,
    # section 2); the elevator is at its limit within a second and alpha leaves the envelope at 1.98 s.
    r = _run("fig1-rate-limited.yaml", "controller={kind: dsc-nn}")
    assert r.status == "diverged"
    assert "angle of attack" in r.reason
    assert 1.8 <= r.stop_time_s <= 2.2
    assert _after_1s_deg(r) == 20.0
    assert np.degrees(np.abs(r.columns["elevator_rate_rad_s"])).max() <= 60.0


@pytest.mark.parametrize("rate_deg_s", [60.0, 20.0, 3.0])
def test_fig1_rate_limited_dsc_nn_cf_converges(rate_deg_s):
    # 60 deg/s: the shipped scenario; 20 deg/s; 3 deg/s: the lowest of the limits measured to pass
    # (2.75 deg/s diverges: docs/actuators-and-saturation.md, section 5).
    r = _run("fig1-rate-limited.yaml", f"actuators.elevator_rate_max_deg_s={rate_deg_s}")
    _fig1_criteria(r)
    rate = np.degrees(np.abs(r.columns["elevator_rate_rad_s"]))
    assert rate.max() <= rate_deg_s
    if rate_deg_s <= 5.0:
        assert rate.max() == pytest.approx(rate_deg_s)  # the limit is reached, and survived
    assert 0.0 < np.abs(r.columns["xi3_rad_s"]).max() < 0.05  # the servo's lag is compensated


def test_below_the_lowest_rate_limit_dsc_nn_cf_diverges():
    r = _run("fig1-rate-limited.yaml", "actuators.elevator_rate_max_deg_s=2.5")
    assert r.status == "diverged"


@pytest.mark.parametrize("actuator", ["ideal", "rate-limited"])
def test_climbing_trim_converges(actuator):
    # gamma = 1 deg at trim and the Fig. 1 command: dsc-nn saturates the elevator at t = 0 and
    # diverges at 15 s (docs/design-choices.md); the limited filters keep dsc-nn-cf inside.
    if actuator == "ideal":
        r = _run("fig1-altitude-step.yaml", "controller={kind: dsc-nn-cf}", "initial.flight_path_angle_deg=1")
    else:
        r = _run("fig1-rate-limited.yaml", "initial.flight_path_angle_deg=1")
    assert r.status == "ok", r.reason
    c = r.columns
    h_cmd = c["altitude_cmd_ft"][-1]
    assert abs(c["altitude_ft"][-1] - h_cmd) <= 20.0
    assert abs(np.degrees(c["flight_path_angle_rad"][-1])) < 0.05
    assert max(np.abs(c[n]).max() for n in XI) > 0.0  # the limits acted, and were compensated


def test_anti_windup_of_the_pi_loop():
    # Fig. 2 with the throttle command limited to 0.3 (the unlimited run peaks at 0.61).
    over = ("actuators.throttle_max=0.3",)
    plain = _run("fig2-velocity-step.yaml", *over).columns
    cf = _run("fig2-velocity-step.yaml", "controller={kind: dsc-nn-cf}", *over).columns
    assert plain["throttle_cmd"].max() == cf["throttle_cmd"].max() == 0.3
    overshoot_plain = (plain["velocity_ft_s"] - V0 - 100.0).max()
    overshoot_cf = (cf["velocity_ft_s"] - V0 - 100.0).max()
    assert overshoot_plain > 30.0  # the integrator wound up while the throttle was held
    assert overshoot_cf < 5.0
    assert abs(cf["velocity_ft_s"][-1] - V0 - 100.0) < 1.0
