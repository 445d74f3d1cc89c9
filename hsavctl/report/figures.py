"""A run's figures in the layout of the paper's Fig. 1 and Fig. 2.

``figure-response.png`` is a 3 x 2 grid whose first two rows are the paper's 2 x 2 figure:

    flight-path angle gamma vs gamma_d [deg] | change of the stepped output vs its reference
    elevator deflection [deg]                | throttle setting and command [-]
    change of the other output [ft or ft/s]  | angle of attack [deg]

The stepped output is altitude for an altitude step (paper Fig. 1) and velocity for a velocity
step (paper Fig. 2); changes are relative to the first sample. ``figure-internals.png`` shows the
DSC surfaces S1-S3, the velocity error and the norms of the four RBF networks' weights (drawn for
the kinds with those signals: the weights only with networks). ``figure-networks.png`` (kinds with
networks) sets each network against the plant's function it stands for.

Reading a run is :mod:`hsavctl.report.run_data`, the matplotlib canvas and style
:mod:`hsavctl.report.canvas`; their names are importable from here too.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hsavctl.report.canvas import (INSTALL_HINT, MAX_POINTS, PAPER_RC, decimate, matplotlib_api, new_figure,
                                   paper_style, save_figure)
from hsavctl.report.run_data import REQUIRED_COLUMNS, RunData, is_run_dir, load_run

__all__ = ["RunData", "load_run", "is_run_dir", "matplotlib_api", "paper_style", "response_figure",
           "internals_figure", "networks_figure", "controller_kind", "paper_note", "save_figure", "write_run_figures", "RESPONSE_PNG",
           "INTERNALS_PNG", "NETWORKS_PNG",
           # re-exported from run_data and canvas
           "REQUIRED_COLUMNS", "INSTALL_HINT", "MAX_POINTS", "PAPER_RC", "decimate", "new_figure"]

RESPONSE_PNG = "figure-response.png"
INTERNALS_PNG = "figure-internals.png"
NETWORKS_PNG = "figure-networks.png"

ACTUAL_COLOUR, REFERENCE_COLOUR, COMMAND_COLOUR = "C0", "C3", "0.45"


# ---------------------------------------------------------------- the response panels


def stepped_output(run: RunData) -> str:
    """``"velocity"`` when only the velocity command changes (paper Fig. 2), else ``"altitude"``."""
    def departs(cmd: str, actual: str) -> bool:
        # a step at t = 0 makes the command constant: compare it with the initial state instead
        c = run.columns.get(cmd)
        if c is None or not c.size:
            return False
        y0 = float(run.columns[actual][0])
        return float(np.max(np.abs(c - y0))) > 1e-9 * max(1.0, abs(y0))

    if departs("velocity_cmd_ft_s", "velocity_ft_s") and not departs("altitude_cmd_ft", "altitude_ft"):
        return "velocity"
    return "altitude"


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


PANELS: dict[str, Panel] = {
    "gamma": Panel("Flight-path angle", r"$\gamma$ [deg]", (
        Series("actual", r"actual $\gamma$", _col("flight_path_angle_rad", DEG)),
        Series("reference", r"desired $\gamma_d$", _col("flight_path_angle_ref_rad", DEG)))),
    "altitude": Panel("Altitude change", r"$h - h_0$ [ft]", (
        Series("actual", "actual", _change("altitude_ft", "altitude_ft")),
        Series("reference", r"reference $h_d$", _change("altitude_ref_ft", "altitude_ft")),
        Series("command", "command (step)", _change("altitude_cmd_ft", "altitude_ft")))),
    "velocity": Panel("Velocity change", r"$V - V_0$ [ft/s]", (
        Series("actual", "actual", _change("velocity_ft_s", "velocity_ft_s")),
        Series("reference", r"reference $V_d$", _change("velocity_ref_ft_s", "velocity_ft_s")),
        Series("command", "command (step)", _change("velocity_cmd_ft_s", "velocity_ft_s")))),
    "elevator": Panel("Elevator deflection", r"$\delta_e$ [deg]", (
        Series("actual", r"applied $\delta_e$", _col("elevator_rad", DEG)),)),
    "throttle": Panel("Throttle setting", r"$\beta$ [-]", (
        Series("actual", r"actual $\beta$", _col("throttle")),
        Series("reference", r"command $\beta_c$", _col("throttle_cmd")))),
    "alpha": Panel("Angle of attack", r"$\alpha$ [deg]", (
        Series("actual", r"actual $\alpha$", _col("angle_of_attack_rad", DEG)),)),
}

INTERNAL_PANELS: dict[str, Panel] = {
    "s1": Panel(r"Surface $S_1 = \gamma - \gamma_d$", r"$S_1$ [deg]", (
        Series("actual", "$S_1$", _col("s1_rad", DEG)),)),
    "s2": Panel(r"Surface $S_2 = \theta - z_2$", r"$S_2$ [deg]", (
        Series("actual", "$S_2$", _col("s2_rad", DEG)),)),
    "s3": Panel(r"Surface $S_3 = q - z_3$", r"$S_3$ [deg/s]", (
        Series("actual", "$S_3$", _col("s3_rad_s", DEG)),)),
    "verr": Panel(r"Velocity error $V_d - V$", r"$e_V$ [ft/s]", (
        Series("actual", "$V_d - V$", _col("velocity_error_ft_s")),)),
    "w_gamma": Panel("RBF weight norms, flight-path subsystem", r"$\|W\|_2$ [-]", (
        Series("actual", r"$\|W_{gf1}\|$", _col("gf1_weight_norm")),
        Series("reference", r"$\|W_{g1}\|$", _col("g1_weight_norm"))), log_when_wide=True),
    "w_pitch": Panel("RBF weight norms, pitch-rate subsystem", r"$\|W\|_2$ [-]", (
        Series("actual", r"$\|W_{gf3}\|$", _col("gf3_weight_norm")),
        Series("reference", r"$\|W_{g3}\|$", _col("g3_weight_norm"))), log_when_wide=True),
}


def response_layout(primary: str) -> tuple[tuple[str, str], ...]:
    """The panel keys, row by row; ``primary`` is the stepped output ("altitude" or "velocity")."""
    other = "velocity" if primary == "altitude" else "altitude"
    return (("gamma", primary), ("elevator", "throttle"), (other, "alpha"))


INTERNALS_LAYOUT = (("s1", "s2"), ("s3", "verr"), ("w_gamma", "w_pitch"))
SURFACES_LAYOUT = INTERNALS_LAYOUT[:2]  # a kind without networks (dsc-nominal, backstepping): no weight panels

# Which figures a controller kind has signals for (declarations.KINDS): the surfaces S1-S3 (the DSC
# steps and backstepping), the networks' weights and outputs (the kinds with networks).
SURFACE_KINDS = ("dsc-nn", "dsc-nn-cf", "dsc-nominal", "backstepping")
NETWORK_KINDS = ("dsc-nn", "dsc-nn-cf")


REL_ERROR_FLOOR = 1e-6  # the relative error panel's floor (at trim the fit is exact: 1e-16)


def _relative_error(net: str, unit: str):
    def values(r: RunData):
        err, true = f"{net}_error_{unit}", f"{net}_true_{unit}"
        if not r.has(err, true):
            return None
        return np.maximum(np.abs(r.columns[err]) / np.maximum(np.abs(r.columns[true]), 1e-300), REL_ERROR_FLOOR)
    return values


def _share(terms: str, total: str):
    """|change of the terms part| / (|its change| + |feedback part|): the terms part's change from
    the first sample (at trim it holds the trim value, and the feedback part total - terms is 0)."""
    def values(r: RunData):
        if not r.has(terms, total):
            return None
        t = np.abs(r.columns[terms] - r.columns[terms][0])
        fb = np.abs(r.columns[total] - r.columns[terms])
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(t + fb > 0.0, t / (t + fb), np.nan)
    return values


def _feedback(terms: str, total: str, scale: float = 1.0):
    return lambda r: (r.columns[total] - r.columns[terms]) * scale if r.has(terms, total) else None


# network: (what it stands for, its column suffix, the axis's unit, the factor to it)
_NETWORK_TERMS = {"gf1": (r"f_1/g_1", "rad", "deg", DEG), "g1": (r"1/g_1", "s", "s", 1.0),
                  "gf3": (r"f_3/g_3", "rad", "deg", DEG), "g3": (r"1/g_3", "s2", "s$^2$", 1.0)}


def _network_panel(net: str) -> Panel:
    what, suffix, unit, factor = _NETWORK_TERMS[net]
    return Panel(rf"{net} network vs the plant's ${what}$", rf"${what}$ [{unit}]", (
        Series("actual", rf"network $\hat W_{{{net}}}^T\xi$", _col(f"{net}_output_{suffix}", factor)),
        Series("reference", rf"plant ${what}$", _col(f"{net}_true_{suffix}", factor))))


NETWORK_PANELS: dict[str, Panel] = {
    **{net: _network_panel(net) for net in _NETWORK_TERMS},
    "x2_split": Panel(r"Virtual control $\bar x_2$: networks vs feedback", r"[deg]", (
        Series("actual", r"networks $-\hat{gf}_1 + \hat g_1 \dot\gamma_d$", _col("virtual_pitch_angle_terms_rad", DEG)),
        Series("reference", r"feedback $-k_1 S_1$", _feedback("virtual_pitch_angle_terms_rad",
                                                               "virtual_pitch_angle_rad", DEG)))),
    "elev_split": Panel(r"Elevator command: networks vs feedback", r"[deg]", (
        Series("actual", r"networks $-\hat{gf}_3 + \hat g_3 \dot z_3$", _col("elevator_cmd_terms_rad", DEG)),
        Series("reference", r"feedback $-k_3 S_3$", _feedback("elevator_cmd_terms_rad", "elevator_cmd_rad", DEG)))),
    "rel_error": Panel("Relative approximation error |network - plant| / |plant| (floor 1e-6)", "[-]", (
        Series("actual", "gf1", _relative_error("gf1", "rad")),
        Series("reference", "g1", _relative_error("g1", "s")),
        Series("command", "gf3", _relative_error("gf3", "rad")),
        Series("other", "g3", _relative_error("g3", "s2"))), log_when_wide=True),
    "share": Panel("Networks' share of the control's change from trim",
                   r"|$\Delta$networks| / (|$\Delta$networks| + |feedback|)", (
        Series("actual", r"in $\bar x_2$", _share("virtual_pitch_angle_terms_rad", "virtual_pitch_angle_rad")),
        Series("reference", "in the elevator", _share("elevator_cmd_terms_rad", "elevator_cmd_rad")))),
}
NETWORKS_LAYOUT = (("gf1", "g1"), ("gf3", "g3"), ("x2_split", "elev_split"), ("rel_error", "share"))

_SINGLE_STYLE = {
    "actual": dict(color=ACTUAL_COLOUR, linestyle="-", linewidth=1.6, zorder=3),
    "reference": dict(color=REFERENCE_COLOUR, linestyle="--", linewidth=1.4, zorder=4),  # on top: tracking hides it
    "command": dict(color=COMMAND_COLOUR, linestyle=":", linewidth=1.2, zorder=1),
    "other": dict(color="C2", linestyle="-.", linewidth=1.2, zorder=2),
}
_OVERLAY_STYLE = {  # colour per run; the role shows in the line style
    "actual": dict(linestyle="-", linewidth=1.5, zorder=3),
    "reference": dict(linestyle="--", linewidth=1.1, alpha=0.9, zorder=4),
    "command": dict(linestyle=":", linewidth=1.0, alpha=0.8, zorder=1),
    "other": dict(linestyle="-.", linewidth=1.0, alpha=0.8, zorder=2),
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
        curves = [(run.columns["time_s"], y, colour, i) for i, (run, colour) in enumerate(zip(runs, colours))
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


PAPER_FIG2_THROTTLE_MAX = 2.5  # the throttle's peak in the paper's Fig. 2 (read from the figure)


def paper_note(run: RunData) -> str:
    """What this run shows differently from the paper's figure of its layout, with where it is
    explained ("" when nothing is known to differ): the throttle of a velocity step (paper Fig. 2)."""
    if stepped_output(run) != "velocity" or "throttle" not in run.columns:
        return ""
    peak = float(np.nanmax(run.columns["throttle"]))
    vel = (run.scenario.get("controller") or {}).get("velocity") if isinstance(run.scenario.get("controller"), dict) else None
    scale = vel.get("error_scale_ft_s") if isinstance(vel, dict) else None
    unit = f"PI error in units of {scale:g} ft/s" if isinstance(scale, (int, float)) else "this run's PI error"
    return (f"Differs from the paper's Fig. 2: its throttle reaches about {PAPER_FIG2_THROTTLE_MAX:g}, here {peak:.2f} "
            f"({unit}).\nWhy: docs/differences-from-the-paper.md; the paper's unit: scenarios/fig2-paper-throttle.yaml")


def response_figure(runs: Sequence[RunData], *, labels: Sequence[str] | None = None, title: str | None = None):
    """The closed-loop response (see the module docstring) of one run, or of several overlaid.

    Args:
        runs: one run, or several to compare (one colour each; layout from the first run).
        labels: legend labels of the runs (default: the run folder names).
        title: the figure title (default: the scenario name).

    Returns:
        a matplotlib ``Figure`` (draw inside :func:`paper_style`).
    """
    runs = list(runs)
    labels = list(labels) if labels is not None else [r.path.name for r in runs]
    primary = stepped_output(runs[0])
    fig_no = "Fig. 2" if primary == "velocity" else "Fig. 1"
    if len(runs) == 1:
        run = runs[0]
        note = paper_note(run)
        return _grid_figure(response_layout(primary), PANELS, runs, [ACTUAL_COLOUR],
                            title or f"{run.scenario_name}: closed-loop response",
                            (run.description or f"layout of the paper's {fig_no}") + _status_note(run)
                            + (f"\n{note}" if note else ""))
    colours = [f"C{i % 10}" for i in range(len(runs))]
    names = {r.scenario_name for r in runs}
    default_title = (f"{names.pop()}: {len(runs)} runs compared" if len(names) == 1
                     else "Comparison: " + ", ".join(labels))
    fig = _grid_figure(response_layout(primary), PANELS, runs, colours, title or default_title,
                       f"layout of the paper's {fig_no}")
    _, _, Line2D, _ = matplotlib_api()
    runs_legend = [Line2D([], [], color=c, linewidth=2.2, label=lab + _status_note(r, reason=False))
                   for c, lab, r in zip(colours, labels, runs)]
    fig.legend(handles=runs_legend, loc="outside lower center", ncols=min(len(runs), 3), frameon=False,
               fontsize=PAPER_RC["legend.fontsize"] + 1)
    styles = [Line2D([], [], color="0.3", linestyle="-", label="actual"),
              Line2D([], [], color="0.3", linestyle="--", label="reference / desired / command"),
              Line2D([], [], color="0.3", linestyle=":", label="step command"),
              Line2D([], [], color="black", linestyle="--", label="black: shared by all runs")]
    fig.axes[0].legend(handles=styles, loc="best")
    return fig


def controller_kind(run: RunData) -> str:
    """The run's ``controller.kind`` from its scenario.yaml ("" when unknown)."""
    ctl = run.scenario.get("controller")
    return str(ctl.get("kind") or "") if isinstance(ctl, dict) else ""


def internals_figure(run: RunData, *, title: str | None = None):
    """The DSC internals of one run: surfaces S1-S3, velocity error and, for the kinds with networks,
    the RBF weight norms."""
    layout = INTERNALS_LAYOUT if controller_kind(run) in NETWORK_KINDS else SURFACES_LAYOUT
    return _grid_figure(layout, INTERNAL_PANELS, [run], [ACTUAL_COLOUR],
                        title or f"{run.scenario_name}: DSC internals", _status_note(run).strip())


def networks_figure(run: RunData, *, title: str | None = None):
    """The networks judged (docs/design-choices.md): each network's output against the simulated
    plant's function it stands for along the trajectory, x2_bar and the elevator command split into
    the networks' part and the feedback part, the relative approximation error and the networks'
    share of the control."""
    return _grid_figure(NETWORKS_LAYOUT, NETWORK_PANELS, [run], [ACTUAL_COLOUR],
                        title or f"{run.scenario_name}: the networks against the plant", _status_note(run).strip())


def write_run_figures(run_dir: Path, out_dir: Path | None = None) -> list[Path]:
    """Draw and write ``figure-response.png`` of ``run_dir`` and the figures its controller kind has
    signals for: ``figure-internals.png`` (the kinds with DSC surfaces) and ``figure-networks.png``
    (the kinds with networks).

    Args:
        run_dir: a run directory written by ``hsavctl run``.
        out_dir: where to write (default: the run directory).

    Returns:
        the paths written.

    Raises:
        InputError: not a run directory, or matplotlib missing.
    """
    run = load_run(run_dir)
    matplotlib_api()
    out_dir = Path(out_dir) if out_dir is not None else run.path
    written = []
    with paper_style():
        written.append(save_figure(response_figure([run]), out_dir / RESPONSE_PNG))
        kind = controller_kind(run)
        if kind in SURFACE_KINDS:
            written.append(save_figure(internals_figure(run), out_dir / INTERNALS_PNG))
        if kind in NETWORK_KINDS and run.has("gf1_output_rad"):  # runs written before these columns have none
            written.append(save_figure(networks_figure(run), out_dir / NETWORKS_PNG))
    return written
