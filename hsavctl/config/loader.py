"""Scenarios: the one path from a YAML file, a ``--set`` list or a dict to a :class:`LoadedScenario`,
the validated :class:`~hsavctl.config.schema.Scenario` with the vehicle it flies, the folder its
relative paths are taken from, its hash and the text its run folder's scenario.yaml saves.
``hsavctl run``, ``hsavctl sweep`` (and its ``--resume``), ``hsavctl validate`` and the Python API
all build scenarios through :func:`build_scenario`, the one place a Scenario is validated.

The concerns live in their own modules: :mod:`~hsavctl.config.yaml_lines` (YAML with line numbers),
:mod:`~hsavctl.config.overrides` (``KEY=VALUE`` overrides), :mod:`~hsavctl.config.validation`
(pydantic errors as one-line messages), :mod:`~hsavctl.config.tables` (CSV command tables).
Every error is a :class:`~hsavctl.errors.ScenarioError` whose message is one line::

    <file>:<line>: <dotted.key>: <what is wrong>
    <file>: --set <dotted.key>: <what is wrong>        (the value came from an override)
    <file>: <what is wrong>                            (no line applies: missing or empty file)
"""

from __future__ import annotations

import functools
import hashlib
import json
from collections.abc import Collection, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import yaml
from pydantic import BaseModel

from hsavctl.config.messages import LineMap, line_of, under, where
from hsavctl.config.overrides import Overrides, apply_overrides, apply_tracked, drop_lines, override_texts
from hsavctl.config.schema import Scenario
from hsavctl.config.tables import inline_tables
from hsavctl.config.validation import validate_model
from hsavctl.config.vehicles import load_vehicle, looks_like_path
from hsavctl.config.yaml_lines import SCENARIO_EMPTY_HINT, LineLoader, load_yaml_mapping, parse_yaml_text
from hsavctl.errors import InputError, ScenarioError

if TYPE_CHECKING:
    from hsavctl.vehicle.params import Vehicle

__all__ = [
    "LineMap", "ScenarioError", "LineLoader", "SCENARIO_EMPTY_HINT", "load_yaml_mapping", "parse_yaml_text",
    "apply_overrides", "validate_model", "LoadedScenario", "Origin", "build_scenario", "load", "from_dict",
    "load_scenario", "load_scenario_and_vehicle", "scenario_and_vehicle_from_dict", "vehicle_of", "saved_scenario",
    "resolved_yaml", "scenario_hash",
]

SAVED_VEHICLE = "vehicle.yaml"
"""The run folder's copy of the vehicle (:data:`hsavctl.io.run_folder.VEHICLE`); a saved scenario
whose vehicle was a path names it."""


@dataclass(frozen=True, eq=False)
class Origin:
    """Where a scenario was loaded: the folder its relative paths are taken from and the vehicle
    its ``vehicle`` reference gave then. A :class:`~hsavctl.config.schema.Scenario` carries it as a
    private attribute, which ``model_copy`` keeps and ``model_dump`` leaves out; it takes no part
    in a scenario's equality (two scenarios are equal when their fields are)."""

    source_dir: Path
    """Absolute: the current folder may change after loading."""
    vehicle_ref: str
    vehicle: Vehicle

    def __eq__(self, other: object) -> bool:
        return other is None or isinstance(other, Origin)

    def __hash__(self) -> int:
        return 0


def vehicle_of(scenario: Scenario) -> Vehicle:
    """The vehicle ``scenario`` flies: the one it was loaded with while its ``vehicle`` reference is
    the one it was loaded with; another reference is looked up from the folder it was loaded from
    (the current folder for a scenario that was never loaded, e.g. ``Scenario.model_validate``).

    Raises:
        InputError: ``scenario <name>: vehicle: ...``, no such vehicle.
    """
    origin = scenario._origin
    if origin is not None and origin.vehicle_ref == scenario.vehicle:
        return origin.vehicle
    try:
        return load_vehicle(scenario.vehicle, origin.source_dir if origin is not None else Path.cwd())
    except InputError as exc:
        raise InputError(f"scenario {scenario.name}: vehicle: {exc}") from None


@dataclass(frozen=True)
class LoadedScenario:
    """A scenario as one value: what :func:`load` and :func:`from_dict` return and a run is given.

    ``hash``, ``resolved_yaml`` and ``vehicle_yaml`` are computed once: by :func:`load` and
    :func:`from_dict`, else on first use."""

    scenario: Scenario
    """Validated, every default filled in, its CSV tables inlined; it carries its :class:`Origin`."""
    vehicle: Vehicle
    source_dir: Path | None = None
    """The folder the scenario's relative paths were taken from (None: rebuilt from saved data)."""

    @classmethod
    def of(cls, scenario: Scenario, vehicle: Vehicle | None = None) -> LoadedScenario:
        """``scenario`` with ``vehicle``, by default :func:`vehicle_of` it."""
        origin = scenario._origin
        return cls(scenario, vehicle if vehicle is not None else vehicle_of(scenario),
                   origin.source_dir if origin is not None else None)

    @functools.cached_property
    def hash(self) -> str:
        """:func:`scenario_hash` of the scenario and its vehicle."""
        return scenario_hash(self.scenario, self.vehicle)

    @functools.cached_property
    def resolved_yaml(self) -> str:
        """What a run folder's scenario.yaml holds: :func:`resolved_yaml` of :func:`saved_scenario`."""
        return resolved_yaml(saved_scenario(self.scenario))

    @functools.cached_property
    def vehicle_yaml(self) -> str:
        """What a run folder's vehicle.yaml holds."""
        return resolved_yaml(self.vehicle)

    def _computed(self) -> LoadedScenario:
        """``self``, its hash and texts computed (the cached properties filled)."""
        _ = (self.hash, self.resolved_yaml, self.vehicle_yaml)
        return self


def build_scenario(data: Any, *, display: str, line_map: LineMap, base_dir: Path,
                   overridden: Collection[str] = ()) -> LoadedScenario:
    """Validate plain scenario data, load its vehicle and read its CSV tables.

    Args:
        data: the scenario as plain data (overrides already applied).
        display: how messages name the file.
        line_map: dotted path -> line in that file (``{}`` when there is no file).
        base_dir: the folder relative paths (``vehicle``, ``table_csv``) are taken from [folder].
        overridden: dotted paths set by overrides; errors at or under them name ``--set``.

    Returns:
        The :class:`LoadedScenario`; every ``table_csv`` is read into its ``table``, so the scenario
        is self-contained (what scenario.yaml holds and scenario_hash covers).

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
    scenario = inline_tables(scenario, display, base_dir, line_map)
    source_dir = base_dir.resolve()
    scenario._origin = Origin(source_dir, scenario.vehicle, vehicle)
    return LoadedScenario(scenario, vehicle, source_dir)


def load(path: Path | str, overrides: Overrides = ()) -> LoadedScenario:
    """The :class:`LoadedScenario` of a scenario file with ``overrides`` applied (see :func:`load_scenario`)."""
    path = Path(path)
    data, lines = load_yaml_mapping(path)
    data, set_paths = apply_tracked(data, override_texts(overrides))
    return build_scenario(data, display=str(path), line_map=drop_lines(lines, set_paths),
                          base_dir=path.parent, overridden=set_paths)._computed()


def load_scenario_and_vehicle(path: Path | str, overrides: Overrides = ()) -> tuple[Scenario, Vehicle]:
    """``(Scenario, Vehicle)`` of :func:`load`."""
    loaded = load(path, overrides)
    return loaded.scenario, loaded.vehicle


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
    return load(path, overrides).scenario


def from_dict(data: Mapping[str, Any], base_dir: Path | str = ".") -> LoadedScenario:
    """The :class:`LoadedScenario` of a scenario built in code; messages name ``<dict>``.

    Relative paths in it (``vehicle``, ``table_csv``) are taken from ``base_dir``.
    """
    if not isinstance(data, Mapping):
        raise ScenarioError(f"<dict>: a scenario is a mapping, got {type(data).__name__}")
    return build_scenario(json.loads(json.dumps(dict(data), default=_plain)), display="<dict>", line_map={},
                          base_dir=Path(base_dir))._computed()


def scenario_and_vehicle_from_dict(data: Mapping[str, Any], base_dir: Path | str = ".") -> tuple[Scenario, Vehicle]:
    """``(Scenario, Vehicle)`` of :func:`from_dict`."""
    loaded = from_dict(data, base_dir)
    return loaded.scenario, loaded.vehicle


def _plain(value: Any) -> Any:
    """numpy numbers and arrays as plain Python for a dict built in a notebook."""
    if hasattr(value, "tolist"):
        return value.tolist()
    raise ScenarioError(f"<dict>: cannot use {value!r} ({type(value).__name__}) in a scenario")


def saved_scenario(scenario: Scenario) -> Scenario:
    """The scenario as scenario.yaml saves it: a vehicle given by a path is the run folder's own
    vehicle.yaml (found beside scenario.yaml wherever it is run from); a vehicle name stays."""
    if looks_like_path(scenario.vehicle):
        return scenario.model_copy(update={"vehicle": SAVED_VEHICLE})
    return scenario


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
