"""Kind dsc-nn-cf: the paper's DSC with RBF networks (control/dsc_nn.py, paper eqs. 12-32) with
command-filtered saturation compensation in the style of Farrell, Polycarpou, Sharma & Dong,
"Command filtered backstepping", IEEE Trans. Automatic Control 54(6), 2009, and back-calculation
anti-windup on the PI velocity loop. Derivation, names and defaults: docs/actuators-and-saturation.md,
section 3; the equation numbers below are that page's.

Its states beyond dsc-nn's, xi1..xi3, sit in the optional block after the network weights
(control/layout.py, X_XI1..X_XI3), so that dsc-nn's state vector, and its results, are untouched.
"""

from __future__ import annotations

import numpy as np

from hsavctl.control import actuators, layout as L
from hsavctl.control.common import guidance, report_surfaces, report_terms, saturate
from hsavctl.control.dsc_nn import DscData, network_inputs
from hsavctl.control.rbf import rbf_eval_update
from hsavctl.jit import compiled
from hsavctl.vehicle.layout import BETA, N_PARAMS, H, V
from hsavctl.vehicle.model import strict_feedback_terms


@compiled("fma", inline=True)
def cf_elevator(ext: int, y: np.ndarray, c: np.ndarray, c_gf1: np.ndarray, c_g1: np.ndarray, c_gf3: np.ndarray,
                c_g3: np.ndarray, dy: np.ndarray, aux: np.ndarray, s: np.ndarray) -> float:
    """Elevator command delta_0 of dsc-nn-cf; writes z2', z3', the weights' and xi's derivatives.
    ext: where the optional state block (xi1..xi3) starts in y; s: the scratch space."""
    x1, x2, x3 = network_inputs(y, c, s)
    xi1 = y[ext + L.X_XI1]
    xi2 = y[ext + L.X_XI2]
    xi3 = y[ext + L.X_XI3]
    tau2 = c[L.TAU2]
    tau3 = c[L.TAU3]
    q_max = c[L.CF_Q_MAX]
    a_max = c[L.CF_A_MAX]

    yr, yr_dot = guidance(y, c, aux)
    s1 = x1 - yr
    v1 = s1 - xi1  # compensated error (section 3.3)
    s3 = x3 - y[L.Z3]
    v3 = s3 - xi3
    o1 = L.N_FIXED  # the weights' blocks, as dsc-nn's (control/dsc_nn.py)
    o2 = o1 + c_gf1.shape[1]
    o3 = o2 + c_g1.shape[1]
    o4 = o3 + c_gf3.shape[1]
    o5 = o4 + c_g3.shape[1]
    # Step 1; the update laws see v1 (section 3.4).
    gf1 = rbf_eval_update(y[o1:o2], c_gf1, c[L.INV_ETA2_GF1], s, c[L.GAMMA_GF1], c[L.SIGMA1], v1, dy[o1:o2])
    g1 = rbf_eval_update(y[o2:o3], c_g1, c[L.INV_ETA2_G1], s, c[L.GAMMA_G1], c[L.SIGMA2], -v1 * yr_dot, dy[o2:o3])
    x2_bar = -gf1 + g1 * yr_dot - c[L.K1] * s1
    # The limited filter on x2_bar (section 3.1): z2 inside the pitch-angle range, |z2'| <= q_max.
    centre = c[L.X2_CENTRE]
    z2 = y[L.Z2]
    z2_dot = saturate((saturate(x2_bar, centre - c[L.CF_THETA_RANGE], centre + c[L.CF_THETA_RANGE]) - z2) / tau2,
                      -q_max, q_max)
    d2 = tau2 * (z2_dot - (x2_bar - z2) / tau2)  # D2 (section 3.2): 0.0 while no limit acts
    # Step 2.
    s2 = x2 - z2
    x3_bar = -c[L.K2] * s2 + z2_dot
    z3 = y[L.Z3]
    z3_dot = saturate((saturate(x3_bar, -q_max, q_max) - z3) / tau3, -a_max, a_max)
    d3 = tau3 * (z3_dot - (x3_bar - z3) / tau3)  # D3
    # Step 3; the update laws see v3.
    gf3 = rbf_eval_update(y[o3:o4], c_gf3, c[L.INV_ETA2_GF3], s, c[L.GAMMA_GF3], c[L.SIGMA3], v3, dy[o3:o4])
    g3 = rbf_eval_update(y[o4:o5], c_g3, c[L.INV_ETA2_G3], s, c[L.GAMMA_G3], c[L.SIGMA4], -v3 * z3_dot, dy[o4:o5])
    elevator = -gf3 + g3 * z3_dot - c[L.K3] * s3
    de = actuators.elevator_position(y, c, elevator) - elevator  # De: delivered minus commanded

    # Compensating signals (section 3.3), with the nominal model's g1, g3 (paper eq. 10) at the
    # measured state.
    out = s[L.S_TERMS:L.S_TERMS + 4]
    strict_feedback_terms(x1, x2, x3, y[V], y[H], y[BETA], c[L.C_NOMINAL:L.C_NOMINAL + N_PARAMS], out)
    g1_hat = out[1]
    g3_hat = out[3]
    dy[ext + L.X_XI1] = -c[L.K1] * g1_hat * xi1 + g1_hat * (xi2 + d2)
    dy[ext + L.X_XI2] = -c[L.K2] * xi2 + xi3 + d3
    dy[ext + L.X_XI3] = -c[L.K3] * g3_hat * xi3 + g3_hat * de
    dy[L.Z2] = z2_dot
    dy[L.Z3] = z3_dot
    aux[L.A_XI1] = xi1
    aux[L.A_XI2] = xi2
    aux[L.A_XI3] = xi3
    report_surfaces(aux, s1, s2, s3, x2_bar, x3_bar)
    report_terms(aux, gf1, g1, gf3, g3, z3_dot)
    return elevator


@compiled(inline=True)
def pi_throttle_aw(y: np.ndarray, c: np.ndarray, dy: np.ndarray, aux: np.ndarray) -> float:
    """The PI law beta_0 = beta_ff + k_p e + k_i I with back-calculation anti-windup
    I' = e + k_aw (beta - beta_0) / k_i, beta what the throttle channel delivers (section 3.5)."""
    err_ft_s = y[L.V_REF] - y[V]
    e = err_ft_s / c[L.V_ERR_SCALE]
    aux[L.A_V_ERR] = err_ft_s
    cmd = c[L.THROTTLE_FF] + c[L.KP] * e + c[L.KI] * y[L.V_INT]
    back = 0.0
    if c[L.KI] > 0.0:
        back = c[L.K_AW] * (actuators.throttle_position(y, c, cmd) - cmd) / c[L.KI]
    dy[L.V_INT] = e + back
    return cmd


class DscCfData(DscData):
    """dsc-nn-cf's record: dsc-nn's fields (the per-run sizes and offsets, the networks' centres),
    under a class name of its own, whose type selects this law in the core (control/laws.py)."""

    __slots__ = ()


@compiled(inline=True)
def controls(law: DscCfData, t: float, y: np.ndarray, u: np.ndarray, c: np.ndarray, h_cmd: float, v_cmd: float,
             dy: np.ndarray, aux: np.ndarray, s: np.ndarray) -> tuple[float, float]:
    """(elevator, throttle) commands of kind dsc-nn-cf."""
    elev_cmd = cf_elevator(law.sizes.ext, y, c, law.c_gf1, law.c_g1, law.c_gf3, law.c_g3, dy, aux, s)
    thr_cmd = pi_throttle_aw(y, c, dy, aux)
    return elev_cmd, thr_cmd


Data = DscCfData  # the name control/laws.py looks for
