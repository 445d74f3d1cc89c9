"""The metric registry (sim/metrics.py) names exactly what compute_metrics returns, with units."""

from __future__ import annotations

import numpy as np

from hsavctl.sim.metrics import METRICS, compute_metrics, metric_names, metric_units


def _step_run():
    t = np.linspace(0.0, 20.0, 2001)
    cmd = np.where(t >= 1.0, 2000.0, 0.0) + 110000.0
    h = 110000.0 + 2000.0 * np.clip((t - 1.0) / 5.0, 0.0, 1.0) ** 2
    cols = {"time_s": t, "altitude_ft": h, "altitude_cmd_ft": cmd, "altitude_ref_ft": h,
            "velocity_ft_s": np.full_like(t, 15060.0), "velocity_cmd_ft_s": np.full_like(t, 15060.0),
            "velocity_ref_ft_s": np.full_like(t, 15060.0), "elevator_rad": np.full_like(t, 0.01),
            "throttle": np.full_like(t, 0.2), "flight_path_angle_rad": np.zeros_like(t)}
    return compute_metrics(cols, elevator_saturated_s=0.5, throttle_saturated_s=0.0, wall_time_s=0.1)


def test_compute_metrics_returns_the_registry_in_order():
    assert list(_step_run()) == metric_names() == list(METRICS)


def test_every_metric_has_a_unit_matching_its_name_and_a_description():
    suffix = {"ft": "_ft", "ft/s": "_ft_s", "s": "_s", "deg": "_deg", "deg/s": "_deg_s", "%": "_pct"}
    for name, (unit, text, _) in METRICS.items():
        assert text
        if unit in suffix:
            assert name.endswith(suffix[unit]), name
        else:
            assert unit == "1" and name.startswith("throttle_"), name
    assert metric_units()["altitude_rise_time_s"] == "s"
    assert metric_units()["velocity_final_error_ft_s"] == "ft/s"


def test_metric_names_of_a_sweep_come_from_the_registry():
    from hsavctl.sweep.expand import metric_names as sweep_names

    assert sweep_names() == list(METRICS)
