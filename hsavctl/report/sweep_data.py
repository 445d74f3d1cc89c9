"""A finished sweep read for its report: summary.parquet's rows and what manifest.json says about
them (parameters, metrics, criteria...), the numbers and labels the report prints, and Markdown
tables (also :mod:`hsavctl.report.compare`'s)."""

from __future__ import annotations

import math
import textwrap
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hsavctl.sim.metrics import Metric, unit_suffix, unit_text
from hsavctl.sweep import folder as SF  # the same files, pass rule and numbers as `hsavctl summarize`
from hsavctl.sweep.summary import SPREAD_PERCENTILES, metric_of, spread, worst_runs as summary_worst_runs

__all__ = ["SweepData", "load_sweep", "pass_rate_interval", "status_counts", "metric_values", "metric_spreads",
           "worst_runs", "metric_header", "axis_label", "fmt", "criterion_text", "markdown_table", "WORST_RUNS",
           "PERCENTILES"]

WORST_RUNS = 5
PERCENTILES = SPREAD_PERCENTILES[1:-1]  # p5, median, p95 (min and max are their own columns)
_FIXED_COLUMNS = {"run_id", "index", "sample", "seed", "arm", "point", "status", "reason", "pass"}


# ---------------------------------------------------------------- reading


@dataclass(frozen=True)
class SweepData:
    """A finished sweep's table and what its manifest says about it."""

    path: Path
    name: str
    rows: list[dict]
    parameters: list[str]
    """Swept parameters (dotted scenario paths), in table order."""
    metrics: list[str]
    criteria: dict[str, dict[str, float | None]]
    """metric -> {"min": bound or None, "max": bound or None}."""
    manifest: dict
    require_pass_rate: float | None
    described: dict[str, Metric] = field(default_factory=dict)
    """metric -> its unit and description, from summary.parquet's field metadata (the metric
    registry's when it was written), else from the registry; absent when neither knows it."""
    arms: list[str] = field(default_factory=list)
    """The arms in file order; [] for a sweep without arms."""

    def arm_colour(self, arm: str | None) -> str:
        """The colour of an arm in every figure (matplotlib's cycle, in arm order)."""
        return f"C{self.arms.index(arm) % 10}" if arm in self.arms else "C0"

    def results(self):
        """The same folder as a :class:`~hsavctl.sweep.results.SweepResults` (per-arm numbers,
        comparisons, gates)."""
        from hsavctl.sweep.results import SweepResults

        return SweepResults.open(self.path)

    def unit(self, name: str) -> str | None:
        m = self.described.get(name)
        return m.unit if m is not None else None

    @property
    def runs(self) -> int:
        return len(self.rows)

    def passed(self, row: Mapping) -> bool:
        return SF.row_passes(row, self.criteria)

    def run_dir(self, row: Mapping) -> Path:
        return SF.run_dir(self.path, str(row.get("run_id", "")))


def _number(value: Any) -> float | None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def load_sweep(sweep_dir: Path) -> SweepData:
    """Read a sweep folder.

    Raises:
        InputError: no such folder, no summary.parquet, or an unreadable table.
    """
    import pyarrow as pa

    sweep_dir = Path(sweep_dir)
    table = SF.read_summary_table(sweep_dir)
    columns = table.column_names
    rows = table.to_pylist()
    manifest = SF.read_manifest(sweep_dir)
    criteria = SF.criteria_bounds(table, manifest)
    pass_cols = {f"pass_{c}" for c in criteria}
    listed_params = manifest.get("parameters")
    if isinstance(listed_params, list):
        parameters = [p for p in map(str, listed_params) if p in columns]
    else:
        parameters = [c for c in columns if "." in c and c not in _FIXED_COLUMNS]
    listed_metrics = manifest.get("metrics")
    if isinstance(listed_metrics, list):
        metrics = [m for m in map(str, listed_metrics) if m in columns]
    else:
        numeric = {f.name for f in table.schema if pa.types.is_floating(f.type) or pa.types.is_integer(f.type)}
        metrics = [c for c in columns if c in numeric and c not in _FIXED_COLUMNS
                   and c not in pass_cols and c not in parameters]
    name = str(manifest.get("name") or (table.schema.metadata or {}).get(b"hsavctl_sweep", b"").decode()
               or sweep_dir.name)
    described = {m: d for m in [*metrics, *criteria] if (d := metric_of(table, m)) is not None}
    from hsavctl.sweep.results import SweepResults

    arms = SweepResults(sweep_dir, table, manifest).arms
    return SweepData(path=sweep_dir, name=name, rows=rows, parameters=parameters, metrics=metrics,
                     criteria=criteria, manifest=manifest, require_pass_rate=_number(manifest.get("require_pass_rate")),
                     described=described, arms=arms)


# ---------------------------------------------------------------- numbers


def pass_rate_interval(sweep: SweepData) -> tuple[int, int, float, tuple[float, float]]:
    """``(passed, runs, rate, (low, high))``: the pass rate and its Wilson 95 % interval."""
    rate = SF.pass_rate(sweep.rows, sweep.criteria)
    return rate.passed, rate.runs, rate.rate, rate.interval_95


def status_counts(sweep: SweepData) -> dict[str, int]:
    counts: dict[str, int] = {}
    for r in sweep.rows:
        counts[str(r.get("status"))] = counts.get(str(r.get("status")), 0) + 1
    order = {"ok": 0, "diverged": 1, "failed": 2}
    return dict(sorted(counts.items(), key=lambda kv: (order.get(kv[0], 3), kv[0])))


def metric_values(sweep: SweepData, name: str) -> np.ndarray:
    """The finite values of a metric over the runs (null = not defined, e.g. never settled)."""
    vals = [_number(r.get(name)) for r in sweep.rows]
    return np.array([v for v in vals if v is not None], dtype=float)


def metric_spreads(sweep: SweepData) -> list[dict[str, Any]]:
    """Per metric: count, null, min, the :data:`PERCENTILES` and max (NaN when no run has a value)."""
    out = []
    for name in sweep.metrics:
        count, q = spread([_number(r.get(name)) for r in sweep.rows])
        out.append({"metric": name, "unit": unit_text(sweep.unit(name)), "count": count, "null": sweep.runs - count,
                    **dict(zip(["min", *[f"p{p}" for p in PERCENTILES], "max"], q, strict=True))})
    return out


def worst_runs(sweep: SweepData, count: int = WORST_RUNS) -> list[dict]:
    """The ``count`` worst runs, ranked as ``hsavctl summarize`` ranks them."""
    rows = [{**r, **{c: _number(r.get(c)) for c in sweep.criteria}, "_row": i} for i, r in enumerate(sweep.rows)]
    chosen = summary_worst_runs(rows, sweep.criteria, count, passed=sweep.passed)
    return [sweep.rows[r["_row"]] for r in chosen]


# ---------------------------------------------------------------- labels


AXIS_LABEL_WIDTH = 44  # characters per line of a histogram's axis label


def metric_header(sweep: SweepData, name: str) -> str:
    """A table header: ``altitude_settling_time_s [s]`` (the name as criteria spell it, the unit of
    :attr:`SweepData.described`)."""
    return name + unit_suffix(sweep.unit(name))


def axis_label(sweep: SweepData, name: str) -> str:
    """An axis label: the metric's description (its name when none is known, see
    :attr:`SweepData.described`) and its unit, wrapped to :data:`AXIS_LABEL_WIDTH` characters."""
    m = sweep.described.get(name)
    return textwrap.fill(((m.description if m else "") or name) + unit_suffix(sweep.unit(name)), AXIS_LABEL_WIDTH)


def fmt(value: Any) -> str:
    """A number for a table: 4 significant digits, ``-`` for null/NaN."""
    v = _number(value)
    if v is None:
        return "-" if not isinstance(value, (str, bool)) else str(value)
    if v != 0 and (abs(v) >= 1e5 or abs(v) < 1e-3):
        return f"{v:.3e}"
    return f"{v:.4g}"


def criterion_text(name: str, bounds: Mapping[str, float | None]) -> str:
    parts = []
    if bounds.get("min") is not None:
        parts.append(f">= {fmt(bounds['min'])}")
    if bounds.get("max") is not None:
        parts.append(f"<= {fmt(bounds['max'])}")
    return f"{name} {' and '.join(parts) if parts else '(bounds not recorded)'}"



def markdown_table(header: Sequence[str], rows: Sequence[Sequence[str]], align: Sequence[str] | None = None) -> str:
    """A GitHub-flavoured Markdown table; ``align`` per column, "l" or "r" (default: first left, others right)."""
    align = align or ["l"] + ["r"] * (len(header) - 1)
    sep = ["---:" if a == "r" else "---" for a in align]
    esc = lambda s: str(s).replace("|", "\\|")  # noqa: E731
    lines = ["| " + " | ".join(map(esc, header)) + " |", "| " + " | ".join(sep) + " |"]
    lines += ["| " + " | ".join(map(esc, r)) + " |" for r in rows]
    return "\n".join(lines)
