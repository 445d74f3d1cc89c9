"""The vehicle model against its equations (paper eqs. 1-6, docs/vehicle-model.md), term by term, and trim."""

import math

import numpy as np
import pytest

from hsavctl.vehicle import layout as P
from hsavctl.vehicle.model import derivatives, strict_feedback_terms
from hsavctl.vehicle.params import pack
from hsavctl.vehicle.trim import TrimError, trim
from tests_support import spec_rhs


@pytest.mark.parametrize("state", [
    (15060.0, 0.0, 110000.0, 0.0312, 0.0, 0.176, 0.0, -0.007, 0.2),
    (14000.0, 0.01, 95000.0, 0.05, 0.02, 0.6, 0.1, 0.02, 0.5),
    (16000.0, -0.02, 120000.0, -0.01, -0.03, 1.4, -0.2, -0.05, 1.2),  # beta >= 1 branch
])
def test_derivatives_match_the_equations_of_motion(winged_cone, state):
    *x, de, bc = state
    got = derivatives(np.array(x), de, bc, pack(winged_cone))
    want = spec_rhs(np.array(x), de, bc)
    np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-15)


def test_density_and_dynamic_pressure_at_cruise_by_hand(winged_cone):
    # docs/vehicle-model.md: rho = 2.4325e-5 slug/ft^3 at 110,000 ft, qbar = rho V^2 / 2 at 15,060 ft/s.
    p = pack(winged_cone)
    rho = p[P.RHO0] * math.exp(-110000.0 / p[P.SCALE_HEIGHT])
    assert rho == pytest.approx(2.4325e-5, rel=2e-4)
    assert 0.5 * rho * 15060.0**2 == pytest.approx(2758.5, rel=1e-3)


def test_trim_at_the_papers_cruise_gives_the_documented_numbers(winged_cone):
    tr = trim(pack(winged_cone), 110000.0, 15060.0, 0.0)
    assert tr.alpha_rad == pytest.approx(0.031227, abs=5e-7)
    assert tr.throttle == pytest.approx(0.17619, abs=5e-6)
    assert tr.elevator_rad == pytest.approx(-0.006945, abs=5e-7)
    assert max(abs(r) for r in tr.residuals) < 1e-10


@pytest.mark.parametrize("h,V,gamma_deg", [(110000, 15060, 0), (90000, 13000, 0), (120000, 16000, 1.0),
                                           (100000, 14500, -0.5), (110000, 15060, 2.0)])
def test_trim_residuals_vanish_across_the_envelope(winged_cone, h, V, gamma_deg):
    p = pack(winged_cone)
    tr = trim(p, h, V, math.radians(gamma_deg))
    dx = derivatives(tr.state(), tr.elevator_rad, tr.throttle, p)
    assert abs(dx[P.V]) < 1e-10 and abs(dx[P.GAMMA]) < 1e-10 and abs(dx[P.Q]) < 1e-10
    assert abs(dx[P.ALPHA]) < 1e-10 and abs(dx[P.BETA_DOT]) < 1e-10


def test_no_trim_in_a_steep_descent_says_why(winged_cone):
    with pytest.raises(TrimError, match="negative thrust"):
        trim(pack(winged_cone), 110000.0, 15060.0, math.radians(-10.0))


def test_no_trim_where_lift_cannot_hold_weight(winged_cone):
    with pytest.raises(TrimError, match="balances lift and weight"):
        trim(pack(winged_cone), 250000.0, 8000.0, 0.0)


def test_strict_feedback_form_reproduces_the_plant(winged_cone):
    """gammadot = f1 + g1 x2 and qdot = f3 + g3 delta_e (the paper's strict-feedback form) equal the full model."""
    p = pack(winged_cone)
    x = np.array([15100.0, 0.004, 110500.0, 0.029, 0.01, 0.3, 0.0])
    de = -0.01
    dx = derivatives(x, de, 0.3, p)
    out = np.empty(4)
    x1, x2, x3 = x[P.GAMMA], x[P.GAMMA] + x[P.ALPHA], x[P.Q]
    strict_feedback_terms(x1, x2, x3, x[P.V], x[P.H], x[P.BETA], p, out)
    f1, g1, f3, g3 = out
    assert f1 + g1 * x2 == pytest.approx(dx[P.GAMMA], rel=1e-12)
    assert f3 + g3 * de == pytest.approx(dx[P.Q], rel=1e-12)
    # The nominal expressions written out (docs/vehicle-model.md, paper eq. 8).
    rho = 0.00238 * math.exp(-x[P.H] / 24000.0)
    V = x[P.V]
    assert g1 == pytest.approx(0.31015 * rho * V * 3603.0 / 9375.0, rel=1e-12)
    assert g3 == pytest.approx(1.168 * rho * V**2 * 3603.0 / 7.0e6, rel=1e-12)


def test_uncertainty_perturbs_the_plant_only(winged_cone):
    from hsavctl.config.schema import Uncertainty

    nominal = pack(winged_cone)
    plant = pack(winged_cone, Uncertainty(mass=0.1, c_l=-0.05, c_e=0.2, density=0.15))
    assert plant[P.MASS] == pytest.approx(1.1 * nominal[P.MASS])
    assert plant[P.CL1] == pytest.approx(0.95 * nominal[P.CL1])
    assert plant[P.CE] == pytest.approx(1.2 * nominal[P.CE])
    assert plant[P.RHO0] == pytest.approx(1.15 * nominal[P.RHO0])
    assert plant[P.IYY] == nominal[P.IYY]
