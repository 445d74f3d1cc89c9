"""Frozen vehicle sets: the draws of a sweep's distribution parameters, written once and flown again.

``hsavctl vehicles draw SWEEP --out set.parquet`` (or ``set.csv``) writes the samples a sweep file
would draw (its method, samples, seed and distribution parameters; :func:`hsavctl.sweep.draws.draw_samples`),
and ``vehicles: set.parquet`` in a sweep or a tune flies exactly those samples.

Layout, the same in both formats:

* ``vehicle``: the row's number, 0, 1, ... (the sample index the runs record);
* one column per drawn parameter, named by its dotted scenario key (``uncertainty.mass``), holding
  the value set in the scenario (for ``uncertainty.*``, the relative error);
* for each ``uncertainty.<name>`` column, ``<name>_factor`` = 1 + the relative error: the factor the
  plant quantity is multiplied by, for another tool. It is derived: when read back it must agree
  with its column (to 1e-12), and it is not applied.

CSV values are written with 17 significant digits, so that they read back to the same floats and a
sweep on the set makes the same runs (the same run_ids) as the sweep that drew it.
"""

from __future__ import annotations

import csv
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import NoReturn

from hsavctl.errors import InputError, ScenarioError

__all__ = ["VEHICLE_COLUMN", "FORMATS", "factor_column", "write_vehicle_set", "load_vehicle_set"]

VEHICLE_COLUMN = "vehicle"
FORMATS = (".parquet", ".csv")
_UNCERTAINTY = "uncertainty."
_FACTOR_TOLERANCE = 1e-12


def factor_column(key: str) -> str | None:
    """``mass_factor`` for ``uncertainty.mass``; None for another key."""
    return key[len(_UNCERTAINTY):] + "_factor" if key.startswith(_UNCERTAINTY) else None


def _format(path: Path) -> str:
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise InputError(f"{path}: a vehicle set is a .parquet or .csv file, not {suffix or 'a file without suffix'!r}")
    return suffix


def _columns(rows: Sequence[Mapping[str, float]]) -> list[str]:
    keys = list(rows[0]) if rows else []
    return [VEHICLE_COLUMN] + keys + [f for k in keys if (f := factor_column(k)) is not None]


def _row(i: int, row: Mapping[str, float]) -> dict[str, float | int]:
    out: dict[str, float | int] = {VEHICLE_COLUMN: i, **row}
    for key, value in row.items():
        if (f := factor_column(key)) is not None:
            out[f] = 1.0 + float(value)
    return out


def write_vehicle_set(path: Path, rows: Sequence[Mapping[str, float]], *, metadata: Mapping[str, str]) -> None:
    """Write ``rows`` (dotted key -> value, one per vehicle) to ``path`` (.parquet or .csv) atomically;
    Parquet keeps ``metadata`` (the sweep file, its seed) in its schema metadata."""
    from hsavctl.io.atomic import atomic_path

    path = Path(path)
    kind = _format(path)
    columns = _columns(rows)
    table = [_row(i, r) for i, r in enumerate(rows)]
    with atomic_path(path) as tmp:
        if kind == ".csv":
            with open(tmp, "w", newline="", encoding="utf-8") as fh:
                writer = csv.writer(fh)
                writer.writerow(columns)
                for r in table:
                    writer.writerow([str(r[c]) if c == VEHICLE_COLUMN else repr(float(r[c])) for c in columns])
        else:
            import pyarrow as pa
            import pyarrow.parquet as pq

            arrays = [pa.array([r[c] for r in table], type=pa.int64() if c == VEHICLE_COLUMN else pa.float64())
                      for c in columns]
            t = pa.Table.from_arrays(arrays, names=columns)
            t = t.replace_schema_metadata({k.encode(): str(v).encode() for k, v in metadata.items()})
            pq.write_table(t, tmp)


def _read(path: Path, kind: str) -> tuple[list[str], list[dict[str, object]]]:
    if kind == ".csv":
        with open(path, newline="", encoding="utf-8-sig") as fh:
            reader = csv.reader(fh)
            header = next(reader, None)
            if header is None:
                return [], []
            header = [h.strip() for h in header]
            rows: list[dict[str, object]] = []
            for n, line in enumerate(reader, start=2):
                if not any(cell.strip() for cell in line):
                    continue
                if len(line) != len(header):
                    raise ValueError(f"line {n}: {len(line)} cells, the header has {len(header)}")
                rows.append({h: cell.strip() for h, cell in zip(header, line, strict=True)})
            return header, rows
    import pyarrow.parquet as pq

    table = pq.read_table(path)
    return list(table.column_names), table.to_pylist()


def _number(value: object) -> float:
    if isinstance(value, bool):
        raise ValueError(f"{value!r} is not a number")
    number = float(value)  # type: ignore[arg-type]
    if not math.isfinite(number):
        raise ValueError(f"{value!r} is not a finite number")
    return number


def load_vehicle_set(path: Path, *, where: str = "") -> list[dict[str, float]]:
    """The rows of a vehicle set, dotted key -> value, in ``vehicle`` order.

    Raises:
        ScenarioError: ``<where><path>: <what is wrong>``: missing or unreadable file, no rows, no
            ``vehicle`` column or one that is not 0..n-1, a non-numeric cell, a factor column that
            disagrees with its parameter.
    """
    path = Path(path)

    def fail(text: str) -> NoReturn:
        raise ScenarioError(f"{where}{path}: {text}")

    try:
        kind = _format(path)
    except InputError as exc:
        fail(str(exc).partition(": ")[2])
    if not path.is_file():
        fail("no such vehicle set (paths are relative to the sweep file's folder); write one with "
             "'hsavctl vehicles draw SWEEP --out FILE'")
    try:
        header, raw = _read(path, kind)
    except Exception as exc:  # noqa: BLE001 - a damaged file (csv, parquet, encoding): exit 2 with its reason
        fail(f"cannot read the vehicle set ({exc})")
    if VEHICLE_COLUMN not in header:
        fail(f"no '{VEHICLE_COLUMN}' column; a vehicle set has '{VEHICLE_COLUMN}' and one column per parameter")
    if not raw:
        fail("no vehicles in the set")
    factors = {f: k for k in header if (f := factor_column(k)) is not None}
    keys = [h for h in header if h != VEHICLE_COLUMN and h not in factors]
    if not keys:
        fail("no parameter columns (dotted scenario keys such as uncertainty.mass)")
    rows = []
    for i, r in enumerate(raw):
        try:
            number = _number(r[VEHICLE_COLUMN])
            values = {k: _number(r[k]) for k in keys}
            for f, k in factors.items():
                if abs(_number(r[f]) - (1.0 + values[k])) > _FACTOR_TOLERANCE:
                    raise ValueError(f"{f} = {r[f]} is not 1 + {k} ({values[k]!r}); edit {k}, the factor "
                                     "is derived from it")
        except ValueError as exc:
            fail(f"vehicle row {i}: {exc}")
        if number != i:
            fail(f"vehicle row {i}: '{VEHICLE_COLUMN}' is {r[VEHICLE_COLUMN]}; "
                 "the rows are numbered 0, 1, ... in order")
        rows.append(values)
    return rows
