"""A PID law on the flight-path angle with pitch damping, written outside hsavctl
(docs/your-own-controller.md):

    gamma_d  = asin(k_h (h_d - h) / V)                     guidance, as the paper's eq. 7
    e_gamma  = gamma_d - gamma
    delta_e  = delta_e_trim + kp e_gamma + ki int(e_gamma) - kq q - k_alpha (alpha - alpha_trim)
    beta_c   = the paper's PI velocity loop (hsavctl.law.velocity_pi)

Its two integrators are states of its own; it records its flight-path angle error.
"""

import math

from pydantic import Field

from hsavctl.law import ALPHA, GAMMA, H, H_D, Q, V, Law, LawParameters, Signal, State, velocity_pi


class PidGammaParameters(LawParameters):
    k_h: float = Field(0.2, gt=0, le=10, description="Guidance gain in gamma_d = asin(k_h (h_d - h) / V) [1/s]")
    max_flight_path_angle_ref_deg: float = Field(5.0, gt=0, lt=90, description="Clamp on |gamma_d| [deg]")
    kp: float = Field(3.0, ge=0, le=1e3, description="Proportional gain on e_gamma [rad/rad]")
    ki: float = Field(0.4, ge=0, le=1e3, description="Integral gain on e_gamma [1/s]")
    kq: float = Field(0.2, ge=0, le=1e3, description="Pitch-rate damping [s]")
    k_alpha: float = Field(0.5, ge=0, le=1e3, description="Angle-of-attack feedback [rad/rad]")
    velocity_kp: float = Field(0.6, ge=0, description="PI velocity loop: proportional gain [-]")
    velocity_ki: float = Field(0.8, ge=0, description="PI velocity loop: integral gain [1/s]")
    velocity_error_scale_ft_s: float = Field(5.0, gt=0, description="PI velocity loop: error unit [ft/s]")


class PidGamma(Law):
    description = "PID on the flight-path angle with pitch damping; the paper's PI velocity loop"
    Parameters = PidGammaParameters
    states = (
        State("gamma_error_integral_rad_s", "rad*s", "integral of gamma_d - gamma", typical=1e-3),
        State("pid_velocity_error_integral_s", "s", "integral of the scaled velocity error", typical=1.0),
    )
    signals = (
        Signal("pid_flight_path_angle_ref_rad", "rad", "gamma_d from the guidance law"),
        Signal("gamma_error_rad", "rad", "gamma_d - gamma"),
    )

    @staticmethod
    def design(params, point):
        return {"sin_gamma_max": math.sin(math.radians(params.max_flight_path_angle_ref_deg))}

    @staticmethod
    def control(t, x, ref, trim, k, z, dz, out, model):
        s = k.k_h * (ref[H_D] - x[H]) / x[V]
        s = min(max(s, -k.sin_gamma_max), k.sin_gamma_max)
        gamma_d = math.asin(s)
        e = gamma_d - x[GAMMA]
        dz[0] = e
        elevator = (trim.elevator_rad + k.kp * e + k.ki * z[0] - k.kq * x[Q]
                    - k.k_alpha * (x[ALPHA] - trim.angle_of_attack_rad))
        throttle, dz[1] = velocity_pi(x, ref, z[1], k.velocity_kp, k.velocity_ki, k.velocity_error_scale_ft_s,
                                      trim.throttle)
        out[0] = gamma_d
        out[1] = e
        return elevator, throttle
