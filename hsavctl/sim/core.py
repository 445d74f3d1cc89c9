"""The compiled simulation core: the closed-loop right-hand side and a fixed-step RK4 loop.

Everything here works on flat float64 arrays laid out by :mod:`hsavctl.vehicle.layout` and
:mod:`hsavctl.control.layout`; nothing allocates inside the step loop. Piecewise-constant inputs
(command steps, open-loop schedules) change only at step boundaries: a step that would straddle
an event time is split there, so RK4 never integrates across a discontinuity.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hsavctl.control import layout as L
from hsavctl.control.dsc_nn import dsc_nn_elevator, pi_throttle, saturate
from hsavctl.vehicle.layout import ALPHA, BETA, GAMMA, H, N_PLANT, V
from hsavctl.vehicle.model import plant_derivatives

# Input vector u: the piecewise-constant commands of the current step.
U_H_CMD = 0  # altitude command [ft]
U_V_CMD = 1  # velocity command [ft/s]
U_ELEV_DELTA = 2  # open-loop elevator change from trim [rad]
U_THR_DELTA = 3  # open-loop throttle change from trim [-]
N_INPUT = 4

# Envelope vector: divergence limits.
E_ALPHA_MAX = 0  # |alpha| limit [rad]
E_H_MIN = 1
E_H_MAX = 2
E_V_MIN = 3
E_V_MAX = 4
N_ENVELOPE = 5

# Output row: time, the fixed part of the state, the auxiliary signals, four weight norms.
COL_TIME = 0
COL_STATE = 1
COL_AUX = COL_STATE + L.N_FIXED
COL_WNORM = COL_AUX + L.N_AUX
N_COLS = COL_WNORM + 4


@njit(cache=True)
def command_filter(y: np.ndarray, i0: int, u: float, wn: float, zeta: float, dy: np.ndarray) -> None:
    """Third-order filter wn^3 / ((s + wn)(s^2 + 2 zeta wn s + wn^2)) on states y[i0:i0+3]."""
    a = (1.0 + 2.0 * zeta) * wn
    dy[i0] = y[i0 + 1]
    dy[i0 + 1] = y[i0 + 2]
    dy[i0 + 2] = wn * wn * wn * (u - y[i0]) - a * wn * y[i0 + 1] - a * y[i0 + 2]


@njit(cache=True)
def closed_loop_rhs(kind: int, y: np.ndarray, u: np.ndarray, p: np.ndarray, c: np.ndarray,
                    c_gf1: np.ndarray, c_g1: np.ndarray, c_gf3: np.ndarray, c_g3: np.ndarray,
                    dy: np.ndarray, aux: np.ndarray, xi: np.ndarray, s: np.ndarray) -> None:
    """dy = f(y) for the whole closed loop; the algebraic signals go to ``aux``."""
    n = y.shape[0]
    for i in range(N_PLANT, n):
        dy[i] = 0.0
    command_filter(y, L.H_REF, u[U_H_CMD], c[L.FILTER_WN], c[L.FILTER_ZETA], dy)
    command_filter(y, L.V_REF, u[U_V_CMD], c[L.FILTER_WN], c[L.FILTER_ZETA], dy)
    aux[L.A_H_CMD] = u[U_H_CMD]
    aux[L.A_V_CMD] = u[U_V_CMD]

    if kind == L.KIND_DSC_NN:
        elev_cmd = dsc_nn_elevator(y, c, c_gf1, c_g1, c_gf3, c_g3, dy, aux, xi, s)
        thr_cmd = pi_throttle(y, c, dy, aux)
    else:  # open loop: trim plus the scheduled changes
        elev_cmd = c[L.ELEV_TRIM] + u[U_ELEV_DELTA]
        thr_cmd = c[L.THR_TRIM] + u[U_THR_DELTA]
        aux[L.A_V_ERR] = y[L.V_REF] - y[V]

    elev = saturate(elev_cmd, c[L.ELEV_MIN], c[L.ELEV_MAX])
    thr = saturate(thr_cmd, c[L.THR_MIN], c[L.THR_MAX])
    aux[L.A_ELEV] = elev
    aux[L.A_ELEV_CMD] = elev_cmd
    aux[L.A_THR_CMD] = thr
    aux[L.A_THR_CMD_RAW] = thr_cmd
    aux[L.A_ELEV_SAT] = 1.0 if elev != elev_cmd else 0.0
    aux[L.A_THR_SAT] = 1.0 if thr != thr_cmd else 0.0
    plant_derivatives(y, elev, thr, p, dy)


@njit(cache=True)
def _record(row: np.ndarray, t: float, y: np.ndarray, aux: np.ndarray, c: np.ndarray) -> None:
    row[COL_TIME] = t
    for i in range(L.N_FIXED):
        row[COL_STATE + i] = y[i]
    for i in range(L.N_AUX):
        row[COL_AUX + i] = aux[i]
    o = L.N_FIXED
    for k in range(4):
        nk = int(c[L.N_GF1 + k])
        acc = 0.0
        for j in range(o, o + nk):
            acc += y[j] * y[j]
        row[COL_WNORM + k] = math.sqrt(acc)
        o += nk


@njit(cache=True)
def _check(y: np.ndarray, env: np.ndarray) -> int:
    for i in range(y.shape[0]):
        if not math.isfinite(y[i]):
            return L.NONFINITE
    if abs(y[ALPHA]) > env[E_ALPHA_MAX]:
        return L.ALPHA_OUT
    if y[H] < env[E_H_MIN] or y[H] > env[E_H_MAX]:
        return L.ALTITUDE_OUT
    if y[V] < env[E_V_MIN] or y[V] > env[E_V_MAX]:
        return L.VELOCITY_OUT
    return L.OK


@njit(cache=True)
def _event_value(times: np.ndarray, values: np.ndarray, t: float, default: float) -> float:
    v = default
    for i in range(times.shape[0]):
        if times[i] <= t + 1e-9:
            v = values[i]
        else:
            break
    return v


@njit(cache=True)
def simulate(kind: int, y0: np.ndarray, duration_s: float, step_s: float, output_dt_s: float,
             p: np.ndarray, c: np.ndarray,
             c_gf1: np.ndarray, c_g1: np.ndarray, c_gf3: np.ndarray, c_g3: np.ndarray,
             h_evt_t: np.ndarray, h_evt_v: np.ndarray, v_evt_t: np.ndarray, v_evt_v: np.ndarray,
             el_evt_t: np.ndarray, el_evt_v: np.ndarray, th_evt_t: np.ndarray, th_evt_v: np.ndarray,
             breaks: np.ndarray, env: np.ndarray, out: np.ndarray, stats: np.ndarray) -> int:
    """Integrate the closed loop from y0 over ``duration_s`` with RK4 steps of at most ``step_s``.

    Rows of ``out`` receive the state every ``output_dt_s`` (row 0 at t = 0). Event values are
    offsets from trim (altitude [ft], velocity [ft/s], elevator [rad], throttle [-]); ``breaks``
    is the sorted union of event times. ``stats`` receives [rows written, stop time [s],
    steps taken, elevator saturated [s], throttle saturated [s]]. Returns the status code.
    """
    n = y0.shape[0]
    y = y0.copy()
    k1 = np.empty(n)
    k2 = np.empty(n)
    k3 = np.empty(n)
    k4 = np.empty(n)
    yt = np.empty(n)
    aux = np.zeros(L.N_AUX)
    xi = np.empty(int(c[L.N_GF1] + c[L.N_G1] + c[L.N_GF3] + c[L.N_G3]) + 1)
    s = np.zeros(3)
    u = np.zeros(N_INPUT)
    n_out = out.shape[0]
    nb = breaks.shape[0]

    t = 0.0
    u[U_H_CMD] = c[L.H_TRIM] + _event_value(h_evt_t, h_evt_v, t, 0.0)
    u[U_V_CMD] = c[L.V_TRIM] + _event_value(v_evt_t, v_evt_v, t, 0.0)
    u[U_ELEV_DELTA] = _event_value(el_evt_t, el_evt_v, t, 0.0)
    u[U_THR_DELTA] = _event_value(th_evt_t, th_evt_v, t, 0.0)
    closed_loop_rhs(kind, y, u, p, c, c_gf1, c_g1, c_gf3, c_g3, k1, aux, xi, s)
    _record(out[0], t, y, aux, c)
    rows = 1
    steps = 0
    sat_e = 0.0
    sat_t = 0.0
    status = _check(y, env)
    bi = 0
    k = 1
    while status == L.OK and k < n_out:
        t_target = k * output_dt_s
        while t < t_target - 1e-12:
            while bi < nb and breaks[bi] <= t + 1e-9:
                bi += 1
            seg_end = t_target
            if bi < nb and breaks[bi] < seg_end - 1e-9:
                seg_end = breaks[bi]
            u[U_H_CMD] = c[L.H_TRIM] + _event_value(h_evt_t, h_evt_v, t, 0.0)
            u[U_V_CMD] = c[L.V_TRIM] + _event_value(v_evt_t, v_evt_v, t, 0.0)
            u[U_ELEV_DELTA] = _event_value(el_evt_t, el_evt_v, t, 0.0)
            u[U_THR_DELTA] = _event_value(th_evt_t, th_evt_v, t, 0.0)
            seg_t0 = t
            length = seg_end - seg_t0
            m = int(math.ceil(length / step_s - 1e-9))
            if m < 1:
                m = 1
            h = length / m
            for i in range(m):
                closed_loop_rhs(kind, y, u, p, c, c_gf1, c_g1, c_gf3, c_g3, k1, aux, xi, s)
                sat_e += h * aux[L.A_ELEV_SAT]
                sat_t += h * aux[L.A_THR_SAT]
                for j in range(n):
                    yt[j] = y[j] + 0.5 * h * k1[j]
                closed_loop_rhs(kind, yt, u, p, c, c_gf1, c_g1, c_gf3, c_g3, k2, aux, xi, s)
                for j in range(n):
                    yt[j] = y[j] + 0.5 * h * k2[j]
                closed_loop_rhs(kind, yt, u, p, c, c_gf1, c_g1, c_gf3, c_g3, k3, aux, xi, s)
                for j in range(n):
                    yt[j] = y[j] + h * k3[j]
                closed_loop_rhs(kind, yt, u, p, c, c_gf1, c_g1, c_gf3, c_g3, k4, aux, xi, s)
                for j in range(n):
                    y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
                steps += 1
                t = seg_t0 + (i + 1) * h
                status = _check(y, env)
                if status != L.OK:
                    break
            if status != L.OK:
                break
            t = seg_end
        if status != L.OK:
            if rows < n_out:
                closed_loop_rhs(kind, y, u, p, c, c_gf1, c_g1, c_gf3, c_g3, k1, aux, xi, s)
                _record(out[rows], t, y, aux, c)
                rows += 1
            break
        closed_loop_rhs(kind, y, u, p, c, c_gf1, c_g1, c_gf3, c_g3, k1, aux, xi, s)
        _record(out[rows], t_target, y, aux, c)
        rows += 1
        k += 1
    stats[0] = rows
    stats[1] = t
    stats[2] = steps
    stats[3] = sat_e
    stats[4] = sat_t
    return status
