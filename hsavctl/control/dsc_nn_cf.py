"""Kind dsc-nn-cf: the paper's DSC with RBF networks (control/dsc_nn.py, paper eqs. 12-32) with
command-filtered saturation compensation in the style of Farrell, Polycarpou, Sharma & Dong,
"Command filtered backstepping", IEEE Trans. Automatic Control 54(6), 2009, and back-calculation
anti-windup on the PI velocity loop. Derivation, names and defaults: docs/actuators-and-saturation.md,
section 3; the equation numbers below are that page's. A law of hsavctl/law.py: its states are
dsc-nn's and the compensating signals xi1..xi3.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from hsavctl.config.controllers import DscNnCfController
from hsavctl.control import actuators
from hsavctl.control.common import (
    O_GF1,
    SURFACE_SIGNALS,
    TERM_SIGNALS,
    guidance,
    loop_numbers,
    report_surfaces,
    report_terms,
)
from hsavctl.control.dsc_nn import FILTER_STATES, V_INT, WEIGHT_STATES, Z2, Z3, DscNn, filter_start, network_numbers
from hsavctl.control.law_parts import saturate
from hsavctl.control.rbf import rbf_eval_update
from hsavctl.control.references import ELEV_ACTUATOR, THR_ACTUATOR, V_D
from hsavctl.declarations import ACTUATOR_MODELS
from hsavctl.jit import compiled
from hsavctl.law import Law, State
from hsavctl.vehicle.layout import ALPHA, BETA, GAMMA, H, Q, V
from hsavctl.vehicle.model import strict_feedback_terms

XI1, XI2, XI3 = 3, 4, 5  # the compensating signals in z, after dsc-nn's filters and integral
W0 = 6  # then the networks' weights, as dsc-nn's

XI_STATES = (
    State("xi1_rad", "rad", "compensating signal xi1 (S1 - xi1 is what the update laws see)", mode="compensation"),
    State("xi2_rad", "rad", "compensating signal xi2", mode="compensation"),
    State("xi3_rad_s", "rad/s", "compensating signal xi3 (S3 - xi3 is what the update laws see)", mode="compensation"),
)


@compiled("fma", inline=True)
def cf_elevator(x: np.ndarray, ref: np.ndarray, k: Any, z: np.ndarray, dz: np.ndarray, out: np.ndarray,
                model: np.ndarray) -> float:
    """Elevator command delta_0 of dsc-nn-cf; writes z2', z3', the weights' and xi's derivatives."""
    x1 = x[GAMMA]
    x2 = x[GAMMA] + x[ALPHA]
    x3 = x[Q]
    u1 = (x1 - k.x1_centre) / k.x1_half
    u2 = (x2 - k.x2_centre) / k.x2_half
    u3 = (x3 - k.x3_centre) / k.x3_half
    xi1 = z[XI1]
    xi2 = z[XI2]
    xi3 = z[XI3]
    tau2 = k.altitude_tau2_s
    tau3 = k.altitude_tau3_s
    q_max = k.q_max
    a_max = k.a_max

    yr, yr_dot = guidance(x, ref, k.altitude_k_h, k.gamma_d_max)
    s1 = x1 - yr
    v1 = s1 - xi1  # compensated error (section 3.3)
    s3 = x3 - z[Z3]
    v3 = s3 - xi3
    o1 = W0
    o2 = o1 + int(k.n_gf1)
    o3 = o2 + int(k.n_g1)
    o4 = o3 + int(k.n_gf3)
    o5 = o4 + int(k.n_g3)
    # Step 1; the update laws see v1 (section 3.4).
    gf1 = rbf_eval_update(z[o1:o2], k.c_gf1, k.inv_eta2_gf1, u1, u2, u3, k.gain_gf1, k.sigma_gf1, v1, dz[o1:o2])
    g1 = rbf_eval_update(z[o2:o3], k.c_g1, k.inv_eta2_g1, u1, u2, u3, k.gain_g1, k.sigma_g1, -v1 * yr_dot, dz[o2:o3])
    x2_bar = -gf1 + g1 * yr_dot - k.altitude_k1 * s1
    # The limited filter on x2_bar (section 3.1): z2 inside the pitch-angle range, |z2'| <= q_max.
    centre = k.x2_centre
    z2 = z[Z2]
    z2_dot = saturate((saturate(x2_bar, centre - k.theta_range, centre + k.theta_range) - z2) / tau2, -q_max, q_max)
    d2 = tau2 * (z2_dot - (x2_bar - z2) / tau2)  # D2 (section 3.2): 0.0 while no limit acts
    # Step 2.
    s2 = x2 - z2
    x3_bar = -k.altitude_k2 * s2 + z2_dot
    z3 = z[Z3]
    z3_dot = saturate((saturate(x3_bar, -q_max, q_max) - z3) / tau3, -a_max, a_max)
    d3 = tau3 * (z3_dot - (x3_bar - z3) / tau3)  # D3
    # Step 3; the update laws see v3.
    gf3 = rbf_eval_update(z[o3:o4], k.c_gf3, k.inv_eta2_gf3, u1, u2, u3, k.gain_gf3, k.sigma_gf3, v3, dz[o3:o4])
    g3 = rbf_eval_update(z[o4:o5], k.c_g3, k.inv_eta2_g3, u1, u2, u3, k.gain_g3, k.sigma_g3, -v3 * z3_dot, dz[o4:o5])
    elevator = -gf3 + g3 * z3_dot - k.altitude_k3 * s3
    delivered = actuators.position(int(k.elevator_model), ref[ELEV_ACTUATOR], elevator, k.elevator_min_rad,
                                   k.elevator_max_rad)
    de = delivered - elevator  # De: delivered minus commanded

    # Compensating signals (section 3.3), with the nominal model's g1, g3 (paper eq. 10) at the
    # measured state (written where the terms' outputs go next).
    terms = out[O_GF1:O_GF1 + 4]
    strict_feedback_terms(x1, x2, x3, x[V], x[H], x[BETA], model, terms)
    g1_hat = terms[1]
    g3_hat = terms[3]
    dz[XI1] = -k.altitude_k1 * g1_hat * xi1 + g1_hat * (xi2 + d2)
    dz[XI2] = -k.altitude_k2 * xi2 + xi3 + d3
    dz[XI3] = -k.altitude_k3 * g3_hat * xi3 + g3_hat * de
    dz[Z2] = z2_dot
    dz[Z3] = z3_dot
    report_surfaces(out, yr, yr_dot, s1, s2, s3, x2_bar, x3_bar)
    report_terms(out, gf1, g1, gf3, g3, z3_dot)
    return elevator


@compiled(inline=True)
def pi_throttle_aw(x: np.ndarray, ref: np.ndarray, k: Any, z: np.ndarray, dz: np.ndarray) -> float:
    """The PI law beta_0 = beta_ff + k_p e + k_i I with back-calculation anti-windup
    I' = e + k_aw (beta - beta_0) / k_i, beta what the throttle channel delivers (section 3.5)."""
    e = (ref[V_D] - x[V]) / k.velocity_error_scale_ft_s
    cmd = k.throttle_ff + k.velocity_kp * e + k.velocity_ki * z[V_INT]
    back = 0.0
    if k.velocity_ki > 0.0:
        delivered = actuators.position(int(k.throttle_model), ref[THR_ACTUATOR], cmd, k.throttle_min, k.throttle_max)
        back = k.velocity_anti_windup_gain_1_s * (delivered - cmd) / k.velocity_ki
    dz[V_INT] = e + back
    return cmd


def cf_control(t, x, ref, trim, k, z, dz, out, model):
    """(elevator, throttle) commands of kind dsc-nn-cf."""
    elevator = cf_elevator(x, ref, k, z, dz, out, model)
    throttle = pi_throttle_aw(x, ref, k, z, dz)
    return elevator, throttle


class DscNnCf(Law):
    description = "dsc-nn with command-filtered saturation compensation"
    Parameters = DscNnCfController
    states = (*FILTER_STATES, *XI_STATES, *WEIGHT_STATES)
    signals = (*SURFACE_SIGNALS, *TERM_SIGNALS)
    control = staticmethod(cf_control)

    @staticmethod
    def design(params, point):
        comp = params.compensation
        act = point.scenario.actuators
        return {**loop_numbers(params, point), **filter_start(point), **network_numbers(params.networks, point),
                "theta_range": math.radians(comp.pitch_angle_range_deg),
                "q_max": math.radians(comp.pitch_rate_max_deg_s),
                "a_max": math.radians(comp.pitch_acceleration_max_deg_s2),
                # the actuators, whose delivered positions the compensation takes (control/actuators.py)
                "elevator_model": float(ACTUATOR_MODELS[act.elevator_model]),
                "elevator_min_rad": math.radians(act.elevator_min_deg),
                "elevator_max_rad": math.radians(act.elevator_max_deg),
                "throttle_model": float(ACTUATOR_MODELS[act.throttle_model]),
                "throttle_min": act.throttle_min, "throttle_max": act.throttle_max}

    run_info = staticmethod(DscNn.run_info)
