"""From a tune file to a validated :class:`TunePlan`: the base scenario, the normalised search
coordinates of the gains, and the scenarios of a generation's runs.

:func:`load_tune` is the boundary: every error is a
:class:`~hsavctl.config.loader.ScenarioError` ``<tune file>:<line>: <key>: <what is wrong>``, as for
sweep files. The base scenario's own errors name the base file.

Normalised coordinates (what CMA-ES searches): a parameter with ``low``, ``high`` maps its value
``v`` to ``u = (v - low) / (high - low)``, or with ``log: true`` to
``u = (ln v - ln low) / (ln high - ln low)``; every ``u`` lies in [0, 1].
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hsavctl.config.loader import LineMap, apply_overrides, load_yaml_mapping, validate_model
from hsavctl.config.schema import Scenario
from hsavctl.sim.metrics import unknown_metric
from hsavctl.sweep.checks import _fail, _setting, load_base, probe_values
from hsavctl.sweep.schema import Sweep
from hsavctl.tuning.memory import tune_memory_problem
from hsavctl.tuning.schema import Tune

__all__ = ["TunePlan", "load_tune", "to_unit", "from_unit", "numeric_key", "RUN_OUTPUTS"]

TUNE_EMPTY_HINT = ("a tune file needs at least 'name', 'base', 'parameters', 'vehicles', 'objective' "
                   "and 'optimizer'")

RUN_OUTPUTS = ("outputs.recording=false", "outputs.timeseries=false")
"""Set in the runs of a generation: their cost needs summary.json only (the validation sweeps keep
the time series)."""


def to_unit(value: float, low: float, high: float, log: bool) -> float:
    """The normalised coordinate of ``value`` (see the module docstring)."""
    if log:
        return (math.log(value) - math.log(low)) / (math.log(high) - math.log(low))
    return (value - low) / (high - low)


def from_unit(u: float, low: float, high: float, log: bool) -> float:
    """The value at normalised coordinate ``u``, clipped into [low, high]."""
    u = min(max(float(u), 0.0), 1.0)
    if log:
        return float(min(max(math.exp(math.log(low) + u * (math.log(high) - math.log(low))), low), high))
    return float(min(max(low + u * (high - low), low), high))


@dataclass(frozen=True)
class TunePlan:
    tune: Tune
    path: Path
    text: str
    """The tune file's text (kept in the tune folder, compared on --resume)."""
    base_path: Path
    base_data: dict
    """The base scenario's data with the tune's overrides applied."""
    start: dict[str, float]
    """The base scenario's value of every tuned parameter (the search's starting point)."""
    vehicle: Any
    """The validated Vehicle of the base scenario."""
    vehicle_set: tuple[dict[str, float], ...] | None = None
    """The frozen vehicle set's rows (``vehicles.set``): every generation flies them instead of draws."""

    @property
    def names(self) -> list[str]:
        return list(self.tune.parameters)

    @property
    def per_generation(self) -> int:
        """The vehicles of each generation (with ``vehicles.set``, the set's size: :func:`load_tune`)."""
        per = self.tune.vehicles.per_generation
        assert per is not None  # Vehicles requires it without a set; _with_set sets it with one
        return per

    def encode(self, values: Mapping[str, float]) -> list[float]:
        return [to_unit(values[n], g.low, g.high, g.log) for n, g in self.tune.parameters.items()]

    def decode(self, x: Sequence[float]) -> dict[str, float]:
        return {n: from_unit(u, g.low, g.high, g.log)
                for (n, g), u in zip(self.tune.parameters.items(), x, strict=True)}

    def scenario(self, gains: Mapping[str, float], draw: Mapping[str, Any] | None = None, *,
                 extra: Sequence[str] = ()) -> Scenario:
        """The base scenario with ``gains``, a vehicle ``draw`` and ``extra`` KEY=VALUE settings."""
        settings = [_setting(k, v) for k, v in {**dict(gains), **dict(draw or {})}.items()] + list(extra)
        return Scenario.model_validate(apply_overrides(self.base_data, settings))

    def vehicle_sweep(self, *, seed: int, samples: int, name: str) -> Sweep:
        """The monte-carlo sweep that draws ``samples`` vehicles with ``seed`` (as ``hsavctl sweep``)."""
        return Sweep(name=name, base=str(self.base_path), method="monte-carlo", samples=samples, seed=seed,
                     parameters=dict(self.tune.vehicles.parameters), overrides=list(self.tune.overrides),
                     criteria=dict(self.tune.objective.criteria))


def _value_at(data: Any, dotted: str) -> Any:
    for part in dotted.split("."):
        if isinstance(data, list) and part.isdigit() and int(part) < len(data):
            data = data[int(part)]
        elif isinstance(data, dict) and part in data:
            data = data[part]
        else:
            return None
    return data


def numeric_key(base_data: dict, base: dict, key: str, name: str, bounds: Sequence[float], *, display: str,
                lines: LineMap, base_dir: Path, verb: str) -> float:
    """The base scenario's number at scenario key ``name``, after checking that ``name`` set to each
    of ``bounds`` makes a valid scenario; an error names the line of ``key`` (``verb``: what the
    file does with the key, for the message)."""
    probe_values(base_data, key, name, bounds, display=display, lines=lines, base_dir=base_dir)
    value = _value_at(base, name)
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        _fail(display, lines, key, f"the base scenario has no number here (found {value!r}); "
              f"{verb} a numeric scenario key")
    return float(value)


def _check_metrics(tune: Tune, display: str, lines: LineMap) -> None:
    keys = [f"objective.metrics.{m}" for m in tune.objective.metrics]
    keys += [f"objective.criteria.{m}" for m in tune.objective.criteria]
    for key in keys:
        metric = key.split(".", 2)[2]
        if (reason := unknown_metric(metric)) is not None:
            _fail(display, lines, key, reason)
    if not tune.objective.metrics and not tune.objective.criteria:
        _fail(display, lines, "objective", "give 'metrics' to weigh, 'criteria' to pass, or both")


def load_tune(path: Path | str) -> TunePlan:
    """Read and validate a tune file and its base scenario.

    Checks, in order: the file against :class:`~hsavctl.tuning.schema.Tune`; the base scenario;
    the overrides; every tuned parameter at both bounds and its base value inside them; every
    vehicle distribution at its bounds (or mean); the metric names of the objective; the memory
    the tune needs (:mod:`hsavctl.tuning.memory`).

    Raises:
        ScenarioError: ``<tune file>:<line>: <key>: <what is wrong>``.
    """
    path = Path(path)
    display = str(path)
    data, lines = load_yaml_mapping(path, empty_hint=TUNE_EMPTY_HINT)
    if isinstance(data.get("vehicles"), str):  # `vehicles: set.parquet`, as in a sweep
        data = {**data, "vehicles": {"set": data["vehicles"]}}
        lines = {**lines, "vehicles.set": lines.get("vehicles", 1)}
    tune = validate_model(Tune, data, path=display, line_map=lines)
    base_path, base_data, base_scenario, vehicle = load_base(path, tune.base, tune.overrides, display=display,
                                                             lines=lines)
    base = base_scenario.model_dump(mode="json")

    start: dict[str, float] = {}
    for name, gain in tune.parameters.items():
        key = f"parameters.{name}"
        value = numeric_key(base_data, base, key, name, [gain.low, gain.high], display=display, lines=lines,
                            base_dir=base_path.parent, verb="tune")
        if not gain.low <= value <= gain.high:
            _fail(display, lines, key, f"the base scenario's value {value} is outside [low, high] = "
                  f"[{gain.low}, {gain.high}]; the search starts from it")
        start[name] = value

    for name, p in tune.vehicles.parameters.items():
        key = f"vehicles.parameters.{name}"
        if name in tune.parameters:
            _fail(display, lines, key, "is also a tuned parameter; a key is either tuned or drawn")
        if p.kind == "values":
            _fail(display, lines, key, "vehicles are drawn: give 'uniform: [low, high]' or "
                  "'normal: {mean: M, std: S}'")
        if p.uniform is not None:
            probe = p.uniform
        else:
            assert p.normal is not None  # exactly one of values, uniform and normal (Parameter)
            probe = [p.normal.mean]
        probe_values(base_data, key, name, probe, display=display, lines=lines, base_dir=base_path.parent)
    vehicle_set = None
    if tune.vehicles.set is not None:
        tune, vehicle_set = _with_set(tune, path, base_data, base_path, display, lines)
    _check_metrics(tune, display, lines)
    problem = tune_memory_problem(tune, base_scenario)  # before the first generation is built
    if problem is not None:
        _fail(display, lines, *problem)
    text = path.read_text(encoding="utf-8-sig")
    return TunePlan(tune=tune, path=path, text=text, base_path=base_path, base_data=base_data,
                    start=start, vehicle=vehicle, vehicle_set=vehicle_set)


def _with_set(tune: Tune, path: Path, base_data: dict, base_path: Path, display: str, lines: LineMap):
    """``(tune with per_generation = the set's size, the set's rows)``; every column is checked at
    its smallest and largest value, and must not be a tuned parameter."""
    from hsavctl.sweep.checks import _where
    from hsavctl.sweep.vehicle_set import load_vehicle_set

    key = "vehicles.set"
    assert tune.vehicles.set is not None  # load_tune calls this for a tune with a set
    rows = load_vehicle_set(path.parent / tune.vehicles.set, where=_where(display, lines, key))
    for name in rows[0]:
        if name in tune.parameters:
            _fail(display, lines, key, f"the set's column {name!r} is also a tuned parameter; a key is either "
                  "tuned or flown from the set")
        values = [r[name] for r in rows]
        probe_values(base_data, key, name, [min(values), max(values)], display=display, lines=lines,
                     base_dir=base_path.parent)
    vehicles = tune.vehicles.model_copy(update={"per_generation": len(rows)})
    return tune.model_copy(update={"vehicles": vehicles}), tuple(rows)
