"""The backstepping baseline (tools/generate_backstepping.py): the DSC's three steps without the
filters, the nominal model's exact derivatives of the virtual controls in their place."""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from hsavctl.control import layout as L
from hsavctl.control.backstepping_generated import backstepping_law
from hsavctl.control.common import pi_throttle, report_surfaces
from hsavctl.control.contract import Sizes
from hsavctl.jit import compiled
from hsavctl.vehicle import layout as P
from hsavctl.vehicle.layout import ALPHA, BETA, BETA_DOT, GAMMA, N_PARAMS, H, Q, V
from hsavctl.vehicle.model import thrust_segment


@compiled("fma")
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


class BacksteppingData(NamedTuple):
    """What the law needs beyond the parameter vector c (its type selects the law in the core)."""

    sizes: Sizes  # the per-run blocks' sizes and offsets (every law's record has them)
    kind: int


@compiled(inline=True)
def controls(law: BacksteppingData, t: float, y: np.ndarray, u: np.ndarray, c: np.ndarray, h_cmd: float, v_cmd: float,
             dy: np.ndarray, aux: np.ndarray, s: np.ndarray) -> tuple[float, float]:
    """(elevator, throttle) commands of kind backstepping: the law above, the PI loop."""
    elev_cmd = backstepping_elevator(y, c, h_cmd, v_cmd, aux)
    thr_cmd = pi_throttle(y, c, dy, aux)
    return elev_cmd, thr_cmd


Data = BacksteppingData  # the name control/laws.py looks for
