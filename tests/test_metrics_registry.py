"""The metric registry (sim/metrics.py) names exactly what compute_metrics returns, with units."""

from __future__ import annotations

import numpy as np
import pytest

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


# ---------------------------------------------------------------- the consumers read the registry

TINY_SWEEP = """\
name: tiny-metrics
base: {base}
method: grid
seed: 3
overrides: [simulation.duration_s=2, outputs.recording=false]
parameters:
  uncertainty.mass: {{values: [0.0, 0.02]}}
criteria:
  {criterion}: {{max: 100}}
"""


def _sweep_file(tmp_path, criterion="altitude_final_error_ft"):
    from conftest import REPO

    path = tmp_path / "sweep.yaml"
    path.write_text(TINY_SWEEP.format(base=REPO / "scenarios" / "fig1-altitude-step.yaml", criterion=criterion))
    return path


def _add_metric(monkeypatch):
    """A registry entry compute_metrics does not fill in (its column is null in every run)."""
    from hsavctl.sim.metrics import Metric

    monkeypatch.setitem(METRICS, "pitch_rate_max_abs_deg_s", Metric("deg/s", "largest |pitch rate|"))


def test_summary_json_has_the_registry_units_of_its_metrics(tmp_path):
    import json

    from conftest import make_scenario

    import hsavctl
    from hsavctl.report.sweep_data import fmt

    run = hsavctl.simulate(make_scenario(simulation={"duration_s": 1.0}))
    folder = hsavctl.write_run(run, tmp_path, recording=False)
    summary = json.loads((folder / "summary.json").read_text())
    assert list(summary["metrics"]) == metric_names()
    assert summary["metric_units"] == metric_units()
    assert summary["metric_units"]["velocity_overshoot_pct"] == "%"
    again = hsavctl.open_run(folder)  # read back: the units are not one of the run's details
    assert "metric_units" not in again.details and again.summary["metric_units"] == metric_units()

    # `hsavctl compare`'s table: a unit column, as summary.json gives it
    from hsavctl.report.compare import metrics_table
    from hsavctl.report.run_data import load_run

    summary["metric_units"]["throttle_max"] = "percent of full"  # summary.json's unit wins over the registry's
    (folder / "summary.json").write_text(json.dumps(summary))
    run_data = load_run(folder)
    table = metrics_table([run_data, run_data], ["a", "b"])
    md = table.as_markdown()
    assert md.startswith("| metric | unit | a | b |")
    assert f"| altitude_final_error_ft | ft | {fmt(run.metrics['altitude_final_error_ft'])} |" in md
    assert "| throttle_max | percent of full |" in md and "| throttle_min | - |" in md
    assert "| status |  | ok | ok |" in md


def test_sweep_summary_columns_units_and_summarize_come_from_the_registry(tmp_path, monkeypatch):
    import pyarrow.parquet as pq
    from conftest import run_hsavctl

    import hsavctl

    _add_metric(monkeypatch)
    results = hsavctl.run_sweep(_sweep_file(tmp_path, "pitch_rate_max_abs_deg_s"), tmp_path / "out", workers=1)
    schema = pq.read_schema(results.path / "summary.parquet")
    for name, m in METRICS.items():
        meta = schema.field(name).metadata
        assert meta == {b"unit": m.unit.encode(), b"description": m.description.encode()}, name
    assert schema.field("pass").metadata is None  # only metrics carry a unit
    rows = pq.read_table(results.path / "summary.parquet").to_pylist()
    assert [r["pitch_rate_max_abs_deg_s"] for r in rows] == [None, None]  # no run computes it: null fails
    assert [r["pass"] for r in rows] == [False, False]

    monkeypatch.delitem(METRICS, "pitch_rate_max_abs_deg_s")  # summarize reads the unit from the table
    out = run_hsavctl("summarize", str(results.path), cwd=tmp_path)
    assert out.returncode == 0, out.stderr
    table = out.stdout[out.stdout.index("metrics"):]
    lines = {line.split()[0]: line.split() for line in table.splitlines()[1:] if line.strip()}
    assert lines["metric"][:2] == ["metric", "unit"]
    assert lines["pitch_rate_max_abs_deg_s"][1:4] == ["deg/s", "0", "2"]  # unit, n, null
    assert lines["altitude_settling_time_s"][1] == "s" and lines["velocity_overshoot_pct"][1] == "%"
    assert lines["throttle_max"][1] == "-"  # a plain number

    pytest.importorskip("matplotlib")
    from hsavctl.report.sweep_figures import histograms_figure
    from hsavctl.report.sweep_report import load_sweep, write_sweep_report

    md = write_sweep_report(results.path, tmp_path / "report")[-1].read_text()
    assert "| metric | unit | runs | null |" in md
    assert "| altitude_final_error_ft | ft | 2 | 0 |" in md and "| throttle_max | - | 2 | 0 |" in md
    assert "| pitch_rate_max_abs_deg_s | deg/s | 0 | 2 |" in md
    assert "| pitch_rate_max_abs_deg_s [deg/s] |" in md  # the worst runs' criterion column
    sweep = load_sweep(results.path)
    labels = [ax.get_xlabel().replace("\n", " ") for ax in histograms_figure(sweep).axes if ax.get_visible()]
    assert labels[0] == "largest |pitch rate| [deg/s]"  # the criterion's metric, described in the table
    assert "altitude: |response - command| at the end of the run [ft]" in labels


def test_a_criterion_on_an_unknown_metric_exits_2_listing_the_registry(tmp_path):
    from conftest import run_hsavctl

    _sweep_file(tmp_path, "pitch_rate_max_abs_deg_s")
    res = run_hsavctl("sweep", "sweep.yaml", "--dry-run", cwd=tmp_path)
    assert res.returncode == 2
    assert res.stderr == ("error: sweep.yaml:9: criteria.pitch_rate_max_abs_deg_s: unknown metric; did you mean "
                          "'flight_path_angle_max_abs_deg'? the metrics are " + ", ".join(METRICS) + "\n")
    assert not (tmp_path / "results").exists()


def test_a_metric_added_to_the_registry_is_a_valid_criterion_and_a_summary_column(tmp_path, monkeypatch):
    from hsavctl.sweep.expand import load_sweep
    from hsavctl.sweep.folder import summary_rows

    _add_metric(monkeypatch)
    plan = load_sweep(_sweep_file(tmp_path, "pitch_rate_max_abs_deg_s"))  # no error
    columns, _, metrics = summary_rows(plan, {}, metric_names=metric_names())
    assert metrics[-1] == "pitch_rate_max_abs_deg_s"
    assert columns[-3:] == ["pitch_rate_max_abs_deg_s", "pass_pitch_rate_max_abs_deg_s", "pass"]


def test_altitude_max_abs_error_is_against_the_filtered_reference_the_raw_step_has_its_own_name():
    # altitude lags the filtered reference by 30 ft at most; the raw 2000 ft step is 2000 ft away at t = 1 s
    t = np.linspace(0.0, 20.0, 2001)
    cmd = np.where(t >= 1.0, 2000.0, 0.0) + 110000.0
    ref = 110000.0 + 2000.0 * np.clip((t - 1.0) / 5.0, 0.0, 1.0)
    h = ref - 30.0 * np.sin(np.pi * np.clip((t - 1.0) / 5.0, 0.0, 1.0))
    cols = {"time_s": t, "altitude_ft": h, "altitude_cmd_ft": cmd, "altitude_ref_ft": ref,
            "velocity_ft_s": np.full_like(t, 15060.0), "velocity_cmd_ft_s": np.full_like(t, 15060.0),
            "velocity_ref_ft_s": np.full_like(t, 15060.0), "elevator_rad": np.full_like(t, 0.01),
            "throttle": np.full_like(t, 0.2), "flight_path_angle_rad": np.zeros_like(t)}
    m = compute_metrics(cols, elevator_saturated_s=0.0, throttle_saturated_s=0.0, wall_time_s=0.1)
    assert m["altitude_max_abs_error_ft"] == pytest.approx(30.0, rel=1e-4)
    assert m["altitude_max_abs_error_to_step_ft"] == pytest.approx(2000.0)
