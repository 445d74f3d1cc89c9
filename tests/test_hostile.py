"""hsavctl attacked as a hostile user would attack it: names, YAML, CSV and special files, --out
targets, budgets, signals, concurrent runs and corrupted folders.

The rule behind every test: bad input or a bad environment gives exit 2 and a one-line message
naming the file, key or path; a run that cannot finish in reasonable time says so and stops;
nothing hsavctl did not write is removed or overwritten; no process is left behind.

Most cases run the CLI in this process (``cli``: the typer application with the exit code, stdout,
stderr and traceback a ``python -m hsavctl`` process would give, a timeout, and a check that no
child process outlives it), so that the compiled core is loaded once, not once per case. What
needs a process of its own goes through the real entry point (``cli_process``: ``python -m
hsavctl`` in its own process group, so that a hang is killed and a leftover child is seen):
signals (a run of the compiled core), stdin, a whole process's memory limit, two writers at once,
and one case of each kind (names, YAML, CSV, special files, --out targets, budgets, corrupted
folders), so that the entry point itself is exercised. Sweeps start their worker processes either
way. Scenarios are short (0.2-0.5 s of flight) and sweeps small.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import json
import os
import shutil
import signal
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest
from hostile_support import (PIN_THREADS, cli, cli_process, default_sigint, group_gone, limit_memory,
                             wait_for_second_thread)

REPO = Path(__file__).resolve().parent.parent
WINGED_CONE = REPO / "configs" / "vehicles" / "winged-cone.yaml"
IS_ROOT = os.geteuid() == 0

SHORT = """\
name: {name}
initial:
  altitude_ft: 85000
  velocity_ft_s: 15060
simulation: {{duration_s: 0.5}}
outputs: {{recording: false}}
"""

# ---------------------------------------------------------------- helpers


def assert_input_error(res: subprocess.CompletedProcess, *names: str) -> str:
    """Exit 2, no traceback, one ``error: ...`` line on stderr per problem; the lines together name
    each of ``names``. Returns them joined."""
    assert "Traceback" not in res.stderr, res.stderr
    assert res.returncode == 2, (res.returncode, res.stdout, res.stderr)
    # a sweep's progress lines ("sweep NAME: ...") may come first; then an error line per problem
    lines = [line for line in res.stderr.strip().splitlines() if not line.startswith("sweep ")]
    assert lines and all(line.startswith("error: ") for line in lines), res.stderr
    err = "\n".join(lines)
    for name in names:
        assert str(name) in err, (name, err)
    return err


def snapshot(folder: Path) -> dict[str, bytes]:
    """Every file under ``folder`` (hidden ones too) with its bytes, and every folder."""
    out = {}
    for p in sorted(folder.rglob("*")):
        rel = p.relative_to(folder).as_posix()
        out[rel] = p.read_bytes() if p.is_file() and not p.is_symlink() else b"<dir>" if p.is_dir() else b"<other>"
    return out


def write_scenario(folder: Path, name: str = "demo", extra: str = "", file: str | None = None) -> Path:
    path = folder / (file or f"{name}.yaml")
    path.write_text(SHORT.format(name=name) + extra)
    return path


def write_sweep(folder: Path, name: str = "mini", samples: int = 2, extra: str = "", base: str = "base.yaml",
                parameters: str = "  uncertainty.mass: {uniform: [-0.01, 0.01]}\n") -> Path:
    if not (folder / base).exists():
        write_scenario(folder, "base", file=base)
    path = folder / f"{name}.yaml"
    # every run keeps its time series (a sampled sweep keeps only the failing runs' by default)
    path.write_text(f"name: {name}\nbase: {base}\nmethod: monte-carlo\nsamples: {samples}\nseed: 1\n"
                    f"outputs: {{timeseries: all}}\nparameters:\n{parameters}{extra}")
    return path


@contextlib.contextmanager
def tmpfs(folder: Path, size: str, *options: str):
    """A small tmpfs mounted at ``folder`` (root only), unmounted afterwards."""
    folder.mkdir(parents=True, exist_ok=True)
    opts = ",".join([f"size={size}", *options])
    subprocess.run(["mount", "-t", "tmpfs", "-o", opts, "tmpfs", str(folder)], check=True)
    try:
        yield folder
    finally:
        subprocess.run(["umount", "-l", str(folder)], check=False)


ONE_WORKER = ("--workers", "1")
"""For the sweeps of a few short runs: one worker process to start (each loads the compiled core)
rather than one per core of a shared machine; how many workers run does not matter to these tests."""

needs_root = pytest.mark.skipif(not IS_ROOT, reason="mounting a small tmpfs needs root")


@pytest.fixture(scope="module")
def finished_run(tmp_path_factory) -> Path:
    """A finished run folder (read-only for the tests: they copy it)."""
    work = tmp_path_factory.mktemp("finished")
    write_scenario(work, "demo")
    res = cli("run", "demo.yaml", "--out", "out", cwd=work)
    assert res.returncode == 0, res.stderr
    return work / "out" / "demo"


@pytest.fixture(scope="module")
def finished_sweep(tmp_path_factory) -> Path:
    """A finished two-run sweep folder named ci-smoke (read-only for the tests: they copy it)."""
    work = tmp_path_factory.mktemp("sweep")
    write_sweep(work, "ci-smoke")
    res = cli("sweep", "ci-smoke.yaml", "--out", "out", *ONE_WORKER, cwd=work)
    assert res.returncode == 0, res.stderr
    return work / "out" / "ci-smoke"


def copy_run(src: Path, dst_parent: Path) -> Path:
    dst_parent.mkdir(parents=True, exist_ok=True)
    return Path(shutil.copytree(src, dst_parent / src.name))


# ================================================================ data loss


def test_run_refuses_to_replace_a_folder_it_did_not_write(tmp_path):
    precious = tmp_path / "out" / "precious"
    precious.mkdir(parents=True)
    (precious / "thesis.txt").write_text("x")
    write_scenario(tmp_path, "precious")
    before = snapshot(tmp_path / "out")
    res = cli_process("run", "precious.yaml", "--out", "out", cwd=tmp_path)
    assert_input_error(res, "precious")
    assert snapshot(tmp_path / "out") == before


def test_run_refuses_to_replace_a_sweep_folder_even_while_it_is_locked(tmp_path, finished_sweep):
    sweep = copy_run(finished_sweep, tmp_path / "out")
    write_scenario(tmp_path, "ci-smoke")
    before = snapshot(tmp_path / "out")
    res = cli("run", "ci-smoke.yaml", "--out", "out", cwd=tmp_path)
    assert_input_error(res, "ci-smoke")
    assert snapshot(tmp_path / "out") == before
    with open(sweep / ".lock", "a+") as fh:  # the sweep holds its lock
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        res = cli("run", "ci-smoke.yaml", "--out", "out", cwd=tmp_path)
    assert_input_error(res, "ci-smoke")
    assert (sweep / "manifest.json").is_file() and (sweep / "summary.parquet").is_file()
    assert {k: v for k, v in snapshot(tmp_path / "out").items() if k != "ci-smoke/.lock"} == \
        {k: v for k, v in before.items() if k != "ci-smoke/.lock"}


def test_run_refuses_to_replace_a_plain_file(tmp_path):
    (tmp_path / "out").mkdir()
    (tmp_path / "out" / "demo").write_text("not a run")
    write_scenario(tmp_path, "demo")
    before = snapshot(tmp_path / "out")
    res = cli("run", "demo.yaml", "--out", "out", cwd=tmp_path)
    assert_input_error(res, "demo")
    assert snapshot(tmp_path / "out") == before


def test_run_replaces_its_own_finished_and_failed_runs(tmp_path, finished_run):
    copy_run(finished_run, tmp_path / "out")
    write_scenario(tmp_path, "demo", "controller: {altitude: {k1: 11}}\n")
    res = cli("run", "demo.yaml", "--out", "out", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert "k1: 11" in (tmp_path / "out" / "demo" / "scenario.yaml").read_text()
    # a failed run is replaced too
    summary_path = tmp_path / "out" / "demo" / "summary.json"
    summary_path.write_text(json.dumps({**json.loads(summary_path.read_text()), "status": "failed",
                                        "reason": "the step budget simulation.max_steps ran out"}))
    res = cli("run", "demo.yaml", "--out", "out", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert json.loads((tmp_path / "out" / "demo" / "summary.json").read_text())["status"] == "ok"


ENVELOPE = """\
name: {name}
vehicle: winged-cone
altitude_ft: {{values: [110000]}}
velocity_ft_s: {{values: [15060]}}
flight_path_angle_deg: {{values: [0]}}
"""


@pytest.mark.parametrize("target", ["a user's folder", "a plain file"])
def test_envelope_refuses_to_replace_what_it_did_not_write(tmp_path, target):
    (tmp_path / "env.yaml").write_text(ENVELOPE.format(name="precious"))
    (tmp_path / "out").mkdir()
    if target == "a plain file":
        (tmp_path / "out" / "precious").write_text("not an envelope")
    else:
        (tmp_path / "out" / "precious").mkdir()
        (tmp_path / "out" / "precious" / "thesis.txt").write_text("x")
    before = snapshot(tmp_path / "out")
    res = cli("envelope", "env.yaml", "--out", "out", cwd=tmp_path)
    assert_input_error(res, "precious")
    assert snapshot(tmp_path / "out") == before


def test_envelope_replaces_its_own_folder(tmp_path):
    from hsavctl.analysis.grid_run import envelope

    (tmp_path / "env.yaml").write_text(ENVELOPE.format(name="mine"))
    for _ in range(2):
        envelope(tmp_path / "env.yaml", out=tmp_path / "out")
    assert sorted(p.name for p in (tmp_path / "out").iterdir()) == ["mine"]
    assert sorted(p.name for p in (tmp_path / "out" / "mine").iterdir()) == \
        ["envelope.parquet", "envelope.yaml", "vehicle.yaml"]


@needs_root
def test_sweep_on_a_full_disk_stops_and_can_be_resumed(tmp_path):
    write_sweep(tmp_path, "full", samples=6)
    disk = tmp_path / "disk"
    with tmpfs(disk, "160k"):
        res = cli("sweep", "full.yaml", "--out", str(disk), *ONE_WORKER, cwd=tmp_path, timeout=120)
        assert_input_error(res, str(disk))
        assert "space" in res.stderr.lower()
        subprocess.run(["mount", "-o", "remount,size=64m", str(disk)], check=True)
        res = cli("sweep", "full.yaml", "--out", str(disk), "--resume", *ONE_WORKER, cwd=tmp_path, timeout=120)
        assert res.returncode == 0, res.stderr
        manifest = json.loads((disk / "full" / "manifest.json").read_text())
        assert (disk / "full" / "summary.parquet").is_file()
        runs = [p for p in (disk / "full" / "runs").iterdir() if not p.name.startswith(".")]
        assert len(runs) == 6, (manifest, runs)
        for run in runs:
            assert json.loads((run / "summary.json").read_text())["status"] == "ok"


# ================================================================ silently wrong results


@pytest.mark.parametrize("first, second", [
    ("commands.altitude.0.step_ft", "commands.altitude[0].step_ft"),
    ("controller.altitude", "controller.altitude.k1"),
])
def test_sweep_rejects_overlapping_parameter_paths(tmp_path, first, second):
    params = (f"  {first}: {{values: [1, 2]}}\n  {second}: {{values: [3, 4]}}\n" if "altitude.k1" not in second else
              f"  {first}: {{values: [{{k1: 5}}, {{k1: 6}}]}}\n  {second}: {{values: [7, 8]}}\n")
    path = tmp_path / "overlap.yaml"
    write_scenario(tmp_path, "base", "commands: {altitude: [{time_s: 0, step_ft: 100}]}\n", file="base.yaml")
    path.write_text(f"name: overlap\nbase: base.yaml\nmethod: grid\nparameters:\n{params}")
    res = cli("sweep", "overlap.yaml", "--out", "out", "--dry-run", cwd=tmp_path)
    assert_input_error(res, "overlap.yaml", second)
    assert not (tmp_path / "out").exists()


def _vehicle_with_mass(path: Path, mass: float) -> Path:
    import yaml

    data = yaml.safe_load(WINGED_CONE.read_text())
    data["mass_slug"] = mass
    path.write_text(yaml.safe_dump(data))
    return path


@pytest.fixture(scope="module")
def myveh_runs(tmp_path_factory) -> dict[float, Path]:
    """A run of the same scenario (``vehicle: myveh.yaml``) in two folders whose myveh.yaml differ in
    mass: mass -> the folder holding myveh.yaml, demo.yaml and out/demo/ (read-only for the tests)."""
    folders = {}
    for mass in (9000.0, 9800.0):
        d = tmp_path_factory.mktemp(f"mass{int(mass)}")
        _vehicle_with_mass(d / "myveh.yaml", mass)
        write_scenario(d, "demo", "vehicle: myveh.yaml\n")
        res = cli("run", "demo.yaml", "--out", "out", cwd=d)
        assert res.returncode == 0, res.stderr
        folders[mass] = d
    return folders


def test_saved_scenario_flies_the_same_vehicle_from_anywhere(tmp_path, myveh_runs):
    a, b = myveh_runs[9000.0], myveh_runs[9800.0]  # b holds another file of the same name, myveh.yaml
    c = tmp_path / "c"
    c.mkdir()
    saved = a / "out" / "demo" / "scenario.yaml"
    first = json.loads((a / "out" / "demo" / "summary.json").read_text())
    for where, out in ((b, "second"), (c, "third")):
        res = cli("run", str(saved), "--out", str(tmp_path / out), cwd=where)
        assert res.returncode == 0, res.stderr
        again = json.loads((tmp_path / out / "demo" / "summary.json").read_text())
        assert again["scenario_hash"] == first["scenario_hash"]
        assert again["trim"] == first["trim"]
        assert "9000" in (tmp_path / out / "demo" / "vehicle.yaml").read_text()


def test_scenario_hash_covers_the_vehicles_values(myveh_runs):
    hashes = [json.loads((d / "out" / "demo" / "summary.json").read_text())["scenario_hash"]
              for d in myveh_runs.values()]
    assert hashes[0] != hashes[1]


def _all_values(obj):
    if isinstance(obj, dict):
        for v in obj.values():
            yield from _all_values(v)
    elif isinstance(obj, list):
        for v in obj:
            yield from _all_values(v)
    else:
        yield obj


def test_summary_records_each_outputs_size_and_checksum(finished_run):
    summary = json.loads((finished_run / "summary.json").read_text())
    values = set(map(str, _all_values(summary)))
    for p in finished_run.iterdir():
        if p.name == "summary.json":
            continue
        assert str(p.stat().st_size) in values, p.name
        assert hashlib.sha256(p.read_bytes()).hexdigest() in values, p.name


def _damage(path: Path, how: str) -> None:
    data = path.read_bytes()
    if how == "deleted":
        path.unlink()
    elif how == "truncated":
        path.write_bytes(data[: len(data) // 2])
    elif how == "empty":
        path.write_bytes(b"")
    elif how == "body":  # the footer intact, the body overwritten
        mid = len(data) // 3
        path.write_bytes(data[:mid] + bytes(b ^ 0xFF for b in data[mid: mid + 64]) + data[mid + 64:])


@pytest.mark.parametrize("how", ["deleted", "truncated", "empty", "body"])
def test_inspect_names_the_damaged_file(tmp_path, finished_run, how):
    run = copy_run(finished_run, tmp_path)
    _damage(run / "timeseries.parquet", how)
    call = cli_process if how == "deleted" else cli  # one case through the real entry point
    res = call("inspect", str(run), cwd=tmp_path)
    assert_input_error(res, "timeseries.parquet")
    assert "status ok" not in res.stdout


def test_report_names_the_damaged_file(tmp_path, finished_run):
    pytest.importorskip("matplotlib")
    run = copy_run(finished_run, tmp_path)
    _damage(run / "timeseries.parquet", "body")
    res = cli("report", str(run), "--out", "figs", cwd=tmp_path)
    assert_input_error(res, "timeseries.parquet")
    assert not (tmp_path / "figs").exists() or not any((tmp_path / "figs").iterdir())


def test_open_run_names_the_damaged_file(tmp_path, finished_run):
    import hsavctl

    run = copy_run(finished_run, tmp_path)
    _damage(run / "scenario.yaml", "truncated")
    with pytest.raises(hsavctl.RunFolderError, match="scenario.yaml"):
        hsavctl.open_run(run)


def test_resume_reruns_a_run_whose_parquet_body_was_overwritten(tmp_path, finished_sweep):
    sweep = copy_run(finished_sweep, tmp_path / "out")
    runs = sorted(p for p in (sweep / "runs").iterdir() if not p.name.startswith("."))
    target = runs[0] / "timeseries.parquet"
    _damage(target, "body")
    damaged = target.read_bytes()
    write_sweep(tmp_path, "ci-smoke")
    res = cli("sweep", "ci-smoke.yaml", "--out", "out", "--resume", *ONE_WORKER, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert target.read_bytes() != damaged
    import pyarrow.parquet as pq

    assert pq.read_table(target).num_rows > 0


@pytest.mark.parametrize("args, key", [
    (["--altitude-ft", "110000", "--velocity-ft-s", "1e308"], "velocity"),
    (["--altitude-ft", "-5", "--velocity-ft-s", "15060"], "altitude"),
    (["--altitude-ft", "110000", "--velocity-ft-s", "15060", "--flight-path-angle-deg", "1e9"], "flight"),
])
def test_trim_flags_have_the_scenario_ranges(tmp_path, args, key):
    for extra in ([], ["--json"]):
        res = cli("trim", *args, *extra, cwd=tmp_path)
        assert_input_error(res, key)
        assert "nan" not in res.stdout.lower()


def test_trim_json_is_strict_json(tmp_path):
    res = cli("trim", "--altitude-ft", "110000", "--velocity-ft-s", "15060", "--json", cwd=tmp_path)
    assert res.returncode == 0, res.stderr

    def refuse(token):
        raise ValueError(token)

    json.loads(res.stdout, parse_constant=refuse)


@pytest.mark.parametrize("setting, key", [
    ("simulation.tolerance=1e-300", "simulation.tolerance"),
    ("sensors.delay_s=1e-300", "sensors.delay_s"),
    ("controller.altitude.k1=1e308", "controller.altitude.k1"),
])
def test_values_that_can_only_fail_are_validation_errors(tmp_path, setting, key):
    write_scenario(tmp_path, "demo")
    res = cli("run", "demo.yaml", "--out", "out", "--set", setting, cwd=tmp_path)
    assert_input_error(res, key)
    assert "non-finite" not in res.stderr
    assert not (tmp_path / "out").exists()


# ================================================================ hangs and memory


def test_a_step_below_its_floor_is_its_own_reason():
    """A tolerance no step can meet (validation refuses it from a file, so the scenario is built
    past validation with model_copy) makes the adaptive step shrink below its 1e-12 s floor: the run
    fails with that reason, not with the one of a non-finite state."""
    import hsavctl

    scenario = hsavctl.scenario_from_dict({"name": "floor", "initial": {"altitude_ft": 85000, "velocity_ft_s": 15060},
                                           "simulation": {"duration_s": 0.5}, "outputs": {"recording": False}})
    for tolerance in (1e-40, 1e-300):
        sim = scenario.simulation.model_copy(update={"tolerance": tolerance})
        run = hsavctl.simulate(scenario.model_copy(update={"simulation": sim}))
        assert run.status.value == "failed", (tolerance, run.reason)
        assert "step size fell below its floor" in run.reason and "t = " in run.reason, run.reason
        assert "non-finite" not in run.reason


def test_step_budget_ends_the_run_failed_with_its_reason(tmp_path):
    write_scenario(tmp_path, "demo")
    res = cli("run", "demo.yaml", "--out", "out", "--set", "simulation.max_steps=20", cwd=tmp_path)
    assert res.returncode == 1, res.stderr
    summary = json.loads((tmp_path / "out" / "demo" / "summary.json").read_text())
    assert summary["status"] == "failed"
    assert "max_steps" in summary["reason"] and "t = " in summary["reason"], summary["reason"]
    assert 0 < summary["stop_time_s"] < 0.5


def test_wall_time_budget_ends_a_run_that_does_not_finish(tmp_path):
    write_scenario(tmp_path, "demo")
    t0 = time.monotonic()
    res = cli("run", "demo.yaml", "--out", "out", "--set", "simulation.integrator=rk4", "--set", "simulation.step_s=1e-6",
              "--set", "simulation.duration_s=60", "--set", "simulation.output_rate_hz=1",
              "--set", "simulation.max_steps=1000000000", "--set", "simulation.max_wall_time_s=1", cwd=tmp_path,
              timeout=40)
    assert time.monotonic() - t0 < 30
    assert res.returncode == 1, res.stderr
    summary = json.loads((tmp_path / "out" / "demo" / "summary.json").read_text())
    assert summary["status"] == "failed"
    assert "max_wall_time_s" in summary["reason"] and "t = " in summary["reason"], summary["reason"]


@pytest.mark.parametrize("setting, key", [
    ("simulation.step_s=1e-12", "simulation.step_s"),
    ("commands.altitude_profile={sinusoids: [{time_s: 0, amplitude: 10, frequency_rad_s: 1e300}]}",
     "frequency_rad_s"),
])
def test_settings_that_cannot_finish_are_refused(tmp_path, setting, key):
    write_scenario(tmp_path, "demo")
    extra = ["--set", "simulation.integrator=rk4"] if "step_s" in setting else []
    call = cli_process if "step_s" in setting else cli  # one budget case through the real entry point
    res = call("run", "demo.yaml", "--out", "out", *extra, "--set", setting, cwd=tmp_path, timeout=30)
    assert_input_error(res, key)
    assert not (tmp_path / "out").exists()


def test_a_steep_climb_meets_the_default_step_budget(tmp_path):
    write_scenario(tmp_path, "demo")
    # 0.5 s of flight: the default budget (max_steps) of 150,000 steps, where the climb needs ~1,000,000
    # (0.2 s of it finishes within its budget of 120,000 steps)
    res = cli("run", "demo.yaml", "--out", "out", "--set", "initial.flight_path_angle_deg=30",
              cwd=tmp_path, timeout=60)
    assert res.returncode in (1, 2), res.stderr
    if res.returncode == 1:
        reason = json.loads((tmp_path / "out" / "demo" / "summary.json").read_text())["reason"]
        assert "max_steps" in reason or "max_wall_time_s" in reason, reason


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_stops_the_core_and_removes_the_partial_folder(tmp_path, sig, code):
    write_scenario(tmp_path, "demo")
    args = [sys.executable, "-m", "hsavctl", "run", "demo.yaml", "--out", "out", "--set", "simulation.integrator=rk4",
            "--set", "simulation.step_s=1e-5", "--set", "simulation.duration_s=60",
            "--set", "simulation.output_rate_hz=1", "--set", "simulation.max_steps=100000000"]
    proc = subprocess.Popen(args, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, env={**os.environ, **PIN_THREADS}, preexec_fn=default_sigint)
    try:
        wait_for_second_thread(proc)  # imports done, the compiled core loaded and running on its thread
        assert proc.poll() is None, proc.communicate()
        sent = time.monotonic()
        proc.send_signal(sig)
        out, err = proc.communicate(timeout=5)
        assert time.monotonic() - sent < 3
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()
    assert proc.returncode == code, (proc.returncode, err)
    assert "Traceback" not in err
    assert group_gone(proc.pid)
    leftovers = list((tmp_path / "out").iterdir()) if (tmp_path / "out").exists() else []
    assert leftovers == [], leftovers


def _fifo(path: Path) -> Path:
    os.mkfifo(path)
    return path


@pytest.mark.parametrize("special", ["/dev/zero", "/dev/urandom", "fifo"])
def test_special_files_are_not_read(tmp_path, special):
    target = str(_fifo(tmp_path / "pipe")) if special == "fifo" else special
    call = cli_process if special == "/dev/zero" else cli  # one case through the real entry point
    res = call("validate", target, cwd=tmp_path, timeout=20, memory_gib=3)
    assert_input_error(res, target)
    write_scenario(tmp_path, "demo", f"commands: {{altitude_profile: {{table_csv: {target}}}}}\n")
    res = cli("validate", "demo.yaml", cwd=tmp_path, timeout=20, memory_gib=3)
    assert_input_error(res, "table_csv", Path(target).name)
    write_scenario(tmp_path, "demo", f"vehicle: {target}\n")
    res = cli("validate", "demo.yaml", cwd=tmp_path, timeout=20, memory_gib=3)
    assert_input_error(res, "vehicle", Path(target).name)


@pytest.mark.parametrize("what", ["scenario", "csv"])
def test_files_over_the_size_limit_are_refused(tmp_path, what):
    from hsavctl.io.limited import CSV_LIMIT_BYTES, YAML_LIMIT_BYTES

    big = tmp_path / "big.txt"
    line = "0." + "0" * 120 + ", 1.0\n" if what == "csv" else "# " + "x" * 1000 + "\n"
    limit = CSV_LIMIT_BYTES if what == "csv" else YAML_LIMIT_BYTES
    with big.open("w") as fh:  # valid CSV or YAML, 1 MiB past the limit
        fh.write(line * ((limit + 2**20) // len(line) + 1))
    if what == "scenario":
        target, name = str(big), str(big)
    else:
        write_scenario(tmp_path, "demo", f"commands: {{altitude_profile: {{table_csv: {big}}}}}\n")
        target, name = "demo.yaml", "table_csv"
    res = cli("validate", target, cwd=tmp_path, timeout=30, memory_gib=3)
    assert_input_error(res, name, "MiB")


def test_dry_run_of_a_large_sweep_streams(tmp_path):
    write_sweep(tmp_path, "huge", samples=100_000)
    proc = subprocess.Popen([sys.executable, "-m", "hsavctl", "sweep", "huge.yaml", "--out", "out", "--dry-run"],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=limit_memory(3))
    try:
        t0 = time.monotonic()
        lines = [proc.stdout.readline() for _ in range(5)]
        assert time.monotonic() - t0 < 20, "the first lines of the expansion came late"
        assert all(lines), lines
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
    assert not (tmp_path / "out").exists()


def test_a_run_that_needs_too_much_memory_is_refused(tmp_path):
    write_scenario(tmp_path, "demo")
    res = cli_process("run", "demo.yaml", "--out", "out", "--set", "sensors.sample_rate_hz=10000",
                      "--set", "sensors.noise.altitude_ft=1", "--set", "simulation.output_rate_hz=1",
                      "--set", "simulation.duration_s=100000", cwd=tmp_path, timeout=30, memory_gib=4)
    assert_input_error(res, "GiB")
    assert not (tmp_path / "out").exists()


def test_a_sweep_whose_expansion_needs_too_much_memory_is_refused(tmp_path):
    write_sweep(tmp_path, "enormous", samples=10**9)
    res = cli("sweep", "enormous.yaml", "--out", "out", cwd=tmp_path, timeout=30, memory_gib=4)
    assert_input_error(res, "enormous.yaml", "samples")
    assert not (tmp_path / "out").exists()


def _grid(axes: int, values: int) -> str:
    keys = ["uncertainty.mass", "uncertainty.c_l", "uncertainty.c_d", "uncertainty.c_m_alpha",
            "uncertainty.c_t", "uncertainty.density"][:axes]
    return "".join(f"  {k}: {{values: {[round(-0.01 + 0.02 * i / values, 6) for i in range(values)]}}}\n"
                   for k in keys)


@pytest.mark.parametrize("command", [["sweep"], ["sweep", "--dry-run"], ["validate"]])
def test_a_grid_whose_expansion_cannot_fit_is_refused_before_it_is_built(tmp_path, command):
    path = tmp_path / "vast.yaml"
    write_scenario(tmp_path, "base", file="base.yaml")
    path.write_text(f"name: vast\nbase: base.yaml\nmethod: grid\nparameters:\n{_grid(6, 100)}")  # 1e12 runs
    res = cli(*command, "vast.yaml", *(["--out", "out"] if command[0] == "sweep" else []), cwd=tmp_path,
              timeout=30, memory_gib=3)
    err = assert_input_error(res, "vast.yaml:", "parameters.uncertainty", "GiB")
    assert "1,000,000,000,000 runs" in err, err
    assert not (tmp_path / "out").exists()


def test_samples_times_a_grid_that_cannot_fit_is_refused(tmp_path):
    """samples is capped at 1,000,000, but crossed with a grid axis the runs multiply."""
    write_sweep(tmp_path, "crossed", samples=1_000_000,
                parameters="  uncertainty.mass: {uniform: [-0.01, 0.01]}\n" + _grid(1, 1000).replace(
                    "uncertainty.mass", "uncertainty.c_l"))
    res = cli("sweep", "crossed.yaml", "--out", "out", cwd=tmp_path, timeout=30, memory_gib=3)
    err = assert_input_error(res, "crossed.yaml:4:", "samples", "parameters.uncertainty.c_l (1000 values)")
    assert "1,000,000,000 runs" in err, err
    assert not (tmp_path / "out").exists()


def test_workers_whose_runs_cannot_fit_at_once_are_refused(tmp_path, monkeypatch):
    """Each worker holds one run: the sweep refuses more workers than the memory holds runs of."""
    import hsavctl
    import hsavctl.sweep.memory as memory
    from hsavctl.config.feasibility import estimate_run_bytes
    from hsavctl.sweep.expand import load_sweep

    plan = load_sweep(write_sweep(tmp_path, "pair"))
    one = estimate_run_bytes(plan.runs[0].scenario)
    monkeypatch.setattr(memory, "memory_budget_bytes", lambda: int(1.5 * one))  # one run fits, two do not
    assert memory.sweep_memory_problem(plan.sweep, plan.runs[0].scenario) is None
    with pytest.raises(hsavctl.InputError, match=r"pair\.yaml: --workers 2: 2 runs at once need"):
        hsavctl.run_sweep(plan, tmp_path / "out", workers=2)
    assert not (tmp_path / "out").exists()


# ================================================================ tracebacks, and exit 1 where 2 is meant


@pytest.mark.parametrize("byte", ["\x00", "\x07"])
def test_nul_and_bel_bytes_are_input_errors(tmp_path, byte):
    path = write_scenario(tmp_path, "demo", f"description: a{byte}b\n")
    assert_input_error(cli("validate", "demo.yaml", cwd=tmp_path), "demo.yaml")
    if byte == "\x00":
        return  # an argument cannot hold a NUL byte
    path.write_text(SHORT.format(name="demo"))
    res = cli("run", "demo.yaml", "--out", "out", "--set", f"description=a{byte}b", cwd=tmp_path)
    assert_input_error(res, "--set", "description")
    assert not (tmp_path / "out").exists()


def _out_targets(tmp_path: Path):
    (tmp_path / "afile").write_text("keep")
    return {"a file": tmp_path / "afile", "under a file": tmp_path / "afile" / "sub"}


@pytest.mark.parametrize("command", ["run", "sweep"])
@pytest.mark.parametrize("target", ["a file", "under a file"])
def test_out_that_cannot_be_written(tmp_path, command, target):
    out = _out_targets(tmp_path)[target]
    source = write_scenario(tmp_path, "demo") if command == "run" else write_sweep(tmp_path)
    res = cli(command, source.name, "--out", str(out), cwd=tmp_path)
    assert_input_error(res, str(out))
    assert (tmp_path / "afile").read_text() == "keep"


@needs_root
@pytest.mark.parametrize("command", ["run", "sweep"])
@pytest.mark.parametrize("mount", ["read-only", "full"])
def test_out_on_a_read_only_or_full_disk(tmp_path, command, mount):
    source = write_scenario(tmp_path, "demo") if command == "run" else write_sweep(tmp_path)
    disk = tmp_path / "disk"
    with tmpfs(disk, "16k" if mount == "full" else "1m", *(["ro"] if mount == "read-only" else [])):
        res = cli(command, source.name, "--out", str(disk), *(ONE_WORKER if command == "sweep" else ()), cwd=tmp_path)
        assert_input_error(res, str(disk))
        assert [p for p in disk.iterdir() if not p.name.startswith(".")] == [] or mount == "full"


@contextlib.contextmanager
def immutable(folder: Path):
    """``folder`` with the immutable attribute (chattr +i: nothing in it can be created, renamed or
    removed, even by root), cleared afterwards; skips where the attribute cannot be set."""
    folder.mkdir(parents=True, exist_ok=True)
    if shutil.which("chattr") is None:
        pytest.skip("no chattr to set the immutable attribute")
    res = subprocess.run(["chattr", "+i", str(folder)], capture_output=True, text=True)
    if res.returncode != 0:
        pytest.skip(f"chattr +i is not permitted here (needs CAP_LINUX_IMMUTABLE on ext4 or the like): "
                    f"{res.stderr.strip()}")
    try:
        yield folder
    finally:
        subprocess.run(["chattr", "-i", str(folder)], check=True)


@pytest.mark.parametrize("command", ["run", "sweep"])
def test_out_that_is_immutable(tmp_path, command):
    source = write_scenario(tmp_path, "demo") if command == "run" else write_sweep(tmp_path)
    out = tmp_path / "frozen"
    with immutable(out):
        res = cli(command, source.name, "--out", str(out), cwd=tmp_path)
        assert_input_error(res, str(out))
        assert list(out.iterdir()) == []


def test_compare_out_under_a_file(tmp_path, finished_run):
    pytest.importorskip("matplotlib")
    (tmp_path / "afile").write_text("keep")
    res = cli("compare", str(finished_run), str(finished_run), "--out", str(tmp_path / "afile" / "x.png"), cwd=tmp_path)
    assert_input_error(res, "afile")
    assert (tmp_path / "afile").read_text() == "keep"


@pytest.mark.parametrize("manifest", ["[1, 2]", '{"runs": "many", "total": "x", "parameters": 3}', '"text"'])
def test_summarize_a_damaged_manifest(tmp_path, finished_sweep, manifest):
    sweep = copy_run(finished_sweep, tmp_path)
    (sweep / "manifest.json").write_text(manifest)
    res = cli("summarize", str(sweep), cwd=tmp_path)
    assert_input_error(res, "manifest.json")


@pytest.mark.parametrize("setting, key", [
    ("controller.networks.g1.width=1e-300", "controller.networks.g1.width"),
    ("controller={kind: linear, weights: {altitude_ft: 1e-300}}", "controller.weights.altitude_ft"),
])
def test_degenerate_widths_and_weights_are_validation_errors(tmp_path, setting, key):
    write_scenario(tmp_path, "demo")
    res = cli("run", "demo.yaml", "--out", "out", "--set", setting, cwd=tmp_path)
    assert_input_error(res, key)
    assert not (tmp_path / "out").exists()


def test_a_busy_sweep_folder_exits_2(tmp_path, finished_sweep):
    sweep = copy_run(finished_sweep, tmp_path / "out")
    write_sweep(tmp_path, "ci-smoke")
    before = snapshot(sweep)
    with open(sweep / ".lock", "a+") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        res = cli("sweep", "ci-smoke.yaml", "--out", "out", "--resume", cwd=tmp_path)
    assert_input_error(res, "ci-smoke")
    assert snapshot(sweep) == before


_WRITER = """
import sys
import hsavctl
run = hsavctl.open_run(sys.argv[1])
for _ in range(int(sys.argv[3])):
    hsavctl.write_run(run, sys.argv[2], recording=False)
"""


def test_concurrent_replaces_of_a_run_folder_are_safe(tmp_path, finished_run):
    script = tmp_path / "writer.py"
    script.write_text(_WRITER)
    procs = [subprocess.Popen([sys.executable, str(script), str(finished_run), str(tmp_path / "out"), "60"],
                              stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True) for _ in range(2)]
    results = [p.communicate(timeout=120) + (p.returncode,) for p in procs]
    for out, err, code in results:
        assert code == 0, err
    entries = sorted(p.name for p in (tmp_path / "out").iterdir())
    assert entries == ["demo"], entries
    import hsavctl

    assert hsavctl.open_run(tmp_path / "out" / "demo").status.value == "ok"


# ================================================================ unclear messages


def test_validate_reads_dev_stdin_once(tmp_path):
    res = cli_process("validate", "/dev/stdin", cwd=tmp_path, stdin=SHORT.format(name="demo"))
    assert res.returncode == 0, res.stderr
    assert "empty" not in res.stderr


@pytest.mark.parametrize("csv, expect", [
    ("0, x\n1, 100\n", ":1:"),              # a malformed first row is not a header
    ('"0","0"\n"10","100"\n', None),        # quoted numbers are numbers
    (b"0, 0\n10, 1\xff00\n", "table.csv"),  # not UTF-8: the file is named
])
def test_csv_tables(tmp_path, csv, expect):
    path = tmp_path / "table.csv"
    path.write_bytes(csv if isinstance(csv, bytes) else csv.encode())
    write_scenario(tmp_path, "demo", "commands: {altitude_profile: {table_csv: table.csv}}\n")
    call = cli_process if expect == ":1:" else cli  # one case through the real entry point
    res = call("validate", "demo.yaml", cwd=tmp_path)
    if expect is None:
        assert res.returncode == 0, res.stderr
    else:
        assert_input_error(res, "table.csv", expect)


def test_set_errors_name_the_set_argument(tmp_path):
    write_scenario(tmp_path, "demo")
    res = cli("run", "demo.yaml", "--out", "out", "--set", "controller.altitude.k1=-3", cwd=tmp_path)
    err = assert_input_error(res, "--set controller.altitude.k1")
    assert "demo.yaml:1:" not in err


def test_an_empty_initial_says_it_is_required(tmp_path):
    (tmp_path / "demo.yaml").write_text("name: demo\ninitial:\n")
    err = assert_input_error(cli("validate", "demo.yaml", cwd=tmp_path), "demo.yaml:2", "initial")
    assert "remove it" not in err and "required" in err


def test_a_sweep_killed_before_any_run_finished_starts_again(tmp_path):
    write_sweep(tmp_path, "mini")
    folder = tmp_path / "out" / "mini"
    (folder / "runs" / ".0123abcd.partial-99999-deadbeef").mkdir(parents=True)
    (folder / ".lock").write_text("")
    res = cli("sweep", "mini.yaml", "--out", "out", *ONE_WORKER, cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    assert (folder / "manifest.json").is_file()


@pytest.mark.parametrize("command", ["report", "compare"])
def test_report_and_compare_refuse_a_folder_without_summary(tmp_path, finished_run, command):
    pytest.importorskip("matplotlib")
    run = copy_run(finished_run, tmp_path)
    (run / "summary.json").unlink()
    args = [str(run)] if command == "report" else [str(run), str(finished_run)]
    res = cli(command, *args, "--out", "figs", cwd=tmp_path)
    assert_input_error(res, "summary.json")


def test_view_refuses_a_file_that_is_not_a_recording(tmp_path):
    res = cli("view", "/etc/passwd", cwd=tmp_path, timeout=20)
    assert_input_error(res, "/etc/passwd")


def test_a_vehicle_file_is_never_printed(tmp_path):
    write_scenario(tmp_path, "demo", "vehicle: /etc/passwd\n")
    err = assert_input_error(cli("validate", "demo.yaml", cwd=tmp_path), "vehicle", "/etc/passwd")
    assert "root:" not in err and "/bin/" not in err


# ================================================================ what already held (kept so)


@pytest.mark.parametrize("name", ["../escape", "/abs", "a/b", ".hidden", ".."])
def test_names_cannot_escape_out(tmp_path, name):
    (tmp_path / "demo.yaml").write_text(SHORT.format(name=json.dumps(name)))
    before = snapshot(tmp_path)
    call = cli_process if name == "../escape" else cli  # one case through the real entry point
    res = call("run", "demo.yaml", "--out", "out", cwd=tmp_path)
    assert_input_error(res, "name")
    assert snapshot(tmp_path) == before


@pytest.mark.parametrize("text, key", [
    ("a: &a [1,1,1,1]\nb: &b [*a,*a,*a,*a]\nc: &c [*b,*b,*b,*b]\nname: *c\n", "name"),
    ("name: !!python/object/apply:os.system [echo hi]\n", "name"),
    ("name: demo\nname: demo2\n", "name"),
])
def test_hostile_yaml(tmp_path, text, key):
    (tmp_path / "demo.yaml").write_text(text)
    call = cli_process if text.startswith("a: &a") else cli  # one case (the bomb) through the real entry point
    assert_input_error(call("validate", "demo.yaml", cwd=tmp_path), "demo.yaml")


def test_special_file_modes_untouched(tmp_path):
    """A FIFO named like a run folder is not ours: it stays, as a FIFO."""
    (tmp_path / "out").mkdir()
    _fifo(tmp_path / "out" / "demo")
    write_scenario(tmp_path, "demo")
    res = cli("run", "demo.yaml", "--out", "out", cwd=tmp_path, timeout=30)
    assert_input_error(res, "demo")
    assert stat.S_ISFIFO((tmp_path / "out" / "demo").lstat().st_mode)
