"""The machinery behind hsavctl/declarations.py: an entry of a vector, a signal (a recorded column
or an auxiliary slot), a controller kind, a status code, and the offsets, index constants and codes
derived from an ordered table of them.

Standard library only: the layout modules (vehicle/layout.py, control/layout.py) build their
module-level integers from the tables at import, and numba reads those as compile-time constants.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any


@dataclass(frozen=True)
class Entry:
    """One quantity of a flat vector (the closed-loop state, the controller parameters c, the
    scratch space, the input vector).

    ``size`` is its length (1 for a scalar; None for a block whose length is known per run: such
    blocks follow every fixed entry). ``fill(x)`` gives its value from the build context
    (``hsavctl.sim.driver.build_problem``): the initial value of a state, the value of a parameter;
    None leaves 0. ``typical`` is the state's typical size (times the tolerance: its absolute error
    allowed, ``typical_sizes``). ``group`` names a run of scalar entries that the compiled code
    indexes as ``<group>0 + k``. A state's ``label`` (its name with its unit), ``mode`` (the part of
    the loop it belongs to) and ``scale`` (a typical magnitude) name it in the closed loop's
    linearisation (analysis/closed_loop.py); a block's label gets ``_<k>`` per element.
    ``record``: for a block of per-run size, the fields of the law's record ``Sizes``
    (control/contract.py) that carry its place to the compiled code, as (field, what) with what one of
    ``offset`` (its first index), ``offset or 0`` (0 when the run has no such block), ``length``,
    ``length/N`` (its length divided by N: rows of N)."""

    name: str
    unit: str
    description: str
    size: int | None = 1
    fill: Callable[[Any], Any] | None = None
    typical: float = 1e-2
    group: str | None = None
    label: str | None = None
    mode: str | None = None
    scale: float | None = None
    record: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True)
class Signal:
    """One row of the recorded output, or one auxiliary (algebraic) signal of the right-hand side.

    ``column`` is the Parquet column (its name carries its unit, ``unit`` says it again); None: an
    auxiliary slot that is not recorded. Exactly one source: ``aux`` declares the slot ``A_*`` that
    the right-hand side writes; ``state`` records a state of ``STATE``; ``computed`` is one the
    recorder computes (``time``, ``mach``, ``true_term:k``) or a column that Python
    derives from others declared before it (``sum:a,b``, ``diff:a,b``, ``terms:f,g,rate`` = g rate - f;
    sim/columns.py). ``rerun``: also logged in the Rerun recording as ``/signals/<column>``
    (the paper's panels are styled in hsavctl/io/recording.py)."""

    column: str | None
    unit: str
    description: str
    aux: str | None = None
    state: str | None = None
    computed: str | None = None
    group: str | None = None
    rerun: bool = False


class Layout:
    """Offsets of an ordered table of entries: fixed entries first, in order, then the blocks of
    per-run size (their offsets are found per run by :meth:`variable_offsets`)."""

    def __init__(self, entries: list[Entry] | tuple[Entry, ...], start: int = 0):
        self.entries = tuple(entries)
        self.fixed = tuple(e for e in self.entries if e.size is not None)
        self.variable = tuple(e for e in self.entries if e.size is None)
        names = [e.name for e in self.entries]
        if len(set(names)) != len(names):
            raise ValueError(f"repeated names in a declaration table: {sorted(n for n in names if names.count(n) > 1)}")
        if self.entries.index(self.variable[0]) < len(self.fixed) if self.variable else False:
            raise ValueError("a block of per-run size must follow every fixed entry")
        self.offset: dict[str, int] = {}
        o = start
        for e in self.fixed:
            assert e.size is not None  # the fixed entries: those of a size
            self.offset[e.name] = o
            o += e.size
        self.end = o  # the first index after the fixed entries

    def constants(self) -> dict[str, int]:
        """Name -> offset of every fixed entry, and ``<group>0`` -> the first index of each group."""
        out = dict(self.offset)
        out.update(group_starts([(e.group, self.offset[e.name], e.size) for e in self.fixed if e.group]))
        return out

    def variable_offsets(self, sizes: dict[str, int]) -> dict[str, int]:
        """The offsets of the per-run blocks, given their sizes."""
        out, o = {}, self.end
        for e in self.variable:
            out[e.name] = o
            o += sizes[e.name]
        return out

    def record_values(self, sizes: dict[str, int]) -> dict[str, int]:
        """The ``Sizes`` fields (:attr:`Entry.record`) of the per-run blocks, given their sizes."""
        offsets, out = self.variable_offsets(sizes), {}
        for e in self.variable:
            for field, what in e.record:
                if what == "offset":
                    out[field] = offsets[e.name]
                elif what == "offset or 0":
                    out[field] = offsets[e.name] if sizes[e.name] else 0
                elif what == "length":
                    out[field] = sizes[e.name]
                elif what.startswith("length/"):
                    out[field] = sizes[e.name] // int(what.partition("/")[2])
                else:
                    raise ValueError(f"{e.name}: unknown record value {what!r} of field {field}")
        return out

    def recorded(self, signals) -> tuple[int, ...]:
        """The indices of the entries that ``signals`` record, in the table's order."""
        wanted = {s.state for s in signals if s.state is not None and s.column is not None}
        unknown = wanted - set(self.offset)
        if unknown:
            raise ValueError(f"recorded states that the state table does not declare: {sorted(unknown)}")
        return tuple(self.offset[e.name] for e in self.fixed if e.name in wanted)


def group_starts(items) -> dict[str, int]:
    """``<group>0`` -> first index of each group of (group, index, size), checked contiguous."""
    firsts: dict[str, list[int]] = {}
    for group, index, size in items:
        if size != 1:
            raise ValueError(f"group {group}: only scalar entries form a group")
        firsts.setdefault(group, []).append(index)
    for group, idx in firsts.items():
        if idx != list(range(idx[0], idx[0] + len(idx))):
            raise ValueError(f"group {group} is not contiguous: {idx}")
    return {f"{g}0": idx[0] for g, idx in firsts.items()}


def aux_constants(signals) -> dict[str, int]:
    """``A_*`` -> slot of every auxiliary signal (in the table's order), ``<group>0`` and N_AUX."""
    slots = [s for s in signals if s.aux is not None]
    names = [s.aux for s in slots]
    if len(set(names)) != len(names):
        raise ValueError("repeated auxiliary signal names")
    out = {name: i for i, name in enumerate(names)}
    out.update(group_starts([(s.group, out[s.aux], 1) for s in slots if s.group]))
    out["N_AUX"] = len(slots)
    return out


OUTCOMES = ("ok", "diverged", "failed")


@dataclass(frozen=True)
class Status:
    """A status code that the compiled core returns: its constant's name, the code, the reason a
    result gives for it (``""`` for ``ok``), and the run's ``outcome``: ``ok``, ``diverged`` (the
    state left the envelope or became non-finite) or ``failed`` (the run did not finish)."""

    name: str
    code: int
    reason: str
    outcome: str


def status_constants(statuses) -> dict[str, int]:
    """Name -> code of every status, each name and each code once, every outcome known."""
    out = {s.name: s.code for s in statuses}
    codes = [s.code for s in statuses]
    if len(out) != len(statuses) or len(set(codes)) != len(codes):
        raise ValueError("repeated status names or codes")
    bad = [s.name for s in statuses if s.outcome not in OUTCOMES]
    if bad:
        raise ValueError(f"statuses of unknown outcome (one of {OUTCOMES}): {bad}")
    return out
