"""The closed-loop right-hand side: command profiles and filters, the sensors (delay and noise),
the controller law (bound per law in Python, control/laws.py), the actuators and the plant.

Works on flat float64 arrays laid out by :mod:`hsavctl.vehicle.layout` and
:mod:`hsavctl.control.layout`; nothing allocates.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np
from numba import njit

from hsavctl.control import actuators, laws, layout as L
from hsavctl.control.layout import N_INPUT, U_ELEV_DELTA, U_H_CMD, U_NOISE_IDX, U_THR_DELTA, U_V_CMD  # noqa: F401
from hsavctl.declarations import MEASURED
from hsavctl.jit import compiled, options
from hsavctl.numba_cache import specialise
from hsavctl.sim.records import LawRecord
from hsavctl.vehicle import layout as P
from hsavctl.vehicle.model import plant_derivatives

MEAS_STATE = tuple(getattr(P, name) for name in MEASURED)  # plant states the controller measures

# Bound per compiled copy by numba_cache.specialise (rhs_of, closed_loop_rhs): which optional parts
# the run has, its law's compiled ``controls`` and, for the Python entry point, the right-hand side.
PROFILES = SENSORS = ACTUATORS = False
law_controls: Callable[..., tuple[float, float]] = None  # type: ignore[assignment]  # bound per copy
rhs: Callable[..., None] = None  # type: ignore[assignment]  # bound per copy


@compiled("fma")
def command_filter(y: np.ndarray, i0: int, u: float, wn: float, zeta: float, dy: np.ndarray) -> None:
    """Third-order filter wn^3 / ((s + wn)(s^2 + 2 zeta wn s + wn^2)) on states y[i0:i0+3]."""
    a = (1.0 + 2.0 * zeta) * wn
    dy[i0] = y[i0 + 1]
    dy[i0 + 1] = y[i0 + 2]
    dy[i0 + 2] = wn * wn * wn * (u - y[i0]) - a * wn * y[i0 + 1] - a * y[i0 + 2]


@compiled("fma")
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


def _closed_loop_rhs(law: LawRecord, t: float, y: np.ndarray, u: np.ndarray, p: np.ndarray, c: np.ndarray,
                     dy: np.ndarray, aux: np.ndarray, s: np.ndarray) -> None:
    """dy = f(t, y) for the whole closed loop; the algebraic signals go to ``aux``, ``s`` is the
    scratch space (declarations.SCRATCH); ``law.sizes`` (control/contract.py) locates the per-run blocks.
    ``law_controls`` is the ``controls`` of the law whose record ``law`` is, and ``PROFILES``,
    ``SENSORS``, ``ACTUATORS`` whether the run has command profiles, sensor delay or noise, and
    actuator dynamics: compile-time constants bound by :func:`rhs_of` (:func:`parts`), so that a
    run compiles the parts it has.

    Compiled with reassociation, as are the command filter, the profiles and the DSC (each
    compiled on its own with these flags, set explicitly so that they do not depend on which
    function compiles them first), so that the networks' loops vectorise (3-4 % of the core's
    time, in interleaved runs); the plant is a call of its own and keeps strict IEEE arithmetic,
    the same as trim's."""
    h_cmd = u[U_H_CMD]
    v_cmd = u[U_V_CMD]
    if PROFILES:
        h_cmd += profile_value(c, law.sizes.prof_h, t)
        v_cmd += profile_value(c, law.sizes.prof_v, t)
    command_filter(y, L.H_REF, h_cmd, c[L.FILTER_WN], c[L.FILTER_ZETA], dy)
    command_filter(y, L.V_REF, v_cmd, c[L.FILTER_WN], c[L.FILTER_ZETA], dy)
    aux[L.A_H_CMD] = h_cmd
    aux[L.A_V_CMD] = v_cmd

    # Measurements: the controller sees delayed, noisy plant states. They are written over the
    # plant part of y for the controller's call and restored bit for bit afterwards.
    delay = c[L.DELAY_S]
    n_noise = law.sizes.noise_n
    for ch in range(L.N_MEAS):
        dy[L.DELAY0 + ch] = 0.0
    sensed = SENSORS and (delay > 0.0 or n_noise > 0)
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
                m += c[law.sizes.noise_off + k * L.N_MEAS + ch]
            s[L.S_TRUE + ch] = true
            y[i] = m
            aux[L.A_MEAS0 + ch] = m
    else:
        for ch in range(L.N_MEAS):
            aux[L.A_MEAS0 + ch] = y[MEAS_STATE[ch]]

    ext = law.sizes.ext  # the optional state block (declarations.OPTIONAL): its law and actuators write it
    if ext > 0:
        for i in range(ext, ext + L.N_EXT):
            dy[i] = 0.0
    elev_cmd, thr_cmd = law_controls(law, t, y, u, c, h_cmd, v_cmd, dy, aux, s)

    if sensed:
        for ch in range(L.N_MEAS):
            y[MEAS_STATE[ch]] = s[L.S_TRUE + ch]

    if ACTUATORS:  # the actuators: control/actuators.py
        elev, thr = actuators.apply(y, c, ext, elev_cmd, thr_cmd, dy, aux)
    else:
        elev, thr = actuators.ideal(c, elev_cmd, thr_cmd, dy, aux)
    plant_derivatives(y, elev, thr, p, dy)


_RHS: dict = {}
PARTS = ("profiles", "sensors", "actuators")  # the optional parts of the right-hand side


def parts(law, c: np.ndarray) -> tuple[bool, bool, bool]:
    """Which optional parts the run whose law record is ``law`` and parameters ``c`` has (PARTS):
    a command profile, sensor delay or noise, a dynamic actuator model."""
    def profiled(o: int) -> bool:
        return int(c[o]) > 0 or int(c[o + 1 + 2 * int(c[o])]) > 0  # table points, sinusoids

    sz = law.sizes
    return (profiled(sz.prof_h) or profiled(sz.prof_v), bool(c[L.DELAY_S] > 0.0 or sz.noise_n > 0),
            bool(c[L.ELEV_MODEL] != L.ACT_IDEAL or c[L.THR_MODEL] != L.ACT_IDEAL))


def _variant(law, c: np.ndarray):
    """(name, law's controls, switches) of the run's right-hand side: see :func:`variant`."""
    name, controls = laws.binding(law)
    on = parts(law, c)
    return "_".join([name] + [p for p, f in zip(PARTS, on, strict=True) if f]), controls, on


def variant(law, c: np.ndarray) -> str:
    """The name of the right-hand side :func:`rhs_of` compiles for this run: the law's module and
    the optional parts the run has, e.g. ``dsc_nn`` or ``backstepping_sensors_actuators``."""
    return _variant(law, c)[0]


def rhs_of(law, c: np.ndarray):
    """The compiled right-hand side of the run whose law record is ``law`` and parameters ``c``:
    :func:`_closed_loop_rhs` with that law's ``controls`` (control/laws.py) and the run's
    :func:`parts` bound in Python, so that numba compiles (and caches) the law a run uses, called
    directly, and the optional parts it has (one compiled variant for each combination used)."""
    name, controls, on = _variant(law, c)
    if name not in _RHS:
        flags = {p.upper(): flag for p, flag in zip(PARTS, on, strict=True)}
        _RHS[name] = njit(**options("fma"))(
            specialise(_closed_loop_rhs, name, law_controls=controls, **flags))
    return _RHS[name]


def _call_rhs(law, t, y, u, p, c, dy, aux, s):
    rhs(law, t, y, u, p, c, dy, aux, s)


_FROM_PYTHON: dict = {}


def closed_loop_rhs(law: LawRecord, t: float, y: np.ndarray, u: np.ndarray, p: np.ndarray, c: np.ndarray,
                    dy: np.ndarray, aux: np.ndarray, s: np.ndarray) -> None:
    """dy = f(t, y) for the whole closed loop, from Python (linearisation, tests): :func:`rhs_of`
    through an entry point compiled the first time Python calls it (the compiled right-hand side
    has none: a first run does not compile one for the core)."""
    n_aux = L.N_AUX + law.sizes.law_signals
    if aux.size < n_aux or s.size < L.N_SCRATCH or dy.size != y.size or u.size < N_INPUT:  # compiled code: no bounds
        raise ValueError(f"closed_loop_rhs needs aux of {n_aux} (N_AUX and the law's signals), s of {L.N_SCRATCH}, "
                         f"u of {N_INPUT} and dy of y's size {y.size}; got {aux.size}, {s.size}, {u.size}, {dy.size}")
    name = variant(law, c)
    if name not in _FROM_PYTHON:
        _FROM_PYTHON[name] = njit(**options("fma", called_from="python"))(
            specialise(_call_rhs, name, rhs=rhs_of(law, c)))
    _FROM_PYTHON[name](law, t, y, u, p, c, dy, aux, s)
