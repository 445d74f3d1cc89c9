"""The falsification's figures (matplotlib, the ``report`` extra), drawn on Agg canvases:

* ``margin.png``: the smallest margin so far against the run count, for the search and for the
  baseline, the first failure of each marked; below, every run's margin;
* ``vehicles.png``: the worst vehicles of each method against the box, as parallel coordinates:
  one axis per searched key, from its ``low`` (bottom) to its ``high`` (top), in the normalised
  coordinate the search uses (log keys on a log scale), one line per vehicle coloured by its margin
  (red fails, blue passes);
* ``worst-response.png``: the worst run (``worst/``) in the layout of the paper's Fig. 1.
"""

from __future__ import annotations

from pathlib import Path

from hsavctl.falsification.plan import FalsifyPlan
from hsavctl.report.figures import new_figure, save_figure

__all__ = ["write_report", "WORST_LINES"]

WORST_LINES = 10
"""Vehicles of each method drawn in vehicles.png: its runs of smallest margin."""

_COLOURS = {"search": "tab:blue", "baseline": "tab:orange"}


def _margin_figure(rows: list[dict]):
    fig, axes = new_figure(2, 1, width_in=7.0, height_in=6.0)
    ax_best, ax_all = axes[:, 0]
    for method, colour in _COLOURS.items():
        rs = [r for r in rows if r["method"] == method]
        if not rs:
            continue
        runs, best, so_far = [], [], float("inf")
        for r in rs:
            so_far = min(so_far, r["margin"])
            runs.append(r["run"])
            best.append(so_far)
        ax_best.step(runs, best, where="post", color=colour, label=f"{method} ({len(rs)} runs)")
        first = next((r for r in rs if r["margin"] < 0), None)
        if first is not None:
            ax_best.plot([first["run"]], [first["margin"]], "o", color=colour, ms=6,
                         label=f"{method}: first failure, run {first['run']}")
        ax_all.plot(runs, [r["margin"] for r in rs], ".", color=colour, ms=3, alpha=0.6, label=method)
    for ax in (ax_best, ax_all):
        ax.axhline(0.0, color="k", lw=0.8, ls="--")
        ax.legend(loc="best", fontsize=7)
    ax_best.set_ylabel("smallest margin so far [-]")
    ax_all.set_ylabel("margin of each run [-]\n(< 0: fails, <= -1: did not finish)")
    ax_all.set_xlabel("runs")
    return fig


def _vehicles_figure(plan: FalsifyPlan, rows: list[dict]):
    from matplotlib import colormaps
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import TwoSlopeNorm

    names = plan.names
    fig, axes = new_figure(1, 1, width_in=max(5.0, 1.6 * len(names) + 2.0), height_in=4.5)
    ax = axes[0, 0]
    worst = []
    for method in _COLOURS:
        worst += sorted((r for r in rows if r["method"] == method), key=lambda r: (r["margin"], r["run"]))[:WORST_LINES]
    margins = [r["margin"] for r in worst]
    norm = TwoSlopeNorm(0.0, vmin=min([*margins, -0.1]), vmax=max([*margins, 0.1]))  # 0: white
    cmap = colormaps["coolwarm_r"]
    xs = list(range(len(names)))
    for r in sorted(worst, key=lambda r: -r["margin"]):  # the worst drawn last, on top
        ax.plot(xs, [r[f"u.{n}"] for n in names], "-" if r["method"] == "search" else "--",
                color=cmap(norm(r["margin"])), lw=1.4, marker="o", ms=3)
    for x, n in enumerate(names):
        rng = plan.falsify.search[n]
        ax.axvline(x, color="0.5", lw=0.8)
        ax.text(x, -0.04, f"{rng.low:g}", ha="center", va="top", fontsize=7)
        ax.text(x, 1.04, f"{rng.high:g}" + (" (log)" if rng.log else ""), ha="center", va="bottom", fontsize=7)
    ax.set_xticks(xs, names, rotation=20, ha="right", fontsize=7)
    ax.set_ylim(-0.12, 1.12)
    ax.set_ylabel("position in the box (normalised) [-]")
    ax.set_title(f"the {WORST_LINES} worst vehicles of the search (solid) and of the baseline (dashed)", fontsize=9)
    fig.colorbar(ScalarMappable(norm=norm, cmap=cmap), ax=ax).set_label("margin [-]")
    return fig


def write_report(folder: Path, plan: FalsifyPlan, rows: list[dict], worst_dir: Path) -> list[Path]:
    """Write the figures into ``folder``; return their paths."""
    from hsavctl.report.figures import load_run, paper_style, response_figure

    out = [save_figure(_margin_figure(rows), folder / "margin.png"),
           save_figure(_vehicles_figure(plan, rows), folder / "vehicles.png")]
    run = load_run(worst_dir)
    with paper_style():
        out.append(save_figure(response_figure([run], title=f"{plan.falsify.name}: the worst vehicle found"),
                               folder / "worst-response.png"))
    return out
