"""Several runs overlaid in one figure (the layout of :func:`hsavctl.report.figures.response_figure`)
and one table of their metrics (rows metrics, columns runs), written as PNG and Markdown."""

from __future__ import annotations

import os
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from hsavctl.errors import InputError
from hsavctl.io.atomic import write_text_atomic
from hsavctl.report import figures as F
from hsavctl.report.sweep_data import fmt, markdown_table
from hsavctl.sim.metrics import unit_text

__all__ = ["MetricsTable", "default_labels", "parse_labels", "metrics_table", "resolve_out", "compare_runs",
           "DEFAULT_OUT"]

DEFAULT_OUT = Path("compare.png")
TEXT_CELL = 40  # characters of a cell in the printed table


@dataclass(frozen=True)
class MetricsTable:
    """Rows are metrics (plus status), columns are runs."""

    labels: list[str]
    rows: list[tuple[str, list[str]]]
    """(row name, one formatted cell per run)."""
    units: dict[str, str] = field(default_factory=dict)
    """row name -> its unit as printed (the metric registry's; ``-`` for a plain number; none for
    status and reason)."""

    @property
    def header(self) -> list[str]:
        return ["metric", "unit", *self.labels]

    def cells(self) -> list[list[str]]:
        """One list per row: name, unit, one cell per run."""
        return [[name, self.units.get(name, ""), *cells] for name, cells in self.rows]

    def as_text(self) -> str:
        """A plain aligned text table."""
        header = self.header
        body = [[*row[:2], *[c if len(c) <= TEXT_CELL else c[: TEXT_CELL - 3] + "..." for c in row[2:]]]
                for row in self.cells()]  # long reasons: in full in the Markdown
        widths = [max(len(r[i]) for r in [header, *body]) for i in range(len(header))]
        line = lambda r: "  ".join(c.ljust(w) if i < 2 else c.rjust(w)  # noqa: E731
                                   for i, (c, w) in enumerate(zip(r, widths, strict=True))).rstrip()
        return "\n".join([line(header), "  ".join("-" * w for w in widths), *map(line, body)])

    def as_markdown(self) -> str:
        return markdown_table(self.header, self.cells(), ["l", "l"] + ["r"] * len(self.labels))


def default_labels(run_dirs: Sequence[Path]) -> list[str]:
    """The run folders' names, made unique with their parents' names when two are equal."""
    paths = [Path(p).resolve() for p in run_dirs]
    labels = [p.name for p in paths]
    depth = 1
    while len(set(labels)) < len(labels) and depth < 6:
        depth += 1
        labels = ["/".join(p.parts[-depth:]) for p in paths]
    if len(set(labels)) < len(labels):
        labels = [f"{lab} ({i + 1})" for i, lab in enumerate(labels)]
    return labels


def parse_labels(text: str | None, count: int) -> list[str] | None:
    """``"a,b,c"`` -> ``["a", "b", "c"]`` (None when ``text`` is None).

    Raises:
        InputError: not one non-empty label per run.
    """
    if text is None:
        return None
    labels = [s.strip() for s in text.split(",")]
    if len(labels) != count or not all(labels):
        raise InputError(f"--labels: got {len(labels)} label(s) ({text!r}) for {count} runs; give one "
                         "non-empty label per run, separated by commas, e.g. --labels "
                         + ",".join(f"run{i + 1}" for i in range(count)))
    return labels


def metrics_table(runs: Sequence[F.RunData], labels: Sequence[str]) -> MetricsTable:
    """Status and every metric the runs have (in the first run's order), one column per run."""
    names: list[str] = []
    for r in runs:
        names += [m for m in r.metrics if m not in names]
    rows: list[tuple[str, list[str]]] = [("status", [r.status for r in runs])]
    if any(r.reason for r in runs):
        rows.append(("reason", [r.reason or "-" for r in runs]))
    rows += [(m, [fmt(r.metrics.get(m)) for r in runs]) for m in names]
    units = {m: unit_text(next((u for r in runs if (u := r.metric_unit(m)) is not None), None)) for m in names}
    return MetricsTable(labels=list(labels), rows=rows, units=units)


def resolve_out(out: Path | None) -> Path:
    """The PNG to write: ``out`` itself, or ``compare.png`` inside it when it is a folder.

    Raises:
        InputError: ``out`` is neither a folder nor a ``.png`` path.
    """
    out = Path(out) if out is not None else DEFAULT_OUT
    if out.is_dir():
        return out / DEFAULT_OUT.name
    if out.suffix.lower() != ".png":
        raise InputError(f"--out {out}: give a .png file (e.g. --out {out.with_suffix('.png')}) or an existing folder.")
    for parent in out.parents:
        if parent.exists() and not parent.is_dir():
            raise InputError(f"--out {out}: {parent} is a file, not a folder")
    return out


def compare_runs(run_dirs: Sequence[Path], *, labels: Sequence[str] | None = None,
                 out: Path | None = None) -> tuple[Path, Path, MetricsTable]:
    """Overlay the runs in one figure and tabulate their metrics.

    Args:
        run_dirs: two or more run directories.
        labels: one legend label per run (default :func:`default_labels`).
        out: the PNG (default ``./compare.png``); the Markdown table goes beside it, ``<stem>.md``.

    Returns:
        ``(png, md, table)``.

    Raises:
        InputError: fewer than two runs, a folder that is not a run directory, bad labels or out,
            or matplotlib missing.
    """
    if len(run_dirs) < 2:
        raise InputError("compare needs at least two run directories; for one run use `hsavctl report RUN_DIR`.")
    labels = list(labels) if labels is not None else default_labels(run_dirs)
    if len(labels) != len(run_dirs):
        raise InputError(f"got {len(labels)} labels for {len(run_dirs)} runs; give one label per run.")
    runs = [F.load_run(d) for d in run_dirs]
    png = resolve_out(out)
    F.matplotlib_api()
    with F.paper_style():
        F.save_figure(F.response_figure(runs, labels=labels), png)
    table = metrics_table(runs, labels)
    md = png.with_suffix(".md")
    here = png.parent.resolve()
    runs_md = "\n".join(f"- **{lab}**: `{os.path.relpath(r.path.resolve(), here)}` ({r.scenario_name}, {r.status})"
                        for lab, r in zip(labels, runs, strict=True))
    write_text_atomic(md, f"# Comparison: {', '.join(labels)}\n\n{runs_md}\n\n![Overlaid responses]({png.name})\n\n"
                          f"{table.as_markdown()}\n")
    return png, md, table
