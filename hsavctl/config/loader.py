"""Scenarios: the one path from a YAML file, a ``--set`` list or a dict to a validated
:class:`~hsavctl.config.schema.Scenario` and its vehicle. ``hsavctl run``, ``hsavctl sweep`` (and its
``--resume``), ``hsavctl validate`` and the Python API all build scenarios through
:func:`build_scenario`.

The concerns live in their own modules: :mod:`~hsavctl.config.yaml_lines` (YAML with line numbers),
:mod:`~hsavctl.config.overrides` (``KEY=VALUE`` overrides), :mod:`~hsavctl.config.validation`
(pydantic errors as one-line messages), :mod:`~hsavctl.config.tables` (CSV command tables).
Every error is a :class:`~hsavctl.errors.ScenarioError` whose message is one line::

    <file>:<line>: <dotted.key>: <what is wrong>
    <file>: --set <dotted.key>: <what is wrong>        (the value came from an override)
    <file>: <what is wrong>                            (no line applies: missing or empty file)
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Collection, Mapping
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml
from pydantic import BaseModel

from hsavctl.config.messages import LineMap, line_of, under, where
from hsavctl.config.overrides import Overrides, apply_overrides, apply_tracked, drop_lines, override_texts
from hsavctl.config.schema import Scenario
from hsavctl.config.tables import inline_tables
from hsavctl.config.validation import validate_model
from hsavctl.config.vehicles import load_vehicle
from hsavctl.config.yaml_lines import SCENARIO_EMPTY_HINT, LineLoader, load_yaml_mapping, parse_yaml_text
from hsavctl.errors import InputError, ScenarioError

if TYPE_CHECKING:
    from hsavctl.vehicle.params import Vehicle

__all__ = [
    "LineMap", "ScenarioError", "LineLoader", "SCENARIO_EMPTY_HINT", "load_yaml_mapping", "parse_yaml_text",
    "apply_overrides", "validate_model", "build_scenario", "load_scenario", "load_scenario_and_vehicle",
    "scenario_and_vehicle_from_dict", "resolved_yaml", "scenario_hash",
]


def build_scenario(data: Any, *, display: str, line_map: LineMap, base_dir: Path,
                   overridden: Collection[str] = ()) -> tuple[Scenario, Vehicle]:
    """Validate plain scenario data, load its vehicle and read its CSV tables.

    Args:
        data: the scenario as plain data (overrides already applied).
        display: how messages name the file.
        line_map: dotted path -> line in that file (``{}`` when there is no file).
        base_dir: the folder relative paths (``vehicle``, ``table_csv``) are taken from [folder].
        overridden: dotted paths set by overrides; errors at or under them name ``--set``.

    Returns:
        ``(scenario, vehicle)``; every ``table_csv`` is read into its ``table``, so the scenario is
        self-contained (what scenario.yaml holds and scenario_hash covers).

    Raises:
        ScenarioError: ``<file>:<line>: <dotted.key>: <what is wrong>``.
    """
    scenario = validate_model(Scenario, data, path=display, line_map=line_map, overridden=overridden,
                              context={"base_dir": base_dir})
    try:
        vehicle = load_vehicle(scenario.vehicle, base_dir)
    except InputError as exc:
        raise ScenarioError(where(display, line_of(line_map, ["vehicle"]), "vehicle",
                                  via_set=under("vehicle", overridden)) + str(exc)) from None
    return inline_tables(scenario, display, base_dir, line_map), vehicle


def load_scenario_and_vehicle(path: Path | str, overrides: Overrides = ()) -> tuple[Scenario, Vehicle]:
    """``(Scenario, Vehicle)`` of a scenario file with ``overrides`` applied (see :func:`load_scenario`)."""
    path = Path(path)
    data, lines = load_yaml_mapping(path)
    data, set_paths = apply_tracked(data, override_texts(overrides))
    return build_scenario(data, display=str(path), line_map=drop_lines(lines, set_paths),
                          base_dir=path.parent, overridden=set_paths)


def load_scenario(path: Path | str, overrides: Overrides = ()) -> Scenario:
    """Load, override and validate a scenario file, including that its vehicle loads.

    Args:
        path: the scenario YAML file.
        overrides: ``KEY=VALUE`` strings (the CLI's ``--set``) or a mapping
            ``{"controller.altitude.k1": 5}``, applied in order.

    Returns:
        The frozen :class:`~hsavctl.config.schema.Scenario`.

    Raises:
        ScenarioError: see the module docstring for the message forms.
    """
    return load_scenario_and_vehicle(path, overrides)[0]


def scenario_and_vehicle_from_dict(data: Mapping[str, Any], base_dir: Path | str = ".") -> tuple[Scenario, Vehicle]:
    """``(Scenario, Vehicle)`` of a scenario built in code; messages name ``<dict>``.

    Relative paths in it (``vehicle``, ``table_csv``) are taken from ``base_dir``.
    """
    if not isinstance(data, Mapping):
        raise ScenarioError(f"<dict>: a scenario is a mapping, got {type(data).__name__}")
    return build_scenario(json.loads(json.dumps(dict(data), default=_plain)), display="<dict>", line_map={},
                          base_dir=Path(base_dir))


def _plain(value: Any) -> Any:
    """numpy numbers and arrays as plain Python for a dict built in a notebook."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise ScenarioError(f"<dict>: cannot use {value!r} ({type(value).__name__}) in a scenario")


def resolved_yaml(scenario: BaseModel) -> str:
    """The scenario with every default filled in, as YAML in schema order."""
    dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)  # libyaml when present: ~5x faster
    return yaml.dump(scenario.model_dump(mode="json"), Dumper=dumper, sort_keys=False, allow_unicode=True)


def scenario_hash(scenario: BaseModel, vehicle: BaseModel | None = None) -> str:
    """A 16-hex-digit (64-bit) id of the resolved scenario (and the vehicle it flies).

    The first 16 hex digits of the SHA-256 of the canonical JSON of ``model_dump(mode="json")``
    (sorted keys, no whitespace). Defaults are filled in and numbers normalised (``10`` and
    ``10.0`` of a float field hash alike), so formatting, comments, key order and spelled-out
    defaults do not change it. With ``vehicle``, the scenario's ``vehicle`` reference is replaced
    by the vehicle's values: two files of the same name with other values hash apart, and a run's
    saved scenario (whose vehicle is the run folder's vehicle.yaml) hashes as the run did.
    """
    data = scenario.model_dump(mode="json")
    if vehicle is not None:
        data["vehicle"] = vehicle.model_dump(mode="json")
    canonical = json.dumps(data, sort_keys=True, separators=(",", ":"), ensure_ascii=True, allow_nan=False)
    return hashlib.sha256(canonical.encode("ascii")).hexdigest()[:16]
