"""What `hsavctl run` prints after a run and what `hsavctl inspect` lists come from the metric
registry (hsavctl/sim/metrics.py): the headline metrics, each named with its unit, and every
metric of summary.json with its unit."""

from __future__ import annotations

import json

from conftest import REPO

from hsavctl.cli.run import headline_line, headline_names
from hsavctl.sim.metrics import METRICS, headline_metrics, unit_text


def _unit_in_name(name: str, unit: str) -> bool:
    """Whether ``name`` ends in ``unit`` as the house names units (``ft/s`` -> ``_ft_s``, ``%`` -> ``_pct``)."""
    return unit == "1" or name.endswith("_" + unit.replace("/", "_").replace("%", "pct"))


def test_the_headline_metrics_carry_their_units_in_their_names():
    assert headline_metrics() and all(_unit_in_name(n, METRICS[n].unit) for n in headline_metrics())


def test_the_printed_line_fits_the_commanded_steps_then_the_wall_time():
    metrics = {name: float(i) + 0.123456 for i, name in enumerate(METRICS)}
    metrics["throttle_max"] = float("nan")
    metrics["velocity_overshoot_pct"] = float("nan")  # an altitude step, velocity held (Fig. 1)
    line = headline_line(metrics)
    names = ["altitude_rise_time_s", "altitude_settling_time_s", "altitude_overshoot_pct", "altitude_final_error_ft",
             "velocity_max_abs_error_ft_s", "elevator_max_abs_after_1s_deg", "throttle_max", "wall_time_s"]
    assert line.split() == [f"{n}={metrics[n]:.4g}" for n in names]
    assert "throttle_max=nan" in line
    metrics["velocity_overshoot_pct"], metrics["altitude_overshoot_pct"] = 1.5, float("nan")  # Fig. 2: a velocity step
    names = ["altitude_max_abs_error_ft", "velocity_rise_time_s", "velocity_settling_time_s", "velocity_overshoot_pct",
             "velocity_final_error_ft_s", "elevator_max_abs_after_1s_deg", "throttle_max", "wall_time_s"]
    assert headline_line(metrics).split() == [f"{n}={metrics[n]:.4g}" for n in names]
    partial = {"altitude_overshoot_pct": 2.5, "altitude_settling_time_s": None}  # a metric the run lacks: left out
    assert headline_line(partial) == "altitude_overshoot_pct=2.5"


def test_run_prints_the_headline_metrics_and_inspect_lists_every_metric_with_its_unit(hsavctl, tmp_path):
    r = hsavctl("run", str(REPO / "scenarios/fig1-altitude-step.yaml"), "--out", "out", "--no-recording",
                "--set", "simulation.duration_s=3")
    assert r.returncode == 0, r.stderr
    run = tmp_path / "out/fig1-altitude-step"
    metrics = json.loads((run / "summary.json").read_text())["metrics"]  # NaN is null in JSON
    head, printed = r.stdout.splitlines()
    assert head.startswith("ok: fig1-altitude-step -> ")
    nan = float("nan")
    assert printed.split() == [f"{n}={nan if metrics[n] is None else metrics[n]:.4g}"
                               for n in headline_names({k: nan if v is None else v for k, v in metrics.items()})]
    assert "altitude_settling_time_s=nan" in printed  # 3 s: the step has not settled

    res = hsavctl("inspect", str(run))  # not a terminal: the plain listing
    assert res.returncode == 0, res.stderr
    lines = res.stdout.splitlines()
    start = lines.index("metrics:") + 1
    listed, values = {}, {}
    for line in lines[start:start + len(metrics)]:
        name, value, unit = line.split()
        listed[name] = unit
        values[name] = value
    assert listed == {n: unit_text(METRICS[n].unit) for n in metrics}
    assert values["altitude_settling_time_s"] == "nan"  # null in summary.json: NaN, as open_run reads it
    assert listed["altitude_overshoot_pct"] == "%" and listed["velocity_max_abs_error_ft_s"] == "ft/s"
    assert listed["throttle_max"] == "-"
