"""Open loop: the trim elevator and throttle plus the scheduled changes (kind open-loop)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from hsavctl.control import layout as L
from hsavctl.control.contract import Sizes
from hsavctl.jit import compiled
from hsavctl.vehicle.layout import V


class OpenLoopData(NamedTuple):
    """What the law needs beyond the parameter vector c (its type selects the law in the core)."""

    sizes: Sizes  # the per-run blocks' sizes and offsets (every law's record has them)
    kind: int


@compiled(inline=True)
def controls(law: OpenLoopData, t: float, y: np.ndarray, u: np.ndarray, c: np.ndarray, h_cmd: float, v_cmd: float,
             dy: np.ndarray, aux: np.ndarray, s: np.ndarray) -> tuple[float, float]:
    """(elevator, throttle): trim plus the schedule's current changes u[U_ELEV_DELTA], u[U_THR_DELTA]."""
    elev_cmd = c[L.ELEV_TRIM] + u[L.U_ELEV_DELTA]
    thr_cmd = c[L.THR_TRIM] + u[L.U_THR_DELTA]
    aux[L.A_V_ERR] = y[L.V_REF] - y[V]
    return elev_cmd, thr_cmd


Data = OpenLoopData  # the name control/laws.py looks for
