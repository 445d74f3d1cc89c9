"""The controller-law interface: what a law written outside hsavctl declares, and the pieces of the
vehicle model and of the standard loops it may call (docs/your-own-controller.md).

A law is a subclass of :class:`Law`::

    class PidGamma(Law):
        description = "PID on the flight-path angle with pitch damping"
        Parameters = PidGammaParameters            # a LawParameters: the keys under ``controller:``
        states = (State("gamma_error_integral_rad_s", "rad*s", "integral of gamma_d - gamma"),)
        signals = (Signal("gamma_error_rad", "rad", "gamma_d - gamma"),)

        @staticmethod
        def control(t, x, ref, trim, k, z, dz, out, model):
            ...
            return elevator_cmd_rad, throttle_cmd

and a scenario flies it by naming it: ``controller: {kind: ./pid_gamma.py:PidGamma, kp: 2.0}`` (a
file, relative to the scenario's folder) or ``kind: pid-gamma`` (an entry point of the group
``hsavctl.laws`` of an installed package, as hsavctl's own laws are).

``control`` is compiled by numba (nopython; hsavctl compiles it, and caches it beside its
source). Its arguments, all float64:

========  ==========================================================================================
``t``      time [s]
``x``      the measured plant state (after the sensors' delay and noise): ``x[V]``, ``x[GAMMA]``,
           ``x[H]``, ``x[ALPHA]``, ``x[Q]``, ``x[BETA]``, ``x[BETA_DOT]`` (indices below)
``ref``    the filtered references: ``ref[H_D]`` h_d [ft], ``ref[H_D1]`` ... ``ref[H_D3]`` its first
           three derivatives, ``ref[V_D]`` V_d [ft/s], ``ref[V_D1]``, ``ref[V_D2]`` its first two;
           the unfiltered commands ``ref[H_CMD]`` [ft], ``ref[V_CMD]`` [ft/s]; the scheduled
           open-loop changes ``ref[ELEV_DELTA]`` [rad], ``ref[THR_DELTA]`` (:meth:`Law.schedule`);
           the actuators' states ``ref[ELEV_ACTUATOR]`` [rad], ``ref[THR_ACTUATOR]``
``trim``   the nominal vehicle's trim at the initial condition (:class:`TrimPoint`: ``trim.elevator_rad``,
           ``trim.throttle``, ``trim.angle_of_attack_rad``, ...)
``k``      the parameters: a named tuple of the numeric fields of ``Parameters`` (bools as 0/1),
           then what :meth:`Law.design` returns (``k.kp``)
``z``      the law's own states, in the order of ``states`` (a state of ``size`` n takes n slots);
           ``dz``: write their derivatives
``out``    the law's own signals, in the order of ``signals``: write them (recorded columns)
``model``  the nominal vehicle's packed parameters, for :func:`strict_feedback_terms`,
           :func:`aerodynamics`, :func:`plant_derivatives`
========  ==========================================================================================

It returns ``(elevator_cmd_rad, throttle_cmd)`` before the actuators' limits. A non-finite command
ends the run as ``failed`` with that reason.
"""

from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar, NamedTuple

import numpy as np
from pydantic import BaseModel, ConfigDict

from hsavctl.control.references import (
    ELEV_ACTUATOR,
    ELEV_DELTA,
    H_CMD,
    H_D,
    H_D1,
    H_D2,
    H_D3,
    N_REF,
    THR_ACTUATOR,
    THR_DELTA,
    V_CMD,
    V_D,
    V_D1,
    V_D2,
)
from hsavctl.vehicle.layout import trim_state
from hsavctl.vehicle.layout_constants import ALPHA, BETA, BETA_DOT, GAMMA, H, Q, V

if TYPE_CHECKING:  # imported on first use by __getattr__ below
    from hsavctl.control.law_parts import aerodynamics, plant_derivatives, saturate, strict_feedback_terms, velocity_pi

__all__ = ["Law", "LawParameters", "State", "Signal", "TrimPoint", "V", "GAMMA", "H", "ALPHA", "Q", "BETA",
           "BETA_DOT", "H_D", "H_D1", "H_D2", "H_D3", "V_D", "V_D1", "V_D2", "H_CMD", "V_CMD", "ELEV_DELTA",
           "THR_DELTA", "ELEV_ACTUATOR", "THR_ACTUATOR", "N_REF", "Schedule", "strict_feedback_terms",
           "aerodynamics", "plant_derivatives", "velocity_pi", "saturate"]



class LawParameters(BaseModel):
    """The base of a law's parameters: the keys under the scenario's ``controller:``, each a
    pydantic field with its unit in its name or description, its default and its bounds. Frozen,
    unknown keys refused, no NaN or inf, like every scenario model. ``kind`` names the law."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False, validate_default=True)

    kind: str


@dataclass(frozen=True)
class State:
    """One of the law's own states: its name (with its unit, it names the recorded column and the
    closed loop's linearised state), unit, what it is, its typical size (times the tolerance: the
    absolute error the adaptive step allows it; the linearisation's step and scale), its initial
    value and the part of the loop its modes are grouped under (``hsavctl linearize``).

    A block of states (a network's weights): ``size`` n > 1 slots of ``z``, or the name of a field
    of ``k`` that holds n (what :meth:`Law.design` returned, say). Its column records the block's
    Euclidean norm, as ``<name>_norm``. ``initial`` is a number, or the name of what
    :meth:`Law.design` returns for it: a number (also a field of ``k``), or an array of the
    block's size (its start only: not passed to ``control``). ``adaptive`` marks parameters the law adapts (the
    weights of an adaptive law): ``hsavctl linearize`` holds them at their initial values unless
    asked to treat them as states."""

    name: str
    unit: str
    description: str = ""
    typical: float = 1e-2
    initial: float | str = 0.0
    mode: str = "controller law"
    size: int | str = 1
    adaptive: bool = False
    scale: float | None = None  # its typical magnitude in the linearisation (hsavctl linearize); None: ``typical``


@dataclass(frozen=True)
class Signal:
    """One of the law's own recorded signals: its column name (with its unit), unit, what it is."""

    name: str
    unit: str
    description: str = ""


class TrimPoint(NamedTuple):
    """The nominal vehicle's trim (the law's design point), as ``control`` receives it."""

    velocity_ft_s: float
    flight_path_angle_rad: float
    altitude_ft: float
    angle_of_attack_rad: float
    pitch_angle_rad: float
    elevator_rad: float
    throttle: float

    def state(self) -> np.ndarray:
        """The plant state at trim, indexed as ``x`` (V, GAMMA, H, ALPHA, Q, BETA, BETA_DOT)."""
        return trim_state(self.velocity_ft_s, self.flight_path_angle_rad, self.altitude_ft, self.angle_of_attack_rad,
                          self.throttle)


class DesignPoint(NamedTuple):
    """What :meth:`Law.design` is given: the nominal vehicle's packed parameters and its trim at
    the scenario's initial condition, the scenario (for its sample rates and limits), and the
    simulated vehicle's own trim there (the truth a feedback law does not know: the plant starts
    in it; hsavctl's open-loop law flies its elevator and throttle, and the DSC starts its filter
    z2 at its pitch angle, the measured x2(0) of paper eq. 20)."""

    model: np.ndarray
    trim: TrimPoint
    scenario: Any
    plant_trim: TrimPoint


class Schedule(NamedTuple):
    """Step changes a law adds to its ``ref[ELEV_DELTA]`` [rad] and ``ref[THR_DELTA]``: each
    change holds from its time on (the integrator steps to each time exactly)."""

    elevator_times_s: tuple[float, ...] = ()
    elevator_delta_rad: tuple[float, ...] = ()
    throttle_times_s: tuple[float, ...] = ()
    throttle_delta: tuple[float, ...] = ()


class Law:
    """A controller law: declare ``Parameters``, ``states``, ``signals`` and ``control`` (module
    docstring); optionally ``design``. hsavctl's own laws are declared the same way."""

    name: ClassVar[str] = ""  # set from the kind that named it
    description: ClassVar[str] = ""
    Parameters: ClassVar[type[LawParameters]] = LawParameters
    states: ClassVar[tuple[State, ...]] = ()
    signals: ClassVar[tuple[Signal, ...]] = ()

    @staticmethod
    def design(params: LawParameters, point: DesignPoint) -> dict[str, float]:
        """Numbers computed once per run on the nominal model at trim (gains from a linearisation,
        say), appended to ``k`` by name. The default designs nothing."""
        return {}

    @staticmethod
    def run_info(k) -> dict[str, Any]:
        """What a run's metadata records about the law's design (``k`` as ``control`` gets it):
        the quality of a fit, say. The default records nothing."""
        return {}

    @staticmethod
    def schedule(params: LawParameters) -> Schedule:
        """Scheduled step changes of the elevator and throttle (``ref[ELEV_DELTA]``,
        ``ref[THR_DELTA]``). The default schedules none."""
        return Schedule()

    @staticmethod
    def stiff_rates(k) -> dict[str, float]:
        """For the additive (IMEX) integrators: the rate lambda > 0 [1/s] of each state, by name,
        whose derivative is exactly -lambda z plus terms that do not depend on z (a first-order
        filter z' = (u - z) / tau: lambda = 1 / tau). That decay is integrated implicitly, so that
        it no longer limits the step. ``k`` as ``control`` gets it. The default: none."""
        return {}

    @staticmethod
    def control(t, x, ref, trim, k, z, dz, out, model):  # pragma: no cover - declared by each law
        raise NotImplementedError


_COMPILED = ("strict_feedback_terms", "aerodynamics", "plant_derivatives", "velocity_pi", "saturate")


def __getattr__(name: str):
    """The compiled pieces a law calls (hsavctl/control/law_parts.py), imported on first use so
    that declaring and validating a scenario does not load numba (nor does fitting the networks:
    control/weights.py ``fit_sources`` follows import statements, and this module is not one of
    the fit's)."""
    if name in _COMPILED:
        return getattr(importlib.import_module("hsavctl.control.law_parts"), name)
    raise AttributeError(f"module 'hsavctl.law' has no attribute {name!r}")

