"""Pieces the controller laws share: saturation, the guidance law (paper eq. 7), the PI velocity
loop and the report of the DSC surfaces. Inlined into each law."""

from __future__ import annotations

import math

import numpy as np

from hsavctl.control import layout as L
from hsavctl.jit import compiled
from hsavctl.vehicle.layout import GAMMA, H, V


@compiled(inline=True)
def saturate(u: float, lo: float, hi: float) -> float:
    if u < lo:
        return lo
    if u > hi:
        return hi
    return u


@compiled(inline=True)
def guidance(y: np.ndarray, c: np.ndarray, aux: np.ndarray) -> tuple[float, float]:
    """gamma_d = arcsin(k_h (h_d - h) / V) (paper eq. 7, with the sign that converges) and its
    derivative from hdot = V sin(gamma) and the filtered h_d' (V' neglected; docs/design-choices.md)."""
    vel = y[V]
    u = c[L.K_H] * (y[L.H_REF] - y[H]) / vel
    umax = c[L.GAMMA_D_MAX]
    du = c[L.K_H] * (y[L.H_REF_D1] - vel * math.sin(y[GAMMA])) / vel
    if u > umax:
        u = umax
        du = 0.0
    elif u < -umax:
        u = -umax
        du = 0.0
    gamma_d = math.asin(u)
    gamma_d_dot = du / math.sqrt(1.0 - u * u)
    aux[L.A_GAMMA_D] = gamma_d
    aux[L.A_GAMMA_D_DOT] = gamma_d_dot
    return gamma_d, gamma_d_dot


@compiled(inline=True)
def pi_throttle(y: np.ndarray, c: np.ndarray, dy: np.ndarray, aux: np.ndarray) -> float:
    """beta_c = beta_ff + k_p e + k_i int(e), e = (V_d - V) / scale (paper's PI law; the error's unit:
    docs/design-choices.md)."""
    err_ft_s = y[L.V_REF] - y[V]
    e = err_ft_s / c[L.V_ERR_SCALE]
    dy[L.V_INT] = e
    aux[L.A_V_ERR] = err_ft_s
    return c[L.THROTTLE_FF] + c[L.KP] * e + c[L.KI] * y[L.V_INT]


@compiled(inline=True)
def report_surfaces(aux: np.ndarray, s1: float, s2: float, s3: float, x2_bar: float, x3_bar: float) -> None:
    """The surfaces S1..S3 and virtual controls of the three design steps, as signals."""
    aux[L.A_S1] = s1
    aux[L.A_S2] = s2
    aux[L.A_S3] = s3
    aux[L.A_X2BAR] = x2_bar
    aux[L.A_X3BAR] = x3_bar


@compiled(inline=True)
def report_terms(aux: np.ndarray, gf1: float, g1: float, gf3: float, g3: float, z3_dot: float) -> None:
    """The four terms the DSC used for f1/g1, 1/g1, f3/g3, 1/g3 and z3', as signals (stores only:
    the law's arithmetic is untouched)."""
    aux[L.A_OUT_GF1] = gf1
    aux[L.A_OUT_G1] = g1
    aux[L.A_OUT_GF3] = gf3
    aux[L.A_OUT_G3] = g3
    aux[L.A_Z3_DOT] = z3_dot
