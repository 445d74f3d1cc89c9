"""``hsavctl report`` (figures of a run, or a sweep's report.md) and ``hsavctl compare``."""

from __future__ import annotations

import sys
from pathlib import Path

import typer

from hsavctl.cli.common import handle_errors
from hsavctl.errors import InputError


def report(
    target: Path = typer.Argument(..., help="A run directory (OUT/<name>/), a sweep folder (DIR/<sweep>/) or an "
                                  "envelope folder (of `hsavctl envelope`)."),
    out: Path | None = typer.Option(None, "--out", "-o", help="Folder for the figures "
                                       "(default: the run or sweep folder itself)."),
) -> None:
    """Draw a run's figures in the paper's layout (figure-response.png; figure-internals.png and
    figure-networks.png for the controller kinds with those signals), or a
    sweep's envelope.png, histograms.png and report.md (pass rate, percentiles, worst runs), or an
    envelope folder's heat maps (envelope-<quantity>.png, untrimmed points crossed out).

    Needs the report extra (matplotlib). Exit codes: 0 written; 2 not a run or sweep folder, or
    matplotlib missing."""
    with handle_errors():
        from hsavctl.report.figures import is_run_dir, write_run_figures
        from hsavctl.report.sweep_report import write_sweep_report
        from hsavctl.sweep.folder import SUMMARY_TABLE, is_sweep_dir

        if not target.exists():
            raise InputError(f"{target} does not exist; pass a run directory (OUT/<name>/ of `hsavctl run`) "
                             "or a sweep folder (DIR/<sweep>/ of `hsavctl sweep`).")
        from hsavctl.report.envelope import is_envelope_dir, write_envelope_report

        if is_envelope_dir(target):  # `hsavctl envelope`: heat maps
            written = write_envelope_report(target, out)
        elif is_sweep_dir(target):
            written = write_sweep_report(target, out)
        elif is_run_dir(target) or not target.is_dir():
            written = write_run_figures(target, out)
        else:
            inside = sorted(p.parent.name for p in target.glob(f"*/{SUMMARY_TABLE}"))
            hint = f" It holds sweep folder(s) {', '.join(inside)}: pass one of them." if inside else ""
            raise InputError(f"{target} is neither a run directory (no timeseries.parquet) nor a sweep folder "
                             f"(no {SUMMARY_TABLE}).{hint}")
    for path in written:
        typer.echo(str(path))


def compare(
    run_dirs: list[Path] = typer.Argument(..., help="Two or more run directories."),
    out: Path = typer.Option(Path("compare.png"), "--out", "-o",
                             help="The PNG to write (compare.md, the metrics table, goes beside it as <stem>.md)."),
    labels: str | None = typer.Option(None, "--labels", help="Legend labels, comma-separated, one per run "
                                         "(default: the run folder names)."),
) -> None:
    """Overlay runs (e.g. three controllers on one uncertain vehicle) in one figure, in the paper's
    layout, and print one metrics table (rows metrics, columns runs).

    Needs the report extra (matplotlib). Exit codes: 0 written; 2 bad input or matplotlib missing."""
    with handle_errors():
        from hsavctl.report.compare import compare_runs, parse_labels

        png, md, table = compare_runs(run_dirs, labels=parse_labels(labels, len(run_dirs)), out=out)
    if sys.stdout.isatty():
        from rich.console import Console
        from rich.table import Table

        t = Table(*table.header, title="Metrics")
        for col in t.columns[2:]:
            col.justify = "right"
        for row in table.cells():
            t.add_row(*row)
        Console().print(t)
    else:
        typer.echo(table.as_text())
    typer.echo(str(png))
    typer.echo(str(md))


def register(app: typer.Typer) -> None:
    app.command("report")(report)
    app.command("compare")(compare)
