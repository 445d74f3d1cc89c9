"""The scenario schema. Every field carries its unit in its name and a description; every model
is frozen and forbids unknown keys. Defaults are the paper's design (its Section 5 parameters) and, where
the paper is silent, the choices documented in docs/design-choices.md ("What the paper leaves open")."""

from __future__ import annotations

from itertools import pairwise
from typing import Any, Literal

from pydantic import Field, PrivateAttr, field_validator, model_validator

from hsavctl.config.controllers import (  # noqa: F401
    AltitudeLoop,
    BacksteppingController,
    CfVelocityLoop,
    Compensation,
    Controller,
    DscNnCfController,
    DscNnController,
    DscNominalController,
    ElevatorChange,
    LinearController,
    LqrWeights,
    Network,
    Networks,
    OpenLoopController,
    ThrottleChange,
    VelocityLoop,
)
from hsavctl.config.feasibility import check_feasible
from hsavctl.config.strict import Strict, _ascending

# ---------------------------------------------------------------- initial condition and commands


class Initial(Strict):
    altitude_ft: float = Field(gt=0, le=400_000, description="Trim altitude h [ft]")
    velocity_ft_s: float = Field(gt=0, le=30_000, description="Trim velocity V [ft/s]")
    flight_path_angle_deg: float = Field(default=0.0, ge=-30, le=30,
                                         description="Trim flight-path angle gamma [deg]")


class CommandFilter(Strict):
    natural_frequency_rad_s: float = Field(default=0.4, gt=0, le=100,
                                           description="Natural frequency of the third-order command filter [rad/s]")
    damping: float = Field(default=0.9, gt=0, le=10,
                           description="Damping of the command filter's second-order part [-]")


class AltitudeStep(Strict):
    time_s: float = Field(ge=0, description="When the command changes [s]")
    step_ft: float = Field(description="Commanded altitude from then on, relative to trim [ft]")


class VelocityStep(Strict):
    time_s: float = Field(ge=0, description="When the command changes [s]")
    step_ft_s: float = Field(description="Commanded velocity from then on, relative to trim [ft/s]")


class Ramp(Strict):
    time_s: float = Field(ge=0, description="When the ramp starts [s]")
    duration_s: float = Field(gt=0, description="How long it lasts [s]")
    change: float = Field(description="Change of the command over the ramp, held afterwards [ft or ft/s]")


class Sinusoid(Strict):
    time_s: float = Field(default=0.0, ge=0, description="When it starts [s]")
    amplitude: float = Field(description="Amplitude [ft or ft/s]")
    frequency_rad_s: float = Field(gt=0, description="Angular frequency [rad/s]")
    phase_deg: float = Field(default=0.0, description="Phase at the start [deg]")
    duration_s: float | None = Field(default=None, gt=0, description="How long it lasts; none: to the end [s]")


class Profile(Strict):
    """A command beyond steps: ramps, sinusoids and a table, all relative to trim and added to the
    steps. The sum passes through the command filter like the steps."""

    ramps: list[Ramp] = Field(default_factory=list, description="Linear ramps")
    sinusoids: list[Sinusoid] = Field(default_factory=list, description="Sinusoids, e.g. 100 sin(0.3 t) ft")
    table: list[tuple[float, float]] = Field(
        default_factory=list,
        description="(time_s, value) points, linear in between, 0 before the first, held after the last")
    table_csv: str | None = Field(
        default=None, description="CSV file (columns: time, value; header optional) read into `table` when the "
                                  "scenario is loaded; relative to the scenario file")

    @field_validator("table")
    @classmethod
    def _table_sorted(cls, v):
        times = [p[0] for p in v]
        if any(b < a for a, b in pairwise(times)):
            raise ValueError("table times must be in ascending order")
        return v

    def is_empty(self) -> bool:
        return not (self.ramps or self.sinusoids or self.table)


class Commands(Strict):
    filter: CommandFilter = Field(default_factory=CommandFilter, description="Command filter")
    altitude: list[AltitudeStep] = Field(default_factory=list, description="Altitude step events")
    velocity: list[VelocityStep] = Field(default_factory=list, description="Velocity step events")
    altitude_profile: Profile = Field(default_factory=Profile, description="Altitude ramps, sinusoids, table [ft]")
    velocity_profile: Profile = Field(default_factory=Profile, description="Velocity ramps, sinusoids, table [ft/s]")

    @field_validator("altitude")
    @classmethod
    def _alt_sorted(cls, v):
        return _ascending(v, "altitude")

    @field_validator("velocity")
    @classmethod
    def _vel_sorted(cls, v):
        return _ascending(v, "velocity")




# ---------------------------------------------------------------- plant and simulation


ActuatorModel = Literal["ideal", "first-order", "second-order"]


class Actuators(Strict):
    """Per channel (elevator; throttle command): a model (ideal, first-order, second-order), its
    position limits and a rate limit, applied inside the actuator (docs/design-choices.md,
    "Actuator models"). Without a model, a channel with a rate limit is first-order (the
    rate-limited actuator of earlier versions) and one without is ideal."""

    elevator_model: ActuatorModel = Field(
        default="ideal", description="ideal: the deflection is the command, clipped to its limits; first-order: "
                                     "time constant rate_limit_time_constant_s; second-order: natural frequency and "
                                     "damping below")
    elevator_min_deg: float = Field(default=-20.0, ge=-90, le=0, description="Lower elevator limit [deg]")
    elevator_max_deg: float = Field(default=20.0, ge=0, le=90, description="Upper elevator limit [deg]")
    elevator_rate_max_deg_s: float | None = Field(
        default=None, gt=0, description="Elevator rate limit (first- or second-order model); none: no limit [deg/s]")
    elevator_natural_frequency_rad_s: float = Field(
        default=50.0, gt=0, le=1e4, description="Natural frequency w_a of the second-order elevator [rad/s]")
    elevator_damping: float = Field(default=0.7, gt=0, le=10,
                                    description="Damping ratio zeta_a of the second-order elevator [-]")
    throttle_model: ActuatorModel = Field(default="ideal",
                                          description="Model of the throttle command channel, as elevator_model")
    throttle_min: float = Field(default=0.0, ge=0, description="Lowest throttle command [-]")
    throttle_max: float = Field(default=3.0, gt=0, description="Highest throttle command [-]")
    throttle_rate_max_1_s: float | None = Field(
        default=None, gt=0,
        description="Throttle-command rate limit (first- or second-order model); none: no limit [1/s]")
    throttle_natural_frequency_rad_s: float = Field(
        default=50.0, gt=0, le=1e4,
        description="Natural frequency of the second-order throttle command channel [rad/s]")
    throttle_damping: float = Field(default=0.7, gt=0, le=10,
                                    description="Damping ratio of the second-order throttle command channel [-]")
    rate_limit_time_constant_s: float = Field(
        default=0.005, gt=0, le=1.0, description="Time constant T of a first-order actuator (both channels) [s]")

    @model_validator(mode="before")
    @classmethod
    def _implied_models(cls, data):
        """A rate limit without a model: the first-order actuator that earlier versions had."""
        if isinstance(data, dict):
            data = dict(data)
            for ch, rate in (("elevator", "elevator_rate_max_deg_s"), ("throttle", "throttle_rate_max_1_s")):
                if f"{ch}_model" not in data and data.get(rate) is not None:
                    data[f"{ch}_model"] = "first-order"
        return data

    @model_validator(mode="after")
    def _ordered(self):
        if self.throttle_min >= self.throttle_max:
            raise ValueError(f"throttle_min ({self.throttle_min}) must be below throttle_max ({self.throttle_max})")
        for ch, rate in (("elevator", self.elevator_rate_max_deg_s), ("throttle", self.throttle_rate_max_1_s)):
            if getattr(self, f"{ch}_model") == "ideal" and rate is not None:
                raise ValueError(f"{ch}_model ideal has no state to rate-limit: set {ch}_model to first-order or "
                                 f"second-order, or remove the {ch} rate limit")
        return self


def _relative_error(description: str) -> Any:
    """A field of :class:`Uncertainty`: a relative error in (-1, 10], none by default."""
    return Field(default=0.0, gt=-1.0, le=10.0, description=description)


class Uncertainty(Strict):
    """Relative errors of the simulated plant: each quantity is multiplied by (1 + value)."""

    mass: float = _relative_error("Relative error of the mass [-]")
    pitch_inertia: float = _relative_error("Relative error of I_yy [-]")
    density: float = _relative_error("Relative error of the air density [-]")
    c_l: float = _relative_error("Relative error of C_L [-]")
    c_d: float = _relative_error("Relative error of C_D [-]")
    c_t: float = _relative_error("Relative error of C_T [-]")
    c_m_alpha: float = _relative_error("Relative error of C_M(alpha) [-]")
    c_m_q: float = _relative_error("Relative error of C_M(q) [-]")
    c_e: float = _relative_error("Relative error of the elevator effectiveness c_e [-]")


class SensorNoise(Strict):
    """Standard deviations of zero-mean Gaussian noise on the measured states (0: none)."""

    velocity_ft_s: float = Field(default=0.0, ge=0, description="Velocity noise [ft/s]")
    flight_path_angle_deg: float = Field(default=0.0, ge=0, description="Flight-path angle noise [deg]")
    altitude_ft: float = Field(default=0.0, ge=0, description="Altitude noise [ft]")
    angle_of_attack_deg: float = Field(default=0.0, ge=0, description="Angle-of-attack noise [deg]")
    pitch_rate_deg_s: float = Field(default=0.0, ge=0, description="Pitch-rate noise [deg/s]")

    def any(self) -> bool:
        return any(v > 0 for v in self.model_dump().values())


class Sensors(Strict):
    """What the controller measures: the plant states V, gamma, h, alpha, q, delayed and noisy."""

    noise: SensorNoise = Field(default_factory=SensorNoise, description="Measurement noise")
    sample_rate_hz: float = Field(default=100.0, gt=0, le=10_000,
                                  description="Noise samples are drawn at this rate and held in between [Hz]")
    seed: int = Field(default=0, ge=0, description="Seed of the noise draws (numpy default_rng)")
    delay_s: float = Field(default=0.0, ge=0, le=1.0,
                           description="Measurement delay, as a first-order Pade approximation (0: none, else "
                                       "at least 1e-4) [s]")

    @field_validator("delay_s")
    @classmethod
    def _delay(cls, v: float) -> float:
        if 0 < v < 1e-4:  # the Pade pole 2/delay_s would need steps far below any sensible size
            raise ValueError(f"must be 0 (no delay) or at least 1e-4 s, got {v:g}")
        return v


class Divergence(Strict):
    max_abs_angle_of_attack_deg: float = Field(default=20.0, gt=0, description="|alpha| limit [deg]")
    altitude_band_ft: float = Field(default=20_000.0, gt=0, description="Allowed |h - h_trim| [ft]")
    velocity_band_ft_s: float = Field(default=3_000.0, gt=0, description="Allowed |V - V_trim| [ft/s]")


BATCH_ACCURACY = {"integrator": "bs3", "tolerance": 1e-5}
"""What ``simulation.accuracy: batch`` sets where the section leaves it unset (docs/batch-accuracy.md)."""


class Simulation(Strict):
    accuracy: Literal["reference", "batch"] = Field(
        default="reference", exclude=True,
        description="reference: the integrator and tolerance as given (defaults tsit5, 1e-9); batch: for "
                    "Monte-Carlo work, the defaults become bs3 at tolerance 1e-5, with the pass/fail decisions "
                    "of the reference runs (docs/batch-accuracy.md); a field given explicitly keeps its value. "
                    "Not saved: the resolved scenario holds the integrator and tolerance it chose")
    duration_s: float = Field(default=60.0, gt=0, le=100_000, description="Simulated time [s]")
    integrator: Literal["tsit5", "dopri5", "rk4", "ark324", "ark436", "bs3"] = Field(
        default="tsit5",
        description="tsit5: Tsitouras 5(4) with error control; dopri5: Dormand-Prince 5(4) with error control; "
                    "rk4: classical RK4, fixed step; ark324, ark436: Kennedy-Carpenter additive (IMEX) 3(2) and "
                    "4(3) pairs with error control, the DSC filters' and the delay's linear decay implicit "
                    "(docs/batch-accuracy.md)")
    step_s: float = Field(default=0.01, gt=0, le=0.1,
                          description="rk4: the step; tsit5, dopri5: the largest step [s]")
    dense_output: bool = Field(
        default=True,
        description="tsit5: steps cross output times and those rows come from the pair's continuous extension "
                    "(fewer steps, most at high output rates); false ends a step at every output time, as dopri5 "
                    "and rk4 always do")
    tolerance: float = Field(default=1e-9, ge=1e-13, le=1e-2,
                             description="tsit5, dopri5: relative local error tolerance (absolute = tolerance x "
                                         "a typical size per state) [-]")
    output_rate_hz: float = Field(default=100.0, gt=0, le=100_000,
                                  description="Rows per second in the time series [Hz]")
    max_steps: int | None = Field(default=None, ge=1, description="Step budget: the run fails when it needs more "
                                  "steps; none: 100,000 per simulated second plus 100,000 [-]")
    max_wall_time_s: float | None = Field(default=None, gt=0, description="Wall-time budget of the core: the run "
                                          "fails when it takes longer; none: no limit [s]")
    divergence: Divergence = Field(default_factory=Divergence, description="When a run counts as diverged")

    @model_validator(mode="before")
    @classmethod
    def _preset(cls, data):
        if isinstance(data, dict) and data.get("accuracy") == "batch":
            data = {**BATCH_ACCURACY, **data}
        return data

    @model_validator(mode="after")
    def _aligned(self):
        rows = self.duration_s * self.output_rate_hz
        if abs(rows - round(rows)) > 1e-6 * max(1.0, rows):
            raise ValueError(f"duration_s ({self.duration_s}) times output_rate_hz ({self.output_rate_hz}) "
                             "must be a whole number of output intervals")
        if rows > 10_000_000:
            raise ValueError(f"{rows:.0f} output rows is more than the 10,000,000 allowed; lower output_rate_hz")
        return self


class Outputs(Strict):
    timeseries: bool = Field(default=True, description="Write timeseries.parquet")
    recording: bool = Field(default=True, description="Write recording.rrd (Rerun)")


class Scenario(Strict):
    """One closed-loop (or open-loop) simulation."""

    name: str = Field(min_length=1, max_length=120, pattern=r"^[A-Za-z0-9][A-Za-z0-9._-]*$",
                      description="Run name; also the output folder's name")
    description: str = Field(default="", description="What the scenario shows")
    vehicle: str = Field(default="winged-cone", min_length=1,
                         description="Vehicle file: a name in configs/vehicles or a path to a YAML file")
    initial: Initial = Field(description="Trim condition the run starts from")
    commands: Commands = Field(default_factory=Commands, description="Altitude and velocity commands")
    controller: Controller = Field(default_factory=DscNnController, description="Controller")
    actuators: Actuators = Field(default_factory=Actuators, description="Actuator limits")
    uncertainty: Uncertainty = Field(default_factory=Uncertainty,
                                     description="Plant errors the controller does not know")
    sensors: Sensors = Field(default_factory=Sensors, description="Measurement noise and delay")
    simulation: Simulation = Field(default_factory=Simulation, description="Integration and output settings")
    outputs: Outputs = Field(default_factory=Outputs, description="Which files a run writes")

    _origin: Any = PrivateAttr(default=None)
    """Where the scenario was loaded (:class:`hsavctl.config.loader.Origin`), None when it was not."""

    @model_validator(mode="after")
    def _feasible(self):
        check_feasible(self)
        return self
