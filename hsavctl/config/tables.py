"""Command tables from CSV files: a profile's ``table_csv`` read into its ``table`` when the
scenario is loaded, so that the resolved scenario saved beside the results is self-contained."""

from __future__ import annotations

import itertools
import math
from pathlib import Path

from hsavctl.config.messages import LineMap, line_of, where
from hsavctl.config.schema import Scenario
from hsavctl.errors import InputError, ScenarioError
from hsavctl.io.limited import CSV_LIMIT_BYTES, read_limited

__all__ = ["read_csv_table", "inline_tables"]


def _unquote(cell: str) -> str:
    cell = cell.strip()
    if len(cell) >= 2 and cell[0] == cell[-1] and cell[0] in "\"'":
        cell = cell[1:-1].strip()
    return cell


def _numeric(cell: str) -> bool:
    try:
        float(cell)
    except ValueError:
        return False
    return True


def _first_line(text: str) -> int:
    """The number of the first line that is neither blank nor a comment."""
    for number, line in enumerate(text.splitlines(), start=1):
        if line.strip() and not line.lstrip().startswith("#"):
            return number
    return 0

PROFILE_AXES = ("altitude_profile", "velocity_profile")


def read_csv_table(csv_path: Path) -> list[tuple[float, float]]:
    """(time, value) rows of a two-column CSV. The first row may be a header of two names (cells
    that are not numbers, such as ``time_s, altitude_ft``); a number may be quoted (``"10"``)."""
    rows: list[tuple[float, float]] = []
    raw = read_limited(csv_path, CSV_LIMIT_BYTES)
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        bad_line = raw.count(b"\n", 0, exc.start) + 1
        raise ValueError(f"{csv_path}:{bad_line}: not UTF-8 text; save the file as UTF-8") from None
    for number, line in enumerate(text.splitlines(), start=1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        cells = [_unquote(c) for c in line.split(",")]
        try:
            if len(cells) != 2:
                raise ValueError
            t, v = float(cells[0]), float(cells[1])
        except ValueError:
            if not rows and number == _first_line(text) and len(cells) == 2 and not any(map(_numeric, cells)):
                continue  # a header: two names, neither a number
            raise ValueError(f"{csv_path}:{number}: expected two numbers 'time, value', got {line.strip()!r}") from None
        if not (math.isfinite(t) and math.isfinite(v)):
            raise ValueError(f"{csv_path}:{number}: values must be finite numbers, got {line.strip()!r}")
        rows.append((t, v))
    if not rows:
        raise ValueError(f"{csv_path}: no (time, value) rows")
    if any(b[0] < a[0] for a, b in itertools.pairwise(rows)):
        raise ValueError(f"{csv_path}: times must be in ascending order")
    return rows


def inline_tables(scenario: Scenario, display: str, base_dir: Path, lines: LineMap) -> Scenario:
    """Read each profile's ``table_csv`` (relative to the scenario file) into its ``table``, so that
    the resolved scenario saved beside the results is self-contained."""
    updates = {}
    for axis in PROFILE_AXES:
        prof = getattr(scenario.commands, axis)
        if prof.table_csv is None:
            continue
        key = f"commands.{axis}.table_csv"
        csv_path = Path(prof.table_csv)
        if not csv_path.is_absolute():
            csv_path = Path(base_dir) / csv_path
        try:
            table = read_csv_table(csv_path)
        except FileNotFoundError:
            raise ScenarioError(where(display, line_of(lines, key.split(".")), key)
                                + f"no such file {str(csv_path)!r}") from None
        except IsADirectoryError:
            raise ScenarioError(where(display, line_of(lines, key.split(".")), key)
                                + f"{str(csv_path)!r} is a folder, expected a CSV file") from None
        except OSError as exc:
            raise ScenarioError(where(display, line_of(lines, key.split(".")), key)
                                + f"{csv_path}: cannot read: {exc.strerror or exc}") from None
        except (InputError, ValueError) as exc:
            raise ScenarioError(where(display, line_of(lines, key.split(".")), key) + str(exc)) from None
        if prof.table:
            raise ScenarioError(where(display, line_of(lines, key.split(".")), key)
                                + "give either table or table_csv, not both")
        updates[axis] = prof.model_copy(update={"table": table, "table_csv": None})
    if not updates:
        return scenario
    commands = scenario.commands.model_copy(update=updates)
    return Scenario.model_validate(scenario.model_copy(update={"commands": commands}).model_dump())

