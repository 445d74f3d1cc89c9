"""Seeded sensor noise, measurement delay and actuator rate limits."""


import numpy as np
import pytest

from hsavctl.sim.driver import simulate_scenario
from tests_support import make_scenario


def _run(winged_cone, **sections):
    sections.setdefault("simulation", {"duration_s": 5.0, "output_rate_hz": 100.0})
    return simulate_scenario(make_scenario(**sections), winged_cone)


def test_noise_is_seeded_sampled_and_held(winged_cone):
    sensors = {"noise": {"pitch_rate_deg_s": 0.01, "velocity_ft_s": 0.5}, "sample_rate_hz": 50.0, "seed": 7}
    a = _run(winged_cone, sensors=sensors)
    b = _run(winged_cone, sensors=sensors)
    c = _run(winged_cone, sensors={**sensors, "seed": 8})
    np.testing.assert_array_equal(a.columns["pitch_rate_measured_rad_s"], b.columns["pitch_rate_measured_rad_s"])
    assert not np.array_equal(a.columns["pitch_rate_measured_rad_s"], c.columns["pitch_rate_measured_rad_s"])
    noise = a.columns["velocity_measured_ft_s"] - a.columns["velocity_ft_s"]
    assert np.std(noise) == pytest.approx(0.5, rel=0.2)
    # Held for 1/50 s: at 100 Hz output, rows come in equal pairs.
    assert np.all(noise[1:-1:2] == noise[2::2])
    assert a.status == "ok"


def test_without_noise_or_delay_the_controller_sees_the_plant(winged_cone):
    r = _run(winged_cone)
    for meas, true in (("altitude_measured_ft", "altitude_ft"), ("pitch_rate_measured_rad_s", "pitch_rate_rad_s")):
        np.testing.assert_array_equal(r.columns[meas], r.columns[true])


def test_delay_is_a_first_order_pade_lag(winged_cone):
    # Open loop, altitude climbing after an elevator pulse: the measured altitude trails by the delay.
    r = _run(winged_cone, controller={"kind": "open-loop", "elevator": [{"time_s": 0.1, "delta_deg": 0.5}]},
             sensors={"delay_s": 0.2})
    c = r.columns
    t = c["time_s"]
    late = t > 3.0
    hdot = np.gradient(c["altitude_ft"], t)
    lag = (c["altitude_ft"] - c["altitude_measured_ft"])[late] / hdot[late]
    assert np.all((lag > 0.17) & (lag < 0.21))  # a pure 0.2 s delay on an accelerating climb


def test_elevator_rate_limit(winged_cone):
    r = _run(winged_cone, controller={"kind": "open-loop", "elevator": [{"time_s": 0.5, "delta_deg": 2.0}]},
             actuators={"elevator_rate_max_deg_s": 4.0}, simulation={"duration_s": 1.5, "output_rate_hz": 100.0})
    c = r.columns
    el = np.degrees(c["elevator_rad"])
    rate = np.diff(el) / np.diff(c["time_s"])
    assert rate.max() <= 4.0 + 1e-6
    trim_deg = el[0]
    assert el[c["time_s"] <= 0.5].max() == pytest.approx(trim_deg)
    # 2 deg at 4 deg/s takes 0.5 s (plus the small first-order tail).
    assert el[-1] - trim_deg == pytest.approx(2.0, abs=1e-3)
    assert (el[np.searchsorted(c["time_s"], 0.75)] - trim_deg) == pytest.approx(1.0, abs=0.05)
