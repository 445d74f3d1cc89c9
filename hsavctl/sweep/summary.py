"""A sweep's output folder: verifying run directories, summary.parquet, manifest.json, and the
numbers ``hsavctl summarize`` prints.

Layout of ``DIR/<sweep>/``::

    runs/<run_id>/        one complete run directory per unique run (as runner.execute writes it)
    summary.parquet       one row per run (written atomically when the sweep ends)
    manifest.json         sweep file text, seed, counts, versions, timings (written last)
"""

from __future__ import annotations

import json
import math
import os
import shutil
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hsavctl.errors import InputError
from hsavctl.io.atomic import atomic_path, write_text_atomic
from hsavctl.runner import SUMMARY, TIMESERIES
from hsavctl.sweep.stats import wilson_interval

__all__ = ["RUNS", "SUMMARY_TABLE", "MANIFEST", "verify_run_dir", "clean_stale", "summary_rows",
           "write_summary_table", "write_manifest", "SweepReport", "load_report"]

RUNS = "runs"
SUMMARY_TABLE = "summary.parquet"
MANIFEST = "manifest.json"

# hidden leftovers of a killed run (runner.execute) or of a killed replace
_STALE_MARKERS = (".partial-", ".old-")


def verify_run_dir(run_dir: Path, run_id: str) -> dict | None:
    """The run's summary if ``run_dir`` is complete, else None.

    Complete means: summary.json parses, its scenario_hash equals ``run_id``, every file it lists
    exists, and timeseries.parquet (when listed) opens as Parquet.
    """
    try:
        summary = json.loads((run_dir / SUMMARY).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(summary, dict) or summary.get("scenario_hash") != run_id:
        return None
    files = summary.get("files")
    if not isinstance(files, list) or not all(isinstance(f, str) and (run_dir / f).is_file() for f in files):
        return None
    if TIMESERIES in files:
        import pyarrow.parquet as pq

        try:
            pq.ParquetFile(run_dir / TIMESERIES).close()
        except Exception:  # pyarrow raises ArrowInvalid, OSError...: any of them means not complete
            return None
    return summary


def clean_stale(runs_dir: Path) -> int:
    """Remove hidden leftovers of killed runs (``.<id>.partial-*``, ``.<id>.old-*``); return how many."""
    removed = 0
    if not runs_dir.is_dir():
        return 0
    for entry in runs_dir.iterdir():
        if entry.name.startswith(".") and any(m in entry.name for m in _STALE_MARKERS):
            shutil.rmtree(entry, ignore_errors=True) if entry.is_dir() else entry.unlink(missing_ok=True)
            removed += 1
    return removed


# ---------------------------------------------------------------- summary.parquet


def _metric(value: Any) -> float | None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def summary_rows(plan, summaries: Mapping[str, dict], *,
                 metric_names: Sequence[str]) -> tuple[list[str], list[dict], list[str]]:
    """``(columns, rows, metrics)`` of summary.parquet: one row per unique run of ``plan`` in index order.

    Args:
        plan: the :class:`~hsavctl.sweep.expand.SweepPlan`.
        summaries: run_id -> the run's summary (its summary.json, or a stand-in ``{"status":
            "failed", "reason": ...}`` for a run whose worker died).
        metric_names: the metric columns, in order (more found in the summaries are appended).

    Columns: run_id, index, sample, seed, status, reason, one per swept parameter (its dotted path),
    every metric, ``pass_<metric>`` per criterion, and ``pass`` (status ok and every criterion met).
    """
    sweep = plan.sweep
    metrics = list(metric_names)
    for s in summaries.values():
        metrics += [m for m in (s.get("metrics") or {}) if m not in metrics]
    criteria = sweep.criteria
    rows = []
    for run in plan.runs:
        s = summaries.get(run.run_id, {"status": "failed", "reason": "not run"})
        m = s.get("metrics") or {}
        row: dict[str, Any] = {"run_id": run.run_id, "index": run.index, "sample": run.sample,
                               "seed": sweep.seed, "status": s.get("status", "failed"),
                               "reason": s.get("reason") or ""}
        row.update(run.values)
        row.update({name: _metric(m.get(name)) for name in metrics})
        ok = row["status"] == "ok"
        for name, crit in criteria.items():
            row[f"pass_{name}"] = crit.passes(row[name])
            ok = ok and row[f"pass_{name}"]
        row["pass"] = ok
        rows.append(row)
    columns = (["run_id", "index", "sample", "seed", "status", "reason"] + list(sweep.parameters)
               + metrics + [f"pass_{n}" for n in criteria] + ["pass"])
    return columns, rows, metrics


def _column(name: str, values: list, metrics: set[str]):
    import pyarrow as pa

    if name in metrics:
        return pa.array(values, type=pa.float64())
    if name in ("index", "sample", "seed"):
        return pa.array(values, type=pa.int64())
    try:
        return pa.array(values)
    except (pa.ArrowInvalid, pa.ArrowTypeError):  # mixed kinds of grid values: keep them as JSON text
        return pa.array([json.dumps(v) for v in values], type=pa.string())


def write_summary_table(path: Path, columns: Sequence[str], rows: Sequence[dict], *,
                        metric_names: Sequence[str], metadata: Mapping[str, str]) -> None:
    """Write summary.parquet atomically (a reader sees the old file, none, or the whole new one)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    metric_set = set(metric_names)
    arrays = [_column(c, [r.get(c) for r in rows], metric_set) for c in columns]
    table = pa.Table.from_arrays(arrays, names=list(columns))
    table = table.replace_schema_metadata({k.encode(): str(v).encode() for k, v in metadata.items()})
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp, compression="zstd")


def write_manifest(path: Path, manifest: Mapping[str, Any]) -> None:
    write_text_atomic(path, json.dumps(manifest, indent=2, allow_nan=False) + "\n")


# ---------------------------------------------------------------- hsavctl summarize


@dataclass(frozen=True)
class MetricSpread:
    name: str
    count: int
    """Runs with a value (null metrics, e.g. never settled, are left out)."""
    missing: int
    min: float
    p5: float
    median: float
    p95: float
    max: float


@dataclass(frozen=True)
class Probability:
    """An estimated probability with its Wilson 95 % interval."""

    successes: int
    n: int
    interval_95: tuple[float, float]

    @property
    def value(self) -> float:
        return self.successes / self.n if self.n else math.nan


@dataclass(frozen=True)
class GroupRobustness:
    """Robustness statistics of the runs sharing one value of every grid axis (Wang & Stengel
    style): the probability of passing, of diverging, and of meeting each criterion."""

    group: dict[str, Any]
    n: int
    passed: Probability
    diverged: Probability
    criteria: dict[str, Probability]


def _probability(k: int, n: int) -> Probability:
    return Probability(k, n, wilson_interval(k, n) if n else (math.nan, math.nan))


def grid_axes(manifest: Mapping[str, Any]) -> list[str]:
    """The swept parameters given as ``values`` (grid axes) in the sweep file."""
    import yaml

    try:
        spec = yaml.safe_load(manifest.get("sweep_yaml") or "") or {}
    except yaml.YAMLError:
        return []
    params = spec.get("parameters") or {}
    return [k for k, v in params.items() if isinstance(v, dict) and "values" in v]


def robustness_by_group(rows: Sequence[Mapping], criteria: Mapping[str, Mapping],
                        axes: Sequence[str]) -> list[GroupRobustness]:
    """One :class:`GroupRobustness` per combination of the grid axes' values (one group without axes)."""
    groups: dict[tuple, list[Mapping]] = {}
    for r in rows:
        groups.setdefault(tuple(r.get(a) for a in axes), []).append(r)
    out = []
    for key, members in groups.items():
        n = len(members)
        out.append(GroupRobustness(
            group=dict(zip(axes, key)), n=n,
            passed=_probability(sum(1 for r in members if r["pass"]), n),
            diverged=_probability(sum(1 for r in members if r["status"] == "diverged"), n),
            criteria={c: _probability(sum(1 for r in members if r.get(f"pass_{c}")), n) for c in criteria}))
    return out


@dataclass(frozen=True)
class SweepReport:
    """What ``hsavctl summarize`` prints, computed from summary.parquet and manifest.json."""

    name: str
    runs: int
    by_status: dict[str, int]
    passed: int
    pass_rate: float
    interval_95: tuple[float, float]
    """Wilson 95 % confidence interval of the pass rate."""
    require_pass_rate: float | None
    metrics: list[MetricSpread]
    parameters: list[str]
    worst: list[dict]
    """The worst runs (failed, diverged, then by the largest relative criterion excess), with parameters."""
    groups: list[GroupRobustness]
    """Robustness statistics per combination of the grid axes (all runs when there is none)."""


SPREAD_PERCENTILES = (0, 5, 50, 95, 100)  # min, p5, median, p95, max


def spread(values: Sequence[Any]) -> tuple[int, list[float]]:
    """(count, [min, p5, median, p95, max]) of the finite values (nulls and NaN left out)."""
    import numpy as np

    vals = np.array([float(v) for v in values if _finite(v)], dtype=float)
    if not vals.size:
        return 0, [math.nan] * len(SPREAD_PERCENTILES)
    return int(vals.size), [float(q) for q in np.percentile(vals, SPREAD_PERCENTILES)]


def _finite(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def criterion_excess(value: Any, bounds: Mapping[str, Any]) -> float:
    """How far ``value`` is beyond its bounds, relative to each bound (> 0 fails; inf when null)."""
    if not _finite(value):
        return math.inf
    excess = -math.inf
    for key, sign in (("max", 1.0), ("min", -1.0)):
        limit = bounds.get(key)
        if limit is not None:
            excess = max(excess, sign * (value - limit) / max(abs(limit), 1e-12))
    return excess


def worst_runs(rows: Sequence[Mapping], criteria: Mapping[str, Mapping], count: int,
               passed: Callable[[Mapping], bool] = lambda r: bool(r["pass"])) -> list[Mapping]:
    """The ``count`` worst runs: failed, diverged, failing the criteria, then closest to a bound
    (what both ``hsavctl summarize`` and ``hsavctl report`` list)."""
    def badness(item):
        i, r = item
        rank = {"failed": 0, "diverged": 1}.get(r.get("status"), 2 if not passed(r) else 3)
        excess = max((criterion_excess(r.get(c), b) for c, b in criteria.items()), default=-math.inf)
        return rank, -excess, i

    return [r for _, r in sorted(enumerate(rows), key=badness)[:count]]


def load_report(sweep_dir: Path, *, worst: int = 5) -> SweepReport:
    """Read ``sweep_dir``'s summary.parquet and manifest.json into a :class:`SweepReport`.

    Raises:
        InputError: no finished sweep there.
    """
    import pyarrow.parquet as pq

    sweep_dir = Path(sweep_dir)
    table_path, manifest_path = sweep_dir / SUMMARY_TABLE, sweep_dir / MANIFEST
    if not table_path.is_file() or not manifest_path.is_file():
        raise InputError(f"{sweep_dir}: no {SUMMARY_TABLE} and {MANIFEST}; point at DIR/<sweep> of a "
                         "finished sweep (an interrupted one finishes with 'hsavctl sweep FILE --resume')")
    try:
        manifest = json.loads(manifest_path.read_text(encoding="utf-8"))
        rows = pq.read_table(table_path).to_pylist()
    except (OSError, ValueError) as exc:
        raise InputError(f"{sweep_dir}: cannot read the sweep summary: {exc}") from None
    params = list(manifest.get("parameters", []))
    metrics = list(manifest.get("metrics", []))
    criteria = manifest.get("criteria", {})
    by_status: dict[str, int] = {}
    for r in rows:
        by_status[r["status"]] = by_status.get(r["status"], 0) + 1
    passed = sum(1 for r in rows if r["pass"])
    n = len(rows)
    spreads = []
    for name in metrics:
        count, q = spread([r.get(name) for r in rows])
        spreads.append(MetricSpread(name, count, n - count, *q))
    bad = worst_runs(rows, criteria, worst)
    return SweepReport(name=manifest.get("name", sweep_dir.name), runs=n, by_status=by_status,
                       passed=passed, pass_rate=passed / n if n else math.nan,
                       interval_95=wilson_interval(passed, n), require_pass_rate=manifest.get("require_pass_rate"),
                       metrics=spreads, parameters=params, worst=bad,
                       groups=robustness_by_group(rows, criteria, grid_axes(manifest)))


def remove_outputs(sweep_dir: Path) -> None:
    """Remove summary.parquet and manifest.json so that, until the sweep ends, none is left that
    describes another state of the folder."""
    for name in (MANIFEST, SUMMARY_TABLE):
        try:
            os.unlink(sweep_dir / name)
        except FileNotFoundError:
            pass
