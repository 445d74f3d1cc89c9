"""The scenario's commands and sensor noise as the core's inputs: the event schedules, the command
profiles packed for sim/rhs.py ``profile_value`` with their kinks (step boundaries), and the noise
samples drawn from the scenario's seed."""

from __future__ import annotations

import math

import numpy as np

from hsavctl.config.schema import Profile, Scenario
from hsavctl.control import layout as L


def events(items, time_attr: str, value_attr: str, scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    t = np.array([getattr(e, time_attr) for e in items], dtype=np.float64)
    v = np.array([getattr(e, value_attr) * scale for e in items], dtype=np.float64)
    return t, v


def noise_block(scenario: Scenario) -> np.ndarray:
    """Sensor noise samples (n x 5, flattened) drawn from the scenario's seed, or empty."""
    sens = scenario.sensors
    if not sens.noise.any():
        return np.zeros(0)
    n = math.floor(scenario.simulation.duration_s * sens.sample_rate_hz + 1e-9) + 1
    sd = sens.noise
    sigma = np.array([sd.velocity_ft_s, math.radians(sd.flight_path_angle_deg), sd.altitude_ft,
                      math.radians(sd.angle_of_attack_deg), math.radians(sd.pitch_rate_deg_s)])
    rng = np.random.default_rng(sens.seed)
    return (rng.standard_normal((n, L.N_MEAS)) * sigma).ravel()


def profile_block(profile: Profile) -> tuple[np.ndarray, np.ndarray]:
    """The profile packed for the core (see control/layout.py), and its kinks (step boundaries)."""
    pieces = []  # piecewise-linear parts as (times, values), each 0 before and held after
    for r in profile.ramps:
        pieces.append((np.array([r.time_s, r.time_s + r.duration_s]), np.array([0.0, r.change])))
    if profile.table:
        tab = np.asarray(profile.table, dtype=np.float64)
        t, v = tab[:, 0], tab[:, 1]
        if v[0] != 0.0:  # a jump from 0 to the first value at the first time
            t, v = np.concatenate([[t[0]], t]), np.concatenate([[0.0], v])
        pieces.append((t, v))
    if pieces:
        knots = np.unique(np.concatenate([p[0] for p in pieces]))
        # Where a table jumps (repeated time), keep both sides: evaluate just before and at the knot.
        times, values = [], []
        for k in knots:
            before = sum(_pl(pt, pv, k, left=True) for pt, pv in pieces)
            at = sum(_pl(pt, pv, k, left=False) for pt, pv in pieces)
            if before != at:
                times.append(k)
                values.append(before)
            times.append(k)
            values.append(at)
        table_t, table_v = np.array(times), np.array(values)
    else:
        knots = table_t = table_v = np.zeros(0)
    sines = []
    for sn in profile.sinusoids:
        end = math.inf if sn.duration_s is None else sn.time_s + sn.duration_s
        sines.append([sn.time_s, end, sn.amplitude, sn.frequency_rad_s, math.radians(sn.phase_deg)])
    sine_knots = [v for sn in sines for v in sn[:2] if math.isfinite(v)]
    block = np.concatenate([[float(table_t.size)], table_t, table_v, [float(len(sines))],
                            np.array(sines, dtype=np.float64).ravel()])
    block[~np.isfinite(block)] = 1e300  # an open end
    return block, np.concatenate([knots, np.array(sine_knots)])


def _pl(t: np.ndarray, v: np.ndarray, x: float, left: bool) -> float:
    """Value of the piecewise-linear (t, v) at x, 0 before t[0] and held after t[-1]: the limit
    from the left or from the right (they differ where a time repeats: a jump)."""
    n = len(t)
    if left:
        if x <= t[0]:
            return 0.0
        i = int(np.searchsorted(t, x, side="left"))  # t[i-1] < x <= t[i]
    else:
        if x < t[0]:
            return 0.0
        i = int(np.searchsorted(t, x, side="right"))  # t[i-1] <= x < t[i]
    if i >= n:
        return float(v[-1])
    ta, tb = float(t[i - 1]), float(t[i])
    a, b = float(v[i - 1]), float(v[i])
    d = b - a  # Python floats: an overflow is inf, without numpy's warning; then the weighted mean
    if math.isfinite(d):
        return a + d * (x - ta) / (tb - ta)
    w = (x - ta) / (tb - ta)
    return (1.0 - w) * a + w * b
