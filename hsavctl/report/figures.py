"""A run's figures in the layout of the paper's Fig. 1 and Fig. 2.

``figure-response.png`` is a 3 x 2 grid whose first two rows are the paper's 2 x 2 figure:

    flight-path angle gamma vs gamma_d [deg] | change of the stepped output vs its reference
    elevator deflection [deg]                | throttle setting and command [-]
    change of the other output [ft or ft/s]  | angle of attack [deg]

The stepped output is altitude for an altitude step (paper Fig. 1) and velocity for a velocity
step (paper Fig. 2); changes are relative to the first sample. ``figure-internals.png`` shows the
DSC surfaces S1-S3, the velocity error and the norms of the four RBF networks' weights (drawn for
the kinds with those signals: the weights only with networks). ``figure-networks.png`` (kinds with
networks) sets each network against the plant's function it stands for (drawn by
:mod:`hsavctl.report.networks`).

The panels and the grid that draws them are :mod:`hsavctl.report.panels`; reading a run is
:mod:`hsavctl.report.run_data`, the matplotlib canvas and style :mod:`hsavctl.report.canvas`; their
public names are importable from here too.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from hsavctl.report.canvas import (
    INSTALL_HINT,
    MAX_POINTS,
    PAPER_RC,
    decimate,
    matplotlib_api,
    new_figure,
    paper_style,
    save_figure,
)
from hsavctl.report.networks import networks_figure
from hsavctl.report.panels import ACTUAL_COLOUR, DEG, Panel, Series, _change, _col, _grid_figure, _status_note
from hsavctl.report.run_data import REQUIRED_COLUMNS, RunData, is_run_dir, load_run

__all__ = ["RunData", "load_run", "is_run_dir", "matplotlib_api", "paper_style", "response_figure",
           "internals_figure", "networks_figure", "controller_kind", "paper_note", "save_figure", "write_run_figures",
           "RESPONSE_PNG", "INTERNALS_PNG", "NETWORKS_PNG",
           # re-exported from run_data and canvas
           "REQUIRED_COLUMNS", "INSTALL_HINT", "MAX_POINTS", "PAPER_RC", "decimate", "new_figure"]

RESPONSE_PNG = "figure-response.png"
INTERNALS_PNG = "figure-internals.png"
NETWORKS_PNG = "figure-networks.png"
LAW_PNG = "figure-law.png"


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

# Which figures a run has signals for, by the columns its law records (hsavctl/law.py): the surfaces
# S1-S3 (the DSC kinds and backstepping: control/common.py SURFACE_SIGNALS), the networks' weights
# (the kinds with networks) and the terms the DSC used (control/common.py TERM_SIGNALS).
SURFACE_COLUMN = "s1_rad"
WEIGHT_COLUMN = "gf1_weight_norm"
TERM_COLUMN = "gf1_output_rad"


PAPER_FIG2_THROTTLE_MAX = 2.5  # the throttle's peak in the paper's Fig. 2 (read from the figure)


def paper_note(run: RunData) -> str:
    """What this run shows differently from the paper's figure of its layout, with where it is
    explained ("" when nothing is known to differ): the throttle of a velocity step (paper Fig. 2)."""
    if stepped_output(run) != "velocity" or "throttle" not in run.columns:
        return ""
    peak = float(np.nanmax(run.columns["throttle"]))
    ctl = run.scenario.get("controller")
    vel = ctl.get("velocity") if isinstance(ctl, dict) else None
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
    if len(labels) != len(runs):
        raise ValueError(f"{len(labels)} labels for {len(runs)} runs")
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
                   for c, lab, r in zip(colours, labels, runs, strict=True)]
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
    layout = INTERNALS_LAYOUT if run.has(WEIGHT_COLUMN) else SURFACES_LAYOUT
    return _grid_figure(layout, INTERNAL_PANELS, [run], [ACTUAL_COLOUR],
                        title or f"{run.scenario_name}: DSC internals", _status_note(run).strip())


def own_columns(run: RunData) -> list[str]:
    """The columns of the run's law (hsavctl/law.py: its states and signals), in their order: those
    hsavctl's tables do not declare, less those the DSC figures draw (surfaces, weights, terms)."""
    from hsavctl.declarations import SIGNALS

    known = {sg.column for sg in SIGNALS if sg.column}
    drawn = set(DSC_FIGURE_COLUMNS) if run.has(SURFACE_COLUMN) else set()
    return [c for c in run.columns if c not in known and c not in drawn]


# The law's columns the DSC figures draw (figure-internals.png, figure-networks.png).
DSC_FIGURE_COLUMNS = ("s1_rad", "s2_rad", "s3_rad_s", "gf1_weight_norm", "g1_weight_norm", "gf3_weight_norm",
                      "g3_weight_norm", "gf1_output_rad", "g1_output_s", "gf3_output_rad", "g3_output_s2")


def law_figure(run: RunData, *, title: str | None = None):
    """The states and signals of a law of hsavctl/law.py, one panel each, against time."""
    names = own_columns(run)
    panels = {n: Panel(n.replace("_", " "), n, (Series("actual", n, _col(n)),)) for n in names}
    width = 2 if len(names) % 2 == 0 else 1
    layout = tuple(tuple(names[i:i + width]) for i in range(0, len(names), width))
    return _grid_figure(layout, panels, [run], [ACTUAL_COLOUR],
                        title or f"{run.scenario_name}: {controller_kind(run).rpartition(':')[2]} law's own signals",
                        _status_note(run).strip())


def write_run_figures(run_dir: Path, out_dir: Path | None = None) -> list[Path]:
    """Draw and write ``figure-response.png`` of ``run_dir`` and the figures its controller kind has
    signals for: ``figure-internals.png`` (the kinds with DSC surfaces), ``figure-networks.png``
    (the kinds with networks) and ``figure-law.png`` (a law of hsavctl/law.py with states or
    signals of its own).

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
        if run.has(SURFACE_COLUMN):
            written.append(save_figure(internals_figure(run), out_dir / INTERNALS_PNG))
        if run.has(TERM_COLUMN) and run.has(WEIGHT_COLUMN):  # the kinds with networks
            written.append(save_figure(networks_figure(run), out_dir / NETWORKS_PNG))
        if own_columns(run):
            written.append(save_figure(law_figure(run), out_dir / LAW_PNG))
    return written
