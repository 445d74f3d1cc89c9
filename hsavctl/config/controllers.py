"""The scenario's controller models (``controller:``), one per kind of hsavctl's (each the
``Parameters`` of its law, hsavctl/law.py LawParameters: control/dsc_nn.py ...), and the
``Controller`` union that picks one by ``kind``; any other kind is a law's, validated by its own
``Parameters``. Defaults are the paper's design; see docs/design-choices.md."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import Discriminator, Field, SerializeAsAny, Tag, ValidationInfo, WrapValidator, field_validator
from pydantic_core import InitErrorDetails, PydanticCustomError, ValidationError

from hsavctl.config.strict import Strict, _ascending
from hsavctl.control.registry import BUILTIN_KINDS
from hsavctl.law import LawParameters


class AltitudeLoop(Strict):
    k1: float = Field(default=10.0, gt=0, le=1e4, description="Surface gain of step 1 [1/s]")
    k2: float = Field(default=3.0, gt=0, le=1e4, description="Surface gain of step 2 [1/s]")
    k3: float = Field(default=2.0, gt=0, le=1e4, description="Surface gain of step 3 [1/s]")
    tau2_s: float = Field(default=0.005, ge=1e-5, description="Time constant of the first DSC filter [s]")
    tau3_s: float = Field(default=0.005, ge=1e-5, description="Time constant of the second DSC filter [s]")
    k_h: float = Field(default=0.15, gt=0, le=1e4, description="Guidance gain in gamma_d = asin(k_h (h_d - h)/V) [1/s]")
    max_flight_path_angle_ref_deg: float = Field(
        default=30.0, gt=0, lt=90, description="Clamp on |gamma_d| keeping the arcsin defined [deg]")


class Network(Strict):
    nodes: int = Field(gt=0, le=5000, description="Number of Gaussian nodes")
    width: float = Field(ge=1e-3, le=1e3, description="Width eta of the Gaussians, in scaled input units [-]")
    gain: float = Field(default=50.0, gt=0, description="Adaptation gain Gamma (times identity) [-]")
    sigma: float = Field(default=0.001, ge=0, description="sigma-modification coefficient [-]")


def _nodes(default: int) -> Any:
    return Field(default=default, gt=0, le=5000, description="Number of Gaussian nodes")


def _width(default: float) -> Any:
    return Field(default=default, ge=1e-3, le=1e3, description="Width eta of the Gaussians, in scaled input units [-]")


# Each network's defaults are the paper's node count and this project's width, so that a scenario
# may set one field of one network (``controller.networks.gf1.width: 1.0``).
class Gf1Network(Network):
    """RBF network approximating f1/g1 on (x1, x2)."""

    nodes: int = _nodes(41)
    width: float = _width(1.0)


class G1Network(Network):
    """RBF network approximating 1/g1 on (x1, x2)."""

    nodes: int = _nodes(201)
    width: float = _width(0.6)


class Gf3Network(Network):
    """RBF network approximating f3/g3 on (x1, x2, x3)."""

    nodes: int = _nodes(41)
    width: float = _width(1.2)


class G3Network(Network):
    """RBF network approximating 1/g3 on (x1, x2)."""

    nodes: int = _nodes(5)
    width: float = _width(1.5)


class Networks(Strict):
    gf1: Gf1Network = Field(default_factory=Gf1Network, description="Approximates f1/g1 on (x1, x2)")
    g1: G1Network = Field(default_factory=G1Network, description="Approximates 1/g1 on (x1, x2)")
    gf3: Gf3Network = Field(default_factory=Gf3Network, description="Approximates f3/g3 on (x1, x2, x3)")
    g3: G3Network = Field(default_factory=G3Network, description="Approximates 1/g3 on (x1, x2)")
    centres: Literal["sobol", "grid", "diagonal"] = Field(
        default="sobol", description="Layout of the centres over the scaled input box [-1, 1]^d")
    centre_seed: int = Field(default=2010, ge=0, description="Seed of the scrambled Sobol centres")
    initial_weights: Literal["nominal", "zero"] = Field(
        default="nominal",
        description="nominal: least-squares fit to the nominal model over the box; zero: all weights 0")
    flight_path_angle_range_deg: float = Field(
        default=10.0, gt=0, description="Half range of x1 = gamma mapped to [-1, 1], about trim [deg]")
    pitch_angle_range_deg: float = Field(
        default=10.0, gt=0, description="Half range of x2 = theta mapped to [-1, 1], about trim [deg]")
    pitch_rate_range_deg_s: float = Field(
        default=5.0, gt=0, description="Half range of x3 = q mapped to [-1, 1], about 0 [deg/s]")
    fit_points: int = Field(default=4096, ge=16, le=1_000_000,
                            description="Points of the least-squares fit for nominal initial weights")


class VelocityLoop(Strict):
    kp: float = Field(default=0.6, ge=0, description="Proportional gain on the scaled error [-]")
    ki: float = Field(default=0.8, ge=0, description="Integral gain on the scaled error [1/s]")
    error_scale_ft_s: float = Field(
        default=5.0, gt=0, description="e_V = (V_d - V) / error_scale_ft_s: the unit the gains are taken in [ft/s]")
    trim_feedforward: bool = Field(default=True, description="Add the trim throttle to the PI output")


class DscNnController(LawParameters):
    kind: Literal["dsc-nn"] = "dsc-nn"
    altitude: AltitudeLoop = Field(default_factory=AltitudeLoop, description="DSC altitude loop")
    networks: Networks = Field(default_factory=Networks, description="The four RBF networks")
    velocity: VelocityLoop = Field(default_factory=VelocityLoop, description="PI velocity loop")


class DscNominalController(LawParameters):
    """The same dynamic surface design with the nominal model's f1, g1, f3, g3 in place of the
    networks (no adaptation): what the networks add."""

    kind: Literal["dsc-nominal"] = "dsc-nominal"
    altitude: AltitudeLoop = Field(default_factory=AltitudeLoop, description="DSC altitude loop")
    velocity: VelocityLoop = Field(default_factory=VelocityLoop, description="PI velocity loop")


# ---- dsc-nn-cf: the DSC with command-filtered saturation compensation (docs/actuators-and-saturation.md)


class CfVelocityLoop(VelocityLoop):
    """The PI velocity loop of dsc-nn-cf: the paper's, plus back-calculation anti-windup."""

    anti_windup_gain_1_s: float = Field(
        default=1.0, ge=0, le=1e4,
        description="Back-calculation gain k_aw of the PI integrator while the throttle channel limits the "
                    "command; 0: no anti-windup [1/s]")


class Compensation(Strict):
    """The limits of dsc-nn-cf's filters on the virtual controls (docs/actuators-and-saturation.md,
    "Limited filters on the virtual controls")."""

    pitch_angle_range_deg: float = Field(
        default=10.0, gt=0, le=90, description="Half range Dtheta of the commanded pitch angle z2 about the "
                                               "networks' centre (the trim pitch angle) [deg]")
    pitch_rate_max_deg_s: float = Field(
        default=5.0, gt=0, le=1e4, description="q_max: limit on |z2'| and on the commanded pitch rate |z3| [deg/s]")
    pitch_acceleration_max_deg_s2: float = Field(
        default=20.0, gt=0, le=1e6, description="a_max: limit on |z3'| [deg/s^2]")


class DscNnCfController(LawParameters):
    """The paper's DSC with RBF networks plus command-filtered saturation compensation (Farrell,
    Polycarpou, Sharma & Dong, IEEE TAC 54(6) 2009): limited filters, compensating signals
    xi1..xi3 taken out of the errors the update laws see, anti-windup on the PI integrator."""

    kind: Literal["dsc-nn-cf"] = "dsc-nn-cf"
    altitude: AltitudeLoop = Field(default_factory=AltitudeLoop, description="DSC altitude loop")
    networks: Networks = Field(default_factory=Networks, description="The four RBF networks")
    velocity: CfVelocityLoop = Field(default_factory=CfVelocityLoop, description="PI velocity loop with anti-windup")
    compensation: Compensation = Field(default_factory=Compensation,
                                       description="Limits of the filters on the virtual controls")


class BacksteppingController(LawParameters):
    """The same three steps without the first-order filters: the virtual controls are
    differentiated analytically along the nominal model (tools/generate_backstepping.py), the
    "explosion of complexity" the DSC avoids. tau2_s and tau3_s are not used."""

    kind: Literal["backstepping"] = "backstepping"
    altitude: AltitudeLoop = Field(default_factory=AltitudeLoop, description="Gains k1, k2, k3 and k_h")
    velocity: VelocityLoop = Field(default_factory=VelocityLoop, description="PI velocity loop")


class LqrWeights(Strict):
    """Bryson's rule: each state or input is weighted by 1 / (its largest acceptable value)^2."""

    velocity_ft_s: float = Field(default=10.0, ge=1e-6, description="Acceptable velocity error [ft/s]")
    flight_path_angle_deg: float = Field(default=0.5, ge=1e-6, description="Acceptable flight-path angle [deg]")
    altitude_ft: float = Field(default=50.0, ge=1e-6, description="Acceptable altitude error [ft]")
    angle_of_attack_deg: float = Field(default=1.0, ge=1e-6, description="Acceptable angle-of-attack change [deg]")
    pitch_rate_deg_s: float = Field(default=1.0, ge=1e-6, description="Acceptable pitch rate [deg/s]")
    throttle: float = Field(default=1.0, ge=1e-6, description="Acceptable throttle change [-]")
    throttle_rate_1_s: float = Field(default=10.0, ge=1e-6, description="Acceptable throttle rate [1/s]")
    altitude_integral_ft_s: float = Field(default=200.0, ge=1e-6,
                                          description="Acceptable integral of the altitude error [ft s]")
    velocity_integral_s: float = Field(default=4.0, ge=1e-6,
                                       description="Acceptable integral of the scaled velocity error [s]")
    elevator_deg: float = Field(default=2.0, ge=1e-6, description="Acceptable elevator change [deg]")
    throttle_cmd: float = Field(default=0.5, ge=1e-6, description="Acceptable throttle command change [-]")


class LinearController(LawParameters):
    """LQR on the longitudinal model linearised at the nominal trim, with integral action on
    altitude and velocity."""

    kind: Literal["linear"] = "linear"
    weights: LqrWeights = Field(default_factory=LqrWeights, description="LQR weights (Bryson's rule)")
    velocity_error_scale_ft_s: float = Field(default=5.0, gt=0,
                                             description="Scale of the velocity error integrated [ft/s]")


class ElevatorChange(Strict):
    time_s: float = Field(ge=0, description="When the change starts [s]")
    delta_deg: float = Field(description="Elevator from then on, relative to trim [deg]")


class ThrottleChange(Strict):
    time_s: float = Field(ge=0, description="When the change starts [s]")
    delta: float = Field(description="Throttle command from then on, relative to trim [-]")


class OpenLoopController(LawParameters):
    kind: Literal["open-loop"] = "open-loop"
    elevator: list[ElevatorChange] = Field(default_factory=list, description="Elevator schedule")
    throttle: list[ThrottleChange] = Field(default_factory=list, description="Throttle command schedule")

    @field_validator("elevator")
    @classmethod
    def _el_sorted(cls, v):
        return _ascending(v, "elevator")

    @field_validator("throttle")
    @classmethod
    def _th_sorted(cls, v):
        return _ascending(v, "throttle")


def _controller_kind(v) -> str | None:
    """The controller's kind; a mapping without ``kind`` is the paper's dsc-nn."""
    if isinstance(v, dict):
        return v.get("kind", "dsc-nn")
    return getattr(v, "kind", None)


def _controller_tag(v) -> str | None:
    """The union's branch: one of hsavctl's kinds, or ``law`` for any other string (a law of
    hsavctl/law.py, found by :func:`law_parameters`)."""
    kind = _controller_kind(v)
    if kind in BUILTIN_KINDS:
        return kind
    return "law" if isinstance(kind, str) else None


def law_parameters(v: Any, handler: Any, info: ValidationInfo) -> Any:
    """The ``controller`` block: hsavctl's own kinds through the union; any other kind is a law
    (hsavctl/control/registry.py) whose ``Parameters`` validate the block, with ``kind`` recorded
    as the law's canonical name (a file's absolute path). A relative file is taken from the
    validation context's ``base_dir`` (the scenario's folder), else from the current directory."""
    kind = _controller_kind(v)
    if not isinstance(v, dict) or kind in BUILTIN_KINDS or not isinstance(kind, str):
        return handler(v)
    from hsavctl.control.registry import LawError, find_law

    try:
        found = find_law(kind, (info.context or {}).get("base_dir"))
    except LawError as exc:  # reported at controller.kind
        raise _as_law_errors([{"type": "controller_law", "loc": ("kind",), "msg": str(exc), "input": kind}]) from None
    try:
        return found.cls.Parameters.model_validate({**v, "kind": found.kind}, context=info.context)
    except ValidationError as exc:
        raise _as_law_errors(exc.errors(include_url=False)) from None


def _as_law_errors(errors: list) -> ValidationError:
    """``errors`` under the union's tag ``law`` (config/validation.py reads a loc's union tags
    as markers, not keys), each keeping its type and context."""
    return ValidationError.from_exception_data("controller", [InitErrorDetails(
        type=PydanticCustomError(e["type"], "{message}", {**(e.get("ctx") or {}), "message": e["msg"]}),
        loc=("law", *e["loc"]), input=e.get("input")) for e in errors])


Controller = Annotated[
    Annotated[DscNnController, Tag("dsc-nn")] | Annotated[DscNnCfController, Tag("dsc-nn-cf")]
    | Annotated[DscNominalController, Tag("dsc-nominal")]
    | Annotated[LinearController, Tag("linear")] | Annotated[BacksteppingController, Tag("backstepping")]
    | Annotated[OpenLoopController, Tag("open-loop")] | Annotated[SerializeAsAny[LawParameters], Tag("law")],
    Discriminator(_controller_tag, custom_error_type="unknown_controller_kind",
                  custom_error_message="unknown controller kind"),
    WrapValidator(law_parameters),
]
