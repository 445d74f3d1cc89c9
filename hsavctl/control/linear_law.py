"""The compiled linear baseline: LQR with integral action on altitude and velocity. The gain is
designed in Python by control/linear.py."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from hsavctl.control import layout as L
from hsavctl.control.contract import Sizes
from hsavctl.jit import compiled
from hsavctl.vehicle.layout import N_PLANT, H, V


@compiled("fma")  # closed_loop_rhs's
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


class LinearData(NamedTuple):
    """What the law needs beyond the parameter vector c (its type selects the law in the core)."""

    sizes: Sizes  # the per-run blocks' sizes and offsets (every law's record has them)
    kind: int


@compiled(inline=True)
def controls(law: LinearData, t: float, y: np.ndarray, u: np.ndarray, c: np.ndarray, h_cmd: float, v_cmd: float,
             dy: np.ndarray, aux: np.ndarray, s: np.ndarray) -> tuple[float, float]:
    """(elevator, throttle) commands of kind linear."""
    return linear_controls(y, c, dy, aux)


Data = LinearData  # the name control/laws.py looks for
