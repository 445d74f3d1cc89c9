"""The plant's linear model (docs/linear-models.md): the analytic Jacobian against differences of the
compiled model, the modes and zeros at the paper's cruise, the response to a small elevator doublet
against the nonlinear core, python-control, and `hsavctl linearize`."""

import importlib.util
import json
import math
import subprocess
import sys

import numpy as np
import pytest

from conftest import REPO
from hsavctl.analysis.linear import INPUT_SCALE, STATE_SCALE, linear_model, linearize
from hsavctl.vehicle.model import derivatives
from hsavctl.vehicle.params import pack
from hsavctl.vehicle.trim import trim
from tests_support import make_scenario

CRUISE = (110000.0, 15060.0)


def _differences(p, tr) -> np.ndarray:
    """[A B] by central differences of the compiled model, Richardson-extrapolated (error h^4)."""
    x0 = tr.state()
    u0 = np.array([tr.elevator_rad, tr.throttle])
    scale = np.concatenate([STATE_SCALE, INPUT_SCALE])
    out = np.empty((7, 9))
    for j in range(9):
        def f(s, j=j):
            x, u = x0.copy(), u0.copy()
            if j < 7:
                x[j] += s
            else:
                u[j - 7] += s
            return derivatives(x, u[0], u[1], p)

        h = 0.1 * scale[j]
        d1 = (f(h) - f(-h)) / (2 * h)
        d2 = (f(h / 2) - f(-h / 2)) / h
        out[:, j] = (4 * d2 - d1) / 3
    return out


@pytest.mark.parametrize("point", [(110000.0, 15060.0, 0.0), (90000.0, 10000.0, 1.0), (125000.0, 16000.0, -1.5)])
def test_analytic_jacobian_agrees_with_differences(winged_cone, point):
    """Entry by entry, in units of the row's largest entry (states scaled to typical sizes), to 1e-7;
    entries that are not cancellations (above 1e-6 of their row) also to 1e-7 of themselves."""
    h, v, g = point
    p = pack(winged_cone)
    tr = trim(p, h, v, math.radians(g))
    lm = linear_model(p, tr)
    scale = np.concatenate([STATE_SCALE, INPUT_SCALE])
    jac = np.hstack([lm.A, lm.B]) * scale
    num = _differences(p, tr) * scale
    row = np.abs(jac).max(axis=1, keepdims=True)
    assert np.all(np.abs(jac - num) <= 1e-7 * row)
    big = np.abs(jac) > 1e-6 * row
    assert np.all(np.abs(jac - num)[big] <= 1e-7 * np.abs(jac[big]))


def test_the_generated_jacobian_is_current():
    """tools/generate_jacobian.py regenerates the committed module (golden file)."""
    if importlib.util.find_spec("sympy") is None:
        pytest.skip("sympy (a development tool, not a dependency) is not installed")
    target = REPO / "hsavctl/analysis/jacobian_generated.py"
    before = target.read_text()
    subprocess.run([sys.executable, str(REPO / "tools/generate_jacobian.py")], check=True, capture_output=True)
    assert target.read_text() == before


def test_modes_at_the_paper_cruise():
    lm = linearize(*CRUISE)
    names = [m.name for m in lm.modes]
    assert sorted(names) == sorted(["short period"] * 2 + ["phugoid"] * 2 + ["height mode"] + ["engine"] * 2)
    sp = [m.eigenvalue for m in lm.modes if m.name == "short period"]
    # An unstable real short-period root and a stable one (the pitching moment grows with alpha:
    # dC_M/dalpha = 0.036617 - 0.0292 > 0 at trim).
    assert all(z.imag == 0 for z in sp)
    assert max(z.real for z in sp) > 0.5 and min(z.real for z in sp) < -0.5
    unstable = next(m for m in lm.modes if m.name == "short period" and m.eigenvalue.real > 0)
    assert unstable.time_to_double_s == pytest.approx(math.log(2) / unstable.eigenvalue.real)
    ph = [m for m in lm.modes if m.name == "phugoid"]
    assert ph[0].eigenvalue.imag != 0 and 0 < ph[0].damping < 0.01  # lightly damped
    assert 150 < ph[0].period_s < 300
    # The engine is the second-order lag zeta = 0.7, omega_n = 5 rad/s, decoupled from the airframe.
    eng = next(m for m in lm.modes if m.name == "engine")
    assert eng.natural_frequency_rad_s == pytest.approx(5.0, rel=1e-12)
    assert eng.damping == pytest.approx(0.7, rel=1e-12)
    # In level flight V and h enter Vdot and gammadot only through one combination: a root at 0.
    assert next(m for m in lm.modes if m.name == "height mode").eigenvalue == 0
    assert lm.ranks == (7, 7)


def test_altitude_elevator_zero_is_the_speed_zero():
    """The elevator makes only moment here, so with h held the zero dynamics are those of V with
    gammadot = 0: z = -A[V, alpha] A[gamma, V] / A[gamma, alpha], positive (right half-plane)."""
    lm = linearize(*CRUISE)
    a = lm.A
    expected = -a[0, 3] * a[1, 0] / a[1, 3]
    alt, fpa = lm.channel_zeros
    assert (alt.output, alt.input) == ("altitude_ft", "elevator_rad")
    assert alt.relative_degree == 4 and alt.minimal_order == 5  # the engine is not reached by the elevator
    assert len(alt.zeros) == 1 and alt.zeros[0].value.imag == 0
    assert alt.zeros[0].value.real == pytest.approx(expected, rel=1e-8)
    assert alt.any_right_half_plane and expected > 0
    assert [z.value.real for z in fpa.zeros] == pytest.approx([expected], rel=1e-8)
    assert fpa.relative_degree == 3


def test_uncertainty_moves_the_short_period():
    base = linearize(*CRUISE)
    more = linearize(*CRUISE, uncertainty={"c_m_alpha": 0.2})
    assert more.uncertainty == {"c_m_alpha": 0.2}
    top = lambda lm: max(m.eigenvalue.real for m in lm.modes if m.name == "short period")  # noqa: E731
    assert top(more) > top(base)  # a steeper C_M(alpha): a faster divergence


def _doublet(winged_cone, amplitude_deg):
    """Nonlinear (open-loop core) and linear responses to a doublet +a for 1 s, -a for 1 s from t = 0.5 s."""
    control = pytest.importorskip("control")
    from hsavctl.sim.driver import simulate_scenario

    sched = [{"time_s": 0.5, "delta_deg": amplitude_deg}, {"time_s": 1.5, "delta_deg": -amplitude_deg},
             {"time_s": 2.5, "delta_deg": 0.0}]
    scen = make_scenario(controller={"kind": "open-loop", "elevator": sched},
                         simulation={"duration_s": 2.5, "output_rate_hz": 1000})
    c = simulate_scenario(scen, winged_cone).columns
    t = c["time_s"]
    lm = linearize(*CRUISE, vehicle=winged_cone)
    u = np.zeros((2, t.size))
    u[0] = math.radians(amplitude_deg) * (((t >= 0.5) & (t < 1.5)).astype(float) - ((t >= 1.5) & (t < 2.5)))
    y = control.forced_response(lm.to_control(), T=t, U=u).outputs
    x0 = lm.trim.state()
    return {name: (c[name] - x0[i], y[i]) for i, name in enumerate(lm.outputs)}


def test_small_elevator_doublet_matches_the_linear_model(winged_cone):
    """A 0.05 deg doublet: gamma, h, alpha and q within 2 % of their peaks. V is driven by the drag,
    whose alpha^2 term does not cancel over a doublet: its linear part nearly does, so V carries
    the quadratic term visibly (3 %); at a tenth of the amplitude that error falls about tenfold,
    as a second-order term should."""
    big = _doublet(winged_cone, 0.05)
    for name in ("flight_path_angle_rad", "altitude_ft", "angle_of_attack_rad", "pitch_rate_rad_s"):
        nl, lin = big[name]
        assert np.abs(nl - lin).max() <= 0.02 * np.abs(nl).max(), name
    err = lambda r: np.abs(r[0] - r[1]).max() / np.abs(r[0]).max()  # noqa: E731
    assert err(big["velocity_ft_s"]) < 0.05
    small = _doublet(winged_cone, 0.005)
    assert err(small["velocity_ft_s"]) < 0.2 * err(big["velocity_ft_s"])
    assert all(err(small[n]) < 0.005 for n in small)


def test_to_control_names_the_signals():
    control = pytest.importorskip("control")
    sys_ = linearize(*CRUISE).to_control()
    assert isinstance(sys_, control.StateSpace)
    assert sys_.state_labels == ["velocity_ft_s", "flight_path_angle_rad", "altitude_ft", "angle_of_attack_rad",
                                 "pitch_rate_rad_s", "throttle", "throttle_rate_1_s"]
    assert sys_.input_labels == ["elevator_rad", "throttle_cmd"]
    assert sys_.output_labels == sys_.state_labels[:5]


def test_to_control_without_python_control_names_the_extra(monkeypatch):
    from hsavctl.errors import InputError

    lm = linearize(*CRUISE)
    monkeypatch.setitem(sys.modules, "control", None)  # import control raises ImportError
    with pytest.raises(InputError) as err:
        lm.to_control()
    assert str(err.value) == ("LinearModel.to_control() needs python-control; install it with "
                              "pip install 'hsavctl[control]'")


def test_cli_json_and_npz(hsavctl, tmp_path):
    r = hsavctl("linearize", "--altitude-ft", "110000", "--velocity-ft-s", "15060", "--json",
                "--out", "model.npz")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["states"] == ["velocity_ft_s", "flight_path_angle_rad", "altitude_ft", "angle_of_attack_rad",
                           "pitch_rate_rad_s", "throttle", "throttle_rate_1_s"]
    assert d["inputs"] == ["elevator_rad", "throttle_cmd"] and d["outputs"] == d["states"][:5]
    assert np.shape(d["A"]) == (7, 7) and np.shape(d["B"]) == (7, 2)
    assert np.shape(d["C"]) == (5, 7) and np.shape(d["D"]) == (5, 2)
    assert d["trim"]["alpha_rad"] == pytest.approx(0.031227, abs=1e-6)
    assert {m["mode"] for m in d["modes"]} == {"short period", "phugoid", "height mode", "engine"}
    assert d["zeros"][0]["output"] == "altitude_ft" and d["zeros"][0]["right_half_plane"] is True
    assert d["controllability_rank"] == 7 and d["observability_rank"] == 7
    with np.load(tmp_path / "model.npz") as z:
        np.testing.assert_array_equal(z["A"], np.array(d["A"]))
        assert list(z["states"]) == d["states"]
        assert json.loads(str(z["trim_json"]))["throttle"] == d["trim"]["throttle"]


def test_cli_table_and_bad_input(hsavctl):
    r = hsavctl("linearize", "--altitude-ft", "110000", "--velocity-ft-s", "15060")
    assert r.returncode == 0, r.stderr
    assert "short period" in r.stdout and "(RHP)" in r.stdout
    r = hsavctl("linearize", "--altitude-ft", "110000", "--velocity-ft-s", "15060", "--uncertainty", "c_m_alph=0.2")
    assert r.returncode == 2 and r.stderr.strip() == "error: uncertainty.c_m_alph: Extra inputs are not permitted"
    r = hsavctl("linearize", "--altitude-ft", "110000")
    assert r.returncode == 2 and "--velocity-ft-s" in r.stderr
    r = hsavctl("linearize", "--altitude-ft", "110000", "--velocity-ft-s", "15060", "--out", "m.txt")
    assert r.returncode == 2 and r.stderr.strip() == "error: --out m.txt: the file must end in .mat (MATLAB) or .npz (numpy)"
