"""Checking a sweep file (or a tune's or falsification's file) against its base scenario.

Overrides, arms, parameters and a frozen vehicle set are applied to the base scenario's data and
the result is built as ``hsavctl run`` builds a scenario; every error is a
:class:`~hsavctl.config.loader.ScenarioError` naming the file's line of the entry at fault
(``<file>:<line>: <key>: <what is wrong>``). :func:`hsavctl.sweep.expand.stream_sweep` runs these
checks in order.
"""

from __future__ import annotations

import json
import os
import re
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, NoReturn

from hsavctl.config.loader import (
    LineMap,
    ScenarioError,
    apply_overrides,
    build_scenario,
    load_scenario_and_vehicle,
    load_yaml_mapping,
)
from hsavctl.config.overrides import KIND_KEY, kind_first
from hsavctl.config.schema import Scenario
from hsavctl.sweep.schema import SAMPLED_METHODS, Sweep

__all__ = ["load_base", "probe_values"]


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
        loaded = build_scenario(data, display=display, line_map=line_map, base_dir=base_dir)
    except ScenarioError as exc:
        if not suffix:
            raise
        problems = [p + suffix for p in exc.problems]
        raise ScenarioError("\n".join(problems), problems=problems) from None
    return loaded.scenario, loaded.vehicle


def _fail(display: str, lines: LineMap, key: str, text: str) -> NoReturn:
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
    if isinstance(base_data.get("controller"), dict) and "kind" in base_data["controller"]:
        # A law of a file, by its absolute path (what validation found from the base's folder), so
        # that the runs built from this data later find it from any folder.
        base_data = {**base_data, "controller": {**base_data["controller"], "kind": scenario.controller.kind}}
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
