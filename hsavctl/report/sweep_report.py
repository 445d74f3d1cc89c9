"""A sweep's one-page report: envelope.png, histograms.png and report.md.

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
from hsavctl.report.sweep_data import (PERCENTILES, SweepData, criterion_text, fmt, load_sweep, markdown_table,
                                       metric_header, metric_spreads, pass_rate_interval, status_counts,
                                       worst_runs)
from hsavctl.report.sweep_figures import envelope_figure, histograms_figure
from hsavctl.sweep.folder import MANIFEST, SUMMARY_TABLE, is_sweep_dir

__all__ = ["SweepData", "is_sweep_dir", "markdown_table", "load_sweep", "pass_rate_interval", "metric_spreads", "worst_runs",
           "envelope_figure", "histograms_figure", "report_markdown", "write_sweep_report",
           "SUMMARY_TABLE", "MANIFEST", "ENVELOPE_PNG", "HISTOGRAMS_PNG", "REPORT_MD"]

ENVELOPE_PNG = "envelope.png"
HISTOGRAMS_PNG = "histograms.png"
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


def report_markdown(sweep: SweepData, *, out_dir: Path, images: Sequence[str] = (ENVELOPE_PNG, HISTOGRAMS_PNG)) -> str:
    """The text of report.md (images referenced by name: they sit beside it in ``out_dir``)."""
    m = sweep.manifest
    lines = [f"# Sweep report: {sweep.name}", ""]
    desc = m.get("description") or ""
    if not desc and isinstance(m.get("sweep_yaml"), str):
        import yaml

        try:
            desc = (yaml.safe_load(m["sweep_yaml"]) or {}).get("description") or ""
        except Exception:  # only the description is lost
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
    lines += [markdown_table(["status", "runs"], [[s, str(c)] for s, c in counts.items()] + [["total", str(sweep.runs)]]),
              "", pass_rate_line(sweep), ""]
    if sweep.criteria:
        lines += ["Criteria (a run passes when its status is ok and every criterion holds; null fails):", ""]
        for name, bounds in sweep.criteria.items():
            flags = [r.get(f"pass_{name}") for r in sweep.rows]
            met = sum(1 for f in flags if f is True)
            known = sum(1 for f in flags if f is not None)
            tally = f": {met}/{known} runs" if known else ""
            lines.append(f"- `{criterion_text(name, bounds)}`{tally}")
        lines.append("")
    for img, alt in zip(images, ("Altitude and velocity change of every run, with the envelope",
                                 "Histograms of the metrics, criteria as vertical lines")):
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
        header = ["run", "status", "pass", *sweep.parameters, *(metric_header(sweep, c) for c in crit), "reason"]
        rows = []
        for r in worst:
            rel = os.path.relpath(sweep.run_dir(r).resolve(), Path(out_dir).resolve())
            cells = [f"[{r.get('run_id')}]({Path(rel).as_posix()})", str(r.get("status")),
                     "yes" if sweep.passed(r) else "no"]
            cells += [fmt(r.get(p)) for p in sweep.parameters]
            cells += [fmt(r.get(c)) + ("" if r.get(f"pass_{c}") is not False else " (fails)") for c in crit]
            cells.append(str(r.get("reason") or ""))
            rows.append(cells)
        lines += [markdown_table(header, rows, ["l", "l", "l"] + ["r"] * (len(sweep.parameters) + len(crit)) + ["l"]), ""]
    return "\n".join(lines)


def write_sweep_report(sweep_dir: Path, out_dir: Path | None = None) -> list[Path]:
    """Write envelope.png, histograms.png and report.md of ``sweep_dir`` (into it by default).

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
        env = F.save_figure(envelope_figure(sweep), out_dir / ENVELOPE_PNG)
        hist = F.save_figure(histograms_figure(sweep), out_dir / HISTOGRAMS_PNG)
    md = out_dir / REPORT_MD
    write_text_atomic(md, report_markdown(sweep, out_dir=out_dir) + "\n")
    return [env, hist, md]
