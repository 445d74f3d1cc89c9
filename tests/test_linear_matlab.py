"""The linear model for MATLAB and python-control users (docs/linear-models.md): the .mat file read
back with scipy, the plant with the velocity held by the PI autothrottle, and minimal SISO
transfer functions."""

from __future__ import annotations

import math

import numpy as np
import pytest

from conftest import REPO
from hsavctl.analysis.linear import CANCELLATION_RTOL, linearize
from hsavctl.errors import InputError


@pytest.fixture(scope="module")
def cruise():
    return linearize(110000, 15060)


def _response(lm, output: str, input_: str, s: complex) -> complex:
    i, j = lm.outputs.index(output), lm.inputs.index(input_)
    return complex(lm.C[i] @ np.linalg.solve(s * np.eye(lm.A.shape[0]) - lm.A, lm.B[:, j]) + lm.D[i, j])


def test_the_minimal_altitude_elevator_channel_drops_exactly_the_engine(cruise):
    full = cruise.transfer_function("altitude_ft", "elevator_rad", minimal=False)
    tf = cruise.transfer_function("altitude_ft", "elevator_rad")
    # The engine (zeta 0.7, omega_n 5 rad/s) is not moved by the elevator: its pair cancels.
    zeta, wn = 0.7, 5.0
    engine = np.array([complex(-zeta * wn, -wn * math.sqrt(1 - zeta**2)), complex(-zeta * wn, wn * math.sqrt(1 - zeta**2))])
    np.testing.assert_allclose(tf.removed_poles, engine, rtol=1e-9)
    assert tf.poles.size == full.poles.size - 2 == 5 and tf.tolerance == CANCELLATION_RTOL
    # Without the reduction the engine pair is a pole and a zero both.
    assert min(abs(full.zeros - engine[0])) < 1e-6 and min(abs(full.poles - engine[0])) < 1e-9
    # The relative degree is 4 (elevator -> q -> alpha -> gamma -> h): one zero, the speed zero.
    assert tf.zeros.size == 1 and tf.zeros[0].real > 0
    assert tf.zeros[0].real == pytest.approx(cruise.channel_zeros[0].zeros[0].value.real, rel=1e-9)
    for s in (0.37j, 2.0 + 1.0j, 0.03j):
        want = _response(cruise, "altitude_ft", "elevator_rad", s)
        assert tf(s) == pytest.approx(want, rel=1e-8) and full(s) == pytest.approx(want, rel=1e-8)
    # num / den are the same function, for scipy.signal and MATLAB's tf.
    s = 0.5j
    assert np.polyval(tf.numerator, s) / np.polyval(tf.denominator, s) == pytest.approx(tf(s), rel=1e-9)


def test_the_json_form_holds_the_minimal_channels(cruise):
    import json

    d = json.loads(json.dumps(cruise.as_dict()))
    (tf,) = [t for t in d["transfer_functions"] if (t["output"], t["input"]) == ("altitude_ft", "elevator_rad")]
    want = cruise.transfer_function("altitude_ft", "elevator_rad")
    assert tf["poles"] == [[p.real, p.imag] for p in want.poles] and tf["gain"] == want.gain
    assert len(tf["removed_poles"]) == 2 and tf["tolerance"] == CANCELLATION_RTOL


def test_transfer_function_names_the_signals_it_knows(cruise):
    with pytest.raises(InputError, match=r"^transfer_function: no output 'mach'; outputs: velocity_ft_s, "):
        cruise.transfer_function("mach", "elevator_rad")
    with pytest.raises(InputError, match=r"^transfer_function: no input 'thrust'; inputs: elevator_rad, throttle_cmd$"):
        cruise.transfer_function("altitude_ft", "thrust")


def test_velocity_held_by_the_pi_autothrottle(cruise):
    held = cruise.hold_velocity(0.6, 0.8, 5.0)
    assert held.states == (*cruise.states, "velocity_error_integral_s")
    assert held.inputs == ("elevator_rad", "velocity_ref_ft_s")
    # The PI law in deviations: beta_c = kp e + ki int(e), e = (V_d - V) / 5 ft/s, fed through the
    # throttle command's column of B.
    x = np.linspace(0.1, 0.8, 8)
    u = np.array([0.01, 3.0])
    e = (u[1] - x[0]) / 5.0
    want = cruise.A @ x[:7] + cruise.B @ np.array([u[0], 0.6 * e + 0.8 * x[7]])
    np.testing.assert_allclose((held.A @ x + held.B @ u)[:7], want, rtol=1e-12, atol=1e-12)
    assert (held.A @ x + held.B @ u)[7] == pytest.approx(e, rel=1e-12)
    # Integral action: a velocity reference is followed exactly in steady state.
    dc = -held.C @ np.linalg.solve(held.A, held.B)
    assert dc[held.outputs.index("velocity_ft_s"), 1] == pytest.approx(1.0, rel=1e-9)
    # The height mode's root at the origin and the slow speed zero of altitude / elevator are gone.
    tf = held.transfer_function("altitude_ft", "elevator_rad")
    assert min(abs(tf.poles)) > 1e-3 and all(z.real < 0 for z in tf.zeros)
    assert "autothrottle" in {m.name for m in held.modes}
    with pytest.raises(InputError, match="already closed"):
        held.hold_velocity()


def test_mat_file_read_back_with_scipy(hsavctl, tmp_path):
    from scipy.io import loadmat

    r = hsavctl("linearize", "--altitude-ft", "110000", "--velocity-ft-s", "15060", "--hold-velocity",
                "--out", "cruise.mat")
    assert r.returncode == 0, r.stderr
    assert r.stdout.strip().splitlines()[-1] == "cruise.mat"
    m = loadmat(tmp_path / "cruise.mat", squeeze_me=True, simplify_cells=True)
    held = linearize(110000, 15060).hold_velocity()
    for name in ("A", "B", "C", "D"):
        np.testing.assert_array_equal(np.atleast_2d(m[name]), getattr(held, name))
    assert list(m["state_names"]) == list(held.states)
    assert list(m["input_names"]) == ["elevator_rad", "velocity_ref_ft_s"]
    assert list(m["output_names"]) == list(held.outputs)
    assert m["trim"]["alpha_rad"] == held.trim.alpha_rad and m["trim"]["throttle"] == held.trim.throttle
    op = m["operating_point"]
    assert (op["altitude_ft"], op["velocity_ft_s"], op["flight_path_angle_rad"]) == (110000.0, 15060.0, 0.0)
    assert op["vehicle"] == "winged-cone"
    assert op["velocity_loop"] == {"kp": 0.6, "ki_1_s": 0.8, "error_scale_ft_s": 5.0}
    np.testing.assert_allclose(np.sort_complex(m["eigenvalues"]), np.sort_complex(np.linalg.eigvals(held.A)),
                               rtol=1e-9, atol=1e-12)


def test_hold_velocity_takes_a_scenarios_velocity_loop(hsavctl, tmp_path):
    from scipy.io import loadmat

    scenario = REPO / "scenarios/fig2-paper-throttle.yaml"
    r = hsavctl("linearize", "--scenario", str(scenario), "--hold-velocity", "--out", "fig2.mat")
    assert r.returncode == 0, r.stderr
    op = loadmat(tmp_path / "fig2.mat", simplify_cells=True)["operating_point"]
    assert op["velocity_loop"] == {"kp": 0.6, "ki_1_s": 0.8, "error_scale_ft_s": 1.0}
    r = hsavctl("linearize", "--scenario", str(REPO / "scenarios/fig1-linear.yaml"), "--hold-velocity")
    assert r.returncode == 2 and r.stderr.strip() == "error: --hold-velocity: controller kind linear has no PI velocity loop"
