"""The paper's dynamic surface controller with four RBF networks (paper eqs. 12-32), flying the
altitude through the elevator, with the PI velocity loop on the throttle (docs/design-choices.md).
The nominal-model variant (control/dsc_nominal.py) runs the same steps without the networks."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from hsavctl.control import layout as L
from hsavctl.control.common import guidance, pi_throttle, report_surfaces, report_terms
from hsavctl.control.contract import Sizes
from hsavctl.control.rbf import rbf_eval_update
from hsavctl.jit import compiled
from hsavctl.vehicle.layout import ALPHA, BETA, GAMMA, N_PARAMS, H, Q, V
from hsavctl.vehicle.model import strict_feedback_terms


@compiled("fma", inline=True)
def network_inputs(y: np.ndarray, c: np.ndarray, s: np.ndarray):
    """The strict-feedback states x1 = gamma, x2 = theta = gamma + alpha, x3 = q (paper eq. 8), and
    the networks' scaled inputs (x - centre) / half_range written to the scratch slots S_NET_IN."""
    x1 = y[GAMMA]
    x2 = y[GAMMA] + y[ALPHA]  # pitch angle theta
    x3 = y[Q]
    s[L.S_NET_IN] = (x1 - c[L.X1_CENTRE]) / c[L.X1_HALF]
    s[L.S_NET_IN + 1] = (x2 - c[L.X2_CENTRE]) / c[L.X2_HALF]
    s[L.S_NET_IN + 2] = (x3 - c[L.X3_CENTRE]) / c[L.X3_HALF]
    return x1, x2, x3


@compiled("fma", inline=True, called_from="compiled")
def dsc_elevator(networks: bool, y: np.ndarray, c: np.ndarray, c_gf1: np.ndarray, c_g1: np.ndarray,
                 c_gf3: np.ndarray, c_g3: np.ndarray, dy: np.ndarray, aux: np.ndarray,
                 s: np.ndarray) -> float:
    """Elevator command of the DSC (paper eqs. 12-32); writes z2', z3' and, with ``networks``, the
    weight derivatives into ``dy``. Without ``networks`` (kind dsc-nominal), the nominal model's
    f1/g1, 1/g1, f3/g3 and 1/g3 at the measured state replace the four networks, with no
    adaptation. s: the scratch space (declarations.SCRATCH). The centres are (d, N): N nodes.

    Each network is evaluated together with its update law (eqs. 18, 19, 31, 32) in one pass over
    its nodes: the coefficient each law multiplies the basis by (S1, -S1 yr', S3, -S3 z3') is
    known before that network is needed, in the order gf1, g1 (step 1), then gf3, g3 (step 3).
    Inlined (numba IR) into the right-hand side, its one caller, which has its flags: one library
    fewer to compile on a first run, the same numbers."""
    x1, x2, x3 = network_inputs(y, c, s)

    yr, yr_dot = guidance(y, c, aux)
    s1 = x1 - yr
    s3 = x3 - y[L.Z3]
    # Defined on both paths, before the branch: numba types a variable only where every path sets it.
    n1 = c_gf1.shape[1]
    n2 = c_g1.shape[1]
    n3 = c_gf3.shape[1]
    n4 = c_g3.shape[1]
    o1 = L.N_FIXED
    o2 = o1 + n1
    o3 = o2 + n2
    o4 = o3 + n3
    o5 = o4 + n4
    out = s[L.S_TERMS:L.S_TERMS + 4]
    if networks:
        gf1 = rbf_eval_update(y[o1:o2], c_gf1, c[L.INV_ETA2_GF1], s, c[L.GAMMA_GF1], c[L.SIGMA1], s1, dy[o1:o2])
        g1 = rbf_eval_update(y[o2:o3], c_g1, c[L.INV_ETA2_G1], s, c[L.GAMMA_G1], c[L.SIGMA2], -s1 * yr_dot,
                             dy[o2:o3])
    else:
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
    report_terms(aux, gf1, g1, gf3, g3, z3_dot)
    return elevator


class DscData(NamedTuple):
    """The DSC's record, for kinds dsc-nn and dsc-nominal (its type selects the law in the core):
    the networks' centres, each (d, N) with the coordinates contiguous ((d, 1) placeholders for
    dsc-nominal). The two kinds share one compiled law; whether the networks fly is a run-time
    flag (the node counts in ``sizes``, 0 for dsc-nominal): a compile-time flag would let LLVM
    rearrange the nominal kind's arithmetic and change its results at round-off."""

    sizes: Sizes
    c_gf1: np.ndarray
    c_g1: np.ndarray
    c_gf3: np.ndarray
    c_g3: np.ndarray


@compiled(inline=True)
def controls(law: DscData, t: float, y: np.ndarray, u: np.ndarray, c: np.ndarray, h_cmd: float, v_cmd: float,
             dy: np.ndarray, aux: np.ndarray, s: np.ndarray) -> tuple[float, float]:
    """(elevator, throttle) commands of kinds dsc-nn and dsc-nominal: the DSC, the PI loop."""
    networks = law.sizes.n_gf1 > 0  # dsc-nn: every network has nodes; dsc-nominal: none
    elev_cmd = dsc_elevator(networks, y, c, law.c_gf1, law.c_g1, law.c_gf3, law.c_g3, dy, aux, s)
    thr_cmd = pi_throttle(y, c, dy, aux)
    return elev_cmd, thr_cmd


Data = DscData  # the name control/laws.py looks for
