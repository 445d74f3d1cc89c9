"""Pieces hsavctl's laws share: the guidance law (paper eq. 7), the DSC's recorded
signals and the design numbers of its loops. Inlined into each law."""

from __future__ import annotations

import math

import numpy as np

from hsavctl.control.references import H_D, H_D1
from hsavctl.declarations import TERMS
from hsavctl.jit import compiled
from hsavctl.law import Signal
from hsavctl.vehicle.layout import GAMMA, H, V


@compiled(inline=True)
def guidance(x: np.ndarray, ref: np.ndarray, k_h: float, umax: float) -> tuple[float, float]:
    """gamma_d = arcsin(k_h (h_d - h) / V) (paper eq. 7, with the sign that converges) and its
    derivative from hdot = V sin(gamma) and the filtered h_d' (V' neglected; docs/design-choices.md);
    |k_h (h_d - h) / V| is clamped to ``umax``, the sine of the largest |gamma_d|."""
    vel = x[V]
    u = k_h * (ref[H_D] - x[H]) / vel
    du = k_h * (ref[H_D1] - vel * math.sin(x[GAMMA])) / vel
    if u > umax:
        u = umax
        du = 0.0
    elif u < -umax:
        u = -umax
        du = 0.0
    gamma_d = math.asin(u)
    gamma_d_dot = du / math.sqrt(1.0 - u * u)
    return gamma_d, gamma_d_dot


# The signals of the DSC kinds and of backstepping (their ``out``, in this order; the report's DSC
# panels are drawn for the runs that have them), and what the DSC used for its four terms.
SURFACE_SIGNALS = (
    Signal("flight_path_angle_ref_rad", "rad", "flight-path angle demand gamma_d from guidance (paper eq. 7)"),
    Signal("flight_path_angle_ref_rate_rad_s", "rad/s", "time derivative of gamma_d"),
    Signal("s1_rad", "rad", "DSC surface error S1 = x1 - gamma_d"),
    Signal("s2_rad", "rad", "DSC surface error S2 = x2 - z2"),
    Signal("s3_rad_s", "rad/s", "DSC surface error S3 = x3 - z3"),
    Signal("virtual_pitch_angle_rad", "rad", "virtual control x2_bar (paper eq. 17)"),
    Signal("virtual_pitch_rate_rad_s", "rad/s", "virtual control x3_bar (paper eq. 23)"),
)
TERM_SIGNALS = (
    *(Signal(f"{n}_output_{u}", unit, f"the DSC's {what} term: the {n} network's output (dsc-nominal: the "
             "nominal model's)") for n, u, unit, what in TERMS),
    Signal("z3_rate_rad_s2", "rad/s^2", "z3' = (x3_bar - z3) / tau3, the filtered virtual control's rate"),
)
O_GAMMA_D, O_GAMMA_D_DOT, O_S1, O_S2, O_S3, O_X2BAR, O_X3BAR, O_GF1, O_G1, O_GF3, O_G3, O_Z3_DOT = range(12)


@compiled(inline=True)
def report_surfaces(out: np.ndarray, gamma_d: float, gamma_d_dot: float, s1: float, s2: float, s3: float,
                    x2_bar: float, x3_bar: float) -> None:
    """gamma_d, its rate, the surfaces S1..S3 and the virtual controls of the three design steps."""
    out[O_GAMMA_D] = gamma_d
    out[O_GAMMA_D_DOT] = gamma_d_dot
    out[O_S1] = s1
    out[O_S2] = s2
    out[O_S3] = s3
    out[O_X2BAR] = x2_bar
    out[O_X3BAR] = x3_bar


@compiled(inline=True)
def report_terms(out: np.ndarray, gf1: float, g1: float, gf3: float, g3: float, z3_dot: float) -> None:
    """The four terms the DSC used for f1/g1, 1/g1, f3/g3, 1/g3 and z3' (stores only: the law's
    arithmetic is untouched)."""
    out[O_GF1] = gf1
    out[O_G1] = g1
    out[O_GF3] = gf3
    out[O_G3] = g3
    out[O_Z3_DOT] = z3_dot


def loop_numbers(params, point) -> dict[str, float]:
    """The numbers of the DSC's and backstepping's loops that are not parameters: the sine of the
    largest |gamma_d|, and the PI loop's throttle feed-forward (the nominal trim's, or 0)."""
    return {"gamma_d_max": math.sin(math.radians(params.altitude.max_flight_path_angle_ref_deg)),
            "throttle_ff": point.trim.throttle if params.velocity.trim_feedforward else 0.0}
