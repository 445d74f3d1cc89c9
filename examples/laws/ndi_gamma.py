"""A dynamic-inversion law on the flight-path angle, written outside hsavctl with the nominal
model's strict-feedback terms (docs/your-own-controller.md; the paper's eq. 8):

    gamma' = f1 + g1 theta        q' = f3 + g3 delta_e

    gamma_d  = asin((k_h (h_d - h) + h_d') / V)             guidance, as the paper's eq. 7
    theta_c  = (k_gamma (gamma_d - gamma) - f1) / g1        inverts gamma' = f1 + g1 theta
    q_c      = k_theta (theta_c - theta)
    delta_e  = (k_q (q_c - q) - f3) / g3                    inverts q' = f3 + g3 delta_e
    beta_c   = the paper's PI velocity loop (hsavctl.law.velocity_pi)

f1, g1, f3, g3 come from hsavctl.law.strict_feedback_terms on the nominal model at the measured
state, written straight into the law's signals, so that they are recorded too.
"""

import math

from pydantic import Field

from hsavctl.law import (
    ALPHA,
    GAMMA,
    H_D,
    H_D1,
    H,
    Law,
    LawParameters,
    Q,
    Signal,
    State,
    V,
    strict_feedback_terms,
    velocity_pi,
)


class NdiGammaParameters(LawParameters):
    k_h: float = Field(0.2, gt=0, le=10,
                       description="Guidance gain in gamma_d = asin((k_h (h_d - h) + h_d') / V) [1/s]")
    max_flight_path_angle_ref_deg: float = Field(5.0, gt=0, lt=90, description="Clamp on |gamma_d| [deg]")
    k_gamma: float = Field(1.0, gt=0, le=100, description="Flight-path angle loop: desired gamma' per error [1/s]")
    k_theta: float = Field(4.0, gt=0, le=100, description="Pitch-angle loop: commanded q per error [1/s]")
    k_q: float = Field(15.0, gt=0, le=1e3, description="Pitch-rate loop: desired q' per error [1/s]")
    velocity_kp: float = Field(0.6, ge=0, description="PI velocity loop: proportional gain [-]")
    velocity_ki: float = Field(0.8, ge=0, description="PI velocity loop: integral gain [1/s]")
    velocity_error_scale_ft_s: float = Field(5.0, gt=0, description="PI velocity loop: error unit [ft/s]")


class NdiGamma(Law):
    description = "dynamic inversion of the strict-feedback form on the flight-path angle; the paper's PI velocity loop"
    Parameters = NdiGammaParameters
    states = (State("ndi_velocity_error_integral_s", "s", "integral of the scaled velocity error", typical=1.0),)
    signals = (
        Signal("ndi_f1_rad_s", "rad/s", "f1 of gamma' = f1 + g1 theta, nominal model"),
        Signal("ndi_g1_1_s", "1/s", "g1 of gamma' = f1 + g1 theta, nominal model"),
        Signal("ndi_f3_rad_s2", "rad/s^2", "f3 of q' = f3 + g3 delta_e, nominal model"),
        Signal("ndi_g3_1_s2", "1/s^2", "g3 of q' = f3 + g3 delta_e, nominal model"),
        Signal("ndi_pitch_angle_cmd_rad", "rad", "theta_c"),
    )

    @staticmethod
    def design(params, point):
        return {"sin_gamma_max": math.sin(math.radians(params.max_flight_path_angle_ref_deg))}

    @staticmethod
    def control(t, x, ref, trim, k, z, dz, out, model):
        strict_feedback_terms(x, model, out)  # out[0:4] = f1, g1, f3, g3
        f1, g1, f3, g3 = out[0], out[1], out[2], out[3]
        s = (k.k_h * (ref[H_D] - x[H]) + ref[H_D1]) / x[V]
        gamma_d = math.asin(min(max(s, -k.sin_gamma_max), k.sin_gamma_max))
        theta = x[GAMMA] + x[ALPHA]
        theta_c = (k.k_gamma * (gamma_d - x[GAMMA]) - f1) / g1
        q_c = k.k_theta * (theta_c - theta)
        elevator = (k.k_q * (q_c - x[Q]) - f3) / g3
        throttle, dz[0] = velocity_pi(x, ref, z[0], k.velocity_kp, k.velocity_ki, k.velocity_error_scale_ft_s,
                                      trim.throttle)
        out[4] = theta_c
        return elevator, throttle
