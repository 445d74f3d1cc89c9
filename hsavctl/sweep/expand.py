"""From a sweep file to the list of runs it asks for.

:func:`load_sweep` is the boundary: it reads and validates the sweep file and its base scenario
(errors are :class:`~hsavctl.config.loader.ScenarioError` naming the sweep file's line) and
returns a :class:`SweepPlan`. The checks live in :mod:`hsavctl.sweep.checks`; the expansion itself
(:func:`~hsavctl.sweep.draws.grid_points`, :func:`~hsavctl.sweep.draws.draw_samples`,
:func:`~hsavctl.sweep.draws.expand_points`) is pure and lives in :mod:`hsavctl.sweep.draws`, which
says how every draw follows from ``seed`` and how the grid axes cross the samples.

Arms (``arms:``) are crossed with the points: every arm flies every point, so the arms compare on
common vehicles; run ``index = arm * points + point``. A run's scenario is the base, then
``overrides``, then its arm's overrides, then its point's parameter values.
"""

from __future__ import annotations

import copy
import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hsavctl.config.loader import (
    LineMap,
    apply_overrides,
    load_yaml_mapping,
    scenario_hash,
    validate_model,
)
from hsavctl.config.overrides import KIND_KEY
from hsavctl.config.schema import Scenario
from hsavctl.sweep.checks import (
    _arm_data,
    _check,
    _check_arms,
    _check_criteria,
    _check_method,
    _check_overlaps,
    _check_vehicle_set,
    _fail,
    _setting,
    _where,
    load_base,
    probe_values,
)
from hsavctl.sweep.draws import expand_points
from hsavctl.sweep.memory import sweep_memory_problem
from hsavctl.sweep.schema import Sweep

__all__ = ["RunSpec", "SweepPlan", "metric_names", "stream_sweep", "unique_runs", "load_sweep"]

SWEEP_EMPTY_HINT = "a sweep needs at least 'name', 'base', 'method' and 'parameters'"


@dataclass(frozen=True)
class RunSpec:
    """One run of a sweep: where it sits in the expansion, its swept values and its scenario."""

    index: int
    """Position in the expansion (grid point * samples + sample)."""
    sample: int | None
    """Sample index of the sampled methods (the SeedSequence spawn key), None for grid."""
    values: dict[str, Any]
    """Dotted scenario key -> value, for every swept parameter in file order."""
    scenario: Scenario
    run_id: str
    """scenario_hash of the resolved scenario: the run's folder name."""
    arm: str | None = None
    """The arm it belongs to; None in a sweep without arms."""
    point: int | None = None
    """Position in one arm's expansion (grid point * samples + sample): runs of two arms at the same
    point fly the same vehicle. None: ``index`` (a sweep without arms)."""

    @property
    def pair_key(self) -> int:
        """The point: what pairs runs of two arms."""
        return self.index if self.point is None else self.point


@dataclass(frozen=True)
class SweepPlan:
    """A validated sweep and its unique runs."""

    sweep: Sweep
    path: Path
    """The sweep file, as given."""
    text: str
    """The sweep file's text (recorded in manifest.json)."""
    base_path: Path
    runs: tuple[RunSpec, ...]
    """Unique runs of each arm in index order (the first of identical runs of an arm is kept; two
    arms may share a run_id, then the run is made once)."""
    requested: int
    """Runs the expansion produced, duplicates included."""
    duplicates: dict[str, list[int]] = field(default_factory=dict)
    """run_id -> indices of the later runs identical to it."""
    vehicles: dict[str, Any] = field(default_factory=dict)
    """Vehicle reference (scenario.vehicle) -> validated Vehicle."""
    vehicle_set: tuple[dict[str, float], ...] | None = None
    """The frozen vehicle set's rows (dotted key -> value), when the sweep names one."""

    @property
    def parameter_names(self) -> list[str]:
        """The swept parameters, then the vehicle set's columns: the columns of summary.parquet."""
        return list(self.sweep.parameters) + (list(self.vehicle_set[0]) if self.vehicle_set else [])

    @property
    def arm_names(self) -> list[str]:
        return self.sweep.arm_names

    @property
    def unique_runs(self) -> int:
        """Runs made (a run_id shared by two arms is made once)."""
        return len({r.run_id for r in self.runs})


# ---------------------------------------------------------------- metric names


def metric_names() -> list[str]:
    """The metric names a run's summary.json has, in its order (the registry in sim/metrics.py)."""
    from hsavctl.sim.metrics import metric_names as names

    return names()


def stream_sweep(path: Path | str, *, whole: bool = True):
    """Read and validate a sweep file; return ``(plan, runs)``: the plan without its runs, and a
    generator of ``(RunSpec, Vehicle)`` that validates each point of the expansion as it goes
    (duplicates included).

    Checks, in order: the sweep file against :class:`~hsavctl.sweep.schema.Sweep`; method and
    samples; the frozen vehicle set, if any; the base scenario (its own errors name the base file);
    every ``overrides`` entry against the scenario schema; every arm's overrides, and the arms named
    by ``pairs`` and the gates; the memory the sweep needs (:mod:`hsavctl.sweep.memory`: the whole
    sweep, or with ``whole`` False only its streamed expansion); every parameter path and value
    against the scenario schema in every arm (errors name the sweep file line of that entry); the
    criteria against the metric names; then every run's resolved scenario.

    Raises:
        ScenarioError: ``<sweep file>:<line>: <key>: <what is wrong>``, from the generator for a point.
    """
    from hsavctl.sweep.vehicle_set import load_vehicle_set

    path = Path(path)
    display = str(path)
    data, lines = load_yaml_mapping(path, empty_hint=SWEEP_EMPTY_HINT)
    sweep = validate_model(Sweep, data, path=display, line_map=lines)
    vehicle_set = None
    if sweep.vehicles is not None:
        vehicle_set = load_vehicle_set(path.parent / sweep.vehicles, where=_where(display, lines, "vehicles"))
        _check_vehicle_set(sweep, display, lines, vehicle_set)
    else:
        _check_method(sweep, display, lines)
    _check_overlaps(sweep, display, lines)
    set_columns = list(vehicle_set[0]) if vehicle_set else []
    _check_arms(sweep, display, lines, set_columns)

    base_path, base_data, base, _ = load_base(path, sweep.base, sweep.overrides, display=display, lines=lines)
    base_dir = base_path.parent
    arm_data = _arm_data(sweep, base_data, base_dir, display, lines)
    problem = sweep_memory_problem(sweep, base, whole=whole, samples=len(vehicle_set) if vehicle_set else None)
    if problem is not None:  # before the expansion is allocated
        _fail(display, lines, *problem)

    # parameters: every grid value, both uniform bounds and the normal's mean must make a valid scenario
    for data_of_arm in arm_data.values():
        for name, p in sweep.parameters.items():
            probes = (p.grid_values if p.kind == "values" else list(p.uniform_bounds) if p.kind == "uniform"
                      else [p.normal_dist.mean])
            probe_values(data_of_arm, f"parameters.{name}", name, probes, display=display, lines=lines,
                         base_dir=base_dir)

    _check_criteria(sweep, display, lines)
    from hsavctl.sweep.sequential import stop_problem

    if (problem := stop_problem(sweep)) is not None:
        _fail(display, lines, *problem)

    plan = SweepPlan(sweep=sweep, path=path, text=path.read_text(encoding="utf-8-sig"), base_path=base_path, runs=(),
                     requested=0, vehicle_set=tuple(vehicle_set) if vehicle_set is not None else None)
    return plan, _expand(sweep, arm_data, base_dir, display, lines, vehicle_set)

def _expand(sweep: Sweep, arm_data: Mapping[str | None, dict], base_dir: Path, display: str, lines: LineMap,
            vehicle_set: Sequence[Mapping[str, float]] | None = None):
    """Every run of the sweep as ``(RunSpec, vehicle)``, arm by arm, validated one at a time (a
    generator, so that a large expansion can be printed as it goes)."""
    param_lines = {name: lines.get(f"parameters.{name}", 1) for name in sweep.parameters}
    line_map = {"": lines.get("parameters", 1), **param_lines}
    points = expand_points(sweep, vehicle_set)
    for a, (arm, data) in enumerate(arm_data.items()):
        for point, sample, values in points:
            index = a * len(points) + point
            trial = _with_values(data, values)
            where = f"{'arm ' + arm + ', ' if arm is not None else ''}run {index}: {_describe_values(values)}"
            scenario, vehicle = _check(trial, display=display, line_map=line_map, base_dir=base_dir,
                                       suffix=f" (in {where})")
            yield RunSpec(index=index, sample=sample, values=values, scenario=scenario,
                          run_id=scenario_hash(scenario, vehicle), arm=arm,
                          point=point if arm is not None else None), vehicle


def _with_values(data: Mapping, values: Mapping[str, Any]) -> dict:
    """``apply_overrides(data, [_setting(k, v) ...])``: the run's data with each parameter's value.
    When every value is a finite number set at a dotted path of mappings (missing ones are created; a sampled
    sweep's draws), the values are set on a copy directly: the override's JSON text read back as
    YAML is that number, so the result is the same, without parsing a YAML document per value
    (2 ms a run of the expansion, which the parent does before the first run starts)."""
    trial = copy.deepcopy(dict(data))
    for key, value in values.items():
        segments = key.split(".")
        cur = trial
        if (type(value) not in (int, float) or not math.isfinite(value) or key == KIND_KEY
                or "[" in key or any(not s or s.isdigit() for s in segments)):
            break
        for seg in segments[:-1]:
            if cur.get(seg) is None:
                cur[seg] = {}  # a missing level, as apply_overrides creates it
            cur = cur[seg]
            if not isinstance(cur, dict):
                break
        if not isinstance(cur, dict):
            break
        cur[segments[-1]] = value
    else:
        return trial
    return apply_overrides(data, [_setting(k, v) for k, v in values.items()])


def unique_runs(specs: Sequence[RunSpec]) -> tuple[list[RunSpec], dict[str, list[int]], list[str]]:
    """``(runs, duplicates, ids)`` of runs in index order: the first of identical runs (the same
    run_id), run_id -> the indices of the later ones, and every run's id in order."""
    runs: list[RunSpec] = []
    first: set[str] = set()
    duplicates: dict[str, list[int]] = {}
    for spec in specs:
        if spec.run_id in first:
            duplicates.setdefault(spec.run_id, []).append(spec.index)
            continue
        first.add(spec.run_id)
        runs.append(spec)
    return runs, duplicates, [spec.run_id for spec in specs]


def load_sweep(path: Path | str) -> SweepPlan:
    """Read, validate and expand a sweep file (see :func:`stream_sweep` for the checks).

    Returns:
        The plan, with identical runs (same scenario_hash) of an arm deduplicated.

    Raises:
        ScenarioError: ``<sweep file>:<line>: <key>: <what is wrong>``.
    """
    plan, specs = stream_sweep(path)
    runs: list[RunSpec] = []
    first: dict[tuple[str | None, str], int] = {}
    duplicates: dict[str, list[int]] = {}
    vehicles: dict[str, Any] = {}
    requested = 0
    for spec, vehicle in specs:
        requested += 1
        key = (spec.arm, spec.run_id)  # two arms may fly the same run: each keeps its row
        if key in first:
            duplicates.setdefault(spec.run_id, []).append(spec.index)
            continue
        first[key] = spec.index
        vehicles.setdefault(spec.scenario.vehicle, vehicle)
        runs.append(spec)
    return dataclasses.replace(plan, runs=tuple(runs), requested=requested, duplicates=duplicates, vehicles=vehicles)


def _describe_values(values: Mapping[str, Any]) -> str:
    return ", ".join(f"{k}={v!r}" for k, v in values.items())
