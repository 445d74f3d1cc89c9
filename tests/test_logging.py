"""hsavctl's events through Python's logging (hsavctl/logs.py): the library logs and installs only a
NullHandler, the CLI configures -v/-q/--log-level/--log-format, run.log is the same records."""

from __future__ import annotations

import contextlib
import json
import logging
import re
import subprocess
import sys

import pytest

import hsavctl
from conftest import REPO, run_hsavctl, run_hsavctl_process

RUN_LOG_LINE = re.compile(r"^\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}\+00:00 (INFO|WARNING|ERROR) [a-z_.]+ = [^=]*$")


class _Keep(logging.Handler):
    def __init__(self):
        super().__init__(logging.DEBUG)
        self.records: list[logging.LogRecord] = []

    def emit(self, record):
        self.records.append(record)


@contextlib.contextmanager
def _records(level: int):
    """What a library user's handler on the ``hsavctl`` logger at ``level`` receives."""
    logger = logging.getLogger("hsavctl")
    keep = _Keep()
    logger.addHandler(keep)
    old = logger.level
    logger.setLevel(level)
    try:
        yield keep
    finally:
        logger.removeHandler(keep)
        logger.setLevel(old)


@pytest.fixture
def short_fig1():
    return hsavctl.load_scenario(REPO / "scenarios/fig1-altitude-step.yaml", {"simulation.duration_s": 1})


def test_the_package_installs_only_a_null_handler():
    code = ("import logging, hsavctl; hs = logging.getLogger('hsavctl').handlers; "
            "print([type(h).__name__ for h in hs], logging.getLogger().handlers)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "['NullHandler'] []"


def test_a_library_users_handler_receives_a_runs_records(short_fig1):
    with _records(logging.INFO) as keep:
        run = hsavctl.simulate(short_fig1)
    facts = {r.fact: r.fact_value for r in keep.records if getattr(r, "fact", None)}
    assert facts["status"] == "ok" and facts["scenario_name"] == "fig1-altitude-step"
    assert facts["trim.alpha_rad"] == run.trim["alpha_rad"]
    assert facts["integrator.steps"] == run.details["integrator"]["steps"]
    assert all(r.name.startswith("hsavctl.") for r in keep.records)
    # The same records, formatted, are the run's run.log lines, in order.
    fact_records = [r for r in keep.records if getattr(r, "fact", None)]
    assert [line.split(" ", 3)[2] for line in run.log] == [r.fact for r in fact_records]
    assert all(RUN_LOG_LINE.match(line) for line in run.log)


def test_run_log_keeps_every_fact_when_the_application_is_quiet(short_fig1):
    with _records(logging.ERROR) as keep:
        run = hsavctl.simulate(short_fig1)
    assert keep.records == []
    keys = [line.split(" ", 3)[2] for line in run.log]
    assert keys[:3] == ["hsavctl_version", "scenario_name", "scenario_hash"]
    assert {"trim.alpha_rad", "integrator.steps", "status", "compile_time_s"} <= set(keys)


def test_log_format_json_prints_one_object_per_line_and_run_log_is_unchanged_in_form(tmp_path):
    # A process of its own: what the entry point prints, the network fit's record included (a
    # process that fitted before reuses its fit and says so only at DEBUG).
    r = run_hsavctl_process("--log-format", "json", "-v", "run", str(REPO / "scenarios/fig1-altitude-step.yaml"), "--out",
                    "out", "--no-recording", "--set", "simulation.duration_s=1", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    records = [json.loads(line) for line in r.stderr.splitlines()]  # every line is one JSON object
    assert records and all({"time", "level", "logger", "message"} <= set(rec) for rec in records)
    facts = [rec for rec in records if "fact" in rec]
    assert {"hsavctl.run", "hsavctl.networks"} <= {rec["logger"] for rec in records}
    lines = (tmp_path / "out/fig1-altitude-step/run.log").read_text().splitlines()
    assert all(RUN_LOG_LINE.match(line) for line in lines), lines
    # run.log is the same records: one line per fact, same keys, values and levels, same order.
    assert [ln.split(" ", 3)[1:3] for ln in lines] == [[rec["level"], rec["fact"]] for rec in facts]
    assert [ln.split(" = ", 1)[1] for ln in lines] == [rec["message"].split(" = ", 1)[1] for rec in facts]
    assert [ln.split(" ", 1)[0] for ln in lines] == [rec["time"] for rec in facts]


def test_quiet_and_default_print_no_records(tmp_path):
    args = ("run", str(REPO / "scenarios/fig1-altitude-step.yaml"), "--out", "out", "--no-recording",
            "--set", "simulation.duration_s=1")
    r = run_hsavctl("-q", *args, cwd=tmp_path)
    assert r.returncode == 0 and r.stderr == ""
    r = run_hsavctl("--log-level", "loud", *args, cwd=tmp_path)
    assert r.returncode == 2 and "--log-level" in r.stderr and "'loud': expected one of DEBUG, INFO" in r.stderr


def test_a_sweeps_records_carry_the_run_id(tmp_path, monkeypatch):
    sweep_text = (REPO / "scenarios/sweeps/ci-smoke.yaml").read_text()
    sweep_text = sweep_text.replace("base: ../fig1-altitude-step.yaml", f"base: {REPO / 'scenarios/fig1-altitude-step.yaml'}")
    sweep_text = sweep_text.replace("samples: 8", "samples: 2").replace("duration_s=15", "duration_s=1")
    (tmp_path / "s.yaml").write_text(sweep_text)
    monkeypatch.chdir(tmp_path)
    with _records(logging.INFO) as keep:
        sweep = hsavctl.run_sweep("s.yaml", "results", workers=1)
    ids = {row["run_id"] for row in sweep.summary.to_pylist()}
    done = [r for r in keep.records if r.name == "hsavctl.sweep" and getattr(r, "run_id", None)]
    assert {r.run_id for r in done} == ids
    assert any(r.getMessage().startswith("sweep ") and "pass" in r.getMessage() for r in keep.records)
    for rid in ids:  # each worker's records of a run are in that run's own run.log, with its id
        text = (sweep.path / "runs" / rid / "run.log").read_text()
        assert f" INFO run_id = {rid}\n" in text and " INFO status = " in text


def test_wall_time_leaves_out_the_compile(short_fig1, monkeypatch):
    from hsavctl import compile_notice

    calls = iter([0.0, 0.0, 0.0, 1000.0, 1000.0, 1000.0, 1000.0])
    monkeypatch.setattr(compile_notice, "compile_seconds", lambda: next(calls, 1000.0))
    run = hsavctl.simulate(short_fig1)
    assert run.details["compile_time_s"] == 1000.0
    assert run.metrics["wall_time_s"] < 0.0  # the elapsed time (seconds) minus the 1000 s said to be compiling


def test_compile_seconds_counts_a_compilation():
    numba = pytest.importorskip("numba")
    from hsavctl import compile_notice

    compile_notice.install()
    before = compile_notice.compile_seconds()

    @numba.njit(cache=False)
    def _f(x):
        return x + 1.5

    assert _f(1.0) == 2.5
    assert compile_notice.compile_seconds() > before
