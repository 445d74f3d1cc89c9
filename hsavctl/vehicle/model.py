"""Equations of motion of the winged-cone longitudinal model (the paper's vehicle model).

Every function is compiled with numba and works on the packed parameter vector of
:mod:`hsavctl.vehicle.layout`, so the same code serves the simulation core, trim and tests.
"""

from __future__ import annotations

import math

import numpy as np

from hsavctl.jit import compiled
from hsavctl.vehicle.layout import (
    ALPHA,
    AREA,
    BETA,
    BETA_DOT,
    CD0,
    CD1,
    CD2,
    CE,
    CHORD,
    CL0,
    CL1,
    CMA0,
    CMA1,
    CMA2,
    CMQ0,
    CMQ1,
    CMQ2,
    CT_HI0,
    CT_HI1,
    CT_LO0,
    CT_LO1,
    ENGINE_WN,
    ENGINE_ZETA,
    GAMMA,
    IYY,
    MASS,
    MU,
    N_PLANT,
    R_EARTH,
    RHO0,
    SCALE_HEIGHT,
    SOS0,
    SOS1,
    SOS2,
    H,
    Q,
    V,
)

_CACHE = True


@compiled(inline=True, cache=_CACHE)
def density(h_ft: float, p: np.ndarray) -> float:
    """Exponential atmosphere rho(h) [slug/ft^3]."""
    return p[RHO0] * math.exp(-h_ft / p[SCALE_HEIGHT])


@compiled(inline=True, cache=_CACHE)
def speed_of_sound(h_ft: float, p: np.ndarray) -> float:
    """Speed of sound a(h) [ft/s] (Wang & Stengel's quadratic fit)."""
    return p[SOS0] + h_ft * (p[SOS1] + h_ft * p[SOS2])


@compiled(inline=True, cache=_CACHE)
def thrust_segment(beta: float, p: np.ndarray) -> tuple[float, float]:
    """(intercept, slope) of the C_T(beta) line that holds at ``beta``: one line below beta = 1, a
    flatter one above (the paper's vehicle model)."""
    if beta < 1.0:
        return p[CT_LO0], p[CT_LO1]
    return p[CT_HI0], p[CT_HI1]


@compiled(inline=True, cache=_CACHE)
def thrust_coefficient(beta: float, p: np.ndarray) -> float:
    """C_T(beta), piecewise linear (:func:`thrust_segment`)."""
    ct0, ct1 = thrust_segment(beta, p)
    return ct0 + ct1 * beta


# Strict IEEE arithmetic whichever of trim, the network fit or the core compiles it first
# (hsavctl/jit.py; docs/architecture.md, reproducibility of the last bits).
@compiled("strict", inline=True, cache=_CACHE)
def forces(vel: float, alt: float, alpha: float, q: float, beta: float, elevator_rad: float,
           p: np.ndarray) -> tuple[float, float, float, float]:
    """(lift [lbf], drag [lbf], thrust [lbf], pitching moment [ft lbf]) of the vehicle ``p`` at
    velocity [ft/s], altitude [ft], angle of attack [rad], pitch rate [rad/s], throttle [-] and
    elevator [rad] (docs/vehicle-model.md)."""
    rho = density(alt, p)
    qbar = 0.5 * rho * vel * vel
    qs = qbar * p[AREA]

    c_l = p[CL0] + p[CL1] * alpha
    c_d = p[CD0] + alpha * (p[CD1] + alpha * p[CD2])
    c_t = thrust_coefficient(beta, p)
    c_m_alpha = p[CMA0] + alpha * (p[CMA1] + alpha * p[CMA2])
    c_m_q = p[CHORD] / (2.0 * vel) * q * (p[CMQ0] + alpha * (p[CMQ1] + alpha * p[CMQ2]))
    c_m_e = p[CE] * (elevator_rad - alpha)
    return qs * c_l, qs * c_d, qs * c_t, qs * p[CHORD] * (c_m_alpha + c_m_q + c_m_e)


@compiled("strict", inline=True, cache=_CACHE)
def aerodynamics(x: np.ndarray, elevator_rad: float, p: np.ndarray) -> tuple[float, float, float, float]:
    """(lift [lbf], drag [lbf], thrust [lbf], pitching moment [ft lbf]) of the vehicle ``p`` at the
    plant state ``x`` (vehicle/layout.py order) and elevator [rad]: :func:`forces`."""
    return forces(x[V], x[H], x[ALPHA], x[Q], x[BETA], elevator_rad, p)


@compiled("strict", called_from="python", cache=_CACHE)
def plant_derivatives(x: np.ndarray, elevator_rad: float, throttle_cmd: float, p: np.ndarray,
                      dx: np.ndarray) -> None:
    """Write the plant state derivative into ``dx`` (the paper's vehicle model, all seven states).

    x: plant state, layout :mod:`hsavctl.vehicle.layout` (V [ft/s], gamma [rad], h [ft],
    alpha [rad], q [rad/s], beta [-], betadot [1/s]); elevator_rad: delta_e [rad];
    throttle_cmd: beta_c [-]; p: packed vehicle parameters.
    """
    vel = x[V]
    gam = x[GAMMA]
    alt = x[H]
    alpha = x[ALPHA]
    q = x[Q]
    beta = x[BETA]

    r = alt + p[R_EARTH]
    lift, drag, thrust, moment = forces(vel, alt, alpha, q, beta, elevator_rad, p)
    m = p[MASS]
    mu = p[MU]

    sa = math.sin(alpha)
    ca = math.cos(alpha)
    dx[V] = (thrust * ca - drag) / m - mu * math.sin(gam) / (r * r)
    gamma_dot = (lift + thrust * sa) / (m * vel) - (mu - vel * vel * r) * math.cos(gam) / (vel * r * r)
    dx[GAMMA] = gamma_dot
    dx[H] = vel * math.sin(gam)
    dx[ALPHA] = q - gamma_dot
    dx[Q] = moment / p[IYY]
    zeta = p[ENGINE_ZETA]
    wn = p[ENGINE_WN]
    dx[BETA] = x[BETA_DOT]
    dx[BETA_DOT] = -2.0 * zeta * wn * x[BETA_DOT] - wn * wn * beta + wn * wn * throttle_cmd


@compiled("strict", called_from="python", cache=_CACHE)  # set: see plant_derivatives
def strict_feedback_terms(x1: float, x2: float, x3: float, vel: float, alt: float, beta: float,
                          p: np.ndarray, out: np.ndarray) -> None:
    """f1, g1, f3, g3 of the strict/pure-feedback form (the paper's strict-feedback form), into ``out[0:4]``.

    x1 = gamma [rad], x2 = theta [rad], x3 = q [rad/s]; vel [ft/s], alt [ft] and beta [-] enter as
    the parameters the networks do not see. Written for a general coefficient set; with the
    nominal winged-cone numbers it reduces to the expressions of docs/vehicle-model.md (7.417e-3 = CMA1 - CE,
    1.168 = cbar/2 * CE, 0.31015 = CL1 / 2).
    """
    alpha = x2 - x1
    r = alt + p[R_EARTH]
    rho = density(alt, p)
    m = p[MASS]
    area = p[AREA]
    c_t = thrust_coefficient(beta, p)
    # gammadot = f1 + g1 x2, with the lift's x2 part moved into g1 (paper eq. 8).
    f1 = (rho * vel * area / (2.0 * m) * (c_t * math.sin(alpha) + p[CL0] - p[CL1] * x1)
          - (p[MU] - vel * vel * r) * math.cos(x1) / (vel * r * r))
    g1 = 0.5 * p[CL1] * rho * vel * area / m
    half_chord = 0.5 * p[CHORD]
    k = half_chord * rho * vel * vel * area / p[IYY]
    f3 = k * (p[CMA0] + (p[CMA1] - p[CE]) * alpha + p[CMA2] * alpha * alpha
              + x3 * (half_chord / vel) * (p[CMQ0] + alpha * (p[CMQ1] + alpha * p[CMQ2])))
    g3 = k * p[CE]
    out[0] = f1
    out[1] = g1
    out[2] = f3
    out[3] = g3


def derivatives(x: np.ndarray, elevator_rad: float, throttle_cmd: float, p: np.ndarray) -> np.ndarray:
    """Plant derivative as a new array (convenience wrapper for Python callers)."""
    dx = np.empty(N_PLANT)
    plant_derivatives(np.asarray(x, dtype=np.float64), float(elevator_rad), float(throttle_cmd), p, dx)
    return dx
