"""The additive (IMEX) Runge-Kutta core: the closed loop split as f = f_E + f_I with
f_I(y) = -lambda * y, a diagonal linear decay on the stiff states (lambda_i > 0 on them, 0
elsewhere), integrated implicitly, and f_E = f - f_I explicitly, with error control
(Kennedy & Carpenter's ARK3(2)4L[2]SA or ARK4(3)6L[2]SA, sim/tableaux.py).

The stiff states are the ones whose own derivative is exactly a linear decay towards a target that
does not depend on them (:func:`stiff_rates`): the DSC filters z2' = (x2_bar - z2) / tau2 and
z3' = (x3_bar - z3) / tau3 (paper eqs. 20, 24) of kinds dsc-nn and dsc-nominal, and the Pade
states of the measurement delay, w' = 2 (x - w) / T. With f_I diagonal, each implicit stage is a
division per stiff state: Y_i = R_i / (1 + h gamma lambda). The stiffness then no longer limits
the step: tau2 = 2 ms caps an explicit pair's step near 3.5 tau2 (docs/batch-accuracy.md).

The off-diagonal stiff couplings stay in f_E (z3' holds z2' / tau3, the elevator z3'): they are
measured, not assumed harmless (docs/batch-accuracy.md). States whose decay saturates (the
rate-limited actuators, dsc-nn-cf's limited filters) are not split: with the limit active their
true rate is 0 and the split would leave f_E with a growing +lambda.

Steps end at event times and at output times, as tsit5 without dense output does; the row at
an output time is the step's end state with the signals of the next step's first stage."""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from hsavctl.control import layout as L, plugin
from hsavctl.jit import options
from hsavctl.numba_cache import specialise
from hsavctl.sim.integrators import _budget, _check, _set_inputs
from hsavctl.sim.recorder import N_COLS, ROW_BLOCK, _flush, _record
from hsavctl.sim.records import Arrays, RunStats, Settings
from hsavctl.sim.rhs import N_INPUT, closed_loop_rhs, rhs_of, variant
from hsavctl.sim.tableaux import ADDITIVE


def stiff_rates(law, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(indices, rates [1/s]) of the states whose linear decay the IMEX core treats implicitly:
    those the law declares (hsavctl/law.py ``Law.stiff_rates``: z2 at 1/tau2 and z3 at 1/tau3 for
    the DSC of kinds dsc-nn and dsc-nominal, control/dsc_nn.py), and the delay's Pade states (2/T)
    when the sensors have a delay T > 0 (sim/rhs.py)."""
    idx: list[int] = []
    rate: list[float] = []
    found, _ = plugin.binding_of(law)
    declared = found.cls.stiff_rates(law.k)
    if declared:
        where = plugin.state_sizes(found.cls, law.k._asdict())
        for name, lam in declared.items():
            if where.get(name, (0, 0))[1] != 1 or not (math.isfinite(lam) and lam > 0.0):
                raise plugin.LawError(f"{found.kind}: stiff_rates names {name!r} at {lam!r}: each must be one of "
                                      "its states of size 1, at a rate > 0")
            idx.append(law.sizes.law_y + where[name][0])
            rate.append(float(lam))
    if c[L.DELAY_S] > 0.0:
        idx += [L.DELAY0 + ch for ch in range(L.N_MEAS)]
        rate += [2.0 / c[L.DELAY_S]] * L.N_MEAS
    return np.array(idx, dtype=np.int64), np.array(rate, dtype=np.float64)


def simulate_imex(law: tuple, settings: Settings, arrays: Arrays, out: np.ndarray, stop: np.ndarray) -> RunStats:
    """:func:`hsavctl.sim.integrators.simulate` for the additive integrators (settings.integrator
    in sim/tableaux.py ADDITIVE), the stiff states from :func:`stiff_rates`."""
    idx, rate = stiff_rates(law, arrays.c)
    if ADDITIVE[settings.integrator].gamma == 0.0:  # an explicit pair: no stage is implicit
        idx, rate = idx[:0], rate[:0]
    return _core(settings.integrator, law, arrays.c)(law, settings, arrays, idx, rate, out, stop)


_CORES: dict = {}


def _core(integrator: int, law, c: np.ndarray):
    name = variant(law, c)
    key = (int(integrator), name)
    if key not in _CORES:
        _CORES[key] = _compiled_core(int(integrator), name, rhs_of(law, c))
    return _CORES[key]


def _compiled_core(integrator: int, law_name: str, rhs):
    tab = ADDITIVE[integrator]
    n_st = tab.b.shape[0]
    a_e, a_i, b_w, e_w, nodes = tab.a_explicit, tab.a_implicit, tab.b, tab.b_error, tab.c
    a_d = tab.a_explicit - tab.a_implicit  # what the stiff states' stored stages weigh in R_i
    gamma = tab.gamma
    # First same as last: the last stage is the solution (explicit pairs such as BS3), so its
    # right-hand side is the next step's first stage.
    fsal = bool(np.array_equal(a_e[-1], b_w) and np.array_equal(a_i, a_e) and nodes[-1] == 1.0)
    # PI step-size control (Gustafsson): h_new = h 0.9 err^-a err_prev^b, a = 0.7 / (q + 1),
    # b = 0.4 / (q + 1), q the embedded order; it damps the step-size oscillation of a step held at
    # the stability bound, where the elementary controller rejects every few steps.
    alpha = 0.7 / (tab.embedded_order + 1.0)
    beta = 0.4 / (tab.embedded_order + 1.0)
    expo = -1.0 / (tab.embedded_order + 1.0)

    def imex_core(law, settings, arrays, idx, rate, out, stop):
        step_s, output_dt_s, rtol, max_steps = settings.step_s, settings.output_dt_s, settings.rtol, settings.max_steps
        y0, atol, p, c, env, breaks = arrays.y0, arrays.atol, arrays.p, arrays.c, arrays.envelope, arrays.breaks
        ev = arrays.events
        sizes = law.sizes
        n = y0.shape[0]
        m = idx.shape[0]
        y = y0.copy()
        f = np.empty((n_st, n))  # f(Y_l), the full right-hand side at each stage
        ys = np.empty((n_st, m if m > 0 else 1))  # the stiff states' stage values Y_l
        yt = np.empty(n)
        yn = np.empty(n)
        est = np.empty(n)  # the embedded error estimate
        n_aux = L.N_AUX + sizes.law_signals  # the law writes its signals after N_AUX
        aux = np.zeros(n_aux)  # aux(y): the signals of the current state (rows, saturation time)
        auxs = np.zeros(n_aux)  # the later stages' signals, unused
        aux_last = np.zeros(n_aux)  # first same as last: the last stage's signals, aux(y_new)
        s = np.zeros(L.N_SCRATCH)
        u = np.zeros(N_INPUT)
        n_out = out.shape[1]
        nb = breaks.shape[0]
        t_end = (n_out - 1) * output_dt_s

        t = 0.0
        _set_inputs(u, c, sizes.noise_n, t, ev)
        closed_loop_rhs(law, t, y, u, p, c, f[0], aux, s)
        blk = np.empty((ROW_BLOCK, N_COLS + law.blocks.shape[0] + sizes.law_signals))  # recorder.py: the law's last
        rows = np.int64(0)
        _record(blk, out, rows, t, y, aux, sizes, law.blocks, p)
        rows += 1
        steps = 0
        rejected = 0
        nfev = 1
        sat_e = 0.0
        sat_t = 0.0
        status = _check(y, env)
        bi = 0
        k = 1
        fresh = True  # f[0] and aux hold f(y) and aux(y) for the current y and inputs
        h_first = 1e-4 if step_s > 1e-4 else step_s
        h_next = h_first
        err_prev = 1.0  # the last accepted step's error norm (PI control)
        while status == L.OK and k < n_out:
            while bi < nb and breaks[bi] <= t + 1e-9:
                bi += 1
            seg_end = t_end
            if bi < nb and breaks[bi] < seg_end - 1e-9:
                seg_end = breaks[bi]
            if k * output_dt_s < seg_end - 1e-9:
                seg_end = k * output_dt_s
            u0, u1, u2, u3, u4 = u[0], u[1], u[2], u[3], u[4]
            _set_inputs(u, c, sizes.noise_n, t, ev)
            if u[0] != u0 or u[1] != u1 or u[2] != u2 or u[3] != u3 or u[4] != u4:
                fresh = False
            if not fresh:
                closed_loop_rhs(law, t, y, u, p, c, f[0], aux, s)
                nfev += 1
                fresh = True
            while t < seg_end - 1e-12:
                h = step_s if step_s < h_next else h_next
                last = False
                if t + h >= seg_end - 1e-12:
                    h = seg_end - t
                    last = True
                for q in range(m):
                    ys[0, q] = y[idx[q]]
                for i in range(1, n_st):
                    # Stage by stage over contiguous rows, so that each pass vectorises.
                    for j in range(n):
                        yt[j] = y[j]
                    for st in range(i):
                        w = h * a_e[i, st]
                        if w != 0.0:
                            fl = f[st]
                            for j in range(n):
                                yt[j] += w * fl[j]
                    # The stiff states: R_i gains h lambda sum_l (a_E - a_I)_il Y_l (f_E = f + lambda Y,
                    # f_I = -lambda Y), then Y_i = R_i / (1 + h gamma lambda).
                    for q in range(m):
                        corr = 0.0
                        for st in range(i):
                            corr += a_d[i, st] * ys[st, q]
                        lam = rate[q]
                        v = (yt[idx[q]] + h * lam * corr) / (1.0 + h * gamma * lam)
                        ys[i, q] = v
                        yt[idx[q]] = v
                    if fsal and i == n_st - 1:
                        closed_loop_rhs(law, t + nodes[i] * h, yt, u, p, c, f[i], aux_last, s)
                    else:
                        closed_loop_rhs(law, t + nodes[i] * h, yt, u, p, c, f[i], auxs, s)
                nfev += n_st - 1
                # y_new = y + h sum_l b_l f_l (the same operations as the last stage's input when the
                # pair is first same as last, whose last weight is 0), the estimate h sum_l e_l f_l.
                for j in range(n):
                    yn[j] = y[j]
                    est[j] = 0.0
                for st in range(n_st):
                    wb = h * b_w[st]
                    we = h * e_w[st]
                    fl = f[st]
                    if wb != 0.0:
                        for j in range(n):
                            yn[j] += wb * fl[j]
                    for j in range(n):
                        est[j] += we * fl[j]
                err2 = 0.0
                for j in range(n):
                    r = est[j] / (atol[j] + rtol * max(abs(y[j]), abs(yn[j])))
                    err2 += r * r
                err = math.sqrt(err2 / n)
                if not math.isfinite(err):
                    err = 1e10
                if err <= 1.0:
                    t = seg_end if last else t + h
                    sat_e += h * aux[L.A_ELEV_SAT]  # the flags at the step's start, as the explicit pairs count
                    sat_t += h * aux[L.A_THR_SAT]
                    steps += 1
                    for j in range(n):
                        y[j] = yn[j]
                    status = _check(y, env)
                    if status == L.OK:
                        status = _budget(stop, max_steps, steps + rejected)
                    # The next step's first stage, and the signals of a row at t.
                    if fsal:
                        for j in range(n):
                            f[0, j] = f[n_st - 1, j]
                        for j in range(n_aux):
                            aux[j] = aux_last[j]
                    else:
                        closed_loop_rhs(law, t, y, u, p, c, f[0], aux, s)
                        nfev += 1
                    e_now = err if err > 1e-10 else 1e-10
                    fac = 0.9 * e_now ** -alpha * err_prev ** beta
                    err_prev = e_now
                    fac = fac if fac > 0.2 else 0.2
                    fac = fac if fac < 5.0 else 5.0
                    if not last or h >= h_next:
                        h_next = h * fac if h * fac < step_s else step_s
                    if status != L.OK:
                        break
                else:
                    rejected += 1
                    shrink = 0.9 * err ** expo
                    h_next = h * (shrink if shrink > 0.2 else 0.2)
                    if h_next > h * 0.9:
                        h_next = h * 0.9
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
                h_next = h_first
            while k < n_out and k * output_dt_s <= t + 1e-12:
                _record(blk, out, rows, k * output_dt_s, y, aux, sizes, law.blocks, p)
                rows += 1
                k += 1
        if status != L.OK and rows < n_out:
            closed_loop_rhs(law, t, y, u, p, c, f[0], aux, s)
            _record(blk, out, rows, t, y, aux, sizes, law.blocks, p)
            rows += 1
        _flush(blk, out, rows - rows % ROW_BLOCK, rows % ROW_BLOCK)
        if (status == L.NONFINITE or status == L.STEP_FLOOR) and (
                aux[L.A_LAW_FAULT] != 0.0 or auxs[L.A_LAW_FAULT] != 0.0 or aux_last[L.A_LAW_FAULT] != 0.0):
            status = L.LAW_NONFINITE  # the law's command, not the vehicle, went non-finite
        return RunStats(rows, t, steps, sat_e, sat_t, rejected, nfev, status)  # type: ignore[arg-type]  # rows: numba's int64

    return njit(**options("fma", called_from="python", nogil=True))(
        specialise(imex_core, f"{law_name}_ark{integrator}", closed_loop_rhs=rhs))
