"""The backstepping baseline (tools/generate_backstepping.py): the DSC's three steps without the
filters, the nominal model's exact derivatives of the virtual controls in their place; kind
``backstepping``, a law of hsavctl/law.py."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hsavctl.config.controllers import BacksteppingController
from hsavctl.control.backstepping_generated import backstepping_law
from hsavctl.control.common import SURFACE_SIGNALS, loop_numbers, report_surfaces
from hsavctl.control.dsc_nn import FILTER_STATES
from hsavctl.control.law_parts import velocity_pi
from hsavctl.control.references import H_CMD, H_D, H_D1, H_D2, V_CMD, V_D, V_D1, V_D2
from hsavctl.jit import compiled
from hsavctl.law import Law
from hsavctl.vehicle import layout as P
from hsavctl.vehicle.layout import ALPHA, BETA, BETA_DOT, GAMMA, H, Q, V
from hsavctl.vehicle.model import thrust_segment

V_INT = 0  # its one state: the PI loop's integral


@compiled("fma", inline=True)
def backstepping_elevator(x: np.ndarray, ref: np.ndarray, k: Any, v_int: float, model: np.ndarray,
                          out: np.ndarray) -> float:
    """The backstepping baseline (tools/generate_backstepping.py): the nominal model's exact
    derivatives of the virtual controls in place of the DSC filters."""
    m = model
    ct0, ct1 = thrust_segment(x[BETA], m)
    de, s1, s2, s3, a1, a2, yr = backstepping_law(
        x[V], x[GAMMA], x[H], x[ALPHA], x[Q], x[BETA], x[BETA_DOT], ref[H_D], ref[H_D1], ref[H_D2],
        ref[V_D], ref[V_D1], ref[V_D2], v_int,
        m[P.MASS], m[P.IYY], m[P.AREA], m[P.CHORD], m[P.R_EARTH], m[P.MU],
        m[P.RHO0], m[P.SCALE_HEIGHT], m[P.CL0], m[P.CL1], m[P.CD0], m[P.CD1],
        m[P.CD2], ct0, ct1, m[P.CMA0], m[P.CMA1], m[P.CMA2], m[P.CMQ0], m[P.CMQ1],
        m[P.CMQ2], m[P.CE], m[P.ENGINE_ZETA], m[P.ENGINE_WN],
        k.altitude_k1, k.altitude_k2, k.altitude_k3, k.altitude_k_h, k.filter_wn, k.filter_zeta, ref[H_CMD],
        ref[V_CMD], k.velocity_kp, k.velocity_ki, k.velocity_error_scale_ft_s, k.throttle_ff)
    report_surfaces(out, yr, math.nan, s1, s2, s3, a1, a2)
    return de


def backstepping_control(t, x, ref, trim, k, z, dz, out, model):
    """(elevator, throttle) commands of kind backstepping: the law above, the PI loop."""
    elevator = backstepping_elevator(x, ref, k, z[V_INT], model, out)
    throttle, dz[V_INT] = velocity_pi(x, ref, z[V_INT], k.velocity_kp, k.velocity_ki, k.velocity_error_scale_ft_s,
                                      k.throttle_ff)
    return elevator, throttle


class Backstepping(Law):
    description = "the three DSC steps without filters, virtual controls differentiated analytically"
    Parameters = BacksteppingController
    states = FILTER_STATES[2:]  # the PI loop's integral
    signals = SURFACE_SIGNALS
    control = staticmethod(backstepping_control)

    @staticmethod
    def design(params, point):
        """The loops' numbers and the command filter's, which the virtual controls' derivatives
        take (the filtered references' third derivatives follow from the raw commands)."""
        f = point.scenario.commands.filter
        return {**loop_numbers(params, point), "filter_wn": f.natural_frequency_rad_s, "filter_zeta": f.damping}
