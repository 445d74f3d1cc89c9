"""Trim: the angle of attack, throttle and elevator that hold a given altitude, velocity and
flight-path angle steady (Vdot = gammadot = qdot = 0 with q = 0, the paper's vehicle model)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hsavctl.errors import TrimError
from hsavctl.vehicle import layout as P
from hsavctl.vehicle.model import plant_derivatives

ALPHA_BRACKET_RAD = (-0.35, 0.35)  # search interval for the angle of attack (about +-20 deg)


@dataclass(frozen=True)
class Trim:
    altitude_ft: float
    velocity_ft_s: float
    flight_path_angle_rad: float
    alpha_rad: float
    throttle: float
    elevator_rad: float
    residuals: tuple[float, float, float]  # (Vdot [ft/s^2], gammadot [rad/s], qdot [rad/s^2])

    @property
    def pitch_angle_rad(self) -> float:
        return self.flight_path_angle_rad + self.alpha_rad

    def state(self) -> np.ndarray:
        return P.trim_state(self.velocity_ft_s, self.flight_path_angle_rad, self.altitude_ft, self.alpha_rad,
                            self.throttle)

    def as_dict(self) -> dict:
        return {
            "altitude_ft": self.altitude_ft,
            "velocity_ft_s": self.velocity_ft_s,
            "flight_path_angle_rad": self.flight_path_angle_rad,
            "flight_path_angle_deg": math.degrees(self.flight_path_angle_rad),
            "alpha_rad": self.alpha_rad,
            "alpha_deg": math.degrees(self.alpha_rad),
            "throttle": self.throttle,
            "elevator_rad": self.elevator_rad,
            "elevator_deg": math.degrees(self.elevator_rad),
            "residuals": {
                "velocity_dot_ft_s2": self.residuals[0],
                "flight_path_angle_dot_rad_s": self.residuals[1],
                "pitch_rate_dot_rad_s2": self.residuals[2],
            },
        }


def _throttle_for_thrust_coefficient(c_t: float, p: np.ndarray) -> float:
    """Invert the piecewise-linear C_T(beta)."""
    beta = (c_t - p[P.CT_LO0]) / p[P.CT_LO1]
    if beta < 1.0:
        return beta
    return (c_t - p[P.CT_HI0]) / p[P.CT_HI1]


def _bracketed_root(f, a: float, b: float, fa: float, fb: float, max_iter: int = 200) -> float:
    """A root of f in [a, b] (f(a) f(b) <= 0) to machine precision: the Illinois variant of regula
    falsi, with a bisection whenever it stalls. (scipy.optimize.brentq would do; importing
    scipy.optimize costs 0.3 s, more than a whole simulation.)"""
    side = 0
    for _ in range(max_iter):
        if fa == 0.0:
            return a
        if fb == 0.0:
            return b
        c = (a * fb - b * fa) / (fb - fa)
        if not (min(a, b) < c < max(a, b)):
            c = 0.5 * (a + b)
        fc = f(c)
        if fc == 0.0 or abs(b - a) <= 4e-16 * max(1.0, abs(c)):
            return c
        if fc * fb < 0:
            a, fa = b, fb
            b, fb = c, fc
            side = 0
        else:
            b, fb = c, fc
            fa *= 0.5  # Illinois: halve the retained end's value so the bracket shrinks from both sides
            side += 1
            if side > 3:  # slow convergence: bisect
                m = 0.5 * (a + b)
                fm = f(m)
                if fm * fb < 0:
                    a, fa = m, fm
                else:
                    b, fb = m, fm
                side = 0
    return b


def trim(p: np.ndarray, altitude_ft: float, velocity_ft_s: float, flight_path_angle_rad: float = 0.0) -> Trim:
    """Solve the trim at (h, V, gamma) for the packed vehicle ``p``.

    The moment equation is linear in the elevator and the velocity equation linear in the thrust,
    so trim reduces to one scalar equation in alpha (the gammadot balance with the thrust that
    holds Vdot = 0), solved by Brent's method to machine precision.
    Raises :class:`TrimError` where no trim exists, or where the vehicle's numbers overflow there
    (numpy's overflow warnings are silenced: a value that is not finite is refused instead).
    """
    with np.errstate(all="ignore"):
        return _solve(p, altitude_ft, velocity_ft_s, flight_path_angle_rad)


def _solve(p: np.ndarray, altitude_ft: float, velocity_ft_s: float, flight_path_angle_rad: float) -> Trim:
    h, vel, gam = float(altitude_ft), float(velocity_ft_s), float(flight_path_angle_rad)
    if not (vel > 0 and math.isfinite(vel)):
        raise TrimError(f"velocity_ft_s must be positive, got {vel}")
    r = h + p[P.R_EARTH]
    if r <= 0:
        raise TrimError(f"altitude_ft {h} is below the centre of the Earth")
    rho = p[P.RHO0] * math.exp(-h / p[P.SCALE_HEIGHT])
    qs = 0.5 * rho * vel * vel * p[P.AREA]
    m, mu = p[P.MASS], p[P.MU]

    def thrust(alpha: float) -> float:  # from Vdot = 0
        drag = qs * (p[P.CD0] + alpha * (p[P.CD1] + alpha * p[P.CD2]))
        return (drag + m * mu * math.sin(gam) / (r * r)) / math.cos(alpha)

    def gamma_balance(alpha: float) -> float:  # m V gammadot
        lift = qs * (p[P.CL0] + p[P.CL1] * alpha)
        return lift + thrust(alpha) * math.sin(alpha) - m * (mu - vel * vel * r) * math.cos(gam) / (r * r)

    lo, hi = ALPHA_BRACKET_RAD
    f_lo, f_hi = gamma_balance(lo), gamma_balance(hi)
    if not (math.isfinite(f_lo) and math.isfinite(f_hi)):
        raise TrimError(f"no trim at altitude {h:.0f} ft, velocity {vel:.1f} ft/s: the vehicle's forces are not "
                        "finite there (its numbers overflow)")
    if f_lo * f_hi > 0:
        raise TrimError(
            f"no trim at altitude {h:.0f} ft, velocity {vel:.1f} ft/s, flight-path angle "
            f"{math.degrees(gam):.3f} deg: no angle of attack within +-{math.degrees(hi):.0f} deg "
            "balances lift and weight")
    alpha = _bracketed_root(gamma_balance, lo, hi, f_lo, f_hi)
    t_needed = thrust(alpha)
    if t_needed < 0:
        raise TrimError(
            f"no trim at altitude {h:.0f} ft, velocity {vel:.1f} ft/s, flight-path angle "
            f"{math.degrees(gam):.3f} deg: it needs negative thrust ({t_needed:.0f} lbf); "
            "the descent is steeper than drag alone can hold")
    beta = _throttle_for_thrust_coefficient(t_needed / qs, p)
    c_m_alpha = p[P.CMA0] + alpha * (p[P.CMA1] + alpha * p[P.CMA2])
    if p[P.CE] == 0:
        raise TrimError(f"no trim at altitude {h:.0f} ft, velocity {vel:.1f} ft/s: the elevator has no effect "
                        "on the pitching moment (elevator_effectiveness 0), so none holds it at zero")
    elevator = alpha - c_m_alpha / p[P.CE]  # C_M(alpha) + c_e (delta_e - alpha) = 0

    x = np.zeros(P.N_PLANT)
    x[P.V], x[P.GAMMA], x[P.H], x[P.ALPHA], x[P.BETA] = vel, gam, h, alpha, beta
    dx = np.empty(P.N_PLANT)
    plant_derivatives(x, elevator, beta, p, dx)
    res = (float(dx[P.V]), float(dx[P.GAMMA]), float(dx[P.Q]))
    if not all(math.isfinite(v) for v in (alpha, beta, elevator, *res)) or max(abs(v) for v in res) > 1e-10:
        raise TrimError(f"trim did not converge at altitude {h:.0f} ft, velocity {vel:.1f} ft/s: "
                        f"residuals {res}")
    return Trim(h, vel, gam, float(alpha), float(beta), float(elevator), res)
