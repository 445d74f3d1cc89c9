"""`hsavctl envelope` (grid of trims and linear models), its heat maps, and the closed loop of a
scenario linearised at its trim (docs/linear-models.md)."""

import math

import numpy as np
import pyarrow.parquet as pq
import pytest
import yaml

from conftest import REPO
from hsavctl.analysis.grid import Envelope, analyse_point, grid
from hsavctl.vehicle.params import pack

SMALL = """\
name: small
vehicle: winged-cone
altitude_ft: {values: [110000, 130000]}
velocity_ft_s: {start: 8000, stop: 15060, count: 2}
flight_path_angle_deg: {values: [0]}
"""


def _table(path):
    return {k: np.array(v, dtype=object if k == "reason" else None)
            for k, v in pq.read_table(path).to_pydict().items()}


def test_envelope_cli_writes_the_table_and_the_resolved_file(hsavctl, tmp_path):
    (tmp_path / "env.yaml").write_text(SMALL)
    r = hsavctl("envelope", "env.yaml", "--out", "out")
    assert r.returncode == 0, r.stderr
    folder = tmp_path / "out" / "small"
    assert sorted(p.name for p in folder.iterdir()) == ["envelope.parquet", "envelope.yaml", "vehicle.yaml"]
    t = _table(folder / "envelope.parquet")
    assert list(zip(t["altitude_ft"], t["velocity_ft_s"])) == [(110000, 8000), (130000, 8000),
                                                              (110000, 15060), (130000, 15060)]
    # 130,000 ft at 8,000 ft/s needs a throttle far above its limit of 3; the others trim.
    assert list(t["trimmed"]) == [True, False, True, True]
    assert t["reason"][1].startswith("it needs throttle ") and t["reason"][1].endswith("above throttle_max 3")
    cruise = 2
    assert t["alpha_deg"][cruise] == pytest.approx(math.degrees(0.031227), abs=1e-4)
    assert t["short_period_root1_real_1_s"][cruise] > 0 and t["short_period_root1_imag_rad_s"][cruise] == 0
    assert 0 < t["phugoid_damping"][cruise] < 0.01
    assert t["altitude_elevator_rhp_zero"][cruise]
    assert t["max_real_eigenvalue_1_s"][cruise] == t["short_period_root1_real_1_s"][cruise]
    assert abs(t["residual_pitch_rate_dot_rad_s2"][cruise]) < 1e-10
    resolved = yaml.safe_load((folder / "envelope.yaml").read_text())
    assert Envelope.model_validate(resolved).limits.throttle_max == 3.0
    assert not list((tmp_path / "out").glob(".*"))  # no partial folder left


def test_an_impossible_point_is_recorded_with_its_reason(winged_cone):
    row = analyse_point(pack(winged_cone), 110000.0, 2000.0, 0.0)
    assert row["trimmed"] is False and math.isnan(row["alpha_deg"])
    assert row["reason"] == "no angle of attack within +-20 deg balances lift and weight"


@pytest.mark.parametrize("text,message", [
    (SMALL.replace("count: 2", "count: 0"), "env.yaml:4: velocity_ft_s.count: must be at least 1, got 0"),
    (SMALL.replace("start: 8000", "start: -5"), "env.yaml:4: velocity_ft_s: every value must be greater than 0, got -5"),
    (SMALL.replace("{values: [0]}", "{values: [0], start: 1}"),
     "env.yaml:5: flight_path_angle_deg: give either 'values: [...]' or 'start', 'stop' and 'count', not both"),
    (SMALL.replace("[110000, 130000]", "[110000, 110000]"), "env.yaml:3: altitude_ft: values: 110000 is listed twice"),
    (SMALL.replace("vehicle: winged-cone", "vehicle: nosuch"), "env.yaml:2: vehicle: unknown vehicle 'nosuch'"),
    (SMALL + "altitude: 3\n", "env.yaml:6: altitude: unknown key; did you mean 'altitude_ft'?"),
])
def test_bad_envelope_file_exits_2_naming_file_line_key(hsavctl, tmp_path, text, message):
    (tmp_path / "env.yaml").write_text(text)
    r = hsavctl("envelope", "env.yaml", "--out", "out")
    assert r.returncode == 2
    assert r.stderr.startswith("error: " + message), r.stderr
    assert not (tmp_path / "out").exists()


def test_shipped_envelope_is_at_least_11_by_9():
    from hsavctl.analysis.grid import load_envelope

    env, _ = load_envelope(REPO / "scenarios/envelope/winged-cone.yaml")
    assert len(env.altitude_ft.points()) >= 11 and len(env.velocity_ft_s.points()) >= 9
    assert len(grid(env)) == 11 * 9 * 3


def test_envelope_api_on_two_workers_matches_one(tmp_path, winged_cone):
    from hsavctl.analysis import envelope

    env = Envelope.model_validate(yaml.safe_load(SMALL))
    one = envelope(env, vehicle=winged_cone, workers=1)
    two = envelope(env, vehicle=winged_cone, workers=2, out=tmp_path)
    assert one.folder is None and two.folder == tmp_path / "small"
    for name, col in one.columns.items():
        assert list(col) == list(two.columns[name]) or np.allclose(col, two.columns[name], equal_nan=True), name
    assert one.trimmed == 3


def test_report_draws_a_heat_map_per_quantity(hsavctl, tmp_path):
    pytest.importorskip("matplotlib")
    from hsavctl.report.envelope import QUANTITIES

    (tmp_path / "env.yaml").write_text(SMALL)
    assert hsavctl("envelope", "env.yaml", "--out", "out").returncode == 0
    r = hsavctl("report", "out/small")
    assert r.returncode == 0, r.stderr
    written = r.stdout.split()
    assert len(written) == len(QUANTITIES)
    for name in QUANTITIES:
        png = tmp_path / "out" / "small" / f"envelope-{name}.png"
        assert str(png.relative_to(tmp_path)) in written and png.read_bytes()[:4] == b"\x89PNG"


# ---------------------------------------------------------------- closed loop


def _scenario(kind):
    from hsavctl.config.loader import load_scenario_and_vehicle

    name = {"dsc-nn": "fig1-altitude-step", "backstepping": "fig1-backstepping"}[kind]
    return load_scenario_and_vehicle(REPO / f"scenarios/{name}.yaml")


def test_backstepping_closed_loop_has_the_surfaces_poles():
    """The backstepping law makes S1' = -k1 S1 + ..., a triangular surface dynamics: the closed
    loop's eigenvalues include -k1, -k2, -k3 (10, 3, 2) and k_h = 0.15 of the guidance."""
    from hsavctl.analysis.closed_loop import linearize_closed_loop

    cl = linearize_closed_loop(*_scenario("backstepping"))
    ev = np.array([m.eigenvalue for m in cl.modes])
    for k in (-10.0, -3.0, -2.0, -0.15):
        assert np.min(np.abs(ev - k)) < 1e-5 * abs(k), k
    assert "z2_rad" not in cl.states + cl.dropped  # no DSC filters: the law's states are its own
    assert [n for n, g in zip(cl.states, cl.groups, strict=True) if g == "velocity integrator"] == [
        "velocity_error_integral_s"]


def test_the_fig1_elevator_ripple_is_a_mode_of_the_adaptation_not_of_the_frozen_loop():
    """Fig. 1's elevator ripple (0.875 Hz in a simulated run) is a lightly damped mode of the loop
    with the update laws linearised (0.9 Hz, zeta 0.02); with the weights frozen no mode within
    0.7-1.1 Hz is lightly damped."""
    from hsavctl.analysis.closed_loop import linearize_closed_loop

    scen, veh = _scenario("dsc-nn")
    frozen = linearize_closed_loop(scen, veh)
    weights = ("gf1_weight", "g1_weight", "gf3_weight", "g3_weight")  # control/dsc_nn.py: State(adaptive=True)
    assert frozen.adapted == weights and not any(s.startswith(weights) for s in frozen.states)
    assert frozen.as_dict()["network_weights"] == "frozen at their initial values"
    assert max(abs(v) for v in frozen.residual.values()) < 1e-9  # the trim is an equilibrium of the loop
    hz = lambda m: abs(m.eigenvalue.imag) / (2 * math.pi)  # noqa: E731
    assert not [m for m in frozen.modes if 0.7 < hz(m) < 1.1 and m.damping < 0.2]
    adaptive = linearize_closed_loop(scen, veh, frozen_weights=False)
    assert adaptive.as_dict()["network_weights"] == "states (update laws linearised)"
    assert sum(s.startswith(weights) for s in adaptive.states) == 41 + 201 + 41 + 5  # the paper's node counts
    ripple = [m for m in adaptive.modes if 0.7 < hz(m) < 1.1 and m.damping < 0.2]
    assert len(ripple) == 2  # one complex pair
    assert hz(ripple[0]) == pytest.approx(0.9, abs=0.02) and ripple[0].damping < 0.05


def test_cli_closed_loop(hsavctl):
    r = hsavctl("linearize", "--scenario", str(REPO / "scenarios/fig1-backstepping.yaml"), "--json")
    assert r.returncode == 0, r.stderr
    import json

    d = json.loads(r.stdout)
    # backstepping adapts nothing: no weights to freeze, and the text says so
    assert d["controller"] == "backstepping" and d["network_weights"] == "none: the law adapts nothing"
    assert d["adapted_states"] == []
    assert len(d["modes"]) == len(d["states"]) == np.shape(d["A"])[0]
    r = hsavctl("linearize", "--scenario", str(REPO / "scenarios/fig1-backstepping.yaml"))
    assert r.returncode == 0, r.stderr
    first = f"closed loop of fig1-backstepping (backstepping) at its trim: {len(d['states'])} states"
    assert r.stdout.splitlines()[0] == first
    r = hsavctl("linearize", "--scenario", str(REPO / "scenarios/fig1-altitude-step.yaml"))
    assert r.returncode == 0, r.stderr
    assert r.stdout.splitlines()[0].startswith("closed loop of fig1-altitude-step (dsc-nn) at its trim, its adapted "
                                               "states (gf1_weight, g1_weight, gf3_weight, g3_weight) frozen at their "
                                               "initial values: ")
    r = hsavctl("linearize", "--scenario", str(REPO / "scenarios/fig1-backstepping.yaml"), "--altitude-ft", "1")
    assert r.returncode == 2
    assert r.stderr.strip() == "error: --altitude-ft: not with --scenario (the scenario's initial condition is used)"
