"""The panels of a run's figures and the grid that draws them: a :class:`Panel` is a title, a y
label and its :class:`Series` (actual, reference, command, other), each computed from a
:class:`~hsavctl.report.run_data.RunData`; :func:`_grid_figure` lays panels out row by row, for one
run or several overlaid (one colour per run, the role in the line style). The figures are
:mod:`hsavctl.report.figures` and :mod:`hsavctl.report.networks`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from hsavctl.report.canvas import decimate, new_figure
from hsavctl.report.run_data import RunData

ACTUAL_COLOUR, REFERENCE_COLOUR, COMMAND_COLOUR = "C0", "C3", "0.45"


@dataclass(frozen=True)
class Series:
    """One line of a panel: a role (actual, reference, command) and how to compute it from a run."""

    role: str
    label: str
    values: Any  # callable RunData -> np.ndarray | None


def _col(name: str, scale: float = 1.0):
    return lambda r: r.columns[name] * scale if name in r.columns else None


def _change(name: str, base: str):
    """``name - base[0]``: a change relative to the run's first sample."""
    return lambda r: (r.columns[name] - r.columns[base][0]) if r.has(name, base) else None


DEG = 180.0 / math.pi


@dataclass(frozen=True)
class Panel:
    title: str
    ylabel: str
    series: tuple[Series, ...]
    log_when_wide: bool = False
    """Use a log y axis when the positive values span more than :data:`LOG_SPAN` (weight norms)."""


LOG_SPAN = 30.0


_SINGLE_STYLE = {
    "actual": {"color": ACTUAL_COLOUR, "linestyle": "-", "linewidth": 1.6, "zorder": 3},
    # on top: tracking hides it
    "reference": {"color": REFERENCE_COLOUR, "linestyle": "--", "linewidth": 1.4, "zorder": 4},
    "command": {"color": COMMAND_COLOUR, "linestyle": ":", "linewidth": 1.2, "zorder": 1},
    "other": {"color": "C2", "linestyle": "-.", "linewidth": 1.2, "zorder": 2},
}
_OVERLAY_STYLE = {  # colour per run; the role shows in the line style
    "actual": {"linestyle": "-", "linewidth": 1.5, "zorder": 3},
    "reference": {"linestyle": "--", "linewidth": 1.1, "alpha": 0.9, "zorder": 4},
    "command": {"linestyle": ":", "linewidth": 1.0, "alpha": 0.8, "zorder": 1},
    "other": {"linestyle": "-.", "linewidth": 1.0, "alpha": 0.8, "zorder": 2},
}


def _same_curve(a: tuple[np.ndarray, np.ndarray], b: tuple[np.ndarray, np.ndarray]) -> bool:
    """Whether two (time, value) curves agree where both exist (a run that stopped early is a prefix)."""
    n = min(a[0].size, b[0].size)
    return n > 0 and bool(np.allclose(a[0][:n], b[0][:n], rtol=0.0, atol=1e-9)
                          and np.allclose(a[1][:n], b[1][:n], rtol=1e-9, atol=1e-9))


def _draw_panel(ax, panel: Panel, runs: Sequence[RunData], colours: Sequence[str]) -> None:
    single = len(runs) == 1
    lows, highs = [], []
    for s in panel.series:
        curves = [(run.columns["time_s"], y, colour, i)
                  for i, (run, colour) in enumerate(zip(runs, colours, strict=True))
                  if (y := s.values(run)) is not None]
        if not single and s.role != "actual" and curves:
            # references and commands the runs share are drawn once, in black, the longest one
            longest = max(curves, key=lambda c: c[0].size)
            if all(_same_curve(c[:2], longest[:2]) for c in curves):
                curves = [(longest[0], longest[1], "black", longest[3])]
            else:
                unique: list = []
                for c in curves:
                    if not any(_same_curve(c[:2], u[:2]) for u in unique):
                        unique.append(c)
                curves = unique
        for t, y, colour, i in curves:
            t, yy = decimate(t, y)
            if single:
                ax.plot(t, yy, label=s.label, **_SINGLE_STYLE[s.role])
            else:
                style = dict(_OVERLAY_STYLE[s.role])
                if s.role == "actual":  # earlier runs wider, so that coinciding runs stay visible
                    style["linewidth"] = 2.6 - 1.4 * i / max(len(runs) - 1, 1)
                ax.plot(t, yy, color=colour, **style)
            finite = yy[np.isfinite(yy)]
            if finite.size:
                lows.append(float(finite.min()))
                highs.append(float(finite.max()))
    if panel.log_when_wide and lows and min(lows) > 0.0 and max(highs) > LOG_SPAN * min(lows):
        ax.set_yscale("log")
    ax.set_title(panel.title)
    ax.set_ylabel(panel.ylabel)
    ax.set_xlabel("time [s]")
    ax.tick_params(labelbottom=True)
    t_end = max(float(r.columns["time_s"][-1]) for r in runs)
    t_start = min(float(r.columns["time_s"][0]) for r in runs)
    ax.set_xlim(t_start, t_end if t_end > t_start else t_start + 1.0)
    if single and len(panel.series) > 1 and ax.get_legend_handles_labels()[0]:
        ax.legend(loc="best")


def _status_note(run: RunData, *, reason: bool = True) -> str:
    if run.status == "ok":
        return ""
    stop = run.summary.get("stop_time_s")
    when = f" at t = {stop:.3g} s" if isinstance(stop, (int, float)) else ""
    return f"  [{run.status}{when}{': ' + run.reason if reason and run.reason else ''}]"


def _grid_figure(layout, panels: dict[str, Panel], runs: Sequence[RunData], colours: Sequence[str],
                 title: str, subtitle: str = ""):
    fig, axes = new_figure(len(layout), len(layout[0]), width_in=11.0, height_in=3.0 * len(layout) + 0.9)
    for row, keys in enumerate(layout):
        for col, key in enumerate(keys):
            _draw_panel(axes[row][col], panels[key], runs, colours)
    fig.suptitle(title + (f"\n{subtitle}" if subtitle else ""), fontweight="bold")
    return fig
