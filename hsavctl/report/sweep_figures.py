"""A sweep's figures: envelope.png (every run's altitude and velocity change with the min / max
envelope and the median) and histograms.png (one histogram per metric, pass / fail stacked, the
criteria's bounds as vertical lines)."""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass

import numpy as np

from hsavctl.errors import InputError
from hsavctl.report import figures as F
from hsavctl.report.sweep_data import SweepData, _number, axis_label, fmt, metric_values
from hsavctl.sim.metrics import headline_metrics

__all__ = ["envelope_figure", "histogram_metrics", "histograms_figure", "pass_rates_figure", "paired_figure",
           "MAX_RUNS_DRAWN", "MAX_RUNS_READ", "ENVELOPE_POINTS"]

MAX_RUNS_DRAWN = 500  # thin lines drawn in envelope.png (failing runs first); the envelope uses all read
MAX_RUNS_READ = 5000  # time series read for the envelope
ENVELOPE_POINTS = 1200  # samples of the common time grid the runs are interpolated onto
_ENVELOPE_COLUMNS = ("time_s", "altitude_ft", "velocity_ft_s", "altitude_ref_ft", "velocity_ref_ft_s")


@dataclass(frozen=True)
class _Traces:
    t_s: np.ndarray  # common grid
    dh_ft: np.ndarray  # runs x grid, NaN after a run's end
    dv_ft_s: np.ndarray
    passed: np.ndarray  # bool per run
    arms: list  # arm per run (None without arms)
    ref_t_s: np.ndarray | None
    ref_dh_ft: np.ndarray | None
    ref_dv_ft_s: np.ndarray | None
    unreadable: int


def _read_traces(sweep: SweepData) -> _Traces:
    runs, passed, arms, unreadable = [], [], [], 0
    for row in sweep.rows[:MAX_RUNS_READ]:
        try:
            run = F.load_run(sweep.run_dir(row), columns=_ENVELOPE_COLUMNS)
        except InputError:
            unreadable += 1
            continue
        if run.columns["time_s"].size:
            runs.append(run)
            passed.append(sweep.passed(row))
            arms.append(row.get("arm"))
    if not runs:
        empty = np.zeros((0, 2))
        return _Traces(np.array([0.0, 1.0]), empty, empty, np.zeros(0, bool), [], None, None, None, unreadable)
    t_end = max(float(r.columns["time_s"][-1]) for r in runs)
    t_start = min(float(r.columns["time_s"][0]) for r in runs)
    grid = np.linspace(t_start, t_end if t_end > t_start else t_start + 1.0, ENVELOPE_POINTS)

    def on_grid(run, y):
        t = run.columns["time_s"]
        out = np.interp(grid, t, y)
        out[(grid > t[-1]) | (grid < t[0])] = np.nan  # a diverged run stops early
        return out

    dh = np.array([on_grid(r, r.columns["altitude_ft"] - r.columns["altitude_ft"][0]) for r in runs])
    dv = np.array([on_grid(r, r.columns["velocity_ft_s"] - r.columns["velocity_ft_s"][0]) for r in runs])
    longest = max(runs, key=lambda r: r.columns["time_s"][-1])
    c = longest.columns
    ref_dh = c["altitude_ref_ft"] - c["altitude_ft"][0] if "altitude_ref_ft" in c else None
    ref_dv = c["velocity_ref_ft_s"] - c["velocity_ft_s"][0] if "velocity_ref_ft_s" in c else None
    return _Traces(grid, dh, dv, np.array(passed, bool), arms, c["time_s"], ref_dh, ref_dv, unreadable)


def _finish_panel(ax, traces: _Traces, ref, title: str, ylabel: str) -> None:
    """The reference (dashed), the title, the labels and the time axis of an envelope panel."""
    if ref is not None and traces.ref_t_s is not None:
        rt, rr = F.decimate(traces.ref_t_s, ref)
        ax.plot(rt, rr, color="0.2", linestyle="--", linewidth=1.2, zorder=6)
    ax.set_title(title)
    ax.set_ylabel(ylabel)
    ax.set_xlabel("time [s]")
    ax.tick_params(labelbottom=True)
    ax.set_xlim(traces.t_s[0], traces.t_s[-1])


def _drawn_indices(passed: np.ndarray) -> np.ndarray:
    """At most MAX_RUNS_DRAWN runs: every failing one first (up to the cap), then evenly spaced passing ones."""
    fail, ok = np.flatnonzero(~passed), np.flatnonzero(passed)
    fail = fail[:MAX_RUNS_DRAWN]
    room = MAX_RUNS_DRAWN - fail.size
    if ok.size > room:
        ok = ok[np.unique(np.linspace(0, ok.size - 1, room).round().astype(int))] if room > 0 else ok[:0]
    return np.concatenate([ok, fail])  # failing runs drawn last, on top


def envelope_figure(sweep: SweepData, traces: _Traces | None = None):
    """All runs' altitude and velocity change vs time (thin lines) with the min/max envelope and
    median; with arms, each arm in its colour with its own envelope and median."""
    traces = traces or _read_traces(sweep)
    if sweep.arms:
        return _arm_envelope_figure(sweep, traces)
    fig, axes = F.new_figure(2, 1, width_in=10.0, height_in=7.6)
    n_read = traces.dh_ft.shape[0]
    drawn = _drawn_indices(traces.passed)
    alpha = float(np.clip(6.0 / max(len(drawn), 1), 0.04, 0.5))
    panels = ((axes[0][0], traces.dh_ft, traces.ref_dh_ft, "Altitude change", r"$h - h_0$ [ft]"),
              (axes[1][0], traces.dv_ft_s, traces.ref_dv_ft_s, "Velocity change", r"$V - V_0$ [ft/s]"))
    _, _, Line2D, _ = F.matplotlib_api()
    from matplotlib.patches import Patch

    for ax, data, ref, title, ylabel in panels:
        t = traces.t_s
        for i in drawn:  # failing runs above the envelope's edges: they are what the reader looks for
            ok = bool(traces.passed[i])
            ax.plot(t, data[i], color="C0" if ok else "C3", linewidth=0.6 if ok else 0.9,
                    alpha=alpha if ok else max(alpha, 0.6), zorder=2 if ok else 7)
            last = np.flatnonzero(np.isfinite(data[i]))
            if last.size and last[-1] < t.size - 1:  # stopped early (diverged or failed): mark where
                ax.plot(t[last[-1]], data[i][last[-1]], marker="x", color="C3", markersize=7,
                        linestyle="none", zorder=8)
        if n_read:
            with warnings.catch_warnings():  # all-NaN columns once every run has stopped
                warnings.simplefilter("ignore", RuntimeWarning)
                lo, hi, med = np.nanmin(data, 0), np.nanmax(data, 0), np.nanmedian(data, 0)
            ax.fill_between(t, lo, hi, color="C0", alpha=0.12, linewidth=0, zorder=1)
            ax.plot(t, lo, color="C0", linewidth=1.0, zorder=4)
            ax.plot(t, hi, color="C0", linewidth=1.0, zorder=4)
            ax.plot(t, med, color="black", linewidth=1.4, zorder=5)
        _finish_panel(ax, traces, ref, title, ylabel)
    handles = [Line2D([], [], color="C0", linewidth=1.0, label="passing run"),
               Line2D([], [], color="C3", linewidth=1.0, label="failing run"),
               Patch(color="C0", alpha=0.25, label="min / max envelope"),
               Line2D([], [], color="black", linewidth=1.4, label="median"),
               Line2D([], [], color="0.2", linestyle="--", label="reference"),
               Line2D([], [], color="C3", marker="x", linestyle="none", label="run stopped early")]
    axes[0][0].legend(handles=handles, loc="best")
    note = f"{len(drawn)} of {sweep.runs} runs drawn, envelope of {n_read}"
    if traces.unreadable:
        note += f"; {traces.unreadable} without a readable time series"
    fig.suptitle(f"{sweep.name}: response envelope\n{note}", fontweight="bold")
    return fig


_ARM_STYLES = ("-", "--", "-.", ":", (0, (5, 1, 1, 1)))


def _arm_style(sweep: SweepData, arm: str):
    """The line style of an arm's median (arms whose medians coincide stay visible)."""
    return _ARM_STYLES[sweep.arms.index(arm) % len(_ARM_STYLES)] if arm in sweep.arms else "-"


def _arm_envelope_figure(sweep: SweepData, traces: _Traces):
    fig, axes = F.new_figure(2, 1, width_in=10.0, height_in=7.6)
    _, _, Line2D, _ = F.matplotlib_api()
    from matplotlib.patches import Patch

    arms = np.array([str(a) for a in traces.arms], dtype=object)
    per_arm = max(1, MAX_RUNS_DRAWN // max(len(sweep.arms), 1))
    panels = ((axes[0][0], traces.dh_ft, traces.ref_dh_ft, "Altitude change", r"$h - h_0$ [ft]"),
              (axes[1][0], traces.dv_ft_s, traces.ref_dv_ft_s, "Velocity change", r"$V - V_0$ [ft/s]"))
    t = traces.t_s
    for ax, data, ref, title, ylabel in panels:
        for arm in sweep.arms:
            colour = sweep.arm_colour(arm)
            idx = np.flatnonzero(arms == arm)
            if not idx.size:
                continue
            drawn = idx[np.unique(np.linspace(0, idx.size - 1, min(per_arm, idx.size)).round().astype(int))]
            alpha = float(np.clip(4.0 / max(len(drawn), 1), 0.03, 0.4))
            for i in drawn:
                ax.plot(t, data[i], color=colour, linewidth=0.5, alpha=alpha, zorder=2)
                last = np.flatnonzero(np.isfinite(data[i]))
                if last.size and last[-1] < t.size - 1:  # stopped early (diverged or failed)
                    ax.plot(t[last[-1]], data[i][last[-1]], marker="x", color=colour, markersize=6,
                            linestyle="none", zorder=8)
            with warnings.catch_warnings():  # all-NaN columns once every run of the arm has stopped
                warnings.simplefilter("ignore", RuntimeWarning)
                lo, hi, med = (np.nanmin(data[idx], 0), np.nanmax(data[idx], 0), np.nanmedian(data[idx], 0))
            ax.fill_between(t, lo, hi, color=colour, alpha=0.10, linewidth=0, zorder=1)
            ax.plot(t, med, color=colour, linewidth=1.8, linestyle=_arm_style(sweep, arm), zorder=5)
        _finish_panel(ax, traces, ref, title, ylabel)
    handles = [Line2D([], [], color=sweep.arm_colour(a), linewidth=1.8, linestyle=_arm_style(sweep, a),
                      label=f"{a} ({int(np.sum(arms == a))} runs): median") for a in sweep.arms]
    handles += [Patch(color="0.5", alpha=0.25, label="min / max envelope of an arm"),
                Line2D([], [], color="0.2", linestyle="--", label="reference"),
                Line2D([], [], color="0.3", marker="x", linestyle="none", label="run stopped early")]
    axes[0][0].legend(handles=handles, loc="best", fontsize=8)
    note = f"{len(sweep.arms)} arms on common vehicles, up to {per_arm} runs drawn per arm"
    if traces.unreadable:
        note += f"; {traces.unreadable} without a readable time series"
    fig.suptitle(f"{sweep.name}: response envelope by arm\n{note}", fontweight="bold")
    return fig


def histogram_metrics(sweep: SweepData) -> list[str]:
    """The criteria's metrics, then the registry's headline metrics the sweep has (those with at least
    one value)."""
    present = set(sweep.metrics) | (set(sweep.rows[0]) if sweep.rows else set())
    names = [c for c in sweep.criteria if c in present]
    names += [m for m in headline_metrics() if m in sweep.metrics and m not in names
              and metric_values(sweep, m).size]
    return names


def histograms_figure(sweep: SweepData):
    """One histogram per metric (pass/fail stacked), criteria bounds as vertical lines."""
    names = histogram_metrics(sweep) or sweep.metrics[:6]
    ncols = 3 if len(names) > 4 else max(1, min(2, len(names)))
    nrows = max(1, math.ceil(len(names) / ncols))
    Figure, FigureCanvasAgg, _, _ = F.matplotlib_api()
    fig = Figure(figsize=(4.0 * ncols, 3.1 * nrows + 0.8), layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, ncols, squeeze=False)
    for k, ax in enumerate(axes.flat):
        if k >= len(names):
            ax.set_visible(False)
            continue
        name = names[k]
        ok_vals = np.array([v for r in sweep.rows if sweep.passed(r)
                            and (v := _number(r.get(name))) is not None], dtype=float)
        bad_vals = np.array([v for r in sweep.rows if not sweep.passed(r)
                             and (v := _number(r.get(name))) is not None], dtype=float)
        null = sweep.runs - ok_vals.size - bad_vals.size
        bounds = sweep.criteria.get(name, {})
        both = np.concatenate([ok_vals, bad_vals])
        by_arm = [(a, np.array([v for r in sweep.rows if r.get("arm") == a
                                and (v := _number(r.get(name))) is not None], dtype=float)) for a in sweep.arms]
        if both.size and sweep.arms:  # one outline per arm, in its colour
            shown = np.concatenate([both, [b for b in bounds.values() if b is not None]])
            lo, hi = float(shown.min()), float(shown.max())
            if hi <= lo:
                half = abs(lo) * 0.05 if lo else 0.5
                lo, hi = lo - half, hi + half
            edges = np.linspace(lo, hi, int(np.clip(np.sqrt(both.size / max(len(by_arm), 1)) * 2, 10, 40)) + 1)
            for a, vals in by_arm:
                if vals.size:
                    ax.hist(vals, bins=edges, histtype="step", linewidth=1.6, color=sweep.arm_colour(a),
                            label=f"{a} ({vals.size})")
        elif both.size:
            # bins over everything shown (data and bounds), so that a tight cluster far from its
            # bound is still a visible bar
            shown = np.concatenate([both, [b for b in bounds.values() if b is not None]])
            lo, hi = float(shown.min()), float(shown.max())
            if hi <= lo:  # every run has the same value
                half = abs(lo) * 0.05 if lo else 0.5
                lo, hi = lo - half, hi + half
            edges = np.linspace(lo, hi, int(np.clip(np.sqrt(both.size) * 2, 10, 50)) + 1)
            groups = [(v, c, lab) for v, c, lab in ((ok_vals, "C0", "pass"), (bad_vals, "C3", "fail")) if v.size]
            ax.hist([g[0] for g in groups], bins=edges, stacked=True, color=[g[1] for g in groups],
                    label=[g[2] for g in groups], edgecolor="white", linewidth=0.5)
        else:
            ax.text(0.5, 0.5, "no run has a value", ha="center", va="center", transform=ax.transAxes)
        for key in ("min", "max"):
            if bounds.get(key) is not None:
                ax.axvline(bounds[key], color="black", linestyle="--", linewidth=1.6, zorder=5,
                           label=f"criterion {key} {fmt(bounds[key])}")
        title = name + (f"  ({null} null)" if null else "")
        ax.set_title(title, fontsize=9.5)
        ax.set_xlabel(axis_label(sweep, name), fontsize=8.5)
        ax.set_ylabel("runs")
        if k == 0 or bounds:
            ax.legend(loc="best", fontsize=8)
    by = f" in {len(sweep.arms)} arms (runs with a value)" if sweep.arms else ""
    fig.suptitle(f"{sweep.name}: metric distributions over {sweep.runs} runs{by}", fontweight="bold")
    return fig


# ---------------------------------------------------------------- comparisons of arms


def pass_rates_figure(sweep: SweepData):
    """One bar per arm and requirement: the pass rate and each criterion's rate of being met,
    with Wilson 95 % intervals as error bars."""
    results = sweep.results().per_arm()
    crit = list(results[0].violated) if results else []
    groups = ["all criteria\n(pass)", "not diverged", *[c.replace("_", "_\u200b") for c in crit]]
    width = 0.8 / max(len(results), 1)
    Figure, FigureCanvasAgg, _, _ = F.matplotlib_api()
    fig = Figure(figsize=(max(8.0, 1.6 * len(groups) * max(1, len(results)) / 3), 5.2), layout="constrained")
    FigureCanvasAgg(fig)
    ax = fig.subplots()
    x = np.arange(len(groups))
    for k, r in enumerate(results):
        props = [(r.passed.value, r.passed.interval_95), _complement(r.diverged),
                 *[_complement(r.violated[c]) for c in crit]]
        values = np.array([p[0] for p in props]) * 100
        low = values - np.array([p[1][0] for p in props]) * 100
        high = np.array([p[1][1] for p in props]) * 100 - values
        ax.bar(x - 0.4 + width * (k + 0.5), values, width, color=sweep.arm_colour(r.arm), label=r.arm,
               yerr=[low, high], capsize=2.5, error_kw={"linewidth": 0.9})
    need = {g.arm: g.required for g in sweep.results().gates() if g.kind == "pass_rate"}
    for k, r in enumerate(results):
        if r.arm in need:
            ax.hlines(need[r.arm] * 100, -0.4 + width * k, -0.4 + width * (k + 1), color="black", linewidth=1.6)
    ax.set_xticks(x, groups, fontsize=8)
    ax.set_ylabel("runs that meet it [%]")
    ax.set_ylim(0, 105)
    ax.legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), fontsize=8, title="arm")
    fig.suptitle(f"{sweep.name}: pass rate per arm and requirement, Wilson 95 % intervals"
                 + ("\n(black bar: the arm's required pass rate)" if need else ""), fontweight="bold")
    return fig


def _complement(p):
    """``(value, (low, high))`` of 1 - p from a Proportion (its Wilson interval mirrored)."""
    lo, hi = p.interval_95
    return (1.0 - p.value if p.n else math.nan), (1.0 - hi, 1.0 - lo)


def paired_figure(sweep: SweepData):
    """The paired tables as a figure: per pair of arms, the vehicles both pass, only A, only B and
    neither (stacked bars), and the difference of the pass rates with its Newcombe interval and the
    exact McNemar p-value."""
    comps = sweep.results().comparisons()
    Figure, FigureCanvasAgg, _, _ = F.matplotlib_api()
    fig = Figure(figsize=(11.0, 1.0 + 0.62 * max(len(comps), 1)), layout="constrained")
    FigureCanvasAgg(fig)
    left, right = fig.subplots(1, 2, width_ratios=[1.5, 1.0], sharey=True)
    y = np.arange(len(comps))[::-1]
    for yi, c in zip(y, comps, strict=True):
        start = 0
        for count, colour, hatch, _label in ((c.both, "0.65", None, "both pass"),
                                            (c.only_a, sweep.arm_colour(c.a), None, "only A"),
                                            (c.only_b, sweep.arm_colour(c.b), "//", "only B"),
                                            (c.neither, "0.92", None, "neither")):
            if count:
                left.barh(yi, count, left=start, color=colour, hatch=hatch, edgecolor="white", height=0.7)
                if count >= 0.04 * max(c.n, 1):  # a sliver's count is in the table, not on it
                    left.text(start + count / 2, yi, str(count), ha="center", va="center", fontsize=8)
            start += count
        lo, hi = c.difference_interval
        right.errorbar([c.difference * 100], [yi], xerr=[[(c.difference - lo) * 100], [(hi - c.difference) * 100]],
                       fmt="o", color="black", capsize=3)
        right.text(1.02, yi, f"{c.difference * 100:+.1f} % [{lo * 100:+.1f}, {hi * 100:+.1f}], p = {c.p_value:.2g}",
                   transform=right.get_yaxis_transform(), va="center", fontsize=8)
    left.set_yticks(y, [f"A {c.a}\nvs B {c.b}" for c in comps], fontsize=8)
    left.set_xlabel("vehicles")
    left.set_title("both pass (grey) | only A | only B (hatched) | neither (light)", fontsize=9)
    right.axvline(0, color="0.4", linewidth=1.0)
    right.set_xlabel("pass rate A - B [%], Newcombe 95 % interval")
    right.set_xlim(-105, 105)
    fig.suptitle(f"{sweep.name}: paired outcomes on common vehicles (p: McNemar exact, two-sided)",
                 fontweight="bold")
    return fig
