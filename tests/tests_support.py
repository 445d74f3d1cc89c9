"""Helpers the tests import (plain module, so that it can be imported by name)."""

import math

import numpy as np

from conftest import make_scenario  # noqa: F401  (re-exported)


def spec_rhs(y, de, bc):
    """The paper's eqs. 1-6 with the winged-cone's coefficients and constants (docs/vehicle-model.md),
    as plain Python, independent of the compiled model."""
    V, gamma, h, alpha, q, beta, betadot = y
    m, Iyy, S, c, RE, mu = 9375.0, 7.0e6, 3603.0, 80.0, 20903500.0, 1.39e16
    rho = 0.00238 * math.exp(-h / 24000.0)
    r = h + RE
    qbar = 0.5 * rho * V * V
    CL = 0.6203 * alpha
    CD = 0.6450 * alpha**2 + 0.0043378 * alpha + 0.003772
    CT = 0.02576 * beta if beta < 1 else 0.0224 + 0.00336 * beta
    CMa = -0.035 * alpha**2 + 0.036617 * alpha + 5.3261e-6
    CMq = (c / (2 * V)) * q * (-6.796 * alpha**2 + 0.3015 * alpha - 0.2289)
    CMe = 0.0292 * (de - alpha)
    L, D, T = qbar * S * CL, qbar * S * CD, qbar * S * CT
    M = qbar * S * c * (CMa + CMq + CMe)
    Vdot = (T * math.cos(alpha) - D) / m - mu * math.sin(gamma) / r**2
    gdot = (L + T * math.sin(alpha)) / (m * V) - (mu - V**2 * r) * math.cos(gamma) / (V * r**2)
    return np.array([Vdot, gdot, V * math.sin(gamma), q - gdot, M / Iyy, betadot,
                     -2 * 0.7 * 5 * betadot - 25 * beta + 25 * bc])


def law_slot(prob, name: str) -> int:
    """The index in y of the run's law's state ``name`` (hsavctl/law.py State; a block's first)."""
    return prob.law.sizes.law_y + prob.states.offset_of(name)


def signal_slot(prob, name: str) -> int:
    """The index in aux of the run's law's signal ``name`` (hsavctl/law.py Signal)."""
    from hsavctl.control import layout as L

    return L.N_AUX + [sg.name for sg in prob.found.cls.signals].index(name)


def aux_size(prob) -> int:
    """The size of the aux vector of the run: hsavctl's slots, then its law's signals."""
    from hsavctl.control import layout as L

    return L.N_AUX + prob.law.sizes.law_signals
