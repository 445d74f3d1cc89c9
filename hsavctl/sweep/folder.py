"""The sweep folder: the one module that knows its file names, writes its tables and reads them.

Layout of ``DIR/<sweep>/``::

    runs/<run_id>/        one complete run folder per unique run (see :mod:`hsavctl.io.run_folder`)
    summary.parquet       one row per run (written atomically when the sweep ends)
    manifest.json         sweep file text, seed, counts, versions, timings (written last)

The pass rule is here too: a run passes when its status is ``ok`` and it meets every criterion
(:func:`row_passes`); the pass rate's interval is Wilson's (:func:`pass_rate`); the worst runs are
ranked by status and then by how far they are beyond a bound (:func:`worst_runs`).
"""

from __future__ import annotations

import contextlib
import json
import math
import os
from collections.abc import Callable, Collection, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hsavctl.errors import RunFolderError
from hsavctl.io import run_folder as RF, run_folder_read as RR
from hsavctl.io.atomic import atomic_path, write_text_atomic
from hsavctl.sweep.stats import Proportion

__all__ = ["RUNS", "SUMMARY_TABLE", "MANIFEST", "run_dir", "is_sweep_dir", "wrote_sweep", "verify_run_dir",
           "clean_stale", "row_passes", "PassRate", "pass_rate", "summary_rows", "write_summary_table",
           "write_manifest", "remove_outputs", "read_summary_table", "read_manifest", "criteria_bounds",
           "criterion_excess", "worst_runs"]

RUNS = "runs"
SUMMARY_TABLE = "summary.parquet"
MANIFEST = "manifest.json"


def run_dir(sweep_dir: Path, run_id: str) -> Path:
    """The folder of one run of a sweep."""
    return Path(sweep_dir) / RUNS / str(run_id)


def is_sweep_dir(path: Path) -> bool:
    """Whether ``path`` is a finished sweep's folder (it holds summary.parquet)."""
    return (Path(path) / SUMMARY_TABLE).is_file()


def wrote_sweep(sweep_dir: Path) -> bool:
    """Whether hsavctl wrote ``sweep_dir`` (a folder without the marker of
    :mod:`hsavctl.io.ownership`): its summary.parquet records ``hsavctl_sweep`` in its metadata,
    or a run in its ``runs/`` is one hsavctl wrote, or ``runs/`` holds only the hidden leftovers of
    runs killed before they finished."""
    from hsavctl.io.ownership import parquet_metadata

    if b"hsavctl_sweep" in parquet_metadata(Path(sweep_dir) / SUMMARY_TABLE):
        return True
    runs = Path(sweep_dir) / RUNS
    try:
        if not runs.is_dir() or runs.is_symlink():
            return False
        entries = list(runs.iterdir())
        return any(RF.wrote_run(p) for p in entries) or (bool(entries) and all(RF.is_stale(p) for p in entries))
    except OSError:
        return False


def verify_run_dir(folder: Path, run_id: str) -> dict | None:
    """The run's summary if the sweep's run folder is complete and is the run ``run_id``, else None."""
    return RR.verify_run_dir(folder, run_id)


def clean_stale(runs_dir: Path) -> int:
    """Remove hidden leftovers of killed runs in ``runs/``; return how many."""
    return RF.clean_stale(runs_dir)


def row_passes(row: Mapping[str, Any], criteria: Collection[str]) -> bool:
    """Whether a run passes: status ``ok`` and every criterion met (``pass_<metric>``). A row that
    records ``pass`` (every summary.parquet does) is taken at its word."""
    if row.get("pass") is not None:
        return bool(row["pass"])
    return row.get("status") == "ok" and all(row.get(f"pass_{c}") is not False for c in criteria)


@dataclass(frozen=True)
class PassRate(Proportion):
    """The fraction of passing runs and its Wilson 95 % confidence interval (``interval_95``)."""

    @property
    def passed(self) -> int:
        return self.successes

    @property
    def runs(self) -> int:
        return self.n

    @property
    def rate(self) -> float:
        """passed / runs; NaN without runs."""
        return self.value

    def __str__(self) -> str:
        lo, hi = self.interval_95
        return f"{self.rate:.1%} ({self.passed}/{self.runs}), Wilson 95% CI {lo:.1%} - {hi:.1%}"


def pass_rate(rows: Sequence[Mapping[str, Any]], criteria: Collection[str] = ()) -> PassRate:
    """The pass rate of summary rows (see :func:`row_passes`) with its Wilson 95 % interval."""
    return PassRate.of(sum(1 for r in rows if row_passes(r, criteria)), len(rows))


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

    Columns: run_id, index, sample, seed, with arms ``arm`` and ``point`` (the position in the
    arm's expansion: rows of two arms at the same point fly the same vehicle), status, reason, one
    per swept parameter (its dotted path; then the vehicle set's columns), every metric,
    ``pass_<metric>`` per criterion, and ``pass`` (status ok and every criterion met).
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
                               "seed": sweep.seed, "arm": run.arm, "point": run.pair_key,
                               "status": s.get("status", "failed"), "reason": s.get("reason") or ""}
        row.update(run.values)
        row.update({name: _metric(m.get(name)) for name in metrics})
        for name, crit in criteria.items():
            row[f"pass_{name}"] = crit.passes(row[name])
        row["pass"] = row_passes(row, criteria)
        rows.append(row)
    arms = ["arm", "point"] if sweep.arms else []
    columns = (["run_id", "index", "sample", "seed", *arms, "status", "reason"] + plan.parameter_names
               + metrics + [f"pass_{n}" for n in criteria] + ["pass"])
    return columns, rows, metrics


def _column(name: str, values: list, metrics: set[str]):
    import pyarrow as pa

    if name in metrics:
        return pa.array(values, type=pa.float64())
    if name in ("index", "sample", "seed", "point"):
        return pa.array(values, type=pa.int64())
    try:
        return pa.array(values)
    except (pa.ArrowInvalid, pa.ArrowTypeError):  # mixed kinds of grid values: keep them as JSON text
        return pa.array([json.dumps(v) for v in values], type=pa.string())


def write_summary_table(path: Path, columns: Sequence[str], rows: Sequence[dict], *,
                        metric_names: Sequence[str], metadata: Mapping[str, str]) -> None:
    """Write summary.parquet atomically (a reader sees the old file, none, or the whole new one).
    Each metric column's field metadata holds its ``unit`` and ``description`` from the registry
    (:data:`hsavctl.sim.metrics.METRICS`)."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    from hsavctl.sim.metrics import field_metadata

    metric_set = set(metric_names)
    arrays = [_column(c, [r.get(c) for r in rows], metric_set) for c in columns]
    fields = [pa.field(c, a.type, metadata=field_metadata(c) if c in metric_set else None)
              for c, a in zip(columns, arrays, strict=True)]  # a metric's unit and description, from the registry
    table = pa.Table.from_arrays(arrays, schema=pa.schema(fields))
    table = table.replace_schema_metadata({k.encode(): str(v).encode() for k, v in metadata.items()})
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp, compression="zstd")


def write_manifest(path: Path, manifest: Mapping[str, Any]) -> None:
    write_text_atomic(path, json.dumps(manifest, indent=2, allow_nan=False) + "\n")


def remove_outputs(sweep_dir: Path) -> None:
    """Remove summary.parquet and manifest.json so that, until the sweep ends, none is left that
    describes another state of the folder."""
    for name in (MANIFEST, SUMMARY_TABLE):
        with contextlib.suppress(FileNotFoundError):
            os.unlink(Path(sweep_dir) / name)


# ---------------------------------------------------------------- reading


def read_summary_table(sweep_dir: Path):
    """summary.parquet of a finished sweep as a pyarrow Table.

    Raises:
        RunFolderError: no such folder, no summary.parquet (the hint names sweep folders inside
            it), an unreadable table, or one without a ``status`` column.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    sweep_dir = Path(sweep_dir)
    if not sweep_dir.is_dir():
        raise RunFolderError(f"{sweep_dir} does not exist; pass a sweep folder DIR/<sweep> written by `hsavctl sweep`.")
    path = sweep_dir / SUMMARY_TABLE
    if not path.is_file():
        inside = sorted(p.parent.name for p in sweep_dir.glob(f"*/{SUMMARY_TABLE}"))
        hint = f" It holds sweep folder(s) {', '.join(inside)}: pass one of them." if inside else (
            " An interrupted sweep finishes with 'hsavctl sweep FILE --resume'.")
        raise RunFolderError(f"{sweep_dir} is not a sweep folder: it has no {SUMMARY_TABLE}.{hint}")
    try:
        table = pq.read_table(path)
    except (OSError, pa.ArrowException) as exc:
        raise RunFolderError(f"{path}: cannot read the sweep summary ({exc}).") from None
    if "status" not in table.column_names:
        raise RunFolderError(f"{path}: no 'status' column; is it a summary written by `hsavctl sweep`?")
    return table


_MANIFEST_TYPES: dict[str, tuple[type, ...]] = {
    "name": (str,), "sweep_yaml": (str,), "parameters": (list,), "metrics": (list,), "criteria": (dict,),
    "counts": (dict,), "require_pass_rate": (int, float, type(None)), "samples": (int, type(None)),
}


def read_manifest(sweep_dir: Path) -> dict:
    """manifest.json of a sweep ({} when absent: every key of it is optional to readers).

    Raises:
        RunFolderError: it is there but damaged: not JSON, not an object, or a key of the wrong type.
    """
    path = Path(sweep_dir) / MANIFEST
    if not path.exists():
        return {}
    try:
        manifest = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise RunFolderError(f"{path}: damaged, cannot be read ({exc}); run the sweep again with --resume") from None
    if not isinstance(manifest, dict):
        raise RunFolderError(f"{path}: damaged, not a JSON object; run the sweep again with --resume")
    for key, types in _MANIFEST_TYPES.items():
        value = manifest.get(key)
        if key in manifest and (not isinstance(value, types) or isinstance(value, bool)
                                or (isinstance(value, list) and not all(isinstance(v, str) for v in value))):
            raise RunFolderError(f"{path}: damaged, {key!r} is {type(value).__name__}; "
                                 "run the sweep again with --resume")
    return manifest


def _number(value: Any) -> float | None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def criteria_bounds(table, manifest: Mapping[str, Any]) -> dict[str, dict[str, float | None]]:
    """metric -> {"min", "max"} of the sweep's criteria: from the manifest, else from the sweep file
    kept in the table's metadata; a ``pass_<metric>`` column without known bounds still counts."""
    def parse(raw: Any) -> dict[str, dict[str, float | None]]:
        out: dict[str, dict[str, float | None]] = {}
        if isinstance(raw, Mapping):
            for name, bounds in raw.items():
                if isinstance(bounds, Mapping):
                    out[str(name)] = {"min": _number(bounds.get("min")), "max": _number(bounds.get("max"))}
        return out

    criteria = parse(manifest.get("criteria"))
    if not criteria:
        try:
            import yaml

            spec = yaml.safe_load((table.schema.metadata or {}).get(b"sweep_yaml", b"").decode() or "{}")
            criteria = parse(spec.get("criteria") if isinstance(spec, dict) else None)
        except Exception:  # noqa: BLE001 - a damaged sweep_yaml (any parse error) only loses the bounds
            criteria = {}
    for c in table.column_names:
        if c.startswith("pass_") and c[5:] not in criteria:
            criteria[c[5:]] = {"min": None, "max": None}
    return criteria


def criterion_excess(value: Any, bounds: Mapping[str, Any]) -> float:
    """How far ``value`` is beyond its bounds, relative to each bound (> 0 fails; inf when null)."""
    if _number(value) is None:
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
