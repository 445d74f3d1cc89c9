"""The time-series columns: names (with units), units and one-line descriptions, and the mapping
from the core's output rows to them, all derived from ``SIGNALS`` in hsavctl/declarations.py,
then the law's own (hsavctl/law.py). The single source for Parquet, Rerun and reports."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from hsavctl.control import layout as L
from hsavctl.declarations import SIGNALS
from hsavctl.declare import Signal
from hsavctl.sim import core

# name: (unit, description), in the Parquet file's order: every run's, then the columns derived
# from a law's (present in the runs of the laws that record their sources).
COLUMNS: dict[str, tuple[str, str]] = {sg.column: (sg.unit, sg.description) for sg in SIGNALS if sg.column}


def _source(sg: Signal) -> int | tuple[str, ...]:
    """The output row of a recorded signal, or (kind, the columns) of one Python derives."""
    if sg.state is not None:
        return core.COL_STATE + core.OUT_STATE.index(L.STATE.offset[sg.state])
    if sg.aux is not None:
        return core.COL_AUX + core.OUT_AUX.index(getattr(L, sg.aux))
    if sg.computed is None:
        raise ValueError(f"{sg.column}: a recorded signal needs aux, state or computed")
    kind, _, arg = sg.computed.partition(":")
    if kind in _DERIVED:
        return (kind, *arg.split(","))
    rows = {"time": core.COL_TIME, "mach": core.COL_MACH}
    if kind in rows:
        return rows[kind]
    if kind != "true_term":
        raise ValueError(f"{sg.column}: unknown computed signal {sg.computed!r}")
    return core.COL_TRUE + int(arg)


# Columns Python derives from others (declarations.SIGNALS ``computed="<kind>:a,b[,c]"``).
_DERIVED: dict[str, Callable[..., np.ndarray]] = {
    "sum": lambda a, b: a + b,
    "diff": lambda a, b: a - b,
    "terms": lambda f, g, rate: g * rate - f,  # -f + g * rate: a DSC step's part made of its two terms
}


_SOURCE = {sg.column: _source(sg) for sg in SIGNALS if sg.column}


def name_columns(rows: np.ndarray, law_columns: tuple[str, ...]) -> dict[str, np.ndarray]:
    """The named columns of the core's output (N_COLS x rows, then the law's own columns
    ``law_columns``; each a contiguous float64 view), and the columns derived from them: a derived
    column is present where its sources are (the DSC's terms judged: the DSC kinds' runs)."""
    cols = {name: rows[idx] for name, idx in _SOURCE.items() if isinstance(idx, int)}  # views: no copy
    cols.update((name, rows[core.N_COLS + i]) for i, name in enumerate(law_columns))
    for name, idx in _SOURCE.items():  # in declaration order: a derived column follows its sources
        if not isinstance(idx, int) and all(a in cols for a in idx[1:]):
            cols[name] = _DERIVED[idx[0]](*(cols[a] for a in idx[1:]))
    out = {name: cols[name] for name in COLUMNS if name in cols}  # hsavctl's, then the law's
    out.update((name, cols[name]) for name in law_columns)
    return out
