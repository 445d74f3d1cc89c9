"""The trim envelope: the envelope file's schema, its loading with line numbers, and the analysis
of one grid point (trim, linear model, modes, zeros) as one row of ``envelope.parquet``."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
from pydantic import Field, field_validator, model_validator

from hsavctl.config.schema import Strict, Uncertainty

__all__ = ["Axis", "Envelope", "COLUMNS", "load_envelope", "grid", "analyse_point"]

EMPTY_HINT = ("an envelope file needs 'name', 'altitude_ft', 'velocity_ft_s' "
              "(see scenarios/envelope/winged-cone.yaml)")


class Axis(Strict):
    """One axis of the grid: ``values: [...]``, or ``start``, ``stop`` and ``count`` (evenly spaced,
    both ends included)."""

    values: list[float] | None = Field(default=None, min_length=1, description="The axis' values [unit of the axis]")
    start: float | None = Field(default=None, description="First value [unit of the axis]")
    stop: float | None = Field(default=None, description="Last value [unit of the axis]")
    count: int | None = Field(default=None, ge=1, le=1000, description="Number of values, ends included [-]")

    @model_validator(mode="after")
    def _one_form(self):
        spaced = [self.start, self.stop, self.count]
        if self.values is not None and any(v is not None for v in spaced):
            raise ValueError("give either 'values: [...]' or 'start', 'stop' and 'count', not both")
        if self.values is None and any(v is None for v in spaced):
            raise ValueError("give 'values: [...]', or all of 'start', 'stop' and 'count'")
        if self.count == 1 and self.start != self.stop:
            raise ValueError(f"count 1 needs start == stop, got {self.start} and {self.stop}")
        if self.values is not None and len(set(self.values)) < len(self.values):
            twice = next(v for v in self.values if self.values.count(v) > 1)
            raise ValueError(f"values: {twice:g} is listed twice")
        if self.count is not None and self.count > 1 and self.start == self.stop:
            raise ValueError(f"count {self.count} needs start != stop, got {self.start} twice")
        return self

    def _spaced(self) -> tuple[float, float, int]:
        """start, stop and count, all set when there are no ``values`` (``_one_form``)."""
        assert self.start is not None and self.stop is not None and self.count is not None
        return self.start, self.stop, self.count

    def points(self) -> list[float]:
        if self.values is not None:
            return [float(v) for v in self.values]
        return [float(v) for v in np.linspace(*self._spaced())]

    def size(self) -> int:
        """The number of points, without building them."""
        return len(self.values) if self.values is not None else self._spaced()[2]


class Limits(Strict):
    """A trim outside these limits counts as not trimmed (its values are still recorded); the
    defaults are a scenario's actuator limits."""

    throttle_min: float = Field(default=0.0, ge=0, description="Lowest throttle setting [-]")
    throttle_max: float = Field(default=3.0, gt=0, description="Highest throttle setting [-]")
    elevator_min_deg: float = Field(default=-20.0, ge=-90, le=0, description="Lower elevator limit [deg]")
    elevator_max_deg: float = Field(default=20.0, ge=0, le=90, description="Upper elevator limit [deg]")


class Envelope(Strict):
    """Trim and linearise a vehicle over an altitude x velocity x flight-path-angle grid."""

    name: str = Field(min_length=1, max_length=120, pattern=r"^[A-Za-z0-9][A-Za-z0-9._-]*$",
                      description="Envelope name; also its output folder's name")
    description: str = Field(default="", description="What the envelope covers")
    vehicle: str = Field(default="winged-cone", description="Vehicle name or YAML path (relative to this file)")
    altitude_ft: Axis = Field(description="Altitudes [ft]")
    velocity_ft_s: Axis = Field(description="Velocities [ft/s]")
    flight_path_angle_deg: Axis = Field(default=Axis(values=[0.0]), description="Flight-path angles [deg]")
    uncertainty: Uncertainty = Field(default_factory=Uncertainty,
                                     description="Relative errors of the plant, as in a scenario [-]")
    limits: Limits = Field(default_factory=Limits, description="Throttle and elevator a trim may use")

    @field_validator("altitude_ft", "velocity_ft_s", "flight_path_angle_deg")
    @classmethod
    def _flight_conditions(cls, axis: Axis, info) -> Axis:
        """Every value within a scenario's ``initial`` ranges (:mod:`hsavctl.config.condition`)."""
        from hsavctl.config.condition import condition_problem

        for v in axis.points():
            problem = condition_problem(info.field_name, v)
            if problem is not None:
                raise ValueError(f"every value {problem}")
        return axis


# Column -> (unit, description), in the order of envelope.parquet.
COLUMNS: dict[str, tuple[str, str]] = {
    "altitude_ft": ("ft", "Altitude of the grid point"),
    "velocity_ft_s": ("ft/s", "Velocity of the grid point"),
    "flight_path_angle_deg": ("deg", "Flight-path angle of the grid point"),
    "mach": ("-", "Mach number V / a(h)"),
    "trimmed": ("-", "True where a trim exists within the throttle and elevator limits"),
    "reason": ("-", "Why the point does not trim ('' where it does)"),
    "alpha_deg": ("deg", "Trim angle of attack"),
    "throttle": ("-", "Trim throttle setting beta"),
    "elevator_deg": ("deg", "Trim elevator deflection"),
    "residual_velocity_dot_ft_s2": ("ft/s^2", "Vdot at the trim (its residual)"),
    "residual_flight_path_angle_dot_rad_s": ("rad/s", "gammadot at the trim"),
    "residual_pitch_rate_dot_rad_s2": ("rad/s^2", "qdot at the trim"),
    "max_real_eigenvalue_1_s": ("1/s", "Largest real part of the plant's eigenvalues"),
    "short_period_root1_real_1_s": ("1/s", "Short period: real part of the root with the larger real part"),
    "short_period_root1_imag_rad_s": ("rad/s", "Short period: imaginary part of that root"),
    "short_period_root2_real_1_s": ("1/s", "Short period: real part of the other root"),
    "short_period_root2_imag_rad_s": ("rad/s", "Short period: imaginary part of the other root"),
    "short_period_time_to_double_s": ("s", "ln 2 / the unstable short-period root (NaN if none)"),
    "phugoid_frequency_rad_s": ("rad/s", "Phugoid natural frequency"),
    "phugoid_damping": ("-", "Phugoid damping ratio"),
    "height_mode_1_s": ("1/s", "Height-mode root"),
    "altitude_elevator_rhp_zero": ("-", "True where altitude / elevator has a right-half-plane zero"),
    "altitude_elevator_max_zero_real_1_s": ("1/s", "Largest real part of the altitude / elevator zeros"),
    "flight_path_angle_elevator_rhp_zero": ("-", "True where flight-path angle / elevator has a right-half-plane zero"),
    "flight_path_angle_elevator_max_zero_real_1_s": ("1/s",
                                                     "Largest real part of the flight-path angle / elevator zeros"),
    "controllability_rank": ("-", "Rank of the controllability matrix (7 = controllable)"),
    "observability_rank": ("-", "Rank of the observability matrix (7 = observable)"),
}


def load_envelope(path: Path | str):
    """Read and validate an envelope file and its vehicle.

    Returns:
        ``(envelope, vehicle)``.

    Raises:
        ScenarioError: ``<file>:<line>: <key>: <what is wrong>``, as for scenarios.
    """
    from hsavctl.config.loader import ScenarioError, load_yaml_mapping, validate_model
    from hsavctl.config.vehicles import load_vehicle
    from hsavctl.errors import InputError

    path = Path(path)
    data, lines = load_yaml_mapping(path, empty_hint=EMPTY_HINT)
    env = validate_model(Envelope, data, path=path, line_map=lines)
    try:
        vehicle = load_vehicle(env.vehicle, path.parent)
    except InputError as exc:
        line = lines.get("vehicle")
        raise ScenarioError(f"{path}:{line}: vehicle: {exc}" if line else f"{path}: vehicle: {exc}") from None
    return env, vehicle


def grid(env: Envelope) -> list[tuple[float, float, float]]:
    """(altitude_ft, velocity_ft_s, flight_path_angle_deg) of every point: angle slowest, altitude fastest."""
    return [(h, v, g) for g in env.flight_path_angle_deg.points() for v in env.velocity_ft_s.points()
            for h in env.altitude_ft.points()]


def _blank(h: float, v: float, g: float, mach: float, reason: str) -> dict:
    row: dict[str, Any] = dict.fromkeys(COLUMNS, math.nan)
    row.update(altitude_ft=h, velocity_ft_s=v, flight_path_angle_deg=g, mach=mach, trimmed=False, reason=reason,
               altitude_elevator_rhp_zero=False, flight_path_angle_elevator_rhp_zero=False,
               controllability_rank=0, observability_rank=0)
    return row


def _outside(tr, limits: Limits) -> str:
    """Why a trim is outside the limits ('' if it is within)."""
    de = math.degrees(tr.elevator_rad)
    if tr.throttle > limits.throttle_max:
        return f"it needs throttle {tr.throttle:.3g}, above throttle_max {limits.throttle_max:g}"
    if tr.throttle < limits.throttle_min:
        return f"it needs throttle {tr.throttle:.3g}, below throttle_min {limits.throttle_min:g}"
    if not limits.elevator_min_deg <= de <= limits.elevator_max_deg:
        return (f"it needs elevator {de:.3g} deg, outside [{limits.elevator_min_deg:g}, "
                f"{limits.elevator_max_deg:g}] deg")
    return ""


def analyse_point(p: np.ndarray, h: float, v: float, g: float, limits: Limits | None = None) -> dict:
    """One row of the envelope table for the packed plant ``p`` at (h, V, gamma [deg])."""
    from hsavctl.analysis.linear import linear_model
    from hsavctl.vehicle import layout as P
    from hsavctl.vehicle.trim import TrimError, trim

    mach = v / (p[P.SOS0] + h * (p[P.SOS1] + h * p[P.SOS2]))
    try:
        tr = trim(p, h, v, math.radians(g))
        lm = linear_model(p, tr)
    except TrimError as exc:
        return _blank(h, v, g, mach, str(exc).split(": ", 1)[-1])
    reason = _outside(tr, limits or Limits())
    row = _blank(h, v, g, mach, reason)
    row.update(trimmed=not reason, alpha_deg=math.degrees(tr.alpha_rad), throttle=tr.throttle,
               elevator_deg=math.degrees(tr.elevator_rad), residual_velocity_dot_ft_s2=tr.residuals[0],
               residual_flight_path_angle_dot_rad_s=tr.residuals[1], residual_pitch_rate_dot_rad_s2=tr.residuals[2])
    modes = lm.modes
    row["max_real_eigenvalue_1_s"] = max(m.eigenvalue.real for m in modes)
    sp = sorted((m.eigenvalue for m in modes if m.name == "short period"), key=lambda z: (-z.real, -z.imag))
    row.update(short_period_root1_real_1_s=sp[0].real, short_period_root1_imag_rad_s=sp[0].imag,
               short_period_root2_real_1_s=sp[1].real, short_period_root2_imag_rad_s=sp[1].imag)
    if sp[0].real > 0:
        row["short_period_time_to_double_s"] = math.log(2.0) / sp[0].real
    ph = [m for m in modes if m.name == "phugoid"]
    if ph and ph[0].eigenvalue.imag != 0:
        row["phugoid_frequency_rad_s"] = ph[0].natural_frequency_rad_s
        row["phugoid_damping"] = ph[0].damping
    hm = [m for m in modes if m.name == "height mode"]
    if hm:
        row["height_mode_1_s"] = hm[0].eigenvalue.real
    for zs, key in zip(lm.channel_zeros, ("altitude_elevator", "flight_path_angle_elevator"), strict=True):
        row[f"{key}_rhp_zero"] = zs.any_right_half_plane
        if zs.zeros:
            row[f"{key}_max_zero_real_1_s"] = max(z.value.real for z in zs.zeros)
    row["controllability_rank"], row["observability_rank"] = lm.ranks
    return row


def analyse_points(vehicle: dict, uncertainty: dict, limits: dict,
                   points: list[tuple[float, float, float]]) -> list[dict]:
    """Rows of a chunk of points (a worker's task: plain data in, plain data out)."""
    from hsavctl.vehicle.params import Vehicle, pack

    p = pack(Vehicle.model_validate(vehicle), Uncertainty.model_validate(uncertainty))
    lim = Limits.model_validate(limits)
    return [analyse_point(p, *pt, lim) for pt in points]
