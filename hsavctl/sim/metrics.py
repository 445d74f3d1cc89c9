"""Step-response metrics of a run, named with their units (the keys of summary.json)."""

from __future__ import annotations

import difflib
import math
from typing import NamedTuple

import numpy as np

# The registry: every metric a run's summary.json has, in its order, with its unit and meaning.
# compute_metrics returns exactly these keys (tests/test_metrics_registry.py); summary.json's
# metric_units, the sweep summary's columns, criteria and objectives, `hsavctl summarize` and the
# reports read names, units and descriptions from here.


class Metric(NamedTuple):
    """A metric's unit (``"1"`` for a plain number) and one-line meaning; ``headline``: drawn in a
    sweep report's histograms besides the criteria's metrics."""

    unit: str
    description: str
    headline: bool = False


_STEP = (("final_error_{u}", "{u}", "|response - command| at the end of the run"),
         ("rise_time_s", "s", "10 % to 90 % of the last command step"),
         ("settling_time_s", "s", "from the last command step to the last exit from +-2 % of it"),
         ("overshoot_pct", "%", "largest excursion past the last command step, in % of the step"))
_HEADLINE_STEP = {"altitude_settling_time_s", "altitude_overshoot_pct", "altitude_final_error_ft"}
METRICS: dict[str, Metric] = {
    **{(key := f"{axis}_{name.format(u=u)}"): Metric(unit.format(u=u).replace("ft_s", "ft/s"), f"{axis}: {text}",
                                                    key in _HEADLINE_STEP)
       for axis, u in (("altitude", "ft"), ("velocity", "ft_s")) for name, unit, text in _STEP},
    "elevator_max_abs_deg": Metric("deg", "largest |elevator deflection|"),
    "elevator_max_abs_after_1s_deg": Metric("deg", "largest |elevator deflection| after t = 1 s", True),
    "throttle_max": Metric("1", "largest throttle setting", True),
    "throttle_min": Metric("1", "smallest throttle setting"),
    "flight_path_angle_max_abs_deg": Metric("deg", "largest |flight-path angle|"),
    "altitude_max_abs_error_ft": Metric("ft", "largest |altitude - filtered altitude reference| "
                                              "(what the controller tracks)"),
    "altitude_max_abs_error_to_step_ft": Metric("ft", "largest |altitude - raw altitude command| "
                                                      "(the unfiltered step)"),
    "velocity_max_abs_error_ft_s": Metric("ft/s", "largest |velocity - velocity command|", True),
    "altitude_tracking_rms_ft": Metric("ft", "RMS of altitude - filtered altitude reference"),
    "velocity_tracking_rms_ft_s": Metric("ft/s", "RMS of velocity - filtered velocity reference"),
    "elevator_rate_rms_deg_s": Metric("deg/s", "RMS of the elevator deflection's rate of change"),
    "elevator_saturated_s": Metric("s", "time the elevator command spent beyond its limits"),
    "throttle_saturated_s": Metric("s", "time the throttle command spent beyond its limits"),
    "wall_time_s": Metric("s", "wall time of the compiled simulation, without numba's compilation (summary.json "
                          "compile_time_s)"),
}


def metric_names() -> list[str]:
    """The metric names of a run's summary.json, in order."""
    return list(METRICS)


def metric_units() -> dict[str, str]:
    """Metric name -> unit."""
    return {name: m.unit for name, m in METRICS.items()}


def headline_metrics() -> list[str]:
    """The metrics a sweep report draws besides the criteria's, in registry order."""
    return [name for name, m in METRICS.items() if m.headline]


def metric_unit(name: str) -> str | None:
    """The unit of metric ``name`` (None when the registry does not know it)."""
    m = METRICS.get(name)
    return m.unit if m is not None else None


def unit_text(unit: str | None) -> str:
    """A unit as tables and axis labels print it: ``-`` for a plain number or an unknown unit."""
    return "-" if unit in (None, "", "1") else unit


def unit_suffix(unit: str | None) -> str:
    """``" [s]"`` for a table header or an axis label (``" [-]"``: see :func:`unit_text`)."""
    return f" [{unit_text(unit)}]"


def unknown_metric(name: str) -> str | None:
    """None when ``name`` is a metric of the registry, else the one-line reason: the closest name
    and every known one."""
    if name in METRICS:
        return None
    names = metric_names()
    close = difflib.get_close_matches(name, names, n=1, cutoff=0.6)
    hint = f"did you mean '{close[0]}'? " if close else ""
    return f"unknown metric; {hint}the metrics are {', '.join(names)}"


def field_metadata(name: str) -> dict[bytes, bytes]:
    """A metric's unit and description as Arrow field metadata (the keys timeseries.parquet's
    columns carry theirs under, see :mod:`hsavctl.io.parquet`); {} for a name the registry does not know."""
    from hsavctl.io.parquet import FIELD_DESCRIPTION, FIELD_UNIT

    m = METRICS.get(name)
    return {FIELD_UNIT: m.unit.encode(), FIELD_DESCRIPTION: m.description.encode()} if m is not None else {}


SETTLING_BAND = 0.02  # settling time: last exit from +-2 % of the step around the final command
RISE_LOW, RISE_HIGH = 0.1, 0.9  # rise time: 10 % to 90 % of the step


def _step_metrics(t: np.ndarray, y: np.ndarray, cmd: np.ndarray, unit: str, prefix: str) -> dict[str, float]:
    """Metrics of the response ``y`` to the command ``cmd`` (both absolute), measured from the last
    change of the command. Undefined metrics (no step, never reached) are NaN."""
    nan = float("nan")
    out = {f"{prefix}_final_error_{unit}": float(abs(y[-1] - cmd[-1])) if len(y) else nan,
           f"{prefix}_rise_time_s": nan, f"{prefix}_settling_time_s": nan, f"{prefix}_overshoot_pct": nan}
    if len(y) < 2:
        return out
    changes = np.flatnonzero(np.diff(cmd) != 0.0)
    t0_idx = int(changes[-1] + 1) if changes.size else 0
    start = y[t0_idx - 1] if t0_idx > 0 else y[0]
    final = cmd[-1]
    step = final - start
    if abs(step) < 1e-9 * max(1.0, abs(final)):
        return out
    tt, yy = t[t0_idx:], y[t0_idx:]
    frac = (yy - start) / step
    t_start = t[t0_idx - 1] if t0_idx > 0 else t[0]
    lo = np.flatnonzero(frac >= RISE_LOW)
    hi = np.flatnonzero(frac >= RISE_HIGH)
    if lo.size and hi.size:
        out[f"{prefix}_rise_time_s"] = float(tt[hi[0]] - tt[lo[0]])
    outside = np.flatnonzero(np.abs(yy - final) > SETTLING_BAND * abs(step))
    if outside.size == 0:
        out[f"{prefix}_settling_time_s"] = 0.0
    elif outside[-1] < len(yy) - 1:
        out[f"{prefix}_settling_time_s"] = float(tt[outside[-1] + 1] - t_start)
    out[f"{prefix}_overshoot_pct"] = float(max(0.0, np.max(frac) - 1.0) * 100.0)
    return out


def _rms_rate_deg_s(t: np.ndarray, x_rad: np.ndarray) -> float:
    """RMS over the run of the rate of ``x`` between output samples (finite differences) [deg/s];
    an activity measure for tuning (docs/tuning.md), so it depends on the output rate."""
    dt = np.diff(t)
    keep = dt > 0
    if not keep.any():
        return math.nan
    rate = np.diff(np.degrees(x_rad))[keep] / dt[keep]
    return float(np.sqrt(_nanmean(rate ** 2)))


def _all_nan(x) -> bool:
    x = np.asarray(x)
    return x.size == 0 or bool(np.isnan(x).all())


def _nanmax(x) -> float:
    """np.nanmax, NaN (without numpy's "All-NaN slice" warning) when there is no number."""
    return math.nan if _all_nan(x) else float(np.nanmax(x))


def _nanmin(x) -> float:
    return math.nan if _all_nan(x) else float(np.nanmin(x))


def _nanmean(x) -> float:
    return math.nan if _all_nan(x) else float(np.nanmean(x))


def compute_metrics(cols: dict[str, np.ndarray], *, elevator_saturated_s: float, throttle_saturated_s: float,
                    wall_time_s: float) -> dict[str, float]:
    """All metrics of a run from its named columns. A column of NaN or inf (a run that failed)
    gives NaN or inf metrics without numpy's warnings."""
    with np.errstate(all="ignore"):  # thread-local, unlike the warnings filters
        return _metrics(cols, elevator_saturated_s, throttle_saturated_s, wall_time_s)


def _metrics(cols: dict[str, np.ndarray], elevator_saturated_s: float, throttle_saturated_s: float,
             wall_time_s: float) -> dict[str, float]:
    t = cols["time_s"]
    m: dict[str, float] = {}
    m.update(_step_metrics(t, cols["altitude_ft"], cols["altitude_cmd_ft"], "ft", "altitude"))
    m.update(_step_metrics(t, cols["velocity_ft_s"], cols["velocity_cmd_ft_s"], "ft_s", "velocity"))
    el_deg = np.degrees(np.abs(cols["elevator_rad"]))
    after = t >= 1.0
    m["elevator_max_abs_deg"] = float(_nanmax(el_deg)) if el_deg.size else math.nan
    m["elevator_max_abs_after_1s_deg"] = float(_nanmax(el_deg[after])) if after.any() else math.nan
    m["throttle_max"] = float(_nanmax(cols["throttle"])) if t.size else math.nan
    m["throttle_min"] = float(_nanmin(cols["throttle"])) if t.size else math.nan
    m["flight_path_angle_max_abs_deg"] = float(np.degrees(_nanmax(np.abs(cols["flight_path_angle_rad"]))))
    m["altitude_max_abs_error_ft"] = float(_nanmax(np.abs(cols["altitude_ft"] - cols["altitude_ref_ft"])))
    m["altitude_max_abs_error_to_step_ft"] = float(_nanmax(np.abs(cols["altitude_ft"] - cols["altitude_cmd_ft"])))
    m["velocity_max_abs_error_ft_s"] = float(_nanmax(np.abs(cols["velocity_ft_s"] - cols["velocity_cmd_ft_s"])))
    m["altitude_tracking_rms_ft"] = float(np.sqrt(_nanmean((cols["altitude_ft"] - cols["altitude_ref_ft"]) ** 2)))
    m["velocity_tracking_rms_ft_s"] = float(np.sqrt(_nanmean((cols["velocity_ft_s"] - cols["velocity_ref_ft_s"]) ** 2)))
    m["elevator_rate_rms_deg_s"] = _rms_rate_deg_s(t, cols["elevator_rad"])
    m["elevator_saturated_s"] = float(elevator_saturated_s)
    m["throttle_saturated_s"] = float(throttle_saturated_s)
    m["wall_time_s"] = float(wall_time_s)
    return m
