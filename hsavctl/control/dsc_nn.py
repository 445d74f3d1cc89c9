"""The paper's dynamic surface controller with four RBF networks (spec section 5, paper eqs. 12-32),
the guidance law (eq. 7) and the PI velocity loop (spec section 6), as one compiled function that
writes the controller's state derivatives and returns the commands."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hsavctl.control import layout as L
from hsavctl.control.backstepping_generated import backstepping_law
from hsavctl.control.rbf import rbf_eval_update
from hsavctl.vehicle import layout as P
from hsavctl.vehicle.layout import ALPHA, BETA, BETA_DOT, GAMMA, H, N_PARAMS, N_PLANT, Q, V
from hsavctl.vehicle.model import strict_feedback_terms, thrust_segment


@njit(cache=True, inline="always", error_model="numpy")
def saturate(u: float, lo: float, hi: float) -> float:
    if u < lo:
        return lo
    if u > hi:
        return hi
    return u


@njit(cache=True, inline="always", error_model="numpy")
def guidance(y: np.ndarray, c: np.ndarray, aux: np.ndarray) -> tuple[float, float]:
    """gamma_d = arcsin(k_h (h_d - h) / V) (paper eq. 7, with the sign that converges) and its
    derivative from hdot = V sin(gamma) and the filtered h_d' (V' neglected, spec section 8)."""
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


@njit(cache=True, inline="always", error_model="numpy")
def pi_throttle(y: np.ndarray, c: np.ndarray, dy: np.ndarray, aux: np.ndarray) -> float:
    """beta_c = beta_ff + k_p e + k_i int(e), e = (V_d - V) / scale (spec section 6)."""
    err_ft_s = y[L.V_REF] - y[V]
    e = err_ft_s / c[L.V_ERR_SCALE]
    dy[L.V_INT] = e
    aux[L.A_V_ERR] = err_ft_s
    return c[L.THROTTLE_FF] + c[L.KP] * e + c[L.KI] * y[L.V_INT]


@njit(cache=True, inline="always", error_model="numpy")
def report_surfaces(aux: np.ndarray, s1: float, s2: float, s3: float, x2_bar: float, x3_bar: float) -> None:
    """The surfaces S1..S3 and virtual controls of the three design steps, as signals."""
    aux[L.A_S1] = s1
    aux[L.A_S2] = s2
    aux[L.A_S3] = s3
    aux[L.A_X2BAR] = x2_bar
    aux[L.A_X3BAR] = x3_bar


@njit(cache=True, inline="always", fastmath={"reassoc", "contract", "nsz"}, error_model="numpy")
def dsc_elevator(networks: bool, y: np.ndarray, c: np.ndarray, c_gf1: np.ndarray, c_g1: np.ndarray,
                 c_gf3: np.ndarray, c_g3: np.ndarray, dy: np.ndarray, aux: np.ndarray,
                 s: np.ndarray) -> float:
    """Elevator command of the DSC (paper eqs. 12-32); writes z2', z3' and, with ``networks``, the
    weight derivatives into ``dy``. Without ``networks`` (kind dsc-nominal), the nominal model's
    f1/g1, 1/g1, f3/g3 and 1/g3 at the measured state replace the four networks, with no
    adaptation. s: workspace of 16.

    Each network is evaluated together with its update law (eqs. 18, 19, 31, 32) in one pass over
    its nodes: the coefficient each law multiplies the basis by (S1, -S1 yr', S3, -S3 z3') is
    known before that network is needed, in the order gf1, g1 (step 1), then gf3, g3 (step 3)."""
    x1 = y[GAMMA]
    x2 = y[GAMMA] + y[ALPHA]  # pitch angle theta
    x3 = y[Q]
    s[0] = (x1 - c[L.X1_CENTRE]) / c[L.X1_HALF]
    s[1] = (x2 - c[L.X2_CENTRE]) / c[L.X2_HALF]
    s[2] = (x3 - c[L.X3_CENTRE]) / c[L.X3_HALF]

    yr, yr_dot = guidance(y, c, aux)
    s1 = x1 - yr
    s3 = x3 - y[L.Z3]
    if networks:
        n1 = int(c[L.N_GF1])
        n2 = int(c[L.N_G1])
        n3 = int(c[L.N_GF3])
        n4 = int(c[L.N_G3])
        o1 = L.N_FIXED
        o2 = o1 + n1
        o3 = o2 + n2
        o4 = o3 + n3
        o5 = o4 + n4
        gf1 = rbf_eval_update(y[o1:o2], c_gf1, c[L.INV_ETA2_GF1], s, c[L.GAMMA_GF1], c[L.SIGMA1], s1, dy[o1:o2])
        g1 = rbf_eval_update(y[o2:o3], c_g1, c[L.INV_ETA2_G1], s, c[L.GAMMA_G1], c[L.SIGMA2], -s1 * yr_dot,
                             dy[o2:o3])
    else:
        out = s[4:8]
        strict_feedback_terms(x1, x2, x3, y[V], y[H], y[BETA], c[L.C_NOMINAL:L.C_NOMINAL + N_PARAMS], out)
        gf1 = out[0] / out[1]
        g1 = 1.0 / out[1]

    # Step 1 (eqs. 12-20).
    x2_bar = -gf1 + g1 * yr_dot - c[L.K1] * s1
    z2_dot = (x2_bar - y[L.Z2]) / c[L.TAU2]
    # Step 2 (eqs. 21-24).
    s2 = x2 - y[L.Z2]
    x3_bar = -c[L.K2] * s2 + z2_dot
    z3_dot = (x3_bar - y[L.Z3]) / c[L.TAU3]
    # Step 3 (eqs. 25-30).
    if networks:
        gf3 = rbf_eval_update(y[o3:o4], c_gf3, c[L.INV_ETA2_GF3], s, c[L.GAMMA_GF3], c[L.SIGMA3], s3, dy[o3:o4])
        g3 = rbf_eval_update(y[o4:o5], c_g3, c[L.INV_ETA2_G3], s, c[L.GAMMA_G3], c[L.SIGMA4], -s3 * z3_dot,
                             dy[o4:o5])
    else:
        gf3 = out[2] / out[3]
        g3 = 1.0 / out[3]
    elevator = -gf3 + g3 * z3_dot - c[L.K3] * s3

    dy[L.Z2] = z2_dot
    dy[L.Z3] = z3_dot
    report_surfaces(aux, s1, s2, s3, x2_bar, x3_bar)
    return elevator


@njit(cache=True, error_model="numpy")
def linear_controls(y: np.ndarray, c: np.ndarray, dy: np.ndarray, aux: np.ndarray) -> tuple[float, float]:
    """LQR with integral action: [delta_e, beta_c] = u_trim - K [x - x_ref; int(h - h_d); int(e_V)],
    x_ref the nominal trim with h and V replaced by the filtered references."""
    err_ft_s = y[L.V_REF] - y[V]
    aux[L.A_V_ERR] = err_ft_s
    dy[L.V_INT] = err_ft_s / c[L.V_ERR_SCALE]
    dy[L.H_INT] = y[L.H_REF] - y[H]
    k = L.C_LQR_K
    xt = L.C_X_TRIM
    de = c[L.ELEV_TRIM]
    bc = c[L.THR_TRIM]
    for i in range(N_PLANT):
        if i == H:
            dx = y[H] - y[L.H_REF]
        elif i == V:
            dx = y[V] - y[L.V_REF]
        else:
            dx = y[i] - c[xt + i]
        de -= c[k + i] * dx
        bc -= c[k + L.N_LQR + i] * dx
    # The integrals enter with the sign of (reference - measured), like the PI's.
    de -= c[k + N_PLANT] * (-y[L.H_INT]) + c[k + N_PLANT + 1] * (-y[L.V_INT])
    bc -= c[k + L.N_LQR + N_PLANT] * (-y[L.H_INT]) + c[k + L.N_LQR + N_PLANT + 1] * (-y[L.V_INT])
    return de, bc


@njit(cache=True, error_model="numpy")
def backstepping_elevator(y: np.ndarray, c: np.ndarray, h_cmd: float, v_cmd: float, aux: np.ndarray) -> float:
    """The backstepping baseline (tools/generate_backstepping.py): the nominal model's exact
    derivatives of the virtual controls in place of the DSC filters."""
    n = L.C_NOMINAL
    ct0, ct1 = thrust_segment(y[BETA], c[n:n + N_PARAMS])
    de, s1, s2, s3, a1, a2, yr = backstepping_law(
        y[V], y[GAMMA], y[H], y[ALPHA], y[Q], y[BETA], y[BETA_DOT], y[L.H_REF], y[L.H_REF_D1], y[L.H_REF_D2],
        y[L.V_REF], y[L.V_REF_D1], y[L.V_REF_D2], y[L.V_INT],
        c[n + P.MASS], c[n + P.IYY], c[n + P.AREA], c[n + P.CHORD], c[n + P.R_EARTH], c[n + P.MU],
        c[n + P.RHO0], c[n + P.SCALE_HEIGHT], c[n + P.CL0], c[n + P.CL1], c[n + P.CD0], c[n + P.CD1],
        c[n + P.CD2], ct0, ct1, c[n + P.CMA0], c[n + P.CMA1], c[n + P.CMA2], c[n + P.CMQ0], c[n + P.CMQ1],
        c[n + P.CMQ2], c[n + P.CE], c[n + P.ENGINE_ZETA], c[n + P.ENGINE_WN],
        c[L.K1], c[L.K2], c[L.K3], c[L.K_H], c[L.FILTER_WN], c[L.FILTER_ZETA], h_cmd, v_cmd,
        c[L.KP], c[L.KI], c[L.V_ERR_SCALE], c[L.THROTTLE_FF])
    report_surfaces(aux, s1, s2, s3, a1, a2)
    aux[L.A_GAMMA_D] = yr
    aux[L.A_GAMMA_D_DOT] = math.nan
    return de
