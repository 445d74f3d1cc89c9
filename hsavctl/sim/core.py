"""The compiled simulation core: the closed-loop right-hand side, and the integrators (adaptive
Tsitouras or Dormand-Prince 5(4) pairs, fixed-step RK4) around it.

Everything here works on flat float64 arrays laid out by :mod:`hsavctl.vehicle.layout` and
:mod:`hsavctl.control.layout`; nothing allocates inside the step loop. Piecewise-constant inputs
(command steps, open-loop schedules) change only at step boundaries: a step that would straddle
an event time is split there, so no step integrates across a discontinuity.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hsavctl.control import layout as L
from hsavctl.control.dsc_nn import backstepping_elevator, dsc_elevator, linear_controls, pi_throttle, saturate
from hsavctl.vehicle.layout import ALPHA, BETA, BETA_DOT, GAMMA, H, Q, V
from hsavctl.vehicle.model import plant_derivatives, speed_of_sound

# Input vector u: the piecewise-constant commands of the current step.
U_H_CMD = 0  # altitude command [ft]
U_V_CMD = 1  # velocity command [ft/s]
U_ELEV_DELTA = 2  # open-loop elevator change from trim [rad]
U_THR_DELTA = 3  # open-loop throttle change from trim [-]
U_NOISE_IDX = 4  # index of the current sensor-noise sample
N_INPUT = 5

MEAS_STATE = (V, GAMMA, H, ALPHA, Q)  # plant states the controller measures

# Envelope vector: divergence limits.
E_ALPHA_MAX = 0  # |alpha| limit [rad]
E_H_MIN = 1
E_H_MAX = 2
E_V_MIN = 3
E_V_MAX = 4
N_ENVELOPE = 5

# Output row: time, the recorded part of the state, the auxiliary signals, four weight norms,
# Mach. The command filters' higher derivatives and the delay and actuator states are not
# recorded (at 600 s and 1 kHz each row costs 4.8 MB).
OUT_STATE = (V, GAMMA, H, ALPHA, Q, BETA, BETA_DOT, L.H_REF, L.H_REF_D1, L.V_REF, L.Z2, L.Z3, L.V_INT, L.H_INT)
COL_TIME = 0
COL_STATE = 1  # row COL_STATE + r holds state OUT_STATE[r]
COL_AUX = COL_STATE + len(OUT_STATE)
COL_WNORM = COL_AUX + L.N_AUX
COL_MACH = COL_WNORM + 4
N_COLS = COL_MACH + 1


@njit(cache=True, inline="always", error_model="numpy")
def command_filter(y: np.ndarray, i0: int, u: float, wn: float, zeta: float, dy: np.ndarray) -> None:
    """Third-order filter wn^3 / ((s + wn)(s^2 + 2 zeta wn s + wn^2)) on states y[i0:i0+3]."""
    a = (1.0 + 2.0 * zeta) * wn
    dy[i0] = y[i0 + 1]
    dy[i0 + 1] = y[i0 + 2]
    dy[i0 + 2] = wn * wn * wn * (u - y[i0]) - a * wn * y[i0 + 1] - a * y[i0 + 2]


@njit(cache=True, inline="always", error_model="numpy")
def profile_value(c: np.ndarray, o: int, t: float) -> float:
    """The command profile block at c[o:] at time t: a piecewise-linear table (0 before its first
    point, held after its last) plus sinusoids amplitude sin(omega (t - t_start) + phase) on
    [t_start, t_end)."""
    n = int(c[o])
    v = 0.0
    if n > 0:
        t0 = o + 1
        v0 = o + 1 + n
        if t >= c[t0]:
            if t >= c[t0 + n - 1]:
                v = c[v0 + n - 1]
            else:
                lo = 0
                hi = n - 1
                while hi - lo > 1:
                    mid = (lo + hi) // 2
                    if c[t0 + mid] <= t:
                        lo = mid
                    else:
                        hi = mid
                ta = c[t0 + lo]
                tb = c[t0 + hi]
                v = c[v0 + lo] + (c[v0 + hi] - c[v0 + lo]) * (t - ta) / (tb - ta)
    o2 = o + 1 + 2 * n
    m = int(c[o2])
    for k in range(m):
        b = o2 + 1 + 5 * k
        if c[b] <= t < c[b + 1]:
            v += c[b + 2] * math.sin(c[b + 3] * (t - c[b]) + c[b + 4])
    return v


@njit(cache=True, fastmath={"reassoc", "contract", "nsz"}, error_model="numpy")
def closed_loop_rhs(kind: int, t: float, y: np.ndarray, u: np.ndarray, p: np.ndarray, c: np.ndarray,
                    c_gf1: np.ndarray, c_g1: np.ndarray, c_gf3: np.ndarray, c_g3: np.ndarray,
                    dy: np.ndarray, aux: np.ndarray, s: np.ndarray) -> None:
    """dy = f(t, y) for the whole closed loop; the algebraic signals go to ``aux``.

    Compiled with reassociation so that the DSC (networks included) is inlined here with its
    loops still vectorised (3-4 % of the core's time, in interleaved runs); the plant is a call
    of its own and keeps strict IEEE arithmetic, the same as trim's."""
    dy[L.Z2] = 0.0
    dy[L.Z3] = 0.0
    dy[L.V_INT] = 0.0
    dy[L.H_INT] = 0.0
    h_cmd = u[U_H_CMD] + profile_value(c, int(c[L.PROF_H]), t)
    v_cmd = u[U_V_CMD] + profile_value(c, int(c[L.PROF_V]), t)
    command_filter(y, L.H_REF, h_cmd, c[L.FILTER_WN], c[L.FILTER_ZETA], dy)
    command_filter(y, L.V_REF, v_cmd, c[L.FILTER_WN], c[L.FILTER_ZETA], dy)
    aux[L.A_H_CMD] = h_cmd
    aux[L.A_V_CMD] = v_cmd

    # Measurements: the controller sees delayed, noisy plant states. They are written over the
    # plant part of y for the controller's call and restored bit for bit afterwards.
    delay = c[L.DELAY_S]
    n_noise = int(c[L.NOISE_N])
    for ch in range(L.N_MEAS):
        dy[L.DELAY0 + ch] = 0.0
    sensed = delay > 0.0 or n_noise > 0
    if sensed:
        k = int(u[U_NOISE_IDX])
        for ch in range(L.N_MEAS):
            i = MEAS_STATE[ch]
            true = y[i]
            m = true
            if delay > 0.0:  # e^{-s T} ~ (1 - sT/2) / (1 + sT/2) = -1 + 2 / (1 + sT/2)
                w = y[L.DELAY0 + ch]
                dy[L.DELAY0 + ch] = 2.0 / delay * (true - w)
                m = 2.0 * w - true
            if n_noise > 0:
                m += c[int(c[L.NOISE_OFF]) + k * L.N_MEAS + ch]
            s[8 + ch] = true
            y[i] = m
            aux[L.A_MEAS0 + ch] = m
    else:
        for ch in range(L.N_MEAS):
            aux[L.A_MEAS0 + ch] = y[MEAS_STATE[ch]]

    if kind == L.KIND_DSC_NN or kind == L.KIND_DSC_NOMINAL:
        elev_cmd = dsc_elevator(kind == L.KIND_DSC_NN, y, c, c_gf1, c_g1, c_gf3, c_g3, dy, aux, s)
        thr_cmd = pi_throttle(y, c, dy, aux)
    elif kind == L.KIND_LINEAR:
        elev_cmd, thr_cmd = linear_controls(y, c, dy, aux)
    elif kind == L.KIND_BACKSTEPPING:
        elev_cmd = backstepping_elevator(y, c, h_cmd, v_cmd, aux)
        thr_cmd = pi_throttle(y, c, dy, aux)
    else:  # open loop: trim plus the scheduled changes
        elev_cmd = c[L.ELEV_TRIM] + u[U_ELEV_DELTA]
        thr_cmd = c[L.THR_TRIM] + u[U_THR_DELTA]
        aux[L.A_V_ERR] = y[L.V_REF] - y[V]

    if sensed:
        for ch in range(L.N_MEAS):
            y[MEAS_STATE[ch]] = s[8 + ch]

    elev = saturate(elev_cmd, c[L.ELEV_MIN], c[L.ELEV_MAX])
    thr = saturate(thr_cmd, c[L.THR_MIN], c[L.THR_MAX])
    dy[L.ELEV_ACT] = 0.0
    dy[L.THR_ACT] = 0.0
    if c[L.ELEV_RATE_MAX] > 0.0:  # a rate-limited actuator following the saturated command
        dy[L.ELEV_ACT] = saturate((elev - y[L.ELEV_ACT]) / c[L.ACT_TAU], -c[L.ELEV_RATE_MAX], c[L.ELEV_RATE_MAX])
        elev = y[L.ELEV_ACT]
    if c[L.THR_RATE_MAX] > 0.0:
        dy[L.THR_ACT] = saturate((thr - y[L.THR_ACT]) / c[L.ACT_TAU], -c[L.THR_RATE_MAX], c[L.THR_RATE_MAX])
        thr = y[L.THR_ACT]
    aux[L.A_ELEV] = elev
    aux[L.A_ELEV_CMD] = elev_cmd
    aux[L.A_THR_CMD] = thr
    aux[L.A_THR_CMD_RAW] = thr_cmd
    aux[L.A_ELEV_SAT] = 1.0 if (elev_cmd < c[L.ELEV_MIN] or elev_cmd > c[L.ELEV_MAX]) else 0.0
    aux[L.A_THR_SAT] = 1.0 if (thr_cmd < c[L.THR_MIN] or thr_cmd > c[L.THR_MAX]) else 0.0
    plant_derivatives(y, elev, thr, p, dy)


ROW_BLOCK = 32  # rows gathered row by row before they go to the column-major output together


@njit(cache=True, fastmath={"reassoc", "contract", "nsz"}, error_model="numpy")
def _record(blk: np.ndarray, out: np.ndarray, i: int, t: float, y: np.ndarray, aux: np.ndarray, c: np.ndarray,
            p: np.ndarray) -> None:
    """Output row ``i``, written into the row-major block ``blk`` (ROW_BLOCK x N_COLS), which is
    copied into ``out`` (N_COLS x rows) when full: writing each row straight into 41 columns
    touches 41 memory streams per row, more than the prefetchers follow once ``out`` outgrows
    the cache (0.8 us a row at 600 s, 100 Hz). Reassociation lets the weight norms' sums
    vectorise (a sequential sum of 288 squares is bound by the adder's latency: 0.2 us a row)."""
    row = blk[i % ROW_BLOCK]
    row[COL_TIME] = t
    for r in range(len(OUT_STATE)):
        row[COL_STATE + r] = y[OUT_STATE[r]]
    for j in range(L.N_AUX):
        row[COL_AUX + j] = aux[j]
    o = L.N_FIXED
    for k in range(4):
        nk = int(c[L.N_GF1 + k])
        acc = 0.0
        for j in range(o, o + nk):
            acc += y[j] * y[j]
        row[COL_WNORM + k] = math.sqrt(acc)
        o += nk
    row[COL_MACH] = y[V] / speed_of_sound(y[H], p)
    if i % ROW_BLOCK == ROW_BLOCK - 1:
        _flush(blk, out, i + 1 - ROW_BLOCK, ROW_BLOCK)


@njit(cache=True, error_model="numpy")
def _flush(blk: np.ndarray, out: np.ndarray, first: int, m: int) -> None:
    """Copy the block's first ``m`` rows into ``out`` as rows ``first`` ... ``first + m - 1``."""
    for col in range(N_COLS):
        dst = out[col]
        for r in range(m):
            dst[first + r] = blk[r, col]


@njit(cache=True, error_model="numpy")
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


@njit(cache=True, error_model="numpy")
def _event_value(times: np.ndarray, values: np.ndarray, t: float, default: float) -> float:
    v = default
    for i in range(times.shape[0]):
        if times[i] <= t + 1e-9:
            v = values[i]
        else:
            break
    return v


INTEGRATOR_RK4 = 0  # classical RK4, fixed step
INTEGRATOR_DOPRI5 = 1  # Dormand-Prince 5(4), adaptive step with error control
INTEGRATOR_TSIT5 = 2  # Tsitouras 5(4), adaptive step with error control


def _embedded_rk54(a_rows: list[list[float]], e: list[float]) -> np.ndarray:
    """A 7-stage first-same-as-last 5(4) pair as one (9, 7) array: rows 0-6 the stage
    coefficients a_ij (row 6 = the weights b_j, FSAL), row 7 the error weights e_j (b_j minus
    the embedded weights), row 8 the nodes c_i = sum_j a_ij."""
    t = np.zeros((9, 7))
    for i, row in enumerate(a_rows):
        t[i + 1, : len(row)] = row
    t[7] = e
    t[8] = t[:7].sum(axis=1)
    return t


# Dormand-Prince 5(4) (Hairer, Norsett & Wanner, Solving ODEs I, table 5.2).
_DOPRI5 = _embedded_rk54(
    [[1.0 / 5.0],
     [3.0 / 40.0, 9.0 / 40.0],
     [44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0],
     [19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0],
     [9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0],
     [35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0]],
    [71.0 / 57600.0, 0.0, -71.0 / 16695.0, 71.0 / 1920.0, -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0])


def _tsit5() -> np.ndarray:
    """Tsitouras 5(4) (Ch. Tsitouras, "Runge-Kutta pairs of order 5(4) satisfying only the first
    column simplifying assumption", Comput. Math. Appl. 62 (2011) 770-775, table 1). The paper
    gives a_ij for j >= 2; a_i1 follows from c_i = sum_j a_ij."""
    c = [0.161, 0.327, 0.9, 0.9800255409045097, 1.0]
    rows = [[0.0],
            [0.0, 0.3354806554923570],
            [0.0, -6.359448489975075, 4.362295432869581],
            [0.0, -11.74888356406283, 7.495539342889836, -0.09249506636175525],
            [0.0, -12.92096931784711, 8.159367898576159, -0.07158497328140100, -0.02826905039406838],
            [0.09646076681806523, 0.01, 0.4798896504144996, 1.379008574103742, -3.290069515436081,
             2.324710524099774]]
    for row, ci in zip(rows, c):
        row[0] = ci - sum(row[1:])
    e = [-0.00178001105222577714, -0.0008164344596567469, 0.007880878010261995, -0.1447110071732629,
         0.5823571654525552, -0.45808210592918697, 1.0 / 66.0]
    return _embedded_rk54(rows, e)


_TSIT5 = _tsit5()

# Tsitouras' continuous extension (same paper): y(t + theta h) = y + h sum_i b_i(theta) k_i with
# b_i(theta) = r_i1 theta + r_i2 theta^2 + r_i3 theta^3 + r_i4 theta^4, of order 4, using the seven
# stages the step has computed anyway; b_i(1) = b_i. Row i holds r_i1..r_i4.
_TSIT5_DENSE = np.array([
    [1.0, -2.763706197274826, 2.9132554618219126, -1.0530884977290216],
    [0.0, 0.13169999999999998, -0.2234, 0.1017],
    [0.0, 3.9302962368947516, -5.941033872131505, 2.490627285651253],
    [0.0, -12.411077166933676, 30.33818863028232, -16.548102889244902],
    [0.0, 37.50931341651104, -88.1789048947664, 47.37952196281928],
    [0.0, -27.896526289197286, 65.09189467479366, -34.87065786149661],
    [0.0, 1.5, -4.0, 2.5]])
# Indexed by integrator - 1 in the core.
_RK54_TABLEAUX = np.stack([_DOPRI5, _TSIT5])


@njit(cache=True, fastmath={"reassoc", "contract", "nsz"}, error_model="numpy")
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


@njit(cache=True, error_model="numpy")
def _set_inputs(u: np.ndarray, c: np.ndarray, t: float, h_evt_t, h_evt_v, v_evt_t, v_evt_v,
                el_evt_t, el_evt_v, th_evt_t, th_evt_v) -> None:
    u[U_H_CMD] = c[L.H_TRIM] + _event_value(h_evt_t, h_evt_v, t, 0.0)
    u[U_V_CMD] = c[L.V_TRIM] + _event_value(v_evt_t, v_evt_v, t, 0.0)
    u[U_ELEV_DELTA] = _event_value(el_evt_t, el_evt_v, t, 0.0)
    u[U_THR_DELTA] = _event_value(th_evt_t, th_evt_v, t, 0.0)
    n = int(c[L.NOISE_N])
    if n > 0:
        u[U_NOISE_IDX] = min(n - 1, int(math.floor(t * c[L.NOISE_RATE] + 1e-9)))


@njit(cache=True, fastmath={"contract"}, error_model="numpy")
def _combine7(out: np.ndarray, y: np.ndarray, h: float, w: np.ndarray, k1: np.ndarray, k2: np.ndarray,
              k3: np.ndarray, k4: np.ndarray, k5: np.ndarray, k6: np.ndarray, k7: np.ndarray) -> None:
    """out = y + h sum_i w_i k_i."""
    w1, w2, w3, w4, w5, w6, w7 = w[0], w[1], w[2], w[3], w[4], w[5], w[6]
    for j in range(y.shape[0]):
        out[j] = y[j] + h * (w1 * k1[j] + w2 * k2[j] + w3 * k3[j] + w4 * k4[j] + w5 * k5[j] + w6 * k6[j]
                             + w7 * k7[j])


@njit(cache=True, nogil=True, fastmath={"contract"}, error_model="numpy")
def simulate(kind: int, integrator: int, dense_output: bool, y0: np.ndarray, duration_s: float, step_s: float,
             output_dt_s: float, rtol: float, atol: np.ndarray,
             p: np.ndarray, c: np.ndarray,
             c_gf1: np.ndarray, c_g1: np.ndarray, c_gf3: np.ndarray, c_g3: np.ndarray,
             h_evt_t: np.ndarray, h_evt_v: np.ndarray, v_evt_t: np.ndarray, v_evt_v: np.ndarray,
             el_evt_t: np.ndarray, el_evt_v: np.ndarray, th_evt_t: np.ndarray, th_evt_v: np.ndarray,
             breaks: np.ndarray, env: np.ndarray, out: np.ndarray, stats: np.ndarray) -> int:
    """Integrate the closed loop from y0 over ``duration_s``.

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
    ``stats`` receives [rows written, stop time [s], accepted steps, elevator saturated [s],
    throttle saturated [s], rejected steps, right-hand-side evaluations]. Returns the status code.
    """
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
    aux = np.zeros(L.N_AUX)
    s = np.zeros(16)
    u = np.zeros(N_INPUT)
    n_out = out.shape[1]
    nb = breaks.shape[0]
    # The adaptive pair's coefficients as scalars (RK4 uses none of them).
    tab = _RK54_TABLEAUX[max(integrator - 1, 0)]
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
    dense = dense_output and integrator == INTEGRATOR_TSIT5
    bw = np.empty(7)
    yo = np.empty(n)
    ko = np.empty(n)
    auxo = np.zeros(L.N_AUX)
    t_end = (n_out - 1) * output_dt_s

    t = 0.0
    _set_inputs(u, c, t, h_evt_t, h_evt_v, v_evt_t, v_evt_v, el_evt_t, el_evt_v, th_evt_t, th_evt_v)
    closed_loop_rhs(kind, t, y, u, p, c, c_gf1, c_g1, c_gf3, c_g3, k1, aux, s)
    blk = np.empty((ROW_BLOCK, N_COLS))
    _record(blk, out, 0, t, y, aux, c, p)
    rows = 1
    steps = 0
    rejected = 0
    nfev = 1
    sat_e = 0.0
    sat_t = 0.0
    status = _check(y, env)
    bi = 0
    k = 1  # the next output row
    fresh = True  # adaptive pair: k1 and aux hold f(y) and aux(y) for the current y and inputs
    h_first = min(step_s, 1e-4)  # adaptive: small first step after t = 0 and every event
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
        _set_inputs(u, c, t, h_evt_t, h_evt_v, v_evt_t, v_evt_v, el_evt_t, el_evt_v, th_evt_t, th_evt_v)
        if u[0] != u0 or u[1] != u1 or u[2] != u2 or u[3] != u3 or u[4] != u4:
            fresh = False  # an event: k1 and aux of the last step no longer hold
        if integrator == INTEGRATOR_RK4:
            seg_t0 = t
            length = seg_end - seg_t0
            m = int(math.ceil(length / step_s - 1e-9))
            if m < 1:
                m = 1
            h = length / m
            for i in range(m):
                ts = seg_t0 + i * h
                closed_loop_rhs(kind, ts, y, u, p, c, c_gf1, c_g1, c_gf3, c_g3, k1, aux, s)
                sat_e += h * aux[L.A_ELEV_SAT]
                sat_t += h * aux[L.A_THR_SAT]
                for j in range(n):
                    yt[j] = y[j] + 0.5 * h * k1[j]
                closed_loop_rhs(kind, ts + 0.5 * h, yt, u, p, c, c_gf1, c_g1, c_gf3, c_g3, k2, aux, s)
                for j in range(n):
                    yt[j] = y[j] + 0.5 * h * k2[j]
                closed_loop_rhs(kind, ts + 0.5 * h, yt, u, p, c, c_gf1, c_g1, c_gf3, c_g3, k3, aux, s)
                for j in range(n):
                    yt[j] = y[j] + h * k3[j]
                closed_loop_rhs(kind, ts + h, yt, u, p, c, c_gf1, c_g1, c_gf3, c_g3, k4, aux, s)
                for j in range(n):
                    y[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
                steps += 1
                nfev += 4
                t = seg_t0 + (i + 1) * h
                status = _check(y, env)
                if status != L.OK:
                    break
            fresh = False  # aux is from the last stage, not from f(y)
        else:
            # The 5(4) pair, first same as last: k1 = f(y) is the last stage of the previous
            # accepted step unless an event changed the inputs.
            if not fresh:
                closed_loop_rhs(kind, t, y, u, p, c, c_gf1, c_g1, c_gf3, c_g3, k1, aux, s)
                nfev += 1
            sat_flag_e = aux[L.A_ELEV_SAT]
            sat_flag_t = aux[L.A_THR_SAT]
            while t < seg_end - 1e-12:
                h = min(h_next, step_s)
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
                closed_loop_rhs(kind, t + c2 * h, yt, u, p, c, c_gf1, c_g1, c_gf3, c_g3, k2, aux, s)
                for j in range(n):
                    yt[j] = y[j] + (ha31 * k1[j] + ha32 * k2[j])
                closed_loop_rhs(kind, t + c3 * h, yt, u, p, c, c_gf1, c_g1, c_gf3, c_g3, k3, aux, s)
                for j in range(n):
                    yt[j] = y[j] + (ha41 * k1[j] + ha42 * k2[j] + ha43 * k3[j])
                closed_loop_rhs(kind, t + c4 * h, yt, u, p, c, c_gf1, c_g1, c_gf3, c_g3, k4, aux, s)
                for j in range(n):
                    yt[j] = y[j] + (ha51 * k1[j] + ha52 * k2[j] + ha53 * k3[j] + ha54 * k4[j])
                closed_loop_rhs(kind, t + c5 * h, yt, u, p, c, c_gf1, c_g1, c_gf3, c_g3, k5, aux, s)
                for j in range(n):
                    yt[j] = y[j] + (ha61 * k1[j] + ha62 * k2[j] + ha63 * k3[j] + ha64 * k4[j] + ha65 * k5[j])
                closed_loop_rhs(kind, t + h, yt, u, p, c, c_gf1, c_g1, c_gf3, c_g3, k6, aux, s)
                for j in range(n):
                    yn[j] = y[j] + (hb1 * k1[j] + hb2 * k2[j] + hb3 * k3[j] + hb4 * k4[j] + hb5 * k5[j]
                                   + hb6 * k6[j])
                closed_loop_rhs(kind, t + h, yn, u, p, c, c_gf1, c_g1, c_gf3, c_g3, k7, aux, s)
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
                    if status == L.OK and dense:
                        # Rows inside (t, t_new) from the continuous extension; a row at t_new
                        # is the step's end state with its last stage's signals.
                        while k < n_out and k * output_dt_s <= t_new + 1e-12:
                            t_k = k * output_dt_s
                            if t_k >= t_new - 1e-12:
                                _record(blk, out, rows, t_k, yn, aux, c, p)
                            else:
                                th = (t_k - t) / h
                                for i in range(7):
                                    bw[i] = th * (_TSIT5_DENSE[i, 0] + th * (_TSIT5_DENSE[i, 1] + th * (
                                        _TSIT5_DENSE[i, 2] + th * _TSIT5_DENSE[i, 3])))
                                _combine7(yo, y, h, bw, k1, k2, k3, k4, k5, k6, k7)
                                closed_loop_rhs(kind, t_k, yo, u, p, c, c_gf1, c_g1, c_gf3, c_g3, ko, auxo, s)
                                nfev += 1
                                _record(blk, out, rows, t_k, yo, auxo, c, p)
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
                    fac = min(5.0, max(0.2, fac))
                    if not last or h >= h_next:
                        h_next = min(step_s, h * fac)
                    if status != L.OK:
                        break
                else:
                    fresh = False
                    rejected += 1
                    h_next = h * max(0.2, 0.9 * err ** -0.2)
                    if h_next < 1e-12:
                        status = L.NONFINITE
                        break
        if status != L.OK:
            break
        t = seg_end
        if bi < nb and abs(breaks[bi] - seg_end) <= 1e-9:
            h_next = h_first  # an event is next: its transient starts small
        # Rows at t that stepping has not written (rk4, dopri5: every output time ends a step).
        while k < n_out and k * output_dt_s <= t + 1e-12:
            if not fresh:
                closed_loop_rhs(kind, t, y, u, p, c, c_gf1, c_g1, c_gf3, c_g3, k1, aux, s)
                nfev += 1
                fresh = integrator != INTEGRATOR_RK4
            _record(blk, out, rows, k * output_dt_s, y, aux, c, p)
            rows += 1
            k += 1
    if status != L.OK and rows < n_out:
        closed_loop_rhs(kind, t, y, u, p, c, c_gf1, c_g1, c_gf3, c_g3, k1, aux, s)
        _record(blk, out, rows, t, y, aux, c, p)
        rows += 1
    _flush(blk, out, rows - rows % ROW_BLOCK, rows % ROW_BLOCK)  # the last, partial block
    stats[0] = rows
    stats[1] = t
    stats[2] = steps
    stats[3] = sat_e
    stats[4] = sat_t
    stats[5] = rejected
    stats[6] = nfev
    return status
