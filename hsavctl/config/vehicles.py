"""Find and load vehicle files (``configs/vehicles/*.yaml``) into validated
:class:`~hsavctl.vehicle.params.Vehicle` models.

A scenario's ``vehicle`` is either a name or a path:

* a path (it ends in ``.yaml``/``.yml`` or contains a ``/``) is looked up relative to the scenario
  file's folder, then the current folder (an absolute path is used as is);
* a name is ``configs/vehicles/<name>.yaml`` of the source tree, then the copy packaged in
  ``hsavctl/data/vehicles/<name>.yaml`` (in the source tree, a symlink to the same folder).

Loaded vehicles are cached by resolved path and modification time: a sweep loads the same file
once, and an edited file is read again.
"""

from __future__ import annotations

import functools
import os
from pathlib import Path

import hsavctl
from hsavctl.config.validation import validate_model
from hsavctl.config.yaml_lines import load_yaml_mapping
from hsavctl.errors import InputError, ScenarioError
from hsavctl.vehicle.params import Vehicle

__all__ = ["VEHICLE_DIRS", "list_vehicles", "find_vehicle", "load_vehicle", "looks_like_path"]

_PACKAGE = Path(hsavctl.__file__).resolve().parent

VEHICLE_DIRS: tuple[Path, ...] = (
    _PACKAGE.parent / "configs" / "vehicles",  # the repository's files (editable install)
    _PACKAGE / "data" / "vehicles",  # the packaged copy (wheel install)
)
"""Where vehicle names are looked up, in order."""

_SUFFIXES = (".yaml", ".yml")
_EMPTY_HINT = "start from a copy of configs/vehicles/winged-cone.yaml"


def looks_like_path(ref: str) -> bool:
    return ref.endswith(_SUFFIXES) or "/" in ref or os.sep in ref


def list_vehicles() -> list[str]:
    """The vehicle names available without a path, sorted."""
    names: set[str] = set()
    for folder in VEHICLE_DIRS:
        if folder.is_dir():
            names.update(p.stem for p in folder.iterdir() if p.suffix in _SUFFIXES and p.is_file())
    return sorted(names)


def find_vehicle(ref: str, base_dir: Path | None = None) -> Path:
    """The file a vehicle reference means (see the module docstring for the search order).

    Raises:
        InputError: no such vehicle; the message lists the names there are.
    """
    if looks_like_path(ref):
        given = Path(ref).expanduser()
        if given.is_absolute():
            candidates = [given]
        else:
            candidates = ([Path(base_dir) / given] if base_dir is not None else []) + [Path.cwd() / given]
        for candidate in candidates:
            if candidate.exists() and not candidate.is_dir():  # a FIFO or device is refused when read
                return candidate
        tried = ", ".join(dict.fromkeys(str(c.resolve()) for c in candidates))
        raise InputError(f"vehicle file '{ref}' not found; tried {tried} "
                         "(a relative path is taken from the scenario's folder, then the current one)")
    for folder in VEHICLE_DIRS:
        for suffix in _SUFFIXES:
            candidate = folder / f"{ref}{suffix}"
            if candidate.is_file():
                return candidate
    names = ", ".join(f"'{n}'" for n in list_vehicles()) or "none"
    raise InputError(f"unknown vehicle '{ref}'; available: {names}, or give a path to a .yaml file")


def _display(path: Path) -> str:
    """A path as messages show it: relative to the current folder when inside it."""
    try:
        return str(path.relative_to(Path.cwd()))
    except ValueError:
        return str(path)


@functools.lru_cache(maxsize=64)
def _load_cached(path: Path, mtime_ns: int, size: int) -> Vehicle:
    # mtime and size are part of the cache key only, so an edited file is read again
    display = _display(path)
    data, lines = load_yaml_mapping(path, empty_hint=_EMPTY_HINT, display=display)
    return validate_model(Vehicle, data, path=display, line_map=lines)


def load_vehicle(ref: str, base_dir: Path | None = None) -> Vehicle:
    """Load and validate a vehicle by name or path.

    Args:
        ref: a name (``"winged-cone"``) or a path to a YAML file.
        base_dir: the folder relative paths are taken from first (the scenario file's folder).

    Returns:
        The frozen :class:`~hsavctl.vehicle.params.Vehicle`.

    Raises:
        InputError: unknown name or missing file.
        ScenarioError: an invalid vehicle file (``<file>:<line>: <key>: <what is wrong>``).
    """
    path = find_vehicle(ref, base_dir).resolve()
    try:
        stat = path.stat()
    except OSError as exc:  # removed between finding and loading
        raise ScenarioError(f"{_display(path)}: cannot read: {exc.strerror or exc}") from None
    return _load_cached(path, stat.st_mtime_ns, stat.st_size)
