"""The linear baseline: LQR with integral action on altitude and velocity (kind ``linear``), a law
of hsavctl/law.py. Its design step computes the gain on the nominal model linearised at trim
(control/linear.py)."""

from __future__ import annotations

from typing import Any

import numpy as np

from hsavctl.config.controllers import LinearController
from hsavctl.control.references import H_D, V_D
from hsavctl.jit import compiled
from hsavctl.law import Law, State
from hsavctl.vehicle.layout import N_PLANT, H, V

N_LQR = N_PLANT + 2  # LQR state: the 7 plant states and the two error integrals
V_INT, H_INT = 0, 1  # its states: the integrals of the scaled velocity error and of the altitude error


@compiled("fma", inline=True)
def linear_controls(x: np.ndarray, ref: np.ndarray, trim: Any, k: Any, z: np.ndarray, dz: np.ndarray) -> tuple[
        float, float]:
    """LQR with integral action: [delta_e, beta_c] = u_trim - K [x - x_ref; int(h - h_d); int(e_V)],
    x_ref the nominal trim with h and V replaced by the filtered references."""
    err_ft_s = ref[V_D] - x[V]
    dz[V_INT] = err_ft_s / k.velocity_error_scale_ft_s
    dz[H_INT] = ref[H_D] - x[H]
    g = k.lqr_k
    xt = k.x_trim
    de = trim.elevator_rad
    bc = trim.throttle
    for i in range(N_PLANT):
        if i == H:
            dx = x[H] - ref[H_D]
        elif i == V:
            dx = x[V] - ref[V_D]
        else:
            dx = x[i] - xt[i]
        de -= g[i] * dx
        bc -= g[N_LQR + i] * dx
    # The integrals enter with the sign of (reference - measured), like the PI's.
    de -= g[N_PLANT] * (-z[H_INT]) + g[N_PLANT + 1] * (-z[V_INT])
    bc -= g[N_LQR + N_PLANT] * (-z[H_INT]) + g[N_LQR + N_PLANT + 1] * (-z[V_INT])
    return de, bc


def linear_control(t, x, ref, trim, k, z, dz, out, model):
    """(elevator, throttle) commands of kind linear."""
    return linear_controls(x, ref, trim, k, z, dz)


class Linear(Law):
    description = "LQR with integral action, designed at trim"
    Parameters = LinearController
    states = (
        State("velocity_error_integral_s", "s", "integral of the scaled velocity error e_V", mode="velocity integrator",
              scale=1.0),
        State("altitude_error_integral_ft_s", "ft*s", "integral of the altitude error h_d - h", typical=1.0,
              mode="altitude integrator", scale=100.0),
    )
    control = staticmethod(linear_control)

    @staticmethod
    def design(params, point):
        """K (2 x N_LQR, row-major) on the nominal model at its trim (control/linear.py), and that
        trim's plant state."""
        from hsavctl.control.linear import lqr_gain

        return {"lqr_k": lqr_gain(params, point.model, point.trim).ravel(), "x_trim": point.trim.state()}
