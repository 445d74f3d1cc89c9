"""The integrators around the closed-loop right-hand side: classical RK4 with a fixed step, and
the embedded 5(4) pairs (Dormand-Prince, Tsitouras) with error control and, for Tsitouras, dense
output. Piecewise-constant inputs (command steps, open-loop schedules) change only at step
boundaries: a step that would straddle an event time is split there. Nothing allocates inside
the step loop.

The smaller or larger of two numbers is written as the comparison that numba's ``min`` and ``max``
lower to (``b if b < a else a`` is ``min(a, b)``): each builtin compiles apart for each signature
on a first run. The error norm keeps ``max``: with the comparison, LLVM vectorises its
reassociated sum otherwise and the golden values change."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hsavctl.control import layout as L
from hsavctl.control.layout import E_ALPHA_MAX, E_H_MAX, E_H_MIN, E_V_MAX, E_V_MIN, N_ENVELOPE  # noqa: F401
from hsavctl.jit import compiled, options
from hsavctl.numba_cache import specialise
from hsavctl.sim.recorder import N_COLS, ROW_BLOCK, _flush, _record
from hsavctl.sim.records import Arrays, Events, LawRecord, RunStats, Settings
from hsavctl.sim.rhs import (
    N_INPUT,
    U_ELEV_DELTA,
    U_H_CMD,
    U_NOISE_IDX,
    U_THR_DELTA,
    U_V_CMD,
    closed_loop_rhs,
    rhs_of,
    variant,
)
from hsavctl.sim.tableaux import _RK54_TABLEAUX, _TSIT5_DENSE, INTEGRATOR_RK4, INTEGRATOR_TSIT5
from hsavctl.vehicle.layout import ALPHA, H, V


@compiled("strict")
def _check(y: np.ndarray, env: np.ndarray) -> int:
    # Non-finite controller states reach the plant within a step, and NaN errors make the
    # adaptive step fail; checking the plant and fixed states is enough.
    for i in range(L.N_FIXED):
        if not math.isfinite(y[i]):
            return L.NONFINITE
    if abs(y[ALPHA]) > env[E_ALPHA_MAX]:
        return L.ALPHA_OUT
    if y[H] < env[E_H_MIN] or y[H] > env[E_H_MAX]:
        return L.ALTITUDE_OUT
    if y[V] < env[E_V_MIN] or y[V] > env[E_V_MAX]:
        return L.VELOCITY_OUT
    return L.OK


@compiled("strict")
def _budget(stop: np.ndarray, max_steps: int, steps: int) -> int:
    """STOPPED when another thread set the flag ``stop[0]``, STEP_BUDGET past ``max_steps`` steps."""
    if stop[0] != 0:
        return L.STOPPED
    if max_steps > 0 and steps >= max_steps:
        return L.STEP_BUDGET
    return L.OK


@compiled("strict")
def _event_value(times: np.ndarray, values: np.ndarray, t: float, default: float) -> float:
    v = default
    for i in range(times.shape[0]):
        if times[i] <= t + 1e-9:
            v = values[i]
        else:
            break
    return v


@compiled("vector")
def _error_norm(h: float, y: np.ndarray, yn: np.ndarray, k1: np.ndarray, k2: np.ndarray, k3: np.ndarray,
                k4: np.ndarray, k5: np.ndarray, k6: np.ndarray, k7: np.ndarray, e: np.ndarray, rtol: float,
                atol: np.ndarray) -> float:
    """RMS of the embedded error estimate h sum_j e_j k_j, each component scaled by
    atol_i + rtol max(|y_i|, |yn_i|)."""
    n = y.shape[0]
    e1, e2, e3, e4, e5, e6, e7 = e[0], e[1], e[2], e[3], e[4], e[5], e[6]
    err2 = 0.0
    for j in range(n):
        d = h * (e1 * k1[j] + e2 * k2[j] + e3 * k3[j] + e4 * k4[j] + e5 * k5[j] + e6 * k6[j] + e7 * k7[j])
        r = d / (atol[j] + rtol * max(abs(y[j]), abs(yn[j])))
        err2 += r * r
    return math.sqrt(err2 / n)


@compiled("strict")
def _set_inputs(u: np.ndarray, c: np.ndarray, n: int, t: float, ev: Events) -> None:
    """The inputs at time t: trim plus the schedules' values; the noise sample of ``n``."""
    u[U_H_CMD] = c[L.H_TRIM] + _event_value(ev.h_t, ev.h_v, t, 0.0)
    u[U_V_CMD] = c[L.V_TRIM] + _event_value(ev.v_t, ev.v_v, t, 0.0)
    u[U_ELEV_DELTA] = _event_value(ev.el_t, ev.el_v, t, 0.0)
    u[U_THR_DELTA] = _event_value(ev.th_t, ev.th_v, t, 0.0)
    if n > 0:
        i = math.floor(t * c[L.NOISE_RATE] + 1e-9)
        u[U_NOISE_IDX] = i if i < n - 1 else n - 1  # min(n - 1, i)


@compiled("fma")
def _combine7(out: np.ndarray, y: np.ndarray, h: float, w: np.ndarray, k1: np.ndarray, k2: np.ndarray,
              k3: np.ndarray, k4: np.ndarray, k5: np.ndarray, k6: np.ndarray, k7: np.ndarray) -> None:
    """out = y + h sum_i w_i k_i."""
    w1, w2, w3, w4, w5, w6, w7 = w[0], w[1], w[2], w[3], w[4], w[5], w[6]
    for j in range(y.shape[0]):
        out[j] = y[j] + h * (w1 * k1[j] + w2 * k2[j] + w3 * k3[j] + w4 * k4[j] + w5 * k5[j] + w6 * k6[j]
                             + w7 * k7[j])


def simulate(law: LawRecord, settings: Settings, arrays: Arrays, out: np.ndarray, stop: np.ndarray) -> RunStats:
    """Integrate the closed loop from ``arrays.y0`` over ``settings.duration_s``, with the
    controller law whose record ``law`` is (control/laws.py: each law's type compiles apart).
    The records are in sim/records.py.

    integrator: RK4 with steps of at most ``step_s``, or an embedded 5(4) pair (Dormand-Prince or
    Tsitouras) with steps of at most ``step_s`` chosen so that the RMS of the local error, each
    component scaled by atol_i + rtol |y_i|, stays below 1.
    Steps never straddle an event time (``breaks``, sorted). RK4 and Dormand-Prince steps also end
    at every output time. With ``dense_output`` (Tsitouras only), steps cross output times and
    those rows come from the pair's continuous extension (order 4), with the algebraic signals
    evaluated there; without it, Tsitouras steps end at output times too.
    Columns of ``out`` (N_COLS x rows, so that each signal is contiguous) receive the state every
    ``output_dt_s`` (column 0 at t = 0). Event values are
    offsets from trim (altitude [ft], velocity [ft/s], elevator [rad], throttle [-]).
    Another thread sets ``stop[0]`` nonzero to stop the run at its next step; ``settings.max_steps``
    is the step budget (0: none). Returns the run's statistics and status (RunStats).
    """
    return _core(settings.integrator, settings.dense_output, law, arrays.c)(law, settings, arrays, out, stop)


_CORES: dict = {}


def _core(integrator: int, dense_output: bool, law, c: np.ndarray):
    """The compiled core of one integrator (and, for Tsitouras, with or without dense output) and
    one right-hand side (the run's law and optional parts: sim/rhs.py ``rhs_of``): ``integrator``
    and ``dense`` are constants of its body, so numba compiles (and caches) only the integrator a
    run uses, the other branches pruned before typing, and the right-hand side is bound as a
    direct call; the choices are the run's, in Python. The body is the same source for all."""
    dense = bool(dense_output) and integrator == INTEGRATOR_TSIT5
    name = variant(law, c)
    key = (int(integrator), dense, name)
    if key not in _CORES:
        _CORES[key] = _compiled_core(int(integrator), dense, name, rhs_of(law, c))
    return _CORES[key]


def _compiled_core(integrator: int, dense: bool, law_name: str, rhs):
    def simulate_core(law, settings, arrays, out, stop):
        step_s, output_dt_s, rtol, max_steps = settings.step_s, settings.output_dt_s, settings.rtol, settings.max_steps
        y0, atol, p, c, env, breaks = arrays.y0, arrays.atol, arrays.p, arrays.c, arrays.envelope, arrays.breaks
        ev = arrays.events
        sizes = law.sizes
        n = y0.shape[0]
        y = y0.copy()
        k1 = np.empty(n)
        k2 = np.empty(n)
        k3 = np.empty(n)
        k4 = np.empty(n)
        k5 = np.empty(n)
        k6 = np.empty(n)
        k7 = np.empty(n)
        yt = np.empty(n)
        yn = yt  # the new solution overwrites the last stage's input, already consumed: one array
        # less keeps the step's working set (stages, state, tolerances, centres) inside a 32 KB L1.
        n_aux = L.N_AUX + sizes.law_signals  # the law writes its signals after N_AUX
        aux = np.zeros(n_aux)
        s = np.zeros(L.N_SCRATCH)
        u = np.zeros(N_INPUT)
        n_out = out.shape[1]
        nb = breaks.shape[0]
        # The adaptive pair's coefficients as scalars (RK4 uses none of them), read at run time:
        # as constants, LLVM would fold them into the error norm's reassociated sum and round differently.
        tab = _RK54_TABLEAUX[settings.integrator - 1 if settings.integrator > 1 else 0]
        a21 = tab[1, 0]
        a31, a32 = tab[2, 0], tab[2, 1]
        a41, a42, a43 = tab[3, 0], tab[3, 1], tab[3, 2]
        a51, a52, a53, a54 = tab[4, 0], tab[4, 1], tab[4, 2], tab[4, 3]
        a61, a62, a63, a64, a65 = tab[5, 0], tab[5, 1], tab[5, 2], tab[5, 3], tab[5, 4]
        b1, b2, b3, b4, b5, b6 = tab[6, 0], tab[6, 1], tab[6, 2], tab[6, 3], tab[6, 4], tab[6, 5]
        c2, c3, c4, c5 = tab[8, 1], tab[8, 2], tab[8, 3], tab[8, 4]
        err_w = tab[7]

        # With dense output, tsit5 steps across output times and fills them from its continuous
        # extension (plus one right-hand-side evaluation per row for the algebraic signals); otherwise
        # every output time ends a step.
        bw = np.empty(7)
        yo = np.empty(n)
        ko = np.empty(n)
        auxo = np.zeros(n_aux)
        t_end = (n_out - 1) * output_dt_s

        t = 0.0
        _set_inputs(u, c, sizes.noise_n, t, ev)
        closed_loop_rhs(law, t, y, u, p, c, k1, aux, s)
        blk = np.empty((ROW_BLOCK, N_COLS + law.blocks.shape[0] + sizes.law_signals))  # recorder.py: the law's last
        rows = np.int64(0)  # not a constant: a constant row number compiles _record once more for itself
        _record(blk, out, rows, t, y, aux, sizes, law.blocks, p)
        rows += 1
        steps = 0
        rejected = 0
        nfev = 1
        sat_e = 0.0
        sat_t = 0.0
        status = _check(y, env)
        bi = 0
        k = 1  # the next output row
        fresh = True  # adaptive pair: k1 and aux hold f(y) and aux(y) for the current y and inputs
        h_first = 1e-4 if step_s > 1e-4 else step_s  # adaptive: small first step after t = 0 and every event
        h_next = h_first
        while status == L.OK and k < n_out:
            while bi < nb and breaks[bi] <= t + 1e-9:
                bi += 1
            seg_end = t_end
            if bi < nb and breaks[bi] < seg_end - 1e-9:
                seg_end = breaks[bi]
            if not dense and k * output_dt_s < seg_end - 1e-9:
                seg_end = k * output_dt_s
            u0, u1, u2, u3, u4 = u[0], u[1], u[2], u[3], u[4]
            _set_inputs(u, c, sizes.noise_n, t, ev)
            if u[0] != u0 or u[1] != u1 or u[2] != u2 or u[3] != u3 or u[4] != u4:
                fresh = False  # an event: k1 and aux of the last step no longer hold
            if integrator == INTEGRATOR_RK4:
                seg_t0 = t
                length = seg_end - seg_t0
                m = math.ceil(length / step_s - 1e-9)
                if m < 1:
                    m = 1
                h = length / m
                for i in range(m):
                    ts = seg_t0 + i * h
                    closed_loop_rhs(law, ts, y, u, p, c, k1, aux, s)
                    sat_e += h * aux[L.A_ELEV_SAT]
                    sat_t += h * aux[L.A_THR_SAT]
                    for j in range(n):
                        yt[j] = y[j] + 0.5 * h * k1[j]
                    closed_loop_rhs(law, ts + 0.5 * h, yt, u, p, c, k2, aux, s)
                    for j in range(n):
                        yt[j] = y[j] + 0.5 * h * k2[j]
                    closed_loop_rhs(law, ts + 0.5 * h, yt, u, p, c, k3, aux, s)
                    for j in range(n):
                        yt[j] = y[j] + h * k3[j]
                    closed_loop_rhs(law, ts + h, yt, u, p, c, k4, aux, s)
                    for j in range(n):
                        y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
                    steps += 1
                    nfev += 4
                    t = seg_t0 + (i + 1) * h
                    status = _check(y, env)
                    if status == L.OK:
                        status = _budget(stop, max_steps, steps)
                    if status != L.OK:
                        break
                fresh = False  # aux is from the last stage, not from f(y)
            else:
                # The 5(4) pair, first same as last: k1 = f(y) is the last stage of the previous
                # accepted step unless an event changed the inputs.
                if not fresh:
                    closed_loop_rhs(law, t, y, u, p, c, k1, aux, s)
                    nfev += 1
                sat_flag_e = aux[L.A_ELEV_SAT]
                sat_flag_t = aux[L.A_THR_SAT]
                while t < seg_end - 1e-12:
                    h = step_s if step_s < h_next else h_next
                    last = False
                    if t + h >= seg_end - 1e-12:
                        h = seg_end - t
                        last = True
                    # The stage weights times h, once per step rather than once per component.
                    ha21 = h * a21
                    ha31, ha32 = h * a31, h * a32
                    ha41, ha42, ha43 = h * a41, h * a42, h * a43
                    ha51, ha52, ha53, ha54 = h * a51, h * a52, h * a53, h * a54
                    ha61, ha62, ha63, ha64, ha65 = h * a61, h * a62, h * a63, h * a64, h * a65
                    hb1, hb2, hb3, hb4, hb5, hb6 = h * b1, h * b2, h * b3, h * b4, h * b5, h * b6
                    for j in range(n):
                        yt[j] = y[j] + ha21 * k1[j]
                    closed_loop_rhs(law, t + c2 * h, yt, u, p, c, k2, aux, s)
                    for j in range(n):
                        yt[j] = y[j] + (ha31 * k1[j] + ha32 * k2[j])
                    closed_loop_rhs(law, t + c3 * h, yt, u, p, c, k3, aux, s)
                    for j in range(n):
                        yt[j] = y[j] + (ha41 * k1[j] + ha42 * k2[j] + ha43 * k3[j])
                    closed_loop_rhs(law, t + c4 * h, yt, u, p, c, k4, aux, s)
                    for j in range(n):
                        yt[j] = y[j] + (ha51 * k1[j] + ha52 * k2[j] + ha53 * k3[j] + ha54 * k4[j])
                    closed_loop_rhs(law, t + c5 * h, yt, u, p, c, k5, aux, s)
                    for j in range(n):
                        yt[j] = y[j] + (ha61 * k1[j] + ha62 * k2[j] + ha63 * k3[j] + ha64 * k4[j] + ha65 * k5[j])
                    closed_loop_rhs(law, t + h, yt, u, p, c, k6, aux, s)
                    for j in range(n):
                        yn[j] = y[j] + (hb1 * k1[j] + hb2 * k2[j] + hb3 * k3[j] + hb4 * k4[j] + hb5 * k5[j]
                                       + hb6 * k6[j])
                    closed_loop_rhs(law, t + h, yn, u, p, c, k7, aux, s)
                    nfev += 6
                    err = _error_norm(h, y, yn, k1, k2, k3, k4, k5, k6, k7, err_w, rtol, atol)
                    if not math.isfinite(err):
                        err = 1e10
                    if err <= 1.0:
                        t_new = seg_end if last else t + h
                        sat_e += h * sat_flag_e
                        sat_t += h * sat_flag_t
                        steps += 1
                        status = _check(yn, env)
                        if status == L.OK:
                            status = _budget(stop, max_steps, steps + rejected)
                        if status == L.OK and dense:
                            # Rows inside (t, t_new) from the continuous extension; a row at t_new
                            # is the step's end state with its last stage's signals.
                            while k < n_out and k * output_dt_s <= t_new + 1e-12:
                                t_k = k * output_dt_s
                                if t_k >= t_new - 1e-12:
                                    _record(blk, out, rows, t_k, yn, aux, sizes, law.blocks, p)
                                else:
                                    th = (t_k - t) / h
                                    for i in range(7):
                                        bw[i] = th * (_TSIT5_DENSE[i, 0] + th * (_TSIT5_DENSE[i, 1] + th * (
                                            _TSIT5_DENSE[i, 2] + th * _TSIT5_DENSE[i, 3])))
                                    _combine7(yo, y, h, bw, k1, k2, k3, k4, k5, k6, k7)
                                    closed_loop_rhs(law, t_k, yo, u, p, c, ko, auxo, s)
                                    nfev += 1
                                    _record(blk, out, rows, t_k, yo, auxo, sizes, law.blocks, p)
                                rows += 1
                                k += 1
                        t = t_new
                        for j in range(n):
                            y[j] = yn[j]
                            k1[j] = k7[j]  # FSAL within a segment
                        sat_flag_e = aux[L.A_ELEV_SAT]
                        sat_flag_t = aux[L.A_THR_SAT]
                        fresh = True  # k1 = f(y) and aux = aux(y) (the k7 stage)
                        fac = 0.9 * err ** -0.2 if err > 1e-10 else 5.0
                        fac = fac if fac > 0.2 else 0.2
                        fac = fac if fac < 5.0 else 5.0
                        if not last or h >= h_next:
                            h_next = h * fac if h * fac < step_s else step_s
                        if status != L.OK:
                            break
                    else:
                        fresh = False
                        rejected += 1
                        shrink = 0.9 * err ** -0.2
                        h_next = h * (shrink if shrink > 0.2 else 0.2)
                        if h_next < 1e-12:
                            status = L.STEP_FLOOR
                            break
                        status = _budget(stop, max_steps, steps + rejected)
                        if status != L.OK:
                            break
            if status != L.OK:
                break
            t = seg_end
            if bi < nb and abs(breaks[bi] - seg_end) <= 1e-9:
                h_next = h_first  # an event is next: its transient starts small
            # Rows at t that stepping has not written (rk4, dopri5: every output time ends a step).
            while k < n_out and k * output_dt_s <= t + 1e-12:
                if not fresh:
                    closed_loop_rhs(law, t, y, u, p, c, k1, aux, s)
                    nfev += 1
                    fresh = integrator != INTEGRATOR_RK4
                _record(blk, out, rows, k * output_dt_s, y, aux, sizes, law.blocks, p)
                rows += 1
                k += 1
        if status != L.OK and rows < n_out:
            closed_loop_rhs(law, t, y, u, p, c, k1, aux, s)
            _record(blk, out, rows, t, y, aux, sizes, law.blocks, p)
            rows += 1
        _flush(blk, out, rows - rows % ROW_BLOCK, rows % ROW_BLOCK)  # the last, partial block
        if (status == L.NONFINITE or status == L.STEP_FLOOR) and (aux[L.A_LAW_FAULT] != 0.0
                                                                  or auxo[L.A_LAW_FAULT] != 0.0):
            status = L.LAW_NONFINITE  # the law's command, not the vehicle, went non-finite
        return RunStats(rows, t, steps, sat_e, sat_t, rejected, nfev, status)  # type: ignore[arg-type]  # rows: numba's int64

    return njit(**options("fma", called_from="python", nogil=True))(
        specialise(simulate_core, law_name, closed_loop_rhs=rhs))
