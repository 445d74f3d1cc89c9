"""The vehicle file (``configs/vehicles/*.yaml``) as a pydantic model, and its packing into the
flat parameter vector the compiled model reads, with the scenario's uncertainty applied."""

from __future__ import annotations

from typing import Annotated

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

from hsavctl.vehicle import layout as P

Coeffs2 = Annotated[list[float], Field(min_length=2, max_length=2)]
Coeffs3 = Annotated[list[float], Field(min_length=3, max_length=3)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class Atmosphere(_Strict):
    sea_level_density_slug_ft3: float = Field(gt=0, description="rho0 in rho = rho0 exp(-h/H) [slug/ft^3]")
    scale_height_ft: float = Field(gt=0, description="H in rho = rho0 exp(-h/H) [ft]")
    speed_of_sound_ft_s: Coeffs3 = Field(description="a(h) = c0 + c1 h + c2 h^2 [ft/s]")

    @field_validator("speed_of_sound_ft_s")
    @classmethod
    def _positive_speed_of_sound(cls, c: list[float]) -> list[float]:
        """a(h) > 0 at every altitude a scenario may fly (Mach = V / a(h))."""
        from hsavctl.config.condition import altitude_range_ft

        lo, hi = altitude_range_ft()
        at = [lo, hi] + ([-c[1] / (2 * c[2])] if c[2] and lo < -c[1] / (2 * c[2]) < hi else [])
        worst = min(at, key=lambda h: c[0] + h * (c[1] + h * c[2]))
        a = c[0] + worst * (c[1] + worst * c[2])
        if not a > 0:
            raise ValueError(f"a(h) must be positive at every altitude from {lo:g} to {hi:g} ft, "
                             f"got {a:g} ft/s at {worst:g} ft")
        return c


class Engine(_Strict):
    damping: float = Field(gt=0, description="zeta of the second-order engine [-]")
    natural_frequency_rad_s: float = Field(gt=0, description="omega_n of the engine [rad/s]")


class Aerodynamics(_Strict):
    lift_alpha: Coeffs2 = Field(description="C_L = c0 + c1 alpha [alpha in rad]")
    drag_alpha: Coeffs3 = Field(description="C_D = c0 + c1 alpha + c2 alpha^2")
    thrust_below_one: Coeffs2 = Field(description="C_T = c0 + c1 beta for beta < 1")
    thrust_above_one: Coeffs2 = Field(description="C_T = c0 + c1 beta for beta >= 1")
    moment_alpha: Coeffs3 = Field(description="C_M(alpha) = c0 + c1 alpha + c2 alpha^2")
    moment_pitch_rate: Coeffs3 = Field(description="C_M(q) = cbar/(2V) q (c0 + c1 alpha + c2 alpha^2)")
    elevator_effectiveness: float = Field(description="c_e in C_M(delta_e) = c_e (delta_e - alpha) [1/rad]")


class Vehicle(_Strict):
    """A longitudinal vehicle model in the winged-cone form (the paper's vehicle model)."""

    name: str = Field(description="Vehicle name")
    description: str = Field(default="", description="One line on the vehicle")
    mass_slug: float = Field(gt=0, description="Mass m [slug]")
    pitch_inertia_slug_ft2: float = Field(gt=0, description="Pitch moment of inertia I_yy [slug ft^2]")
    reference_area_ft2: float = Field(gt=0, description="Reference area S [ft^2]")
    mean_chord_ft: float = Field(gt=0, description="Mean aerodynamic chord cbar [ft]")
    earth_radius_ft: float = Field(gt=0, description="Radius of the Earth R_E [ft]")
    gravitational_parameter_ft3_s2: float = Field(gt=0, description="mu [ft^3/s^2]")
    atmosphere: Atmosphere
    engine: Engine
    aerodynamics: Aerodynamics


def pack(vehicle: Vehicle, uncertainty=None) -> np.ndarray:
    """The packed parameter vector of :mod:`hsavctl.vehicle.layout`.

    ``uncertainty`` (a :class:`hsavctl.config.schema.Uncertainty` or None) multiplies each named
    quantity by (1 + delta): the simulated plant gets it, the controller's nominal model does not.
    """
    from types import SimpleNamespace

    from hsavctl.vehicle.table import VEHICLE

    x = SimpleNamespace(vehicle=vehicle, factors=_factors(uncertainty))
    p = np.zeros(P.N_PARAMS)
    for entry in VEHICLE:
        assert entry.fill is not None  # every vehicle parameter is filled from the vehicle file
        p[getattr(P, entry.name)] = entry.fill(x)
    return p


_UNCERTAIN = ("mass", "pitch_inertia", "density", "c_l", "c_d", "c_t", "c_m_alpha", "c_m_q", "c_e")


def _factors(uncertainty) -> dict[str, float]:
    if uncertainty is None:
        return dict.fromkeys(_UNCERTAIN, 1.0)
    return {k: 1.0 + float(getattr(uncertainty, k)) for k in _UNCERTAIN}
