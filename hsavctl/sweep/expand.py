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

Grid axes (``values``) are crossed with the samples: run ``index = grid_point * samples + sample``,
and every grid point sees the same draws (common random numbers, so that the axes compare alike).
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
    """Unique runs in index order (the first of identical runs is kept)."""
    requested: int
    """Runs the expansion produced, duplicates included."""
    duplicates: dict[str, list[int]] = field(default_factory=dict)
    """run_id -> indices of the later runs identical to it."""
    vehicles: dict[str, Any] = field(default_factory=dict)
    """Vehicle reference (scenario.vehicle) -> validated Vehicle."""

    @property
    def parameter_names(self) -> list[str]:
        return list(self.sweep.parameters)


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


def expand_points(sweep: Sweep) -> list[tuple[int, int | None, dict[str, Any]]]:
    """Every run as ``(index, sample, values)``: grid points crossed with the samples.

    ``values`` holds every swept parameter in file order. ``sample`` is None for grid.
    """
    grid = grid_points(sweep)
    samples = draw_samples(sweep)
    sampled = sweep.method in SAMPLED_METHODS
    order = list(sweep.parameters)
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
    """Apply ``(sweep key, KEY=VALUE)`` settings; a malformed one names its sweep file line."""
    for key, text in settings:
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
        raise ScenarioError(str(exc) + suffix, problems=[p + suffix for p in exc.problems]) from None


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


def stream_sweep(path: Path | str, *, whole: bool = True):
    """Read and validate a sweep file; return ``(plan, runs)``: the plan without its runs, and a
    generator of ``(RunSpec, Vehicle)`` that validates each point of the expansion as it goes
    (duplicates included).

    Checks, in order: the sweep file against :class:`~hsavctl.sweep.schema.Sweep`; method and
    samples; the base scenario (its own errors name the base file); every ``overrides`` entry
    against the scenario schema; the memory the sweep needs (:mod:`hsavctl.sweep.memory`: the whole
    sweep, or with ``whole`` False only its streamed expansion); every parameter path and value
    against the scenario schema (errors name the sweep file line of that entry); the criteria
    against the metric names; then every run's resolved scenario.

    Raises:
        ScenarioError: ``<sweep file>:<line>: <key>: <what is wrong>``, from the generator for a point.
    """
    path = Path(path)
    display = str(path)
    data, lines = load_yaml_mapping(path, empty_hint=SWEEP_EMPTY_HINT)
    sweep = validate_model(Sweep, data, path=display, line_map=lines)
    _check_method(sweep, display, lines)
    _check_overlaps(sweep, display, lines)

    base_path, base_data, base, _ = load_base(path, sweep.base, sweep.overrides, display=display, lines=lines)
    base_dir = base_path.parent
    problem = sweep_memory_problem(sweep, base, whole=whole)  # before the expansion is allocated
    if problem is not None:
        _fail(display, lines, *problem)

    # parameters: every grid value, both uniform bounds and the normal's mean must make a valid scenario
    for name, p in sweep.parameters.items():
        probes = p.values if p.kind == "values" else p.uniform if p.kind == "uniform" else [p.normal.mean]
        probe_values(base_data, f"parameters.{name}", name, probes, display=display, lines=lines,
                     base_dir=base_dir)

    _check_criteria(sweep, display, lines)

    plan = SweepPlan(sweep=sweep, path=path, text=path.read_text(encoding="utf-8-sig"), base_path=base_path, runs=(),
                     requested=0)
    return plan, _expand(sweep, base_data, base_dir, display, lines)


def _expand(sweep: Sweep, base_data: dict, base_dir: Path, display: str, lines: LineMap):
    """Every point of the sweep as ``(RunSpec, vehicle)``, validated one at a time (a generator, so
    that a large expansion can be printed as it goes)."""
    param_lines = {name: lines.get(f"parameters.{name}", 1) for name in sweep.parameters}
    line_map = {"": lines.get("parameters", 1), **param_lines}
    for index, sample, values in expand_points(sweep):
        trial = apply_overrides(base_data, [_setting(k, v) for k, v in values.items()])
        scenario, vehicle = _check(trial, display=display, line_map=line_map, base_dir=base_dir,
                                   suffix=f" (in run {index}: {_describe_values(values)})")
        yield RunSpec(index=index, sample=sample, values=values, scenario=scenario,
                      run_id=scenario_hash(scenario, vehicle)), vehicle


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
        The plan, with identical runs (same scenario_hash) deduplicated.

    Raises:
        ScenarioError: ``<sweep file>:<line>: <key>: <what is wrong>``.
    """
    plan, specs = stream_sweep(path)
    runs: list[RunSpec] = []
    first: dict[str, int] = {}
    duplicates: dict[str, list[int]] = {}
    vehicles: dict[str, Any] = {}
    requested = 0
    for spec, vehicle in specs:
        requested += 1
        if spec.run_id in first:
            duplicates.setdefault(spec.run_id, []).append(spec.index)
            continue
        first[spec.run_id] = spec.index
        vehicles.setdefault(spec.scenario.vehicle, vehicle)
        runs.append(spec)
    return dataclasses.replace(plan, runs=tuple(runs), requested=requested, duplicates=duplicates, vehicles=vehicles)


def _describe_values(values: Mapping[str, Any]) -> str:
    return ", ".join(f"{k}={v!r}" for k, v in values.items())
