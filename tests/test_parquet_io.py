"""Parquet time series: self-describing (units, descriptions, provenance), zstd, one row group, atomic."""

from __future__ import annotations

import os

import numpy as np
import pyarrow.parquet as pq
import pytest

from hsavctl.io import atomic
from hsavctl.io.parquet import read_timeseries, write_timeseries
from hsavctl.sim.columns import COLUMNS

UNITS = {name: unit for name, (unit, _) in COLUMNS.items()}
DESCRIPTIONS = {name: desc for name, (_, desc) in COLUMNS.items()}
METADATA = {
    "hsavctl_version": "0.1.0",
    "scenario_yaml": "name: fig1\nsimulation:\n  duration_s: 60.0\n# ünïcode ✓\n",
    "scenario_hash": "sha256:" + "ab" * 32,
    "status": "completed",
    "created_utc": "2026-01-02T03:04:05Z",
    "reason": "",
}


def synthetic_columns(n: int = 601, t_end_s: float = 60.0) -> dict[str, np.ndarray]:
    """Smooth, distinct signals for every column of COLUMNS (time_s first)."""
    t = np.linspace(0.0, t_end_s, n)
    return {name: t.copy() if name == "time_s" else np.sin(0.05 * (i + 1) * t) + 0.1 * i
            for i, name in enumerate(COLUMNS)}


def _write(path, columns=None, metadata=METADATA):
    write_timeseries(path, synthetic_columns() if columns is None else columns,
                     units=UNITS, descriptions=DESCRIPTIONS, metadata=metadata)


def test_round_trip_values_units_descriptions_and_metadata(tmp_path):
    path = tmp_path / "timeseries.parquet"
    cols = synthetic_columns()
    _write(path, cols)

    back, schema_meta, field_meta = read_timeseries(path)
    assert list(back) == list(COLUMNS)  # order kept, time_s first
    for name, values in cols.items():
        assert back[name].dtype == np.float64
        np.testing.assert_array_equal(back[name], values)
        assert field_meta[name] == {"unit": UNITS[name], "description": DESCRIPTIONS[name]}
    assert schema_meta == METADATA


def test_field_metadata_raw_bytes_on_every_column(tmp_path):
    path = tmp_path / "timeseries.parquet"
    _write(path)
    schema = pq.read_schema(path)
    assert schema.names == list(COLUMNS)
    for field in schema:
        assert field.metadata[b"unit"] == UNITS[field.name].encode()
        assert field.metadata[b"description"] == DESCRIPTIONS[field.name].encode()
    for key, value in METADATA.items():
        assert schema.metadata[key.encode()] == value.encode()


def test_zstd_and_one_row_group(tmp_path):
    path = tmp_path / "timeseries.parquet"
    _write(path, synthetic_columns(n=6001, t_end_s=600.0))
    meta = pq.ParquetFile(path).metadata
    assert meta.num_row_groups == 1
    assert meta.num_rows == 6001
    rg = meta.row_group(0)
    assert all(rg.column(i).compression == "ZSTD" for i in range(rg.num_columns))


def test_nan_values_survive(tmp_path):
    path = tmp_path / "timeseries.parquet"
    cols = synthetic_columns()
    cols["elevator_cmd_rad"][:] = np.nan  # a law that returned NaN: its run failed, its rows kept
    _write(path, cols)
    back, _, _ = read_timeseries(path)
    assert np.isnan(back["elevator_cmd_rad"]).all()


def test_rejects_a_column_without_unit_and_writes_nothing(tmp_path):
    path = tmp_path / "timeseries.parquet"
    cols = synthetic_columns()
    cols["mystery"] = cols["time_s"].copy()
    with pytest.raises(ValueError, match="mystery"):
        _write(path, cols)
    assert list(tmp_path.iterdir()) == []


def test_atomic_write_leaves_no_temp_file_and_replaces(tmp_path):
    path = tmp_path / "timeseries.parquet"
    _write(path)
    _write(path, metadata={**METADATA, "status": "diverged"})  # replaces the first file
    assert [p.name for p in tmp_path.iterdir()] == ["timeseries.parquet"]
    assert read_timeseries(path)[1]["status"] == "diverged"


def test_failure_mid_write_leaves_no_final_file_and_no_temp(tmp_path, monkeypatch):
    path = tmp_path / "timeseries.parquet"

    def write_half_then_fail(table, where, **kwargs):
        with open(where, "wb") as fh:
            fh.write(b"PAR1 half a file")
        raise OSError("disk full (simulated)")

    monkeypatch.setattr(pq, "write_table", write_half_then_fail)
    with pytest.raises(OSError, match="simulated"):
        _write(path)
    assert list(tmp_path.iterdir()) == []


def test_failure_keeps_the_previous_file(tmp_path, monkeypatch):
    path = tmp_path / "timeseries.parquet"
    _write(path)
    before = path.read_bytes()
    monkeypatch.setattr(pq, "write_table", lambda *a, **k: (_ for _ in ()).throw(RuntimeError("boom")))
    with pytest.raises(RuntimeError):
        _write(path, metadata={**METADATA, "status": "diverged"})
    assert path.read_bytes() == before
    assert [p.name for p in tmp_path.iterdir()] == ["timeseries.parquet"]


def test_atomic_path_names_the_temp_file_beside_the_target(tmp_path):
    target = tmp_path / "out.txt"
    with atomic.atomic_path(target) as tmp:
        assert tmp.parent == tmp_path
        assert tmp.name == f"out.txt.tmp-{os.getpid()}"
        tmp.write_text("hello")
        assert not target.exists()  # nothing visible until the block ends
    assert target.read_text() == "hello"
    assert not tmp.exists()


def test_atomic_path_requires_the_writer_to_create_the_file(tmp_path):
    target = tmp_path / "out.txt"
    with pytest.raises(FileNotFoundError):
        with atomic.atomic_path(target):
            pass
    assert not target.exists()
