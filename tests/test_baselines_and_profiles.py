"""Baseline controllers fly the Fig. 1 command; command profiles reach the filter as specified."""


import numpy as np
import pytest

from hsavctl.config.loader import ScenarioError, load_scenario_and_vehicle
from hsavctl.sim.driver import simulate_scenario
from tests_support import make_scenario

FIG1 = {"altitude": [{"time_s": 0, "step_ft": 2000}]}


@pytest.mark.parametrize("kind,max_overshoot_pct", [("dsc-nominal", 5.0), ("linear", 25.0), ("backstepping", 5.0)])
def test_baseline_flies_the_fig1_command(winged_cone, kind, max_overshoot_pct):
    r = simulate_scenario(make_scenario(commands=FIG1, controller={"kind": kind}), winged_cone)
    c = r.columns
    assert r.status == "ok"
    dh = c["altitude_ft"] - 110000.0
    assert dh[-1] == pytest.approx(2000.0, abs=20.0)
    assert (dh.max() - 2000.0) / 20.0 <= max_overshoot_pct
    assert np.abs(c["velocity_ft_s"] - 15060.0).max() <= 25.0
    assert np.degrees(np.abs(c["elevator_rad"])).max() <= 5.0


def test_dsc_nominal_has_no_weights(winged_cone):
    r = simulate_scenario(make_scenario(controller={"kind": "dsc-nominal"},
                                        simulation={"duration_s": 1.0}), winged_cone)
    assert not [c for c in r.columns if "weight" in c]  # its states: z2, z3 and the PI's integral
    assert [c for c in r.law_columns][:3] == ["z2_rad", "z3_rad_s", "velocity_error_integral_s"]
    assert "gf1_output_rad" in r.columns  # the nominal model's f1/g1 in the networks' place


def _cmd(kind_profile, winged_cone, axis="altitude_profile", duration=20.0):
    scen = make_scenario(commands={axis: kind_profile}, controller={"kind": "open-loop"},
                         simulation={"duration_s": duration, "output_rate_hz": 10.0})
    return simulate_scenario(scen, winged_cone).columns


def test_sinusoid_command(winged_cone):
    c = _cmd({"sinusoids": [{"time_s": 2.0, "amplitude": 100.0, "frequency_rad_s": 0.3, "duration_s": 10.0}]},
             winged_cone)
    t = c["time_s"]
    want = np.where((t >= 2.0) & (t < 12.0), 100.0 * np.sin(0.3 * (t - 2.0)), 0.0)
    np.testing.assert_allclose(c["altitude_cmd_ft"] - 110000.0, want, atol=1e-9)


def test_ramp_and_table_command(winged_cone):
    c = _cmd({"ramps": [{"time_s": 5.0, "duration_s": 10.0, "change": 50.0}],
              "table": [[0.0, 0.0], [4.0, 20.0], [8.0, 20.0]]}, winged_cone, axis="velocity_profile")
    t = c["time_s"]
    ramp = np.clip((t - 5.0) / 10.0, 0.0, 1.0) * 50.0
    table = np.interp(t, [0.0, 4.0, 8.0], [0.0, 20.0, 20.0])
    np.testing.assert_allclose(c["velocity_cmd_ft_s"] - 15060.0, ramp + table, atol=1e-9)


def test_table_csv_is_read_relative_to_the_scenario_and_inlined(tmp_path, winged_cone):
    (tmp_path / "profile.csv").write_text("time_s,altitude_ft\n0,0\n10,100\n20,100\n")
    (tmp_path / "s.yaml").write_text(
        "name: csv\ninitial: {altitude_ft: 110000, velocity_ft_s: 15060}\n"
        "commands:\n  altitude_profile: {table_csv: profile.csv}\n"
        "simulation: {duration_s: 20, output_rate_hz: 10}\n")
    scen, veh = load_scenario_and_vehicle(tmp_path / "s.yaml")
    assert scen.commands.altitude_profile.table == [(0.0, 0.0), (10.0, 100.0), (20.0, 100.0)]
    assert scen.commands.altitude_profile.table_csv is None
    r = simulate_scenario(scen, veh)
    t = r.columns["time_s"]
    np.testing.assert_allclose(r.columns["altitude_cmd_ft"] - 110000.0, np.interp(t, [0, 10, 20], [0, 100, 100]),
                               atol=1e-9)


def test_table_csv_errors_name_the_file_and_row(tmp_path):
    (tmp_path / "bad.csv").write_text("t,v\n0,0\n5,abc\n")
    (tmp_path / "s.yaml").write_text(
        "name: csv\ninitial: {altitude_ft: 110000, velocity_ft_s: 15060}\n"
        "commands:\n  altitude_profile:\n    table_csv: bad.csv\n")
    with pytest.raises(ScenarioError) as err:
        load_scenario_and_vehicle(tmp_path / "s.yaml")
    assert str(err.value) == (f"{tmp_path / 's.yaml'}:5: commands.altitude_profile.table_csv: "
                              f"{tmp_path / 'bad.csv'}:3: expected two numbers 'time, value', got '5,abc'")


def test_sine_scenario_tracks_within_the_filter_lag(winged_cone):
    from pathlib import Path

    scen, veh = load_scenario_and_vehicle(Path(__file__).resolve().parents[1] / "scenarios/sine-altitude.yaml")
    r = simulate_scenario(scen, veh)
    c = r.columns
    assert r.status == "ok"
    err = c["altitude_ft"] - c["altitude_ref_ft"]
    assert np.abs(err[c["time_s"] > 20]).max() < 100.0  # follows the filtered reference
    assert np.abs(c["altitude_ft"] - 110000.0).max() > 30.0  # and actually moves


def test_backstepping_on_the_nominal_model_matches_the_dsc_with_the_nominal_model(winged_cone):
    """Both use the exact nominal functions; they differ only in how x2_bar' and x3_bar' are
    obtained (analytic derivative versus 5 ms filters), so their responses nearly coincide."""
    bs = simulate_scenario(make_scenario(commands=FIG1, controller={"kind": "backstepping"}), winged_cone)
    dn = simulate_scenario(make_scenario(commands=FIG1, controller={"kind": "dsc-nominal"}), winged_cone)
    assert np.abs(bs.columns["altitude_ft"] - dn.columns["altitude_ft"]).max() < 1.0
    assert bs.info["ns_per_rhs_evaluation"] > 0


def test_the_generated_backstepping_law_is_current():
    """tools/generate_backstepping.py regenerates the committed module (golden file)."""
    import importlib.util
    from pathlib import Path

    if importlib.util.find_spec("sympy") is None:
        pytest.skip("sympy (a development tool, not a dependency) is not installed")
    import subprocess
    import sys

    root = Path(__file__).resolve().parents[1]
    target = root / "hsavctl/control/backstepping_generated.py"
    before = target.read_text()
    subprocess.run([sys.executable, str(root / "tools/generate_backstepping.py")], check=True, capture_output=True)
    assert target.read_text() == before
