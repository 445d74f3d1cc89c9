"""``hsavctl inspect``: what a run folder holds: scenario, status, metrics (with their units) and files."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path
from typing import Any

import typer

from hsavctl.cli.common import handle_errors


def human_size(n_bytes: int) -> str:
    """``1234567`` -> ``"1.2 MiB"`` (binary units; bytes shown exactly)."""
    if n_bytes < 1024:
        return f"{n_bytes} B"
    size = float(n_bytes)
    for unit in ("KiB", "MiB", "GiB", "TiB"):
        size /= 1024.0
        if size < 1024.0 or unit == "TiB":
            return f"{size:.1f} {unit}"
    raise AssertionError("unreachable")


def load_run(run_dir: Path) -> tuple[dict[str, Any], list[tuple[str, int]]]:
    """The summary of a run folder and its files ``(relative name, size in bytes)``, sorted by name.

    Raises:
        RunFolderError: the folder or its summary.json is missing or not a JSON object.
    """
    from hsavctl.io import run_folder_read as RR

    summary = RR.read_summary(run_dir)
    RR.check_intact(run_dir, summary)
    return summary, RR.list_files(run_dir)


def _fmt(value: Any) -> str:
    if isinstance(value, bool) or value is None:
        return str(value)
    if isinstance(value, float):
        return "nan" if math.isnan(value) else f"{value:.6g}"
    if isinstance(value, (dict, list)):
        return json.dumps(value)
    return str(value)


def _header(summary: dict[str, Any], run_dir: Path) -> list[tuple[str, str]]:
    rows = [
        ("scenario", _fmt(summary.get("scenario_name", summary.get("name", run_dir.name)))),
        ("status", _fmt(summary.get("status", "unknown"))),
        ("reason", _fmt(summary.get("reason") or "-")),
    ]
    for key in ("hsavctl_version", "scenario_hash"):
        if key in summary:
            rows.append((key, _fmt(summary[key])))
    return rows


def _metrics(summary: dict[str, Any]) -> list[tuple[str, str, str]]:
    """``(name, value, unit)`` of each metric; the unit is summary.json's ``metric_units`` (the
    registry's when the run was written), else the registry's (hsavctl/sim/metrics.py), ``-`` for a
    plain number or a metric neither knows."""
    from hsavctl.sim.metrics import metric_unit, unit_text

    metrics = summary.get("metrics")
    if not isinstance(metrics, dict):
        return []
    units = summary.get("metric_units")
    units = units if isinstance(units, dict) else {}
    out = []
    for k, v in metrics.items():
        unit = units.get(k) if isinstance(units.get(k), str) else metric_unit(str(k))
        out.append((str(k), _fmt(math.nan if v is None else v), unit_text(unit)))  # null: NaN, as open_run reads it
    return out


def render_plain(run_dir: Path, summary: dict[str, Any], files: list[tuple[str, int]]) -> str:
    """The report as plain aligned text (for pipes and files)."""
    lines = [f"run: {run_dir}"]
    header = _header(summary, run_dir)
    width = max(len(k) for k, _ in header)
    lines += [f"{k:<{width}}  {v}" for k, v in header]
    metrics = _metrics(summary)
    lines.append("")
    lines.append("metrics:" if metrics else "metrics: none")
    if metrics:
        width, value_width = max(len(k) for k, _, _ in metrics), max(len(v) for _, v, _ in metrics)
        lines += [f"  {k:<{width}}  {v:>{value_width}}  {unit}" for k, v, unit in metrics]
    lines.append("")
    lines.append("files:")
    if files:
        width = max(len(name) for name, _ in files)
        lines += [f"  {name:<{width}}  {human_size(size):>10}" for name, size in files]
    return "\n".join(lines)


def _print_rich(run_dir: Path, summary: dict[str, Any], files: list[tuple[str, int]]) -> None:
    from rich.console import Console
    from rich.table import Table
    from rich.text import Text  # plain Text cells: names like "error [ft]" are not rich markup

    console = Console()
    head = Table(title=Text(f"run {run_dir}"), show_header=False, title_justify="left")
    head.add_column(style="bold")
    head.add_column()
    for k, v in _header(summary, run_dir):
        head.add_row(Text(k), Text(v))
    console.print(head)
    def columns(title: str, names: tuple[str, ...], rows) -> None:
        table = Table(title=title, title_justify="left")
        for i, name in enumerate(names):
            table.add_column(name, justify="right" if i == 1 else "left")
        for row in rows:
            table.add_row(*(Text(cell) for cell in row))
        console.print(table)

    metrics = _metrics(summary)
    if metrics:
        columns("metrics", ("metric", "value", "unit"), metrics)
    columns("files", ("file", "size"), [(name, human_size(size)) for name, size in files])


def inspect(run_dir: Path = typer.Argument(..., help="A run folder written by `hsavctl run`.")) -> None:
    """Show a run's scenario, status, reason, metrics and files (with sizes)."""
    with handle_errors():
        summary, files = load_run(run_dir)
        if sys.stdout.isatty():
            _print_rich(run_dir, summary, files)
        else:
            typer.echo(render_plain(run_dir, summary, files))


def register(app: typer.Typer) -> None:
    app.command(name="inspect")(inspect)
