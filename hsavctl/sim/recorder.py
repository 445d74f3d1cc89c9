"""The output recorder: one row per output time (time, the recorded states, the auxiliary signals,
Mach, the plant's f1/g1, 1/g1, f3/g3 and 1/g3, then the law's own states and signals), gathered in
row blocks and written column-major."""

from __future__ import annotations

import math

import numpy as np

from hsavctl.control import layout as L
from hsavctl.declarations import SIGNALS
from hsavctl.jit import compiled
from hsavctl.sim.records import Sizes
from hsavctl.vehicle.layout import ALPHA, BETA, GAMMA, H, Q, V
from hsavctl.vehicle.model import speed_of_sound, strict_feedback_terms

# Output row: time, the recorded states (in the state's order), the recorded auxiliary signals
# (in their slots' order), Mach, the plant's four strict-feedback terms: what declarations.SIGNALS
# records; then the law's columns (hsavctl/law.py: one per state, a block's norm, then its
# signals). The command filters' higher derivatives and the delay and actuator states are not
# recorded (at 600 s and 1 kHz each row costs 4.8 MB).
OUT_STATE = L.STATE.recorded(SIGNALS)
OUT_AUX = tuple(L.__dict__[sg.aux] for sg in SIGNALS if sg.aux is not None and sg.column is not None)
COL_TIME = 0
COL_STATE = 1  # row COL_STATE + r holds state OUT_STATE[r]
COL_AUX = COL_STATE + len(OUT_STATE)  # row COL_AUX + r holds auxiliary signal OUT_AUX[r]
COL_MACH = COL_AUX + len(OUT_AUX)
COL_TRUE = COL_MACH + 1  # the simulated plant's f1/g1, 1/g1, f3/g3, 1/g3 at the state (declarations "true_term")
N_COLS = COL_TRUE + 4

ROW_BLOCK = 32  # rows gathered row by row before they go to the column-major output together


@compiled("fma")
def _record(blk: np.ndarray, out: np.ndarray, i: int, t: float, y: np.ndarray, aux: np.ndarray, sizes: Sizes,
            blocks: np.ndarray, p: np.ndarray) -> None:
    """Output row ``i``, written into the row-major block ``blk`` (ROW_BLOCK x (N_COLS + the law's
    columns)), which is copied into ``out`` (columns x rows) when full: writing each row straight
    into 41 columns touches 41 memory streams per row, more than the prefetchers follow once
    ``out`` outgrows the cache (0.8 us a row at 600 s, 100 Hz). The law's states are recorded by
    its ``blocks`` (control/plugin.py, the law record's): a state's value, or a block's Euclidean
    norm (the network weights'; reassociation lets their sums vectorise: a sequential sum of 288
    squares is bound by the adder's latency, 0.2 us a row). It takes the record's parts, not the
    record: its compiled code, cached on its own, is the same for every law (numba's cache index
    names its argument types, and a law's record type exists only once that law is loaded)."""
    row = blk[i % ROW_BLOCK]
    row[COL_TIME] = t
    for r in range(len(OUT_STATE)):
        row[COL_STATE + r] = y[OUT_STATE[r]]
    for r in range(len(OUT_AUX)):
        row[COL_AUX + r] = aux[OUT_AUX[r]]
    row[COL_MACH] = y[V] / speed_of_sound(y[H], p)
    terms = row[COL_TRUE:COL_TRUE + 4]
    strict_feedback_terms(y[GAMMA], y[GAMMA] + y[ALPHA], y[Q], y[V], y[H], y[BETA], p, terms)
    f1, g1, f3, g3 = terms[0], terms[1], terms[2], terms[3]
    terms[0] = f1 / g1
    terms[1] = 1.0 / g1
    terms[2] = f3 / g3
    terms[3] = 1.0 / g3
    o = sizes.law_y  # the law's states, then its signals, after the N_COLS columns
    nb = blocks.shape[0]
    for r in range(nb):
        a = o + blocks[r, 0]
        m = blocks[r, 1]
        if m == 1:
            row[N_COLS + r] = y[a]
        else:
            acc = 0.0
            for j in range(a, a + m):
                acc += y[j] * y[j]
            row[N_COLS + r] = math.sqrt(acc)
    for r in range(sizes.law_signals):
        row[N_COLS + nb + r] = aux[L.N_AUX + r]
    if i % ROW_BLOCK == ROW_BLOCK - 1:
        first = i + 1 - ROW_BLOCK
        _flush(blk, out, first, i + 1 - first)  # m not a literal: one _flush for both callers


@compiled("strict")
def _flush(blk: np.ndarray, out: np.ndarray, first: int, m: int) -> None:
    """Copy the block's first ``m`` rows into ``out`` as rows ``first`` ... ``first + m - 1``."""
    for col in range(blk.shape[1]):
        dst = out[col]
        for r in range(m):
            dst[first + r] = blk[r, col]
