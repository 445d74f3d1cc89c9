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
           three derivatives, ``ref[V_D]`` V_d [ft/s], ``ref[V_D1]`` its derivative
``trim``   the nominal vehicle's trim at the initial condition (:class:`TrimPoint`: ``trim.elevator_rad``,
           ``trim.throttle``, ``trim.angle_of_attack_rad``, ...)
``k``      the parameters: a named tuple of the numeric fields of ``Parameters`` (bools as 0/1),
           then what :meth:`Law.design` returns (``k.kp``)
``z``      the law's own states, in the order of ``states``; ``dz``: write their derivatives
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

from hsavctl.control.references import H_D, H_D1, H_D2, H_D3, N_REF, V_D, V_D1
from hsavctl.vehicle.layout_constants import ALPHA, BETA, BETA_DOT, GAMMA, H, Q, V

if TYPE_CHECKING:  # imported on first use by __getattr__ below
    from hsavctl.control.law_parts import aerodynamics, plant_derivatives, saturate, strict_feedback_terms, velocity_pi

__all__ = ["Law", "LawParameters", "State", "Signal", "TrimPoint", "V", "GAMMA", "H", "ALPHA", "Q", "BETA",
           "BETA_DOT", "H_D", "H_D1", "H_D2", "H_D3", "V_D", "V_D1", "N_REF", "strict_feedback_terms",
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
    value and the part of the loop its modes are grouped under (``hsavctl linearize``)."""

    name: str
    unit: str
    description: str = ""
    typical: float = 1e-2
    initial: float = 0.0
    mode: str = "controller law"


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


class DesignPoint(NamedTuple):
    """What :meth:`Law.design` is given: the nominal vehicle's packed parameters and its trim at
    the scenario's initial condition, and the scenario (for its sample rates and limits)."""

    model: np.ndarray
    trim: TrimPoint
    scenario: Any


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

