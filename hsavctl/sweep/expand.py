"""From a sweep file to the list of runs it asks for.

:func:`load_sweep` is the boundary: it reads and validates the sweep file and its base scenario
(errors are :class:`~hsavctl.config.loader.ScenarioError` naming the sweep file's line) and
returns a :class:`SweepPlan`. The expansion itself (:func:`grid_points`, :func:`draw_samples`,
:func:`expand_points`) is pure: a validated :class:`~hsavctl.sweep.schema.Sweep` in, values out.

Reproducibility: every draw follows from ``seed`` alone.

* random / monte-carlo: sample ``s`` draws from ``numpy.random.default_rng(SeedSequence(seed,
  spawn_key=(s,)))`` -- the ``s``-th child of ``SeedSequence(seed).spawn(...)`` -- one value per
  distribution parameter in file order. A sample's draw therefore depends on neither the number of
  samples nor the grid axes.
* sobol / latin-hypercube: one scrambled ``scipy.stats.qmc`` sequence of ``samples`` points over the
  distribution parameters, seeded with ``SeedSequence(seed)``; a point's coordinate ``u`` in [0, 1)
  maps to ``low + u (high - low)`` (uniform) or the normal's inverse CDF at ``u`` (normal).

Grid axes (``values``) are crossed with the samples: ``point = grid_point * samples + sample``,
and every grid point sees the same draws (common random numbers, so that the axes compare alike).
A frozen vehicle set (``vehicles:``, :mod:`hsavctl.sweep.vehicle_set`) takes the place of the draws:
its row ``s`` is sample ``s``.

Arms (``arms:``) are crossed with the points: every arm flies every point, so the arms compare on
common vehicles; run ``index = arm * points + point``. A run's scenario is the base, then
``overrides``, then its arm's overrides, then its point's parameter values.
"""

from __future__ import annotations

import dataclasses
import itertools
import json
import math
import os
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from hsavctl.config.loader import (
    LineMap,
    ScenarioError,
    apply_overrides,
    build_scenario,
    load_scenario_and_vehicle,
    load_yaml_mapping,
    scenario_hash,
    validate_model,
)
from hsavctl.config.overrides import KIND_KEY, kind_first
from hsavctl.config.schema import Scenario
from hsavctl.sweep.memory import sweep_memory_problem
from hsavctl.sweep.schema import SAMPLED_METHODS, Sweep

__all__ = ["RunSpec", "SweepPlan", "metric_names", "grid_points", "draw_samples", "expand_points",
           "load_base", "probe_values", "unique_runs", "load_sweep"]

SWEEP_EMPTY_HINT = "a sweep needs at least 'name', 'base', 'method' and 'parameters'"

# u is clipped into [_U_EPS, 1 - _U_EPS] before the normal's inverse CDF, so that a (measure-zero)
# coordinate of exactly 0 cannot map to -inf.
_U_EPS = 1e-12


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


# ---------------------------------------------------------------- pure expansion


def grid_points(sweep: Sweep) -> list[dict[str, Any]]:
    """The cartesian product of the ``values`` axes, in file order (last axis fastest)."""
    axes = [(name, p.values) for name, p in sweep.parameters.items() if p.kind == "values"]
    return [dict(zip([n for n, _ in axes], combo)) for combo in itertools.product(*[v for _, v in axes])]


def draw_samples(sweep: Sweep) -> list[dict[str, float]]:
    """``samples`` draws of the distribution parameters (see the module docstring); ``[{}]`` for grid."""
    if sweep.method not in SAMPLED_METHODS:
        return [{}]
    import numpy as np

    dists = [(name, p) for name, p in sweep.parameters.items() if p.kind != "values"]
    n = int(sweep.samples or 0)
    if sweep.method in ("random", "monte-carlo"):
        out = []
        for s in range(n):
            rng = np.random.default_rng(np.random.SeedSequence(sweep.seed, spawn_key=(s,)))
            draw = {}
            for name, p in dists:
                if p.kind == "uniform":
                    draw[name] = float(rng.uniform(p.uniform[0], p.uniform[1]))
                else:
                    draw[name] = float(rng.normal(p.normal.mean, p.normal.std))
            out.append(draw)
        return out
    from scipy.stats import norm, qmc

    rng = np.random.default_rng(np.random.SeedSequence(sweep.seed))
    d = len(dists)
    if sweep.method == "sobol":
        # Sobol points keep their balance in blocks of powers of two: draw the next one, keep n
        u = qmc.Sobol(d=d, scramble=True, rng=rng).random_base2(max(0, math.ceil(math.log2(n))))[:n]
    else:
        u = qmc.LatinHypercube(d=d, rng=rng).random(n)
    out = []
    for row in u:
        draw = {}
        for (name, p), x in zip(dists, row):
            if p.kind == "uniform":
                lo, hi = p.uniform
                draw[name] = float(lo + x * (hi - lo))
            else:
                x = min(max(float(x), _U_EPS), 1.0 - _U_EPS)
                draw[name] = float(norm.ppf(x, loc=p.normal.mean, scale=p.normal.std))
        out.append(draw)
    return out


def expand_points(sweep: Sweep, vehicle_set: Sequence[Mapping[str, float]] | None = None,
                  ) -> list[tuple[int, int | None, dict[str, Any]]]:
    """Every point of one arm as ``(point, sample, values)``: grid points crossed with the samples
    (the rows of ``vehicle_set`` when given, else the draws).

    ``values`` holds every swept parameter in file order, then the set's columns. ``sample`` is
    None for grid without a vehicle set.
    """
    grid = grid_points(sweep)
    samples = [dict(row) for row in vehicle_set] if vehicle_set is not None else draw_samples(sweep)
    sampled = sweep.method in SAMPLED_METHODS or vehicle_set is not None
    order = list(sweep.parameters) + (list(samples[0]) if vehicle_set else [])
    out = []
    for g, point in enumerate(grid):
        for s, draw in enumerate(samples):
            merged = {**point, **draw}
            out.append((g * len(samples) + s, s if sampled else None, {k: merged[k] for k in order}))
    return out


# ---------------------------------------------------------------- loading and checking


_INDEX = re.compile(r"\[(\d+)\]")  # commands.altitude[0].step_ft is commands.altitude.0.step_ft


def _setting(path: str, value: Any) -> str:
    """``KEY=VALUE`` for apply_overrides; JSON is YAML, so the value comes back exactly."""
    return f"{path}={json.dumps(value)}"


def _strip_set(message: str, text: str) -> str:
    prefix = f"--set {text}: "
    return message[len(prefix):] if message.startswith(prefix) else message


def _where(display: str, lines: LineMap, key: str) -> str:
    line = lines.get(key)
    return f"{display}:{line}: {key}: " if line is not None else f"{display}: {key}: "


def _apply(data: dict, settings: Sequence[tuple[str, str]], *, display: str, lines: LineMap) -> dict:
    """Apply ``(sweep key, KEY=VALUE)`` settings, ``controller.kind`` first (see
    :func:`~hsavctl.config.overrides.apply_overrides`); a malformed one names its sweep file line."""
    order = {text: i for i, text in enumerate(kind_first([t for _, t in settings]))}
    for key, text in sorted(settings, key=lambda kt: order[kt[1]]):
        try:
            data = apply_overrides(data, [text])
        except ScenarioError as exc:
            raise ScenarioError(_where(display, lines, key) + _strip_set(str(exc), text)) from None
    return data


def _check(data: dict, *, display: str, line_map: LineMap, base_dir: Path,
           suffix: str = "") -> tuple[Scenario, Any]:
    """``(scenario, vehicle)`` of one run's data, built as ``hsavctl run`` builds a scenario
    (:func:`~hsavctl.config.loader.build_scenario`: its CSV tables are read, its vehicle loaded)."""
    try:
        return build_scenario(data, display=display, line_map=line_map, base_dir=base_dir)
    except ScenarioError as exc:
        if not suffix:
            raise
        problems = [p + suffix for p in exc.problems]
        raise ScenarioError("\n".join(problems), problems=problems) from None


def _fail(display: str, lines: LineMap, key: str, text: str) -> None:
    raise ScenarioError(_where(display, lines, key) + text)


def _check_method(sweep: Sweep, display: str, lines: LineMap) -> None:
    sampled = sweep.method in SAMPLED_METHODS
    if sampled and sweep.samples is None:
        _fail(display, lines, "method", f"{sweep.method} draws samples; add 'samples: N' (the number of draws)")
    if not sampled and sweep.samples is not None:
        _fail(display, lines, "samples", "grid runs every combination of the values axes and draws no "
              "samples; remove 'samples' or use a sampled method (" + ", ".join(SAMPLED_METHODS) + ")")
    for name, p in sweep.parameters.items():
        if not sampled and p.kind != "values":
            _fail(display, lines, f"parameters.{name}",
                  f"method grid needs 'values: [...]', not a {p.kind} distribution; "
                  "list the values or use a sampled method")
    if sampled and not any(p.kind != "values" for p in sweep.parameters.values()):
        _fail(display, lines, "method", f"{sweep.method} has nothing to draw: give a parameter "
              "'uniform: [low, high]' or 'normal: {mean: M, std: S}', or use method grid")


def _check_overlaps(sweep: Sweep, display: str, lines: LineMap) -> None:
    """Two parameters must not reach the same key: the same path spelled twice
    (``a.0.b`` and ``a[0].b``), or a mapping and a key inside it."""
    seen: dict[str, str] = {}
    for name in sweep.parameters:
        norm = _INDEX.sub(r".\1", name.strip())
        for other_norm, other in seen.items():
            if norm == other_norm or norm.startswith(other_norm + ".") or other_norm.startswith(norm + "."):
                _fail(display, lines, f"parameters.{name}", f"reaches the same key as parameter {other!r}; "
                      "the runs would not fly the values summary.parquet records: keep one")
        seen[norm] = name


def _check_criteria(sweep: Sweep, display: str, lines: LineMap) -> None:
    from hsavctl.sim.metrics import unknown_metric

    for metric in sweep.criteria:
        if (reason := unknown_metric(metric)) is not None:
            _fail(display, lines, f"criteria.{metric}", reason)


def load_base(path: Path, base: str, overrides: Sequence[str], *, display: str,
              lines: LineMap) -> tuple[Path, dict, Scenario, Any]:
    """``(base path, base data with the overrides, its Scenario, its Vehicle)`` of a file (sweep, tune) whose
    ``base`` key names a scenario relative to its folder and whose ``overrides`` apply to every run.
    The base's own errors name the base file; an override's name its line of ``path``."""
    base_path = Path(os.path.normpath(path.parent / base))
    if not base_path.is_file():
        _fail(display, lines, "base", f"no scenario file {str(base_path)!r} (paths are relative to the "
              "file's folder)")
    load_scenario_and_vehicle(base_path)  # the base's own errors name the base file
    base_data, _ = load_yaml_mapping(base_path)
    settings = [(f"overrides.{i}", text) for i, text in enumerate(overrides)]
    base_data = _apply(base_data, settings, display=display, lines=lines)
    override_lines = {"": lines.get("overrides", 1)}
    for key, text in settings:
        override_lines[text.partition("=")[0].strip()] = lines.get(key, override_lines[""])
    scenario, vehicle = _check(base_data, display=display, line_map=override_lines, base_dir=base_path.parent)
    return base_path, base_data, scenario, vehicle


def probe_values(base_data: dict, key: str, name: str, values: Sequence[Any], *, display: str,
                 lines: LineMap, base_dir: Path) -> None:
    """Check that setting scenario key ``name`` to each of ``values`` makes a valid scenario; an
    error names the line of ``key`` in the file."""
    line_map = {"": lines.get(key, 1), name: lines.get(key, 1)}
    for value in values:
        trial = _apply(base_data, [(key, _setting(name, value))], display=display, lines=lines)
        _check(trial, display=display, line_map=line_map, base_dir=base_dir)


def _norm(path: str) -> str:
    """A dotted key as the scenario sees it: indices as ``.N``, ``controller.kind`` as all of
    ``controller`` (setting the kind replaces the block)."""
    norm = _INDEX.sub(r".\1", path.strip())
    return "controller" if norm == KIND_KEY else norm


def _overlap(a: str, b: str) -> bool:
    a, b = _norm(a), _norm(b)
    return a == b or a.startswith(b + ".") or b.startswith(a + ".")


def _check_arms(sweep: Sweep, display: str, lines: LineMap, set_columns: Sequence[str]) -> None:
    """Arm names, pairs and gates naming arms; no parameter reaching a key an arm sets."""
    from hsavctl.sweep.schema import ARM_NAME

    arms = sweep.arm_names
    if not arms:
        for key, given in (("pairs", sweep.pairs is not None), ("require", sweep.require is not None),
                           ("require_pass_rate", isinstance(sweep.require_pass_rate, dict))):
            if given:
                _fail(display, lines, key, "names arms, but the sweep has no 'arms:'; add them or give "
                      + ("one number" if key == "require_pass_rate" else f"no '{key}'"))
        return
    for name, settings in (sweep.arms or {}).items():
        if not re.match(ARM_NAME, name):
            _fail(display, lines, f"arms.{name}", "an arm's name is letters, digits, '.', '_' and '-', starting "
                  "with a letter or digit (it names the arm in summary.parquet, the tables and the figures)")
        swept = list(sweep.parameters) + list(set_columns)
        for i, text in enumerate(settings):
            key = text.partition("=")[0]
            for other in swept:
                if _overlap(key, other):
                    _fail(display, lines, f"arms.{name}.{i}", f"sets {key.strip()!r}, which parameter {other!r} "
                          "also reaches (the parameters apply after the arm): keep one")

    def known(key: str, arm: str) -> None:
        if arm not in arms:
            _fail(display, lines, key, f"no arm {arm!r}; the arms are {', '.join(arms)}")

    for i, pair in enumerate(sweep.pairs or []):
        if len(pair) != 2 or pair[0] == pair[1]:
            _fail(display, lines, f"pairs.{i}", f"a pair is [A, B], two different arms; got {pair!r}")
        for arm in pair:
            known(f"pairs.{i}", arm)
    if isinstance(sweep.require_pass_rate, dict):
        for arm in sweep.require_pass_rate:
            known(f"require_pass_rate.{arm}", arm)
    if sweep.require is not None:
        known("require.better", sweep.require.better)
        known("require.than", sweep.require.than)


def _arm_data(sweep: Sweep, base_data: dict, base_dir: Path, display: str, lines: LineMap) -> dict[str | None, dict]:
    """Arm -> the base data with its overrides applied and checked (``{None: base_data}`` without arms)."""
    if not sweep.arms:
        return {None: base_data}
    out: dict[str | None, dict] = {}
    for name, texts in sweep.arms.items():
        settings = [(f"arms.{name}.{i}", text) for i, text in enumerate(texts)]
        data = _apply(base_data, settings, display=display, lines=lines)
        line_map = {"": lines.get(f"arms.{name}", 1)}
        for key, text in settings:
            line_map[_norm(text.partition("=")[0])] = lines.get(key, line_map[""])
        _check(data, display=display, line_map=line_map, base_dir=base_dir, suffix=f" (in arm {name})")
        out[name] = data
    return out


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
            probes = p.values if p.kind == "values" else p.uniform if p.kind == "uniform" else [p.normal.mean]
            probe_values(data_of_arm, f"parameters.{name}", name, probes, display=display, lines=lines,
                         base_dir=base_dir)

    _check_criteria(sweep, display, lines)
    from hsavctl.sweep.sequential import stop_problem

    if (problem := stop_problem(sweep)) is not None:
        _fail(display, lines, *problem)

    plan = SweepPlan(sweep=sweep, path=path, text=path.read_text(encoding="utf-8-sig"), base_path=base_path, runs=(),
                     requested=0, vehicle_set=tuple(vehicle_set) if vehicle_set is not None else None)
    return plan, _expand(sweep, arm_data, base_dir, display, lines, vehicle_set)


def _check_vehicle_set(sweep: Sweep, display: str, lines: LineMap, vehicle_set: Sequence[Mapping]) -> None:
    """A frozen set is the samples: method grid, no samples, no distribution, no column swept twice."""
    if sweep.method != "grid" or sweep.samples is not None:
        _fail(display, lines, "method" if sweep.method != "grid" else "samples",
              "the vehicle set's rows are the samples: use 'method: grid' and no 'samples'")
    for name, p in sweep.parameters.items():
        if p.kind != "values":
            _fail(display, lines, f"parameters.{name}", f"a {p.kind} distribution beside a vehicle set; the set's "
                  "rows are the samples: give 'values: [...]' or put the parameter in the set")
        for column in vehicle_set[0]:
            if _overlap(name, column):
                _fail(display, lines, f"parameters.{name}", f"the vehicle set sets {column!r} too: keep one")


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
            trial = apply_overrides(data, [_setting(k, v) for k, v in values.items()])
            where = f"{'arm ' + arm + ', ' if arm is not None else ''}run {index}: {_describe_values(values)}"
            scenario, vehicle = _check(trial, display=display, line_map=line_map, base_dir=base_dir,
                                       suffix=f" (in {where})")
            yield RunSpec(index=index, sample=sample, values=values, scenario=scenario,
                          run_id=scenario_hash(scenario, vehicle), arm=arm,
                          point=point if arm is not None else None), vehicle


def unique_runs(specs: Sequence[RunSpec]) -> tuple[list[RunSpec], dict[str, list[int]], list[str]]:
    """``(runs, duplicates, ids)`` of runs in index order: the first of identical runs (the same
    run_id), run_id -> the indices of the later ones, and every run's id in order."""
    runs, first, duplicates = [], set(), {}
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
