"""Extreme and meaningless numbers, output files that are not hsavctl's, the Python API's arguments,
worker counts, provenance and messages, attacked through ``trim``, ``linearize``, ``envelope``,
``run``, ``tune`` and ``inspect``.

The rules: one set of flight-condition bounds (a scenario's ``initial``: 0 < h <= 400,000 ft,
0 < V <= 30,000 ft/s, -30 <= gamma <= 30 deg) everywhere; a vehicle whose numbers overflow gives a
one-line refusal (or an untrimmed envelope point with its reason), never a traceback or a numpy
warning; ``linearize --out`` replaces only an ``.npz`` it wrote; the API raises
:class:`hsavctl.HsavError` with the CLI's message; results record what their bits depend on.
"""

from __future__ import annotations

import json
import os
import re
from pathlib import Path

import numpy as np
import pyarrow.parquet as pq
import pytest
from hostile_support import cli, cli_process
from test_hostile import WINGED_CONE, assert_input_error, snapshot, write_scenario

import hsavctl
from hsavctl.errors import HsavError, InputError

AT_CRUISE = ("--altitude-ft", "110000", "--velocity-ft-s", "15060")


def vehicle_with(folder: Path, key: str, value: str, name: str = "veh.yaml") -> Path:
    """The winged-cone vehicle file with ``key: value``."""
    text, n = re.subn(rf"^(\s*{key}:\s*)[^#\n]*?(\s*(#.*)?)$", lambda m: m.group(1) + value + m.group(2),
                      WINGED_CONE.read_text(), count=1, flags=re.M)
    assert n == 1, key
    (folder / name).write_text(text)
    return folder / name


# ---------------------------------------------------------------- extreme numbers (linearize, envelope)


@pytest.mark.parametrize("args, key", [
    (["--altitude-ft", "1e308", "--velocity-ft-s", "15060"], "--altitude-ft"),
    (["--altitude-ft", "110000", "--velocity-ft-s", "1e308"], "--velocity-ft-s"),
    (["--altitude-ft", "0", "--velocity-ft-s", "15060"], "--altitude-ft"),
    (["--altitude-ft", "-5", "--velocity-ft-s", "15060"], "--altitude-ft"),
    ([*AT_CRUISE, "--flight-path-angle-deg", "90"], "--flight-path-angle-deg"),
    ([*AT_CRUISE, "--flight-path-angle-deg", "1e308"], "--flight-path-angle-deg"),
])
def test_trim_and_linearize_share_the_scenario_bounds(tmp_path, args, key):
    errors = {command: assert_input_error(cli(command, *args, cwd=tmp_path), key) for command in ("trim", "linearize")}
    assert errors["trim"] == errors["linearize"]
    assert len(errors["linearize"]) < 200  # no 300-digit angle


@pytest.mark.parametrize("axis, values, key", [
    ("altitude_ft", "[0, 110000]", "altitude_ft"),
    ("altitude_ft", "[-100]", "altitude_ft"),
    ("flight_path_angle_deg", "[90]", "flight_path_angle_deg"),
    ("flight_path_angle_deg", "[1e308]", "flight_path_angle_deg"),
])
def test_envelope_axes_have_the_scenario_bounds(tmp_path, axis, values, key):
    axes = {"altitude_ft": "[110000]", "velocity_ft_s": "[15060]", "flight_path_angle_deg": "[0]", axis: values}
    (tmp_path / "env.yaml").write_text("name: env\n" + "".join(f"{k}: {{values: {v}}}\n" for k, v in axes.items()))
    err = assert_input_error(cli("envelope", "env.yaml", "--out", "out", cwd=tmp_path), "env.yaml", key)
    assert len(err) < 200
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("key, value, reason", [
    ("pitch_inertia_slug_ft2", "1e-300", "not finite"),
    ("mass_slug", "1e308", "not finite"),
    ("elevator_effectiveness", "0", "elevator has no effect"),
])
def test_a_vehicle_whose_numbers_overflow_is_refused_in_one_line(tmp_path, key, value, reason):
    veh = vehicle_with(tmp_path, key, value)
    # its own process: numpy's warnings reach stderr there (pytest would collect them in this one)
    res = cli_process("linearize", *AT_CRUISE, "--vehicle", str(veh), cwd=tmp_path)
    assert_input_error(res, reason)
    assert res.stdout == ""  # not half a table
    assert "Warning" not in res.stderr
    # an envelope of it: the point is not trimmed, and says why
    (tmp_path / "env.yaml").write_text(f"name: env\nvehicle: {veh.name}\naltitude_ft: {{values: [110000]}}\n"
                                       "velocity_ft_s: {values: [15060]}\n")
    res = cli("envelope", "env.yaml", "--out", "out", cwd=tmp_path)
    assert res.returncode == 0 and "Traceback" not in res.stderr and "Warning" not in res.stderr, res.stderr
    row = pq.read_table(tmp_path / "out" / "env" / "envelope.parquet").to_pylist()[0]
    assert row["trimmed"] is False and reason in row["reason"]


def test_a_speed_of_sound_that_is_not_positive_is_refused(tmp_path):
    veh = vehicle_with(tmp_path, "speed_of_sound_ft_s", "[0, 0, 0]")
    write_scenario(tmp_path, "demo", f"vehicle: {veh.name}\n")
    res = cli("run", "demo.yaml", "--out", "out", cwd=tmp_path)
    assert_input_error(res, "veh.yaml", "atmosphere.speed_of_sound_ft_s", "positive")
    assert_input_error(cli("linearize", *AT_CRUISE, "--vehicle", str(veh), cwd=tmp_path),
                       "atmosphere.speed_of_sound_ft_s")


def test_a_profile_of_huge_values_prints_no_numpy_warning(tmp_path):
    (tmp_path / "table.csv").write_text("0, 1e308\n0.2, -1e308\n")
    write_scenario(tmp_path, "demo", "commands: {altitude_profile: {table_csv: table.csv}}\n")
    res = cli_process("run", "demo.yaml", "--out", "out", cwd=tmp_path)  # numpy's warnings reach stderr
    assert "Traceback" not in res.stderr and "Warning" not in res.stderr, res.stderr
    assert res.returncode in (0, 1)
    assert len(res.stdout.strip().splitlines()) == 2  # the result line and its metrics


# ---------------------------------------------------------------- linearize --out


@pytest.mark.parametrize("target", ["a user's .npz", "a FIFO", "a link", "a folder"])
def test_linearize_out_refuses_a_file_it_did_not_write(tmp_path, target):
    out = tmp_path / "mine.npz"
    if target == "a user's .npz":
        np.savez(out, mine=np.arange(3))
    elif target == "a FIFO":
        os.mkfifo(out)
    elif target == "a link":
        (tmp_path / "elsewhere.npz").write_text("x")
        out.symlink_to("elsewhere.npz")
    else:
        out.mkdir()
        (out / "keep.txt").write_text("x")
    before = snapshot(tmp_path)
    err = assert_input_error(cli("linearize", *AT_CRUISE, "--out", "mine.npz", cwd=tmp_path), "mine.npz")
    assert ".tmp" not in err and "partial" not in err
    assert snapshot(tmp_path) == before
    assert out.is_symlink() == (target == "a link") and out.is_fifo() == (target == "a FIFO")


def test_linearize_out_refuses_a_users_mat_and_replaces_its_own(tmp_path):
    from scipy.io import loadmat, savemat

    savemat(tmp_path / "mine.mat", {"A": np.eye(2)})
    before = snapshot(tmp_path)
    assert_input_error(cli("linearize", *AT_CRUISE, "--out", "mine.mat", cwd=tmp_path), "mine.mat")
    assert snapshot(tmp_path) == before
    for _ in range(2):
        res = cli("linearize", *AT_CRUISE, "--out", "lm.mat", cwd=tmp_path)
        assert res.returncode == 0, res.stderr
    assert loadmat(tmp_path / "lm.mat")["A"].shape == (7, 7)


def test_linearize_out_replaces_its_own_npz(tmp_path):
    for _ in range(2):
        res = cli("linearize", *AT_CRUISE, "--out", "lm.npz", cwd=tmp_path)
        assert res.returncode == 0, res.stderr
    with np.load(tmp_path / "lm.npz", allow_pickle=False) as npz:
        assert npz["A"].shape == (7, 7)


# ---------------------------------------------------------------- the Python API


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory):
    work = tmp_path_factory.mktemp("api")
    return hsavctl.simulate(hsavctl.load_scenario(write_scenario(work, "demo")))


@pytest.mark.parametrize("run_id", ["../../escape", "ABSOLUTE", "..", ".hidden", "a/b", ""])
def test_write_run_keeps_run_id_a_plain_name(tmp_path, demo_run, run_id):
    (tmp_path / "out" / "deep").mkdir(parents=True)
    if run_id == "ABSOLUTE":
        run_id = str(tmp_path / "absolute-escape")
    with pytest.raises(InputError, match="run_id"):
        hsavctl.write_run(demo_run, tmp_path / "out" / "deep", run_id=run_id)
    assert sorted(tmp_path.rglob("*")) == [tmp_path / "out", tmp_path / "out" / "deep"]


@pytest.mark.parametrize("call, names", [
    (lambda: hsavctl.linearize("abc", 15060), ["altitude_ft", "a number"]),
    (lambda: hsavctl.trim(110000, None), ["velocity_ft_s", "a number"]),
    (lambda: hsavctl.simulate("x.yaml"), ["scenario", "hsavctl.load_scenario('x.yaml')"]),
    (lambda: hsavctl.simulate(None), ["scenario", "Scenario"]),
    (lambda: hsavctl.run_sweep("s.yaml", "out", workers="2"), ["--workers", "whole number"]),
    (lambda: hsavctl.load_scenario(123), ["path", "int 123"]),
    (lambda: hsavctl.write_run("notarun", "out"), ["run", "Run"]),
    (lambda: hsavctl.open_run(None), ["run_dir", "a path"]),
    (lambda: hsavctl.scenario_from_dict("name: x"), ["data", "mapping"]),
])
def test_api_bad_arguments_raise_hsav_errors_naming_them(tmp_path, monkeypatch, call, names):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(HsavError) as info:
        call()
    assert isinstance(info.value, InputError)
    for name in names:
        assert name in str(info.value), str(info.value)


# ---------------------------------------------------------------- worker counts


@pytest.mark.parametrize("workers", [0, -1, "2", 1.5, True])
def test_one_worker_rule_everywhere(tmp_path, workers):
    from hsavctl.sweep.executors import LocalExecutor
    from hsavctl.tuning.run import make_executor
    from hsavctl.workers import worker_count

    for make in (lambda: worker_count(workers), lambda: LocalExecutor(workers),
                 lambda: make_executor("local", workers)):
        with pytest.raises(InputError, match=r"^--workers .*(at least 1)"):
            make()


def test_workers_are_capped_at_the_cores_and_the_work():
    from hsavctl.sweep.executors import LocalExecutor
    from hsavctl.tuning.run import make_executor
    from hsavctl.workers import cores, worker_count

    assert worker_count(None) == cores() and worker_count(100) == cores()
    assert worker_count(100, 1) == 1 and worker_count(1, 100) == 1
    assert LocalExecutor(100).workers == cores() == make_executor("local", None).workers


def test_tune_refuses_zero_workers(tmp_path):
    from test_hostile_outputs import write_tune

    write_tune(tmp_path)
    assert_input_error(cli("tune", "tune.yaml", "--out", "out", "--workers", "0", cwd=tmp_path), "--workers 0")
    assert not (tmp_path / "out").exists()


# ---------------------------------------------------------------- provenance


def expected_provenance() -> dict[str, str]:
    import platform

    import llvmlite
    import numba

    return {"hsavctl_version": hsavctl.__version__, "python_version": platform.python_version(),
            "numpy_version": np.__version__, "numba_version": numba.__version__,
            "llvmlite_version": llvmlite.__version__}


def test_results_record_what_their_bits_depend_on(tmp_path):
    from hsavctl.provenance import cpu_model

    expected = expected_provenance()
    write_scenario(tmp_path, "demo")
    assert cli("run", "demo.yaml", "--out", "out", cwd=tmp_path).returncode == 0
    summary = json.loads((tmp_path / "out" / "demo" / "summary.json").read_text())
    meta = {k.decode(): v.decode() for k, v in
            pq.read_schema(tmp_path / "out" / "demo" / "timeseries.parquet").metadata.items()}
    (tmp_path / "env.yaml").write_text("name: env\naltitude_ft: {values: [110000]}\nvelocity_ft_s: {values: [15060]}\n")
    assert cli("envelope", "env.yaml", "--out", "out", cwd=tmp_path).returncode == 0
    env_meta = {k.decode(): v.decode() for k, v in
                pq.read_schema(tmp_path / "out" / "env" / "envelope.parquet").metadata.items()}
    for found in (summary, meta, env_meta):
        assert {k: found.get(k) for k in expected} == expected
        assert found["cpu_model"] == cpu_model() and found["cpu_model"]


def test_a_sweeps_manifest_and_table_record_what_their_bits_depend_on(tmp_path):
    from test_hostile import write_sweep

    write_sweep(tmp_path, "mini", samples=1)
    assert cli("sweep", "mini.yaml", "--out", "out", "--workers", "1", cwd=tmp_path).returncode == 0
    manifest = json.loads((tmp_path / "out" / "mini" / "manifest.json").read_text())
    table = {k.decode(): v.decode() for k, v in
             pq.read_schema(tmp_path / "out" / "mini" / "summary.parquet").metadata.items()}
    for found in (manifest, table):
        assert {k: found.get(k) for k in expected_provenance()} == expected_provenance() and found["cpu_model"]


# ---------------------------------------------------------------- messages


def test_a_nan_tune_weight_says_it_must_be_finite(tmp_path):
    from test_hostile_outputs import write_tune

    path = write_tune(tmp_path)
    path.write_text(path.read_text().replace("altitude_tracking_rms_ft: 1.0", "altitude_tracking_rms_ft: .nan"))
    err = assert_input_error(cli("tune", "tune.yaml", "--out", "out", cwd=tmp_path),
                             "tune.yaml:13:", "objective.metrics.altitude_tracking_rms_ft", "finite number, got nan")
    assert "mapping" not in err


def test_inspect_names_an_envelope_folder(tmp_path):
    (tmp_path / "env.yaml").write_text("name: env\naltitude_ft: {values: [110000]}\nvelocity_ft_s: {values: [15060]}\n")
    assert cli("envelope", "env.yaml", "--out", "out", cwd=tmp_path).returncode == 0
    err = assert_input_error(cli("inspect", "out/env", cwd=tmp_path), "out/env", "envelope folder")
    assert "incomplete" not in err


def test_inspect_names_a_tune_folder(tmp_path):
    from hsavctl.io.ownership import claim

    claim(tmp_path / "out" / "tiny", "tune", "tiny")
    err = assert_input_error(cli("inspect", "out/tiny", cwd=tmp_path), "out/tiny", "tune folder")
    assert "incomplete" not in err
