"""A controller law written outside hsavctl (hsavctl/law.py, docs/your-own-controller.md): the
shipped example flies from a folder outside the repository, its states and signals are its own
columns, adding it changes no built-in kind's numbers, and each way a law can be wrong is an
exit-2 message naming its file and line."""

from __future__ import annotations

import json
import math
import shutil
import textwrap
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest

import core_golden as G
from test_core_golden import GOLDEN, within_tolerance

REPO = Path(__file__).resolve().parent.parent
EXAMPLES = REPO / "examples" / "laws"


@pytest.fixture
def laws_folder(tmp_path) -> Path:
    """examples/laws copied into a folder outside the repository."""
    folder = tmp_path / "mine"
    shutil.copytree(EXAMPLES, folder)
    return folder


def test_the_example_flies_fig1_from_a_folder_outside_the_repository(laws_folder, hsavctl):
    out = laws_folder / "results"
    done = hsavctl("run", str(laws_folder / "pid-gamma.yaml"), "--out", str(out))
    assert done.returncode == 0, done.stderr
    run = out / "pid-gamma"
    table = pq.read_table(run / "timeseries.parquet")
    cols = table.column_names
    # The law's states, then its signals, after hsavctl's own columns, each with its unit.
    assert cols[-4:] == ["gamma_error_integral_rad_s", "pid_velocity_error_integral_s",
                         "pid_flight_path_angle_ref_rad", "gamma_error_rad"]
    units = {f.name: (f.metadata or {}).get(b"unit", b"").decode() for f in table.schema}
    assert units["gamma_error_integral_rad_s"] == "rad*s" and units["gamma_error_rad"] == "rad"
    t = table.column("time_s").to_numpy()
    e = table.column("gamma_error_rad").to_numpy()
    ez = table.column("gamma_error_integral_rad_s").to_numpy()
    # Its state is the integral of its signal (trapezoid rule on the 100 Hz rows, to 1e-6 rad s).
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (e[1:] + e[:-1]) * np.diff(t))])
    np.testing.assert_allclose(ez, integral, atol=1e-6)
    metrics = json.loads((run / "summary.json").read_text())["metrics"]
    # Fig. 1's requirements (scenarios/sweeps/robustness-dsc-nn-vs-nominal.yaml criteria).
    assert abs(metrics["altitude_final_error_ft"]) < 20 and metrics["altitude_overshoot_pct"] < 5
    saved = (run / "scenario.yaml").read_text()
    assert f"kind: {laws_folder / 'pid_gamma.py'}:PidGamma" in saved  # the law's absolute path is recorded
    # The recording has the law's columns under /law, named with their declared units.
    from rerun.chunk import RrdReader

    names = {}
    for ch in RrdReader(run / "recording.rrd").stream():
        rb = ch.to_record_batch()
        if ch.is_static and ch.entity_path.startswith("/law/") and "SeriesLines:names" in rb.schema.names:
            names[ch.entity_path] = rb.column("SeriesLines:names").to_pylist()[0][0]
    assert names == {f"/law/{c}": f"{c} [{u}]" for c, u in (
        ("gamma_error_integral_rad_s", "rad*s"), ("pid_velocity_error_integral_s", "s"),
        ("pid_flight_path_angle_ref_rad", "rad"), ("gamma_error_rad", "rad"))}


def _measured_plant_state(c: dict[str, np.ndarray], i: int) -> np.ndarray:
    """The plant state a law received at row ``i`` (vehicle/layout.py order), from the measured columns."""
    from hsavctl.vehicle import layout as P

    x = np.empty(P.N_PLANT)
    x[P.V], x[P.GAMMA], x[P.H] = c["velocity_measured_ft_s"][i], c["flight_path_angle_measured_rad"][i], \
        c["altitude_measured_ft"][i]
    x[P.ALPHA], x[P.Q] = c["angle_of_attack_measured_rad"][i], c["pitch_rate_measured_rad_s"][i]
    x[P.BETA], x[P.BETA_DOT] = c["throttle"][i], c["throttle_rate_1_s"][i]
    return x


def test_a_dynamic_inversion_law_flies_fig1_on_the_models_strict_feedback_terms(laws_folder, winged_cone):
    """examples/laws/ndi_gamma.py inverts the paper's eq. 8 with hsavctl.law.strict_feedback_terms:
    the f1, g1, f3, g3 it records are the nominal model's at the state it measured, its pitch-angle
    command is the inversion of gamma' = f1 + g1 theta, and it flies Fig. 1 within the robustness
    study's criteria."""
    import hsavctl
    from hsavctl.vehicle import layout as P
    from hsavctl.vehicle.model import strict_feedback_terms
    from hsavctl.vehicle.params import pack

    run = hsavctl.simulate(hsavctl.load_scenario(laws_folder / "ndi-gamma.yaml"))
    assert run.status == "ok", run.reason
    c, p, terms = run.columns, pack(winged_cone), np.empty(4)
    law = ("ndi_f1_rad_s", "ndi_g1_1_s", "ndi_f3_rad_s2", "ndi_g3_1_s2")
    k_h, k_gamma, sin_max = 0.2, 1.0, math.sin(math.radians(5.0))  # ndi-gamma.yaml and the law's defaults
    for i in range(0, len(c["time_s"]), 97):
        x = _measured_plant_state(c, i)
        strict_feedback_terms(x[P.GAMMA], x[P.GAMMA] + x[P.ALPHA], x[P.Q], x[P.V], x[P.H], x[P.BETA], p, terms)
        np.testing.assert_allclose([c[n][i] for n in law], terms, rtol=1e-13, err_msg=f"row {i}")
        s = (k_h * (c["altitude_ref_ft"][i] - x[P.H]) + c["altitude_ref_rate_ft_s"][i]) / x[P.V]
        gamma_d = math.asin(min(max(s, -sin_max), sin_max))
        theta_c = (k_gamma * (gamma_d - x[P.GAMMA]) - terms[0]) / terms[1]
        assert c["ndi_pitch_angle_cmd_rad"][i] == pytest.approx(theta_c, rel=1e-12, abs=1e-15), f"row {i}"
    m = run.metrics
    assert abs(m["altitude_final_error_ft"]) < 20 and m["altitude_overshoot_pct"] < 5
    assert m["elevator_max_abs_after_1s_deg"] < 15


# The forces, then the plant's derivatives in vehicle/layout.py order (V, gamma, h, alpha, q, beta, beta').
PROBE = (("lift_lbf", "lbf"), ("drag_lbf", "lbf"), ("thrust_lbf", "lbf"), ("moment_ft_lbf", "ft*lbf"),
         ("velocity_rate_ft_s2", "ft/s^2"), ("flight_path_angle_rate_rad_s", "rad/s"), ("altitude_rate_ft_s", "ft/s"),
         ("angle_of_attack_rate_rad_s", "rad/s"), ("pitch_acceleration_rad_s2", "rad/s^2"),
         ("throttle_rate_1_s", "1/s"), ("throttle_acceleration_1_s2", "1/s^2"))


def test_a_law_may_call_the_models_forces_and_plant_derivatives(tmp_path, winged_cone):
    """hsavctl.law.aerodynamics and plant_derivatives, called from a law's compiled control, give
    the model's forces and derivatives (paper eqs. 1-6) at the state the law measured, away from
    trim (the law pitches the vehicle up; the probe's inputs are off trim too)."""
    import hsavctl
    from hsavctl.vehicle import layout as P
    from hsavctl.vehicle.model import derivatives, forces
    from hsavctl.vehicle.params import pack

    _law(tmp_path, f"PROBE = {PROBE!r}\n" + """
from hsavctl.law import Law, Signal, aerodynamics, plant_derivatives

class Probe(Law):
    signals = tuple(Signal(f"probe_{n}", u) for n, u in PROBE)

    @staticmethod
    def control(t, x, ref, trim, k, z, dz, out, model):
        out[0], out[1], out[2], out[3] = aerodynamics(x, trim.elevator_rad + 0.005, model)
        plant_derivatives(x, trim.elevator_rad + 0.005, trim.throttle + 0.05, model, out[4:11])
        return trim.elevator_rad + 0.002, trim.throttle + 0.02
""")
    run = hsavctl.simulate(hsavctl.load_scenario(_scenario(tmp_path, "./mylaw.py:Probe")))
    assert run.status == "ok", run.reason
    c, p = run.columns, pack(winged_cone)
    de, bc = run.trim["elevator_rad"] + 0.005, run.trim["throttle"] + 0.05
    want = np.array([[*forces(x[P.V], x[P.H], x[P.ALPHA], x[P.Q], x[P.BETA], de, p), *derivatives(x, de, bc, p)]
                     for x in (_measured_plant_state(c, i) for i in range(len(c["time_s"])))])
    assert np.ptp(c["pitch_rate_rad_s"]) > 1e-4  # off trim: the state moves
    for j, (name, _) in enumerate(PROBE):
        scale = np.max(np.abs(want[:, j]))
        assert scale > 0, name
        np.testing.assert_allclose(c[f"probe_{name}"], want[:, j], rtol=1e-12, atol=1e-12 * scale, err_msg=name)


def _law(folder: Path, body: str, name: str = "mylaw.py") -> Path:
    path = folder / name
    path.write_text(textwrap.dedent(body))
    return path


HEADER = """
import math
from hsavctl.law import Law, LawParameters, State, Signal, V, GAMMA, H, H_D
"""

GOOD_CONTROL = """
    @staticmethod
    def control(t, x, ref, trim, k, z, dz, out, model):
        dz[0] = ref[H_D] - x[H]
        return trim.elevator_rad, trim.throttle
"""


def _scenario(folder: Path, kind: str, extra: str = "") -> Path:
    path = folder / "s.yaml"
    path.write_text(textwrap.dedent(f"""\
        name: mine
        initial: {{altitude_ft: 110000, velocity_ft_s: 15060}}
        controller:
          kind: {kind}
        {extra}
        simulation: {{duration_s: 1, output_rate_hz: 10}}
        """))
    return path


@pytest.mark.parametrize("case, law_text, kind, message", [
    ("missing file", None, "./nowhere.py:Mine", "{folder}/nowhere.py: controller law file not found"),
    ("missing class", HEADER + "class Other(Law):\n    pass\n", "./mylaw.py:Mine",
     "{folder}/mylaw.py: no class Mine in the file (its laws: Other)"),
    ("not a law", HEADER + "class Mine:\n    pass\n", "./mylaw.py:Mine", "Mine is not a subclass of hsavctl.law.Law"),
    ("wrong signature", HEADER + "class Mine(Law):\n    @staticmethod\n    def control(t, x, ref):\n"
     "        return 0.0, 0.0\n", "./mylaw.py:Mine",
     "{folder}/mylaw.py:5: Mine.control must be a @staticmethod taking (t, x, ref, trim, k, z, dz, out, model); "
     "it takes (t, x, ref)"),
    ("syntax error", HEADER + "class Mine(Law)\n    pass\n", "./mylaw.py:Mine", "{folder}/mylaw.py:4: expected ':'"),
    ("import fails", HEADER + "raise RuntimeError('no gains file')\n", "./mylaw.py:Mine",
     "{folder}/mylaw.py:4: importing the law failed: RuntimeError: no gains file"),
    ("unknown kind", None, "pid-gammma", "unknown controller kind 'pid-gammma'; expected one of 'dsc-nn', "
     "'dsc-nn-cf', 'dsc-nominal', 'linear', 'backstepping', 'open-loop', a law installed under the entry-point "
     "group hsavctl.laws, or a law in a file (<path>.py:<Class>)"),
])
def test_a_law_that_cannot_be_found_or_loaded_is_refused_at_the_kind_line(tmp_path, hsavctl, case, law_text,
                                                                           kind, message):
    if law_text is not None:
        _law(tmp_path, law_text)
    scen = _scenario(tmp_path, kind)
    done = hsavctl("run", str(scen), "--out", str(tmp_path / "out"))
    assert done.returncode == 2, (case, done.stdout, done.stderr)
    assert f"{scen}:4: controller.kind: " in done.stderr, done.stderr
    assert message.format(folder=tmp_path) in done.stderr, done.stderr
    assert "Traceback" not in done.stderr
    assert not (tmp_path / "out").exists()


def test_parameters_that_fail_the_laws_validation_name_the_scenarios_line(tmp_path, hsavctl):
    _law(tmp_path, HEADER + """
from pydantic import Field
class P(LawParameters):
    gain: float = Field(1.0, gt=0, description="a gain [1/s]")
class Mine(Law):
    Parameters = P
    states = (State("mine_integral_ft_s", "ft*s"),)
""" + GOOD_CONTROL)
    scen = _scenario(tmp_path, "./mylaw.py:Mine", "  gain: -2")
    done = hsavctl("run", str(scen), "--out", str(tmp_path / "out"))
    assert done.returncode == 2
    assert f"{scen}:5: controller.gain: must be greater than 0, got -2" in done.stderr, done.stderr


def test_a_numba_typing_error_points_into_the_laws_file(tmp_path, hsavctl):
    """Code that runs in Python (the dry run at trim passes) but that numba cannot compile."""
    path = _law(tmp_path, HEADER + """
import time

class Mine(Law):
    states = (State("mine_integral_ft_s", "ft*s"),)

    @staticmethod
    def control(t, x, ref, trim, k, z, dz, out, model):
        dz[0] = ref[H_D] - x[H]
        started = time.time()
        return trim.elevator_rad + 0.0 * started, trim.throttle
""")
    line = path.read_text().splitlines().index("        started = time.time()") + 1
    done = hsavctl("run", str(_scenario(tmp_path, "./mylaw.py:Mine")), "--out", str(tmp_path / "out"))
    assert done.returncode == 2, done.stderr
    assert f"{path}:{line}: Mine.control does not compile (numba TypingError): Unknown attribute 'time'" \
        in done.stderr, done.stderr
    assert "Traceback" not in done.stderr
    assert len(done.stderr.splitlines()) < 5


def test_a_design_step_that_raises_names_its_line(tmp_path, hsavctl):
    path = _law(tmp_path, HEADER + """
class Mine(Law):
    @staticmethod
    def design(params, point):
        return {"gain": 1.0 / (point.trim.altitude_ft - point.trim.altitude_ft)}
""" + GOOD_CONTROL.replace("dz[0] = ref[H_D] - x[H]", "pass"))
    line = next(i for i, ln in enumerate(path.read_text().splitlines(), 1) if "1.0 / (" in ln)
    done = hsavctl("run", str(_scenario(tmp_path, "./mylaw.py:Mine")), "--out", str(tmp_path / "out"))
    assert done.returncode == 2, done.stderr
    assert f"{path}:{line}: Mine.design failed: ZeroDivisionError" in done.stderr, done.stderr


def test_a_law_returning_nan_is_a_failed_run_with_that_reason(tmp_path):
    import hsavctl

    _law(tmp_path, HEADER + """
class Mine(Law):
    @staticmethod
    def control(t, x, ref, trim, k, z, dz, out, model):
        e = trim.elevator_rad
        if t > 0.5:
            e = math.nan
        return e, trim.throttle
""")
    run = hsavctl.simulate(hsavctl.load_scenario(_scenario(tmp_path, "./mylaw.py:Mine")))
    assert run.status == "failed"
    assert run.reason.startswith("the controller law returned a non-finite command at t = 0.5"), run.reason


def test_adding_a_law_with_states_of_its_own_changes_no_builtin_kinds_bits(laws_folder):
    """Fly the example (two states, two signals of its own), then hsavctl's own kinds in the same
    process: each equals the golden file (bit for bit on its recording target, else to its tolerance)."""
    import hsavctl

    run = hsavctl.simulate(hsavctl.load_scenario(laws_folder / "pid-gamma.yaml", {"simulation.duration_s": 5}))
    assert run.status == "ok" and "gamma_error_rad" in run.columns
    from hsavctl.sim.driver import simulate_scenario

    cases = {name: (scen, veh) for name, scen, veh in G.cases()}
    for name in ("fig1-altitude-step", "fig1-linear"):
        got = G.record(simulate_scenario(*cases[name]))
        want = GOLDEN["runs"][name]
        if G.target() == GOLDEN["target"]:
            assert {c: v["sha256"] for c, v in got["columns"].items()} == \
                {c: v["sha256"] for c, v in want["columns"].items()}, name
            assert got["steps"] == want["steps"] and got["rhs_evaluations"] == want["rhs_evaluations"], name
        else:
            within_tolerance(got, want, name)


def test_the_law_is_compiled_once_per_source_and_again_when_it_changes(tmp_path):
    """An edited law is a new module and a new compiled variant; the old one stays cached."""
    from hsavctl.control.registry import find_law

    path = _law(tmp_path, HEADER + "class Mine(Law):\n    states = (State('a_ft', 'ft'),)\n" + GOOD_CONTROL)
    first = find_law("./mylaw.py:Mine", tmp_path)
    assert find_law(str(path) + ":Mine") is first
    path.write_text(path.read_text().replace("State('a_ft', 'ft')", "State('b_ft', 'ft')"))
    second = find_law("./mylaw.py:Mine", tmp_path)
    assert second.digest != first.digest and second.cls.states[0].name == "b_ft"
    assert second.cls.__module__ != first.cls.__module__


def test_law_declarations_are_checked(tmp_path):
    from hsavctl.control.registry import find_law
    from hsavctl.errors import LawError

    _law(tmp_path, HEADER + "class Mine(Law):\n    states = (State('altitude_ft', 'ft'),)\n" + GOOD_CONTROL)
    with pytest.raises(LawError, match="the names altitude_ft are used twice or are hsavctl's own columns"):
        find_law("./mylaw.py:Mine", tmp_path)
    _law(tmp_path, HEADER + "class Mine(Law):\n    signals = (Signal('Gain', '1'),)\n" + GOOD_CONTROL, "b.py")
    with pytest.raises(LawError, match="lower-case identifiers"):
        find_law("./b.py:Mine", tmp_path)


def test_the_closed_loop_names_the_laws_states_as_it_declares_them(laws_folder, hsavctl):
    done = hsavctl("linearize", "--scenario", str(laws_folder / "pid-gamma.yaml"), "--json")
    assert done.returncode == 0, done.stderr
    model = json.loads(done.stdout)
    assert model["states"][-2:] == ["gamma_error_integral_rad_s", "pid_velocity_error_integral_s"]
    assert model["groups"][-2:] == ["controller law", "controller law"]
    assert (model["adapted_states"], model["network_weights"]) == ([], "none: the law adapts nothing")
    a = np.array(model["A"])
    i, j = model["states"].index("gamma_error_integral_rad_s"), model["states"].index("flight_path_angle_rad")
    assert a[i, j] == pytest.approx(-1.0, rel=1e-6)  # d/dt int(gamma_d - gamma) = ... - gamma
    assert all(m["real_1_s"] < 0 for m in model["modes"])  # the PID's closed loop is stable at trim


def test_report_draws_the_laws_own_signals_and_no_dsc_panels(laws_folder, hsavctl):
    out = laws_folder / "results"
    assert hsavctl("run", str(laws_folder / "pid-gamma.yaml"), "--out", str(out), "--no-recording",
                   "--set", "simulation.duration_s=5").returncode == 0
    done = hsavctl("report", str(out / "pid-gamma"))
    assert done.returncode == 0, done.stderr
    pngs = sorted(p.name for p in (out / "pid-gamma").glob("figure-*.png"))
    assert pngs == ["figure-law.png", "figure-response.png"]
    from hsavctl.report.figures import law_figure, load_run

    fig = law_figure(load_run(out / "pid-gamma"))
    titles = [ax.get_title() for ax in fig.axes if ax.get_title()]
    assert titles == ["gamma error integral rad s", "pid velocity error integral s",
                      "pid flight path angle ref rad", "gamma error rad"]


def test_dask_workers_fly_the_law_as_the_local_workers_do(laws_folder, hsavctl):
    """The PID-against-dsc-nn sweep on a Dask LocalCluster (its workers load the law from the path
    the scenario records, docs/your-own-controller.md) gives the local executor's summary."""
    pytest.importorskip("distributed")
    sweep = laws_folder / "robustness-pid-vs-dsc.yaml"
    sweep.write_text(sweep.read_text().replace("samples: 200", "samples: 2").replace(
        "  - outputs.recording=false", "  - outputs.recording=false\n  - simulation.duration_s=5"))
    rows = {}
    for executor in ("local", "dask"):
        done = hsavctl("sweep", str(sweep), "--out", str(laws_folder / executor), "--executor", executor,
                       "--workers", "2")
        assert done.returncode in (0, 1), done.stderr  # 1: 5 s flights miss the criteria
        table = pq.read_table(laws_folder / executor / "robustness-pid-vs-dsc" / "summary.parquet")
        rows[executor] = [{k: v for k, v in r.items() if k != "wall_time_s"} for r in table.to_pylist()]
    assert [r["controller.kind"] for r in rows["local"]].count("./pid_gamma.py:PidGamma") == 2
    assert all(r["status"] == "ok" for r in rows["local"])
    assert rows["dask"] == rows["local"]


def test_a_two_generation_tune_of_the_laws_gains(laws_folder, hsavctl):
    tune = laws_folder / "tune-pid-gamma.yaml"
    tune.write_text(tune.read_text().replace("simulation.duration_s=30", "simulation.duration_s=10"))
    done = hsavctl("tune", str(tune), "--out", str(laws_folder / "results"), "--workers", "2")
    assert done.returncode in (0, 1), done.stderr  # 1: the best gains miss validation's pass rate
    import yaml

    best = yaml.safe_load((laws_folder / "results" / "tune-pid-gamma" / "best.yaml").read_text())["controller"]
    assert best["kind"] == f"{laws_folder / 'pid_gamma.py'}:PidGamma"
    bounds = {"kp": (0.5, 10), "ki": (0.05, 2), "kq": (0.05, 2), "k_alpha": (0.1, 3)}
    assert all(lo <= best[k] <= hi for k, (lo, hi) in bounds.items()), best
    # best.yaml names the law by its path: it flies from any folder (exit 1: a 2-generation best may diverge)
    assert hsavctl("run", str(laws_folder / "results" / "tune-pid-gamma" / "best.yaml"), "--out",
                   str(laws_folder / "best"), "--no-recording").returncode in (0, 1)
    summary = json.loads((laws_folder / "best" / "pid-gamma-tuned" / "summary.json").read_text())
    assert summary["status"] in ("ok", "diverged") and summary["metrics"]


def test_an_installed_law_is_found_by_its_entry_point_name(laws_folder, monkeypatch):
    """A package declaring ``[project.entry-points."hsavctl.laws"] pid-gamma = "pid_gamma:PidGamma"``."""
    from importlib.metadata import EntryPoint

    import hsavctl
    from hsavctl.control import registry

    monkeypatch.syspath_prepend(str(laws_folder))
    points = [EntryPoint("pid-gamma", "pid_gamma:PidGamma", registry.ENTRY_POINT_GROUP),
              EntryPoint("dsc-nn", "pid_gamma:PidGamma", registry.ENTRY_POINT_GROUP)]
    monkeypatch.setattr(registry, "installed_laws", lambda: points)
    scen = hsavctl.load_scenario(laws_folder / "pid-gamma.yaml", {"controller.kind": "pid-gamma",
                                                                  "simulation.duration_s": 2})
    assert scen.controller.kind == "pid-gamma" and scen.controller.kp == 3.0
    run = hsavctl.simulate(scen)
    assert run.status == "ok" and "gamma_error_rad" in run.columns
    with pytest.raises(hsavctl.ScenarioError, match="unknown controller kind 'pid-gama'; expected one of "
                                                    "'dsc-nn', .*'open-loop', 'pid-gamma', a law installed"):
        hsavctl.load_scenario(laws_folder / "pid-gamma.yaml", {"controller.kind": "pid-gama"})


@pytest.mark.parametrize("body, message", [
    ("        dz[1] = 0.0\n        return trim.elevator_rad, trim.throttle\n",
     "{path}:{line}: Mine.control failed at the initial trim: IndexError: index 1 is out of bounds"),
    ("        return trim.elevator_rad\n",
     "{path}:{first}: Mine.control must return (elevator_cmd_rad, throttle_cmd), two numbers; it returned"),
])
def test_a_law_indexing_past_its_states_or_returning_one_number_is_refused_before_compiling(tmp_path, hsavctl,
                                                                                             body, message):
    path = _law(tmp_path, HEADER + """
class Mine(Law):
    states = (State("mine_integral_ft_s", "ft*s"),)

    @staticmethod
    def control(t, x, ref, trim, k, z, dz, out, model):
""" + body)
    lines = path.read_text().splitlines()
    line = next(i for i, ln in enumerate(lines, 1) if ln.strip() == body.splitlines()[0].strip())
    first = next(i for i, ln in enumerate(lines, 1) if ln.strip() == "@staticmethod")  # the function's first line
    done = hsavctl("run", str(_scenario(tmp_path, "./mylaw.py:Mine")), "--out", str(tmp_path / "out"))
    assert done.returncode == 2, done.stderr
    assert message.format(path=path, line=line, first=first) in done.stderr, done.stderr
