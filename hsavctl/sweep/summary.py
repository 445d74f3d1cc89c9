"""The numbers ``hsavctl summarize`` prints, computed from a sweep folder read through
:mod:`hsavctl.sweep.folder`: spreads of the metrics, robustness per grid group, the worst runs."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hsavctl.sweep import folder as SF
from hsavctl.sweep.folder import criterion_excess, worst_runs  # the ranking, beside the pass rule
from hsavctl.sweep.stats import Proportion

__all__ = ["MetricSpread", "Probability", "GroupRobustness", "SweepReport", "spread", "grid_axes",
           "robustness_by_group", "criterion_excess", "worst_runs", "load_report", "metric_of"]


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
    unit: str | None = None
    """From the column's field metadata (the registry's when the sweep was written), else from the
    registry; None when neither knows the metric."""


def metric_of(table, name: str):
    """The :class:`~hsavctl.sim.metrics.Metric` (unit, description) of column ``name`` of
    summary.parquet: its field metadata (the registry's when the sweep was written), else the
    registry's entry; None when neither knows the metric."""
    from hsavctl.io.parquet import FIELD_DESCRIPTION, FIELD_UNIT
    from hsavctl.sim.metrics import METRICS, Metric

    field = table.schema.field(name) if name in table.column_names else None
    meta = (field.metadata or {}) if field is not None else {}
    if FIELD_UNIT in meta:
        return Metric(meta[FIELD_UNIT].decode(), meta.get(FIELD_DESCRIPTION, b"").decode())
    return METRICS.get(name)


Probability = Proportion
"""An estimated probability with its Wilson 95 % interval (``successes``, ``n``, ``value``)."""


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
    return Proportion.of(k, n) if n else Proportion(k, n, (math.nan, math.nan))


def grid_axes(manifest: Mapping[str, Any]) -> list[str]:
    """The swept parameters given as ``values`` (grid axes) in the sweep file."""
    import yaml

    try:
        spec = yaml.safe_load(manifest.get("sweep_yaml") or "") or {}
    except yaml.YAMLError:
        return []
    params = spec.get("parameters") or {}
    return [k for k, v in params.items() if isinstance(v, dict) and "values" in v]


def _group_key(value: Any) -> Any:
    """A hashable stand-in for a grid value: mappings and lists (a grid axis over a whole block)
    by their canonical JSON."""
    if isinstance(value, (dict, list)):
        import json

        return json.dumps(value, sort_keys=True, default=str)
    return value


def robustness_by_group(rows: Sequence[Mapping], criteria: Mapping[str, Mapping],
                        axes: Sequence[str]) -> list[GroupRobustness]:
    """One :class:`GroupRobustness` per combination of the grid axes' values (one group without
    axes), in the order the rows first show them; values may be mappings or lists."""
    groups: dict[tuple, list[Mapping]] = {}
    for r in rows:
        groups.setdefault(tuple(_group_key(r.get(a)) for a in axes), []).append(r)
    out = []
    for members in groups.values():
        n = len(members)
        out.append(GroupRobustness(
            group={a: members[0].get(a) for a in axes}, n=n,
            passed=_probability(sum(1 for r in members if SF.row_passes(r, criteria)), n),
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
    """Robustness statistics per combination of the arm and the grid axes (all runs when there is none)."""
    arms: list = dataclasses.field(default_factory=list)
    """Per-arm :class:`~hsavctl.sweep.arms.ArmResult` (empty without arms)."""
    comparisons: list = dataclasses.field(default_factory=list)
    """:class:`~hsavctl.sweep.paired.Comparison` per compared pair of arms."""
    gates: list = dataclasses.field(default_factory=list)
    """The sweep's :class:`~hsavctl.sweep.arms.Gate` list, judged."""
    stopped: dict = dataclasses.field(default_factory=dict)
    """manifest.json's ``stopped`` (a sweep with ``stop_when``); empty otherwise."""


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


def load_report(sweep_dir: Path, *, worst: int = 5) -> SweepReport:
    """Read ``sweep_dir``'s summary.parquet and manifest.json into a :class:`SweepReport`.

    Raises:
        RunFolderError: no finished sweep there.
    """
    sweep_dir = Path(sweep_dir)
    table = SF.read_summary_table(sweep_dir)
    manifest = SF.read_manifest(sweep_dir)
    rows = table.to_pylist()
    params = list(manifest.get("parameters", []))
    metrics = list(manifest.get("metrics", []))
    criteria = SF.criteria_bounds(table, manifest)
    by_status: dict[str, int] = {}
    for r in rows:
        by_status[r["status"]] = by_status.get(r["status"], 0) + 1
    rate = SF.pass_rate(rows, criteria)
    n = len(rows)
    spreads = []
    for name in metrics:
        count, (low, p5, median, p95, high) = spread([r.get(name) for r in rows])
        spreads.append(MetricSpread(name, count, n - count, low, p5, median, p95, high,
                                    unit=getattr(metric_of(table, name), "unit", None)))
    bad = [dict(r) for r in worst_runs(rows, criteria, worst, passed=lambda r: SF.row_passes(r, criteria))]
    from hsavctl.sweep.results import SweepResults

    results = SweepResults(sweep_dir, table, manifest)
    arms = results.arms
    axes = (["arm"] if arms else []) + grid_axes(manifest)
    return SweepReport(name=manifest.get("name", sweep_dir.name), runs=n, by_status=by_status,
                       passed=rate.passed, pass_rate=rate.rate, interval_95=rate.interval_95,
                       require_pass_rate=manifest.get("require_pass_rate"),
                       metrics=spreads, parameters=params, worst=bad,
                       groups=robustness_by_group(rows, criteria, axes),
                       arms=results.per_arm() if arms else [], comparisons=results.comparisons() if arms else [],
                       gates=results.gates(), stopped=dict(manifest.get("stopped") or {}))
