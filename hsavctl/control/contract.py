"""The contract between the compiled core and a controller law: the record every law carries
(:class:`LawRecord`) and its integer sizes and offsets of the per-run blocks (``Sizes``, built at
import from the blocks' ``record`` in hsavctl/declarations.py). Every law's record is built by
control/plugin.py; the simulator (sim/) reads it."""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, NamedTuple, Protocol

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
        ext: int
        law_y: int
        law_n: int
        law_signals: int
else:
    Sizes = _sizes_record()


class LawRecord(Protocol):
    """What the record of every law (a NamedTuple per law: control/plugin.py ``record``) has: the
    per-run blocks' sizes and offsets, its parameters ``k``, the nominal trim and its states'
    blocks (offset in the law's states, size: the recorder's columns)."""

    @property
    def sizes(self) -> Sizes: ...

    @property
    def k(self) -> Any: ...

    @property
    def trim(self) -> Any: ...

    @property
    def blocks(self) -> np.ndarray: ...
