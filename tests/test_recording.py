"""Rerun recordings: read back with rerun.chunk.RrdReader (rerun-sdk 0.41) and check what a viewer
would show: every entity, exact integer-nanosecond times, values in the display units, static
styling, the scenario document and the blueprint; and that writing many does not leak threads."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pyarrow as pa
import pytest
from rerun.chunk import RrdReader

from hsavctl.io import recording as R
from hsavctl.io.recording import recording_entities, time_ns, write_recording
from hsavctl.sim.columns import COLUMNS

SCENARIO_YAML = "name: fig1\ncommands:\n  altitude_step_ft: 100.0\n"
RUN_ID = "fig1-20260102T030405Z-abcdef"


def _dsc_columns() -> list[str]:
    """The columns of dsc-nn's law (control/dsc_nn.py): its states (a block's norm) and signals."""
    from hsavctl.control.registry import find_law

    cls = find_law("dsc-nn").cls
    return [st.name if st.size == 1 else f"{st.name}_norm" for st in cls.states] + [sg.name for sg in cls.signals]


DSC_COLUMNS = _dsc_columns()


def synthetic_columns(n: int = 601, t_end_s: float = 60.0) -> dict[str, np.ndarray]:
    """Smooth, distinct signals for every column of COLUMNS (time_s first) and of a dsc-nn run's
    law, on a 0.1 s grid."""
    t = np.linspace(0.0, t_end_s, n)
    return {name: t.copy() if name == "time_s" else np.sin(0.05 * (i + 1) * t) + 0.1 * i
            for i, name in enumerate([*COLUMNS, *DSC_COLUMNS])}


def _chunks(path: Path, *, blueprint: bool = False):
    reader = RrdReader(path)
    store = reader.blueprints()[0] if blueprint else None
    return list(reader.stream(store=store))


def _series(chunks, entity: str) -> tuple[np.ndarray, np.ndarray]:
    """(sim_time ns int64, values) of an entity's temporal Scalars, in time order."""
    times, values = [], []
    for ch in chunks:
        if ch.entity_path != entity or ch.is_static:
            continue
        rb = ch.to_record_batch()
        if "Scalars:scalars" not in rb.schema.names:
            continue
        times.append(rb.column(R.TIMELINE).cast(pa.int64()).to_numpy())
        values.append(rb.column("Scalars:scalars").flatten().to_numpy())  # one scalar per row
    t, v = np.concatenate(times), np.concatenate(values)
    order = np.argsort(t, kind="stable")
    return t[order], v[order]


def _static(chunks, entity: str, component: str):
    for ch in chunks:
        if ch.entity_path == entity and ch.is_static:
            rb = ch.to_record_batch()
            if component in rb.schema.names:
                return rb.column(component).to_pylist()[0]
    raise AssertionError(f"no static {component} at {entity}")


@pytest.fixture(scope="module")
def written(tmp_path_factory) -> tuple[Path, dict[str, np.ndarray], list]:
    path = tmp_path_factory.mktemp("run") / "recording.rrd"
    cols = synthetic_columns()
    write_recording(path, cols, run_id=RUN_ID, scenario_yaml=SCENARIO_YAML, title="fig1")
    return path, cols, _chunks(path)


def test_one_recording_with_app_and_run_id_and_one_blueprint(written):
    path, _, _ = written
    reader = RrdReader(path)
    [rec] = reader.recordings()
    assert (rec.application_id, rec.recording_id) == ("hsavctl", RUN_ID)
    [bp] = reader.blueprints()
    assert bp.application_id == "hsavctl"
    assert [p.name for p in path.parent.iterdir()] == ["recording.rrd"]  # temp file renamed away


def test_every_entity_is_present(written):
    _, _, chunks = written
    entities = {ch.entity_path for ch in chunks}
    required = {"/altitude/actual", "/altitude/reference", "/velocity/actual", "/velocity/reference",
                "/flight_path_angle/actual", "/flight_path_angle/reference", "/angle_of_attack",
                "/pitch_rate", "/elevator", "/throttle/actual", "/throttle/command", "/surfaces/s1",
                "/surfaces/s2", "/surfaces/s3", "/networks/gf1", "/networks/g1", "/networks/gf3",
                "/networks/g3", "/scenario"}
    assert required <= set(recording_entities())
    assert set(recording_entities()) <= entities


def test_altitude_equals_input_at_exact_integer_nanoseconds(written):
    _, cols, chunks = written
    t, v = _series(chunks, "/altitude/actual")
    expected_t = np.round(cols["time_s"] * 1e9).astype(np.int64)
    np.testing.assert_array_equal(t, expected_t)
    assert t[1] == 100_000_000 and t[-1] == 60_000_000_000  # 0.1 s grid, exactly
    np.testing.assert_array_equal(v, cols["altitude_ft"])
    np.testing.assert_array_equal(time_ns(cols["time_s"]), expected_t)


def test_every_series_has_all_rows_in_display_units(written):
    _, cols, chunks = written
    for s in R.SERIES:
        t, v = _series(chunks, s.entity)
        assert len(t) == len(cols["time_s"]), s.entity
        np.testing.assert_allclose(v, cols[s.column] * s.scale, rtol=1e-15, atol=0, err_msg=s.entity)


def test_angles_are_in_degrees(written):
    _, cols, chunks = written
    for entity, column in (("/flight_path_angle/actual", "flight_path_angle_rad"),
                           ("/elevator", "elevator_rad"), ("/pitch_rate", "pitch_rate_rad_s"),
                           ("/surfaces/s3", "s3_rad_s")):
        _, v = _series(chunks, entity)
        np.testing.assert_allclose(v, np.degrees(cols[column]), rtol=1e-14)


def test_styling_is_static_with_units_in_the_names(written):
    _, _, chunks = written
    assert _static(chunks, "/altitude/actual", "SeriesLines:names") == ["altitude h [ft]"]
    assert _static(chunks, "/flight_path_angle/reference", "SeriesLines:names")[0].endswith("[deg]")
    assert _static(chunks, "/throttle/command", "SeriesLines:names")[0].endswith("[-]")
    for s in R.SERIES:
        assert _static(chunks, s.entity, "SeriesLines:colors"), s.entity
    # styling once: exactly one static SeriesLines chunk per series entity
    for s in R.SERIES:
        n = sum(1 for ch in chunks if ch.entity_path == s.entity and ch.is_static
                and "SeriesLines:names" in ch.to_record_batch().schema.names)
        assert n == 1, s.entity


def test_scenario_document(written):
    _, _, chunks = written
    text = _static(chunks, "/scenario", "TextDocument:text")[0]
    assert SCENARIO_YAML.strip() in text
    assert text.startswith("# fig1")
    assert _static(chunks, "/scenario", "TextDocument:media_type") == ["text/markdown"]


def test_blueprint_lays_out_the_paper_views(written):
    path, _, _ = written
    names, queries = set(), []
    for ch in _chunks(path, blueprint=True):
        rb = ch.to_record_batch()
        for col in ("ViewBlueprint:display_name", "ContainerBlueprint:display_name"):
            if col in rb.schema.names:
                names.update(x for row in rb.column(col).to_pylist() for x in row)
        if "ViewContents:query" in rb.schema.names:
            queries += [x for row in rb.column("ViewContents:query").to_pylist() for x in row]
    assert {"Flight-path angle [deg]", "Altitude [ft]", "Elevator [deg]", "Throttle [-]",
            "Velocity [ft/s]", "Scenario", "Fig. 1: tracking", "Surfaces & networks"} <= names
    assert "+ /altitude/reference" in queries and "+ /networks/g3" in queries


def test_missing_columns_skip_their_entities_and_nan_is_logged(tmp_path):
    cols = synthetic_columns(n=101, t_end_s=10.0)
    del cols["gf1_weight_norm"], cols["altitude_ref_ft"]
    cols["s1_rad"][:] = np.nan  # open loop: controller columns are NaN
    path = tmp_path / "open_loop.rrd"
    write_recording(path, cols, run_id="open-loop", scenario_yaml="name: ol\n")
    chunks = _chunks(path)
    entities = {ch.entity_path for ch in chunks}
    assert "/networks/gf1" not in entities and "/altitude/reference" not in entities
    assert "/networks/g1" in entities
    _, v = _series(chunks, "/surfaces/s1")
    assert len(v) == 101 and np.isnan(v).all()


def test_a_laws_own_columns_are_series_under_law_in_their_declared_units(tmp_path):
    t = np.linspace(0.0, 1.0, 11)
    cols = {"time_s": t, "altitude_ft": 1e5 + t, "gamma_error_rad": 0.01 * t, "pid_gain_ratio": 2.0 + t,
            "gamma_error_integral_rad_s": t * t}
    units = {"time_s": "s", "altitude_ft": "ft", "gamma_error_rad": "rad", "pid_gain_ratio": "1",
             "gamma_error_integral_rad_s": "rad*s"}
    path = tmp_path / "law.rrd"
    write_recording(path, cols, run_id="law", scenario_yaml="name: law\n", units=units)
    chunks = _chunks(path)
    names = {"gamma_error_rad": "gamma_error_rad [rad]", "pid_gain_ratio": "pid_gain_ratio [-]",
             "gamma_error_integral_rad_s": "gamma_error_integral_rad_s [rad*s]"}
    for column, name in names.items():
        assert _static(chunks, f"/law/{column}", "SeriesLines:names") == [name]
        _, v = _series(chunks, f"/law/{column}")
        np.testing.assert_array_equal(v, cols[column])  # as recorded: no display scale
    assert "/law/altitude_ft" not in {ch.entity_path for ch in chunks}  # hsavctl's own column, drawn above
    tabs = set()
    for ch in _chunks(path, blueprint=True):
        rb = ch.to_record_batch()
        if "ContainerBlueprint:display_name" in rb.schema.names:
            tabs.update(x for row in rb.column("ContainerBlueprint:display_name").to_pylist() for x in row)
    assert "Law" in tabs
    write_recording(path, cols, run_id="law", scenario_yaml="name: law\n")  # no units given: "-"
    assert _static(_chunks(path), "/law/gamma_error_rad", "SeriesLines:names") == ["gamma_error_rad [-]"]


def test_needs_time_column(tmp_path):
    with pytest.raises(ValueError, match="time_s"):
        write_recording(tmp_path / "x.rrd", {"altitude_ft": np.zeros(3)}, run_id="x", scenario_yaml="")
    assert list(tmp_path.iterdir()) == []


def test_rewrite_replaces_the_file(tmp_path):
    path = tmp_path / "recording.rrd"
    cols = synthetic_columns(n=11, t_end_s=1.0)
    write_recording(path, cols, run_id="first", scenario_yaml="a: 1\n")
    write_recording(path, cols, run_id="second", scenario_yaml="a: 2\n")
    assert RrdReader(path).recordings()[0].recording_id == "second"
    assert [p.name for p in tmp_path.iterdir()] == ["recording.rrd"]


def _rerun_cli() -> str | None:
    beside = Path(sys.executable).with_name("rerun")
    return str(beside) if beside.is_file() else shutil.which("rerun")


@pytest.mark.skipif(_rerun_cli() is None, reason="the rerun CLI is not installed")
def test_rerun_rrd_verify_accepts_the_file(written):
    path, _, _ = written
    done = subprocess.run([_rerun_cli(), "rrd", "verify", str(path)], capture_output=True, text=True,
                          timeout=120)
    assert done.returncode == 0, done.stderr


@pytest.mark.skipif(not os.path.exists("/proc/self/status"), reason="needs /proc (Linux)")
def test_many_writes_do_not_leak_threads(tmp_path):
    def threads() -> int:
        with open("/proc/self/status") as fh:
            return next(int(line.split()[1]) for line in fh if line.startswith("Threads:"))

    cols = synthetic_columns(n=51, t_end_s=5.0)
    write_recording(tmp_path / "warm.rrd", cols, run_id="warm", scenario_yaml="")
    before = threads()
    for i in range(10):
        write_recording(tmp_path / "r.rrd", cols, run_id=f"r{i}", scenario_yaml="")
    # rerun-sdk 0.41 without cleanup: +4 threads per write (recording + blueprint streams)
    assert threads() <= before + 1


def test_scenario_fence_survives_backticks():
    md = R._scenario_markdown("description: uses ``` inside\n", "t")
    assert "````yaml" in md and md.rstrip().endswith("````")
