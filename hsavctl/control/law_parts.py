"""The compiled pieces a controller law may call (re-exported by hsavctl/law.py): the vehicle
model's strict-feedback terms and forces, the plant's derivatives, the PI velocity loop, saturation."""

from __future__ import annotations

import numpy as np

from hsavctl.control.references import V_D
from hsavctl.jit import compiled
from hsavctl.vehicle.layout import ALPHA, BETA, GAMMA, H, Q, V
from hsavctl.vehicle.model import aerodynamics, plant_derivatives, strict_feedback_terms as _terms

__all__ = ["strict_feedback_terms", "aerodynamics", "plant_derivatives", "velocity_pi", "saturate"]


@compiled(inline=True)
def saturate(u: float, lo: float, hi: float) -> float:
    """``u`` clipped to [lo, hi]."""
    if u < lo:
        return lo
    if u > hi:
        return hi
    return u


@compiled("fma", inline=True)
def strict_feedback_terms(x: np.ndarray, model: np.ndarray, out: np.ndarray) -> None:
    """f1, g1, f3, g3 of the strict-feedback form (paper eq. 8: gamma' = f1 + g1 theta,
    q' = f3 + g3 delta_e) of the vehicle ``model`` at the plant state ``x``, into ``out[0:4]``."""
    _terms(x[GAMMA], x[GAMMA] + x[ALPHA], x[Q], x[V], x[H], x[BETA], model, out)


@compiled("fma", inline=True)
def velocity_pi(x: np.ndarray, ref: np.ndarray, integral: float, kp: float, ki: float, error_scale_ft_s: float,
                throttle_ff: float) -> tuple[float, float]:
    """The paper's PI velocity loop: (throttle command, the integral's derivative) with
    e = (V_d - V) / error_scale_ft_s and beta_c = throttle_ff + kp e + ki int(e) (docs/design-choices.md).
    A law keeps ``integral`` as one of its states."""
    e = (ref[V_D] - x[V]) / error_scale_ft_s
    return throttle_ff + kp * e + ki * integral, e
