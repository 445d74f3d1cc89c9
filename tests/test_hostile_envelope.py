"""``hsavctl envelope`` attacked: its worker processes when the envelope process is killed or
signalled, grids that cannot fit or take long, and more workers than points or cores.

The rules: a worker ends when the envelope process dies (even by SIGKILL); SIGINT and SIGTERM stop
the envelope at once (not after the chunk a worker holds), exit 130 / 143 and leave nothing
written; a grid that cannot fit in memory is refused (exit 2) before anything is computed, and
``--dry-run`` says how many points and how long; no more workers start than cores or points.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import psutil
import pytest
from hostile_support import cli, default_sigint, group_gone
from test_hostile import assert_input_error

BIG = """\
name: big
altitude_ft: {start: 80000, stop: 130000, count: 100}
velocity_ft_s: {start: 8000, stop: 16000, count: 100}
"""
"""10,000 points: minutes of work on 2 workers, so that it is under way when it is stopped."""


def start_envelope(tmp_path: Path, *args: str) -> subprocess.Popen:
    (tmp_path / "big.yaml").write_text(BIG)
    return subprocess.Popen([sys.executable, "-m", "hsavctl", "envelope", "big.yaml", "--out", "out", *args],
                            cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=default_sigint)


def workers_under_way(proc: subprocess.Popen, count: int, timeout: float = 60, lasting_s: float = 2.0) -> list[int]:
    """The pids of ``count`` worker processes of ``proc`` once they have lived ``lasting_s`` (started
    and computing), ignoring multiprocessing's resource tracker."""
    deadline = time.monotonic() + timeout
    first: dict[int, float] = {}
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            pytest.fail(f"the envelope ended before its workers were under way: {proc.communicate()}")
        kids = [c for c in psutil.Process(proc.pid).children()
                if "resource_tracker" not in " ".join(c.cmdline())]
        now = time.monotonic()
        first = {c.pid: first.get(c.pid, now) for c in kids}
        if len(first) >= count and all(now - t >= lasting_s for t in first.values()):
            return list(first)
        time.sleep(0.05)
    pytest.fail("the envelope's workers did not start")


def test_envelope_workers_end_when_the_envelope_is_killed(tmp_path):
    proc = start_envelope(tmp_path, "--workers", "2")
    try:
        workers_under_way(proc, 2)
        os.kill(proc.pid, signal.SIGKILL)
        proc.wait(timeout=10)
        assert group_gone(proc.pid, wait_s=10.0), "the envelope's workers outlived it"
    finally:
        if not group_gone(proc.pid, wait_s=0):
            os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()


@pytest.mark.parametrize("sig, code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_stops_the_envelope_at_once(tmp_path, sig, code):
    proc = start_envelope(tmp_path, "--workers", "2")
    try:
        workers_under_way(proc, 2)
        os.kill(proc.pid, sig)
        try:
            # a chunk of the old kind (an eighth of the grid) takes far longer than this to finish
            out, err = proc.communicate(timeout=8)
        except subprocess.TimeoutExpired:
            pytest.fail("the envelope did not stop within 8 s of the signal")
        assert proc.returncode == code, (proc.returncode, err)
        assert "Traceback" not in err, err
        assert group_gone(proc.pid, wait_s=5.0), "a worker outlived the envelope"
        assert not (tmp_path / "out" / "big").exists()
        assert not any(p.name.startswith(".big") for p in (tmp_path / "out").glob(".*")) \
            if (tmp_path / "out").is_dir() else True
    finally:
        if not group_gone(proc.pid, wait_s=0):
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate()


def test_a_grid_that_cannot_fit_is_refused_before_it_is_built(tmp_path):
    (tmp_path / "huge.yaml").write_text(
        "name: huge\naltitude_ft: {start: 80000, stop: 130000, count: 1000}\n"
        "velocity_ft_s: {start: 8000, stop: 16000, count: 1000}\n"
        "flight_path_angle_deg: {start: -2, stop: 2, count: 1000}\n")
    res = cli("envelope", "huge.yaml", "--out", "out", cwd=tmp_path, timeout=20, memory_gib=2)
    assert_input_error(res, "huge.yaml", "1,000,000,000 points", "memory")
    assert not (tmp_path / "out").exists()


def test_dry_run_says_the_count_and_the_time(tmp_path):
    from hsavctl.analysis.grid_run import SECONDS_PER_POINT

    (tmp_path / "big.yaml").write_text(BIG)
    res = cli("envelope", "big.yaml", "--out", "out", "--workers", "1", "--dry-run", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    minutes = int(10_000 * SECONDS_PER_POINT // 60)
    assert "10,000 points" in res.stdout and f"{minutes} min" in res.stdout and "1 worker" in res.stdout
    assert not (tmp_path / "out").exists()


def test_more_workers_than_points_or_cores_start_no_more_than_those(tmp_path, monkeypatch):
    """--workers 100 on 9 points: at most one worker per core (and per point) is started."""
    import multiprocessing.context as mpc

    from hsavctl.workers import cores

    started = []
    real = mpc.SpawnProcess.start

    def count(self):
        started.append(self)
        return real(self)

    monkeypatch.setattr(mpc.SpawnProcess, "start", count)
    (tmp_path / "small.yaml").write_text("name: small\naltitude_ft: {values: [100000, 110000, 120000]}\n"
                                         "velocity_ft_s: {values: [12000, 14000, 15060]}\n")
    res = cli("envelope", "small.yaml", "--out", "out", "--workers", "100", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    workers = [p for p in started if "resource_tracker" not in str(getattr(p, "_target", ""))]
    assert len(workers) <= min(cores(), 9), len(workers)
    assert f"on {min(cores(), 9)} worker(s)" in res.stdout
