"""A sweep's one-page report: envelope.png, histograms.png and report.md; with arms also
pass-rates.png and paired.png, and report.md's per-arm, failure-probability and paired sections.

Reads ``DIR/<sweep>/summary.parquet`` (one row per run) and, when present, ``manifest.json`` (its
keys are all optional: parameters, metrics, criteria, require_pass_rate...), and each run's
``runs/<run_id>/timeseries.parquet`` for the envelope. Reading and the numbers are
:mod:`hsavctl.report.sweep_data`, the figures :mod:`hsavctl.report.sweep_figures`; their public
names are importable from here too.
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

from hsavctl.io.atomic import write_text_atomic
from hsavctl.report import figures as F
from hsavctl.report.sweep_data import (
    PERCENTILES,
    SweepData,
    criterion_text,
    fmt,
    load_sweep,
    markdown_table,
    metric_header,
    metric_spreads,
    pass_rate_interval,
    status_counts,
    worst_runs,
)
from hsavctl.report.sweep_figures import envelope_figure, histograms_figure, paired_figure, pass_rates_figure
from hsavctl.sweep.folder import MANIFEST, SUMMARY_TABLE, is_sweep_dir

__all__ = ["SweepData", "is_sweep_dir", "markdown_table", "load_sweep", "pass_rate_interval", "metric_spreads",
           "worst_runs", "envelope_figure", "histograms_figure", "report_markdown", "write_sweep_report",
           "SUMMARY_TABLE", "MANIFEST", "ENVELOPE_PNG", "HISTOGRAMS_PNG", "PASS_RATES_PNG", "PAIRED_PNG", "REPORT_MD",
           "arms_markdown"]

ENVELOPE_PNG = "envelope.png"
HISTOGRAMS_PNG = "histograms.png"
PASS_RATES_PNG = "pass-rates.png"
PAIRED_PNG = "paired.png"
REPORT_MD = "report.md"


# ---------------------------------------------------------------- report.md


def pass_rate_line(sweep: SweepData) -> str:
    k, n, rate, (low, high) = pass_rate_interval(sweep)
    line = (f"**Pass rate: {k}/{n} = {rate * 100:.1f} % (Wilson 95 % CI {low * 100:.1f} % - {high * 100:.1f} %)**"
            if n else "**Pass rate: no runs**")
    if sweep.require_pass_rate is not None and n:
        verdict = "met" if rate >= sweep.require_pass_rate else "NOT met"
        line += f"; required {sweep.require_pass_rate * 100:.1f} %: {verdict}."
    return line


def _pct(p) -> str:
    lo, hi = p.interval_95
    return f"{p.value * 100:.1f} % [{lo * 100:.1f}, {hi * 100:.1f}]" if p.n else "-"


def arms_markdown(sweep: SweepData, *, images: Sequence[str] = (PASS_RATES_PNG, PAIRED_PNG)) -> list[str]:
    """The per-arm sections of report.md: pass rates and gates, failure probabilities, the paired
    tables and the median paired differences (the numbers of ``hsavctl summarize``)."""
    from hsavctl.sweep.arms import gate_text

    results = sweep.results()
    per_arm, comps, gate_list = results.per_arm(), results.comparisons(), results.gates()
    need = {g.arm: g for g in gate_list if g.kind == "pass_rate"}
    out = ["## Per arm", "", ("Every arm flies the same vehicles (common random numbers). Pass rate with its "
                              "Wilson 95 % interval; a run passes when its status is ok and it meets every criterion."),
           ""]
    rows = []
    for r in per_arm:
        g = need.get(r.arm)
        rows.append([f"`{r.arm}`", str(r.runs), str(r.by_status.get("ok", 0)), str(r.by_status.get("diverged", 0)),
                     str(r.by_status.get("failed", 0)), _pct(r.passed),
                     "-" if g is None else f"{g.required * 100:.1f} % ({'met' if g.met else 'NOT met'})"])
    out += [markdown_table(["arm", "runs", "ok", "diverged", "failed", "pass rate [95 % CI]", "required"], rows), ""]
    for g in gate_list:
        if g.kind == "paired":
            out += [f"Paired gate: {gate_text(g)}: **{'met' if g.met else 'NOT met'}**.", ""]
    crit = list(per_arm[0].violated) if per_arm else []
    out += ["## Failure probabilities per arm", "",
            ("Each with its Wilson 95 % interval: P(diverged), P(each criterion violated; a null metric violates it, "
             "a diverged run is judged on its flight until it stopped) and P(any violated) = 1 - pass rate."), ""]
    header = ["arm", "P(diverged)", *[f"P({c} violated)" for c in crit], "P(any violated)"]
    out += [markdown_table(header, [[f"`{r.arm}`", _pct(r.diverged), *[_pct(r.violated[c]) for c in crit],
                                     _pct(r.any_violated)] for r in per_arm]), ""]
    if images:
        out += [f"![Pass rate per arm and requirement with Wilson intervals]({images[0]})", ""]
    if comps:
        out += ["## Paired comparisons", "",
                ("On the vehicles both arms flew: the 2 x 2 table, the difference of the pass rates A - B with "
                 "its 95 % interval (Newcombe 1998, method 10), McNemar's exact two-sided p-value, and the "
                 "exact one-sided p-value of \"A passes no more often than B\"."), ""]
        rows = []
        for c in comps:
            lo, hi = c.difference_interval
            rows.append([f"`{c.a}`", f"`{c.b}`", str(c.n), str(c.both), str(c.only_a), str(c.only_b), str(c.neither),
                         f"{c.difference * 100:+.1f} %", f"{lo * 100:+.1f} % to {hi * 100:+.1f} %", f"{c.p_value:.3g}",
                         f"{c.p_value_a_better:.3g}"])
        out += [markdown_table(["A", "B", "pairs", "both pass", "only A", "only B", "neither", "A - B", "95 % CI",
                                "p (McNemar)", "p (A no better)"], rows, ["l", "l"] + ["r"] * 9), ""]
        if len(images) > 1:
            out += [f"![Paired outcomes and differences of the pass rates]({images[1]})", ""]
        metrics = list(comps[0].metrics)
        if metrics:
            out += [("Median paired difference A - B of each criterion's metric, on the pairs where both are "
                     "defined, with its 95 % order-statistic interval:"), ""]
            rows = [[f"`{c.a}`", f"`{c.b}`", *[_median(c.metrics[m]) for m in metrics]] for c in comps]
            out += [markdown_table(["A", "B", *[metric_header(sweep, m) for m in metrics]], rows,
                                   ["l", "l"] + ["r"] * len(metrics)), ""]
    return out


def _median(d) -> str:
    lo, hi = d.interval_95
    return f"{fmt(d.median)} [{fmt(lo)}, {fmt(hi)}] (n = {d.pairs})" if d.pairs else "-"


def report_markdown(sweep: SweepData, *, out_dir: Path, images: Sequence[str] | None = None) -> str:
    """The text of report.md (images referenced by name: they sit beside it in ``out_dir``)."""
    if images is None:
        images = (ENVELOPE_PNG, HISTOGRAMS_PNG) + ((PASS_RATES_PNG, PAIRED_PNG) if sweep.arms else ())
    m = sweep.manifest
    lines = [f"# Sweep report: {sweep.name}", ""]
    desc = m.get("description") or ""
    if not desc and isinstance(m.get("sweep_yaml"), str):
        import yaml

        try:
            desc = (yaml.safe_load(m["sweep_yaml"]) or {}).get("description") or ""
        except (yaml.YAMLError, AttributeError):  # not YAML, or not a mapping: only the description is lost
            desc = ""
    if desc:
        lines += [str(desc), ""]
    facts = [f"folder `{sweep.path}`"]
    for key, label in (("method", "method"), ("samples", "samples"), ("seed", "seed"), ("base", "base scenario")):
        if m.get(key) is not None:
            facts.append(f"{label} `{m[key]}`")
    if sweep.parameters:
        facts.append("parameters " + ", ".join(f"`{p}`" for p in sweep.parameters))
    lines += ["; ".join(facts) + ".", "", "## Outcome", ""]
    counts = status_counts(sweep)
    rows = [[s, str(c)] for s, c in counts.items()]
    lines += [markdown_table(["status", "runs"], [*rows, ["total", str(sweep.runs)]]), ""]
    if sweep.arms:
        lines += arms_markdown(sweep, images=images[2:])
    else:
        lines += [pass_rate_line(sweep), ""]
    if sweep.criteria:
        lines += ["Criteria (a run passes when its status is ok and every criterion holds; null fails):", ""]
        for name, bounds in sweep.criteria.items():
            flags = [r.get(f"pass_{name}") for r in sweep.rows]
            met = sum(1 for f in flags if f is True)
            known = sum(1 for f in flags if f is not None)
            tally = f": {met}/{known} runs" if known else ""
            lines.append(f"- `{criterion_text(name, bounds)}`{tally}")
        lines.append("")
    for img, alt in zip(images[:2], ("Altitude and velocity change of every run, with the envelope",
                                     "Histograms of the metrics, criteria as vertical lines"), strict=False):
        lines += [f"![{alt}]({img})", ""]
    lines += ["## Metric percentiles", ""]
    pcols = [f"p{p}" for p in PERCENTILES]
    spread_rows = [[s["metric"], s["unit"], str(s["count"]), str(s["null"]), fmt(s["min"]), *[fmt(s[c]) for c in pcols],
                    fmt(s["max"])] for s in metric_spreads(sweep)]
    lines += [markdown_table(["metric", "unit", "runs", "null", "min", *pcols, "max"], spread_rows,
                             ["l", "l"] + ["r"] * (len(pcols) + 4)), ""]
    worst = worst_runs(sweep)
    if worst:
        lines += ["## Worst runs", "",
                  "Failed, diverged and failing runs first, then those closest to a criterion bound.", ""]
        crit = list(sweep.criteria)
        arm = ["arm"] if sweep.arms else []
        header = ["run", *arm, "status", "pass", *sweep.parameters, *(metric_header(sweep, c) for c in crit), "reason"]
        rows = []
        for r in worst:
            rel = os.path.relpath(sweep.run_dir(r).resolve(), Path(out_dir).resolve())
            cells = [f"[{r.get('run_id')}]({Path(rel).as_posix()})", *([str(r.get("arm"))] if arm else []),
                     str(r.get("status")), "yes" if sweep.passed(r) else "no"]
            cells += [fmt(r.get(p)) for p in sweep.parameters]
            cells += [fmt(r.get(c)) + ("" if r.get(f"pass_{c}") is not False else " (fails)") for c in crit]
            cells.append(str(r.get("reason") or ""))
            rows.append(cells)
        lines += [markdown_table(header, rows, ["l"] * (3 + len(arm)) + ["r"] * (len(sweep.parameters) + len(crit))
                                 + ["l"]), ""]
    return "\n".join(lines)


def write_sweep_report(sweep_dir: Path, out_dir: Path | None = None) -> list[Path]:
    """Write envelope.png, histograms.png (with arms, pass-rates.png and paired.png) and report.md of
    ``sweep_dir`` (into it by default).

    Returns:
        the paths written, report.md last.

    Raises:
        InputError: not a sweep folder, or matplotlib missing.
    """
    sweep = load_sweep(sweep_dir)
    F.matplotlib_api()
    out_dir = Path(out_dir) if out_dir is not None else sweep.path
    out_dir.mkdir(parents=True, exist_ok=True)
    with F.paper_style():
        written = [F.save_figure(envelope_figure(sweep), out_dir / ENVELOPE_PNG),
                   F.save_figure(histograms_figure(sweep), out_dir / HISTOGRAMS_PNG)]
        if sweep.arms:
            written.append(F.save_figure(pass_rates_figure(sweep), out_dir / PASS_RATES_PNG))
            if sweep.results().pairs():
                written.append(F.save_figure(paired_figure(sweep), out_dir / PAIRED_PNG))
    md = out_dir / REPORT_MD
    images = [p.name for p in written]
    write_text_atomic(md, report_markdown(sweep, out_dir=out_dir, images=images) + "\n")
    return [*written, md]
