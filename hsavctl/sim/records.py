"""The compiled core's named records (numba NamedTuples): what ``simulate`` takes and returns,
and the integer sizes and offsets of the per-run blocks that the law's record carries (``Sizes``,
built at import from the blocks' ``record`` in hsavctl/declarations.py)."""

from __future__ import annotations

from typing import TYPE_CHECKING, NamedTuple, Protocol

import numpy as np

from hsavctl import declarations as _D

# Sizes that no block of c or y carries: name, what it is.
EXTRA_SIZES = (("law_signals",
                "the number of the law's own recorded signals, after aux's N_AUX slots (hsavctl/law.py)"),)


def _sizes_record() -> type:
    """``Sizes``: the integer sizes and offsets of the per-run blocks of c and y (every law's record
    has one), a NamedTuple of the fields that the blocks of declarations.CTRL, then of
    declarations.STATE, name in their ``record`` (built by hsavctl.sim.driver.build_problem)."""
    fields = [(f, what, e) for table in (_D.CTRL, _D.STATE) for e in table if e.size is None for f, what in e.record]
    blocks = [e.name for table in (_D.CTRL, _D.STATE) for e in table if e.size is None and not e.record]
    if blocks:
        raise ValueError(f"per-run blocks without a field of the law's record (Entry.record): {blocks}")
    cls = NamedTuple("Sizes", [(f, int) for f, _, _ in fields] + [(f, int) for f, _ in EXTRA_SIZES])  # type: ignore[misc]  # fields from the tables
    cls.__module__, cls.__qualname__ = __name__, "Sizes"  # pickled by name (numba's cache index)
    cls.__doc__ = ("Integer sizes and offsets of the per-run blocks of c and y (every law's record has one):\n\n"
                   + "\n".join(f"* ``{f}``: {what} of {e.name} ({e.description})" for f, what, e in fields)
                   + "".join(f"\n* ``{f}``: {what}" for f, what in EXTRA_SIZES))
    return cls


if TYPE_CHECKING:
    class Sizes(NamedTuple):
        """The type checker's view of the ``Sizes`` that :func:`_sizes_record` builds (its fields in
        its order: tests/test_sizes_view.py compares them)."""

        prof_h: int
        prof_v: int
        noise_off: int
        noise_n: int
        n_gf1: int
        n_g1: int
        n_gf3: int
        n_g3: int
        ext: int
        law_y: int
        law_n: int
        law_signals: int
else:
    Sizes = _sizes_record()


class LawRecord(Protocol):
    """What the record of every law (a NamedTuple per law: control/laws.py ``Data``, control/plugin.py
    ``record``) has: the per-run blocks' sizes and offsets."""

    @property
    def sizes(self) -> Sizes: ...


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
