"""`hsavctl run` end to end: the run directory, its files, exit codes and reproducibility."""

import json

import pyarrow.parquet as pq

from conftest import REPO


def test_run_writes_a_complete_directory_and_reruns_to_the_same_numbers(hsavctl, hsavctl_process, tmp_path):
    fig1 = str(REPO / "scenarios/fig1-altitude-step.yaml")
    r = hsavctl_process("run", fig1, "--out", "out", "--set", "simulation.duration_s=5")
    assert r.returncode == 0, r.stderr
    run = tmp_path / "out/fig1-altitude-step"
    names = sorted(p.name for p in run.iterdir())
    assert names == ["recording.rrd", "run.log", "scenario.yaml", "summary.json", "timeseries.parquet",
                     "vehicle.yaml"]
    summary = json.loads((run / "summary.json").read_text())
    assert summary["status"] == "ok" and summary["reason"] == ""
    for key in ("altitude_final_error_ft", "altitude_rise_time_s", "altitude_settling_time_s",
                "altitude_overshoot_pct", "velocity_final_error_ft_s", "velocity_rise_time_s",
                "velocity_settling_time_s", "velocity_overshoot_pct", "elevator_max_abs_deg", "throttle_max",
                "elevator_saturated_s", "wall_time_s"):
        assert key in summary["metrics"], key
    first = pq.read_table(run / "timeseries.parquet")
    assert first.num_rows == 501
    # The resolved scenario reproduces the run to the bit.
    again = hsavctl("run", str(run / "scenario.yaml"), "--out", "again", "--no-recording")
    assert again.returncode == 0, again.stderr
    second = pq.read_table(tmp_path / "again/fig1-altitude-step/timeseries.parquet")
    assert second.column_names == first.column_names
    for name in first.column_names:
        assert first.column(name).equals(second.column(name)), name
    assert not (tmp_path / "again/fig1-altitude-step/recording.rrd").exists()
    assert not [p for p in (tmp_path / "out").iterdir() if p.name.startswith(".")]  # no partial folders


def test_a_diverged_run_exits_1_and_keeps_its_data(hsavctl_process, tmp_path):
    (tmp_path / "div.yaml").write_text(
        "name: div\ninitial: {altitude_ft: 110000, velocity_ft_s: 15060}\n"
        "controller: {kind: open-loop, elevator: [{time_s: 0, delta_deg: 10}]}\n"
        "simulation: {duration_s: 30, divergence: {max_abs_angle_of_attack_deg: 5}}\n")
    r = hsavctl_process("run", "div.yaml", "--out", "out", "--no-recording")
    assert r.returncode == 1
    assert r.stdout.startswith("diverged: div -> out/div (the angle of attack left the envelope at t = ")
    summary = json.loads((tmp_path / "out/div/summary.json").read_text())
    assert summary["status"] == "diverged"
    table = pq.read_table(tmp_path / "out/div/timeseries.parquet")
    assert 1 < table.num_rows < 3001
    assert table.schema.metadata[b"status"] == b"diverged"


def test_trim_command_prints_the_documented_trim(hsavctl):
    r = hsavctl("trim", "--altitude-ft", "110000", "--velocity-ft-s", "15060", "--json")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert round(d["alpha_rad"], 6) == 0.031227
    assert round(d["throttle"], 5) == 0.17619
    assert round(d["elevator_rad"], 6) == -0.006945
    assert abs(d["alpha_deg"] - 1.789159) < 1e-6
    assert max(abs(v) for v in d["residuals"].values()) < 1e-10


def test_trim_command_without_a_trim_exits_2_with_the_reason(hsavctl):
    r = hsavctl("trim", "--altitude-ft", "110000", "--velocity-ft-s", "15060", "--flight-path-angle-deg", "-10")
    assert r.returncode == 2
    assert r.stderr.startswith("error: no trim at altitude 110000 ft, velocity 15060.0 ft/s, flight-path angle "
                               "-10.000 deg: it needs negative thrust")
    assert "Traceback" not in r.stderr


def test_parquet_explains_itself_and_its_scenario_rebuilds_the_run(hsavctl, tmp_path):
    from hsavctl.sim.columns import COLUMNS

    r = hsavctl("run", str(REPO / "scenarios/fig2-velocity-step.yaml"), "--out", "out", "--no-recording",
                "--set", "simulation.duration_s=4")
    assert r.returncode == 0, r.stderr
    table = pq.read_table(tmp_path / "out/fig2-velocity-step/timeseries.parquet")
    meta = table.schema.metadata
    assert meta[b"status"] == b"ok" and meta[b"hsavctl_version"] == b"0.1.0"
    from hsavctl.control.registry import find_law

    law = find_law("dsc-nn").cls  # the run's law: its columns after hsavctl's, with its units
    units = {name: unit for name, (unit, _) in COLUMNS.items()}
    units.update({st.name if st.size == 1 else f"{st.name}_norm": st.unit for st in law.states})
    units.update({sg.name: sg.unit for sg in law.signals})
    assert [n for n in table.column_names if n not in COLUMNS][:2] == ["z2_rad", "z3_rad_s"]
    for field in table.schema:
        assert field.metadata[b"unit"].decode() == units[field.name], field.name
        assert field.metadata[b"description"]
    (tmp_path / "from-parquet.yaml").write_bytes(meta[b"scenario_yaml"])
    again = hsavctl("run", "from-parquet.yaml", "--out", "again", "--no-recording")
    assert again.returncode == 0, again.stderr
    rebuilt = pq.read_table(tmp_path / "again/fig2-velocity-step/timeseries.parquet")
    assert rebuilt.schema.metadata[b"scenario_hash"] == meta[b"scenario_hash"]
    for name in table.column_names:
        assert table.column(name).equals(rebuilt.column(name)), name


def test_run_without_a_trim_is_invalid_input_and_writes_nothing(hsavctl, tmp_path):
    fig1 = str(REPO / "scenarios/fig1-altitude-step.yaml")
    r = hsavctl("run", fig1, "--out", "out", "--set", "initial.flight_path_angle_deg=-10")
    assert r.returncode == 2
    assert r.stderr == (f"error: {fig1}: initial: no trim at altitude 110000 ft, velocity 15060.0 ft/s, "
                        "flight-path angle -10.000 deg: it needs negative thrust (-6258 lbf); the descent is "
                        "steeper than drag alone can hold\n")
    assert not (tmp_path / "out").exists()
