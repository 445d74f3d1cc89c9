"""The compiled core's named records (numba NamedTuples): what ``simulate`` takes and returns. The
law's record and its ``Sizes`` are the law contract's (control/contract.py)."""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from hsavctl.control.contract import EXTRA_SIZES, LawRecord, Sizes

__all__ = ["EXTRA_SIZES", "LawRecord", "Sizes", "Events", "Settings", "Arrays", "RunStats"]


class Events(NamedTuple):
    """Piecewise-constant inputs: times [s] and values (offsets from trim) of each schedule."""

    h_t: np.ndarray  # altitude command steps [ft]
    h_v: np.ndarray
    v_t: np.ndarray  # velocity command steps [ft/s]
    v_v: np.ndarray
    el_t: np.ndarray  # open-loop elevator changes [rad]
    el_v: np.ndarray
    th_t: np.ndarray  # open-loop throttle changes [-]
    th_v: np.ndarray


class Settings(NamedTuple):
    """How the core integrates (the scenario's ``simulation`` section, resolved)."""

    integrator: int  # sim/tableaux.py INTEGRATOR_*
    dense_output: bool  # tsit5 only: rows from the continuous extension
    duration_s: float
    step_s: float  # the largest step (RK4: the step)
    output_dt_s: float
    rtol: float
    max_steps: int  # accepted and rejected steps allowed (0: no limit)


class Arrays(NamedTuple):
    """The run's arrays: initial state, absolute tolerances, plant and controller parameters, the
    schedules, the step boundaries and the divergence envelope (sim/integrators.py E_*)."""

    y0: np.ndarray
    atol: np.ndarray
    p: np.ndarray
    c: np.ndarray
    events: Events
    breaks: np.ndarray
    envelope: np.ndarray


class RunStats(NamedTuple):
    """What ``simulate`` returns (the first seven in the order of the core's former stats array)."""

    rows: int  # output rows written
    stop_time_s: float
    steps: int  # accepted steps
    elevator_saturated_s: float
    throttle_saturated_s: float
    rejected_steps: int
    rhs_evaluations: int
    status: int  # control/layout.py OK or a divergence / failure code
