"""The actuator models of the elevator and of the throttle command channel: ideal, first-order and
second-order, each with its position limits and its rate limit applied inside the actuator, so
that the position and rate it delivers never exceed them (docs/design-choices.md, "Actuator
models"; docs/actuators-and-saturation.md, section 1). Inlined into the right-hand side, and into
the laws that need the deflection an actuator delivers (control/dsc_nn_cf.py)."""

from __future__ import annotations

import math

import numpy as np

from hsavctl.control import layout as L
from hsavctl.control.law_parts import saturate
from hsavctl.jit import compiled


@compiled(inline=True)
def position(model: int, x: float, cmd: float, lo: float, hi: float) -> float:
    """What the plant sees: the command clipped to [lo, hi] (ideal), or the position state x
    clipped to [lo, hi] (first- and second-order: held at a limit, x may pass it by an integrator
    step's round-off). As :func:`channel` returns."""
    if model == L.ACT_IDEAL:
        return saturate(cmd, lo, hi)
    return saturate(x, lo, hi)


@compiled(inline=True)
def channel(model: int, y: np.ndarray, i_pos: int, i_rate: int, cmd: float, lo: float, hi: float,
            rate_max: float, tau: float, wn: float, zeta: float, dy: np.ndarray) -> tuple[float, float]:
    """(position, rate) one actuator delivers for command ``cmd``; writes the derivative of its
    position state y[i_pos] and, second-order, of its rate state y[i_rate] into ``dy``.

    With u_M = sat_[lo, hi](cmd) and sat_R the clip to [-R, R] (R = ``rate_max``; 0: none):

    - ideal: position u_M, no state (rate reported 0);
    - first-order: x' = sat_R((u_M - x) / tau), position x clipped to [lo, hi] (round-off);
    - second-order: r_c = sat_R(wn / (2 zeta) (u_M - x)), r' = 2 zeta wn (r_c - r), x' = sat_R(r),
      held at 0 while x is at a limit and r, or the command, points outward: an actuator driven
      against its stop stays there, and delivers the limit itself. Inside the limits this is
      wn^2 / (s^2 + 2 zeta wn s + wn^2).
    """
    target = saturate(cmd, lo, hi)
    dy[i_pos] = 0.0
    if model == L.ACT_IDEAL:
        return target, 0.0
    r_max = rate_max if rate_max > 0.0 else math.inf
    x = y[i_pos]
    if model == L.ACT_FIRST_ORDER:
        # Its target is inside the limits, so x leaves them by an integrator stage's round-off at
        # most: what the plant sees is clipped, so that it never exceeds a limit.
        rate = saturate((target - x) / tau, -r_max, r_max)
        dy[i_pos] = rate
        return saturate(x, lo, hi), rate
    rate_cmd = saturate(wn / (2.0 * zeta) * (target - x), -r_max, r_max)
    dy[i_rate] = 2.0 * zeta * wn * (rate_cmd - y[i_rate])
    rate = saturate(y[i_rate], -r_max, r_max)
    if (x >= hi and (rate > 0.0 or cmd >= hi)) or (x <= lo and (rate < 0.0 or cmd <= lo)):
        rate = 0.0  # held at the limit
    dy[i_pos] = rate
    return saturate(x, lo, hi), rate


@compiled(inline=True)
def elevator_position(y: np.ndarray, c: np.ndarray, cmd: float) -> float:
    """The deflection the elevator delivers for command ``cmd`` [rad] (what :func:`channel` returns)."""
    return position(int(c[L.ELEV_MODEL]), y[L.ELEV_ACT], cmd, c[L.ELEV_MIN], c[L.ELEV_MAX])


@compiled(inline=True)
def throttle_position(y: np.ndarray, c: np.ndarray, cmd: float) -> float:
    """The throttle command the throttle channel delivers for command ``cmd`` [-]."""
    return position(int(c[L.THR_MODEL]), y[L.THR_ACT], cmd, c[L.THR_MIN], c[L.THR_MAX])


@compiled(inline=True)
def apply(y: np.ndarray, c: np.ndarray, ext: int, elev_cmd: float, thr_cmd: float, dy: np.ndarray,
          aux: np.ndarray) -> tuple[float, float]:
    """Both channels: (elevator [rad], throttle command [-]) the plant sees; writes the actuator
    states' derivatives and the recorded signals (position, rate, command, saturation flags).
    ``ext``: where the optional state block (declarations.OPTIONAL) starts in y."""
    elev, elev_rate = channel(int(c[L.ELEV_MODEL]), y, L.ELEV_ACT, ext + L.X_ELEV_RATE, elev_cmd, c[L.ELEV_MIN],
                              c[L.ELEV_MAX], c[L.ELEV_RATE_MAX], c[L.ACT_TAU], c[L.ELEV_WN], c[L.ELEV_ZETA], dy)
    thr, thr_rate = channel(int(c[L.THR_MODEL]), y, L.THR_ACT, ext + L.X_THR_RATE, thr_cmd, c[L.THR_MIN],
                            c[L.THR_MAX], c[L.THR_RATE_MAX], c[L.ACT_TAU], c[L.THR_WN], c[L.THR_ZETA], dy)
    return _report(c, elev, elev_rate, elev_cmd, thr, thr_rate, thr_cmd, aux)


@compiled(inline=True)
def ideal(c: np.ndarray, elev_cmd: float, thr_cmd: float, dy: np.ndarray, aux: np.ndarray) -> tuple[float, float]:
    """:func:`apply` where both channels are ideal (what :func:`channel` does for them), for a run
    without actuator dynamics: its right-hand side then compiles without the dynamic models."""
    dy[L.ELEV_ACT] = 0.0
    dy[L.THR_ACT] = 0.0
    elev = saturate(elev_cmd, c[L.ELEV_MIN], c[L.ELEV_MAX])
    thr = saturate(thr_cmd, c[L.THR_MIN], c[L.THR_MAX])
    return _report(c, elev, 0.0, elev_cmd, thr, 0.0, thr_cmd, aux)


@compiled(inline=True)
def _report(c: np.ndarray, elev: float, elev_rate: float, elev_cmd: float, thr: float, thr_rate: float,
            thr_cmd: float, aux: np.ndarray) -> tuple[float, float]:
    """The actuators' recorded signals; returns (elevator, throttle command) as delivered."""
    aux[L.A_ELEV] = elev
    aux[L.A_ELEV_CMD] = elev_cmd
    aux[L.A_ELEV_RATE] = elev_rate
    aux[L.A_THR_CMD] = thr
    aux[L.A_THR_CMD_RAW] = thr_cmd
    aux[L.A_THR_CMD_RATE] = thr_rate
    aux[L.A_ELEV_SAT] = 1.0 if (elev_cmd < c[L.ELEV_MIN] or elev_cmd > c[L.ELEV_MAX]) else 0.0
    aux[L.A_THR_SAT] = 1.0 if (thr_cmd < c[L.THR_MIN] or thr_cmd > c[L.THR_MAX]) else 0.0
    return elev, thr
