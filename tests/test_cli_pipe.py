"""A reader that leaves early (`hsavctl sweep ... --dry-run | head -1`) stops hsavctl quietly with
the exit code of a process ended by SIGPIPE (128 + 13), as a Unix tool does: no error message and
no traceback."""

from __future__ import annotations

import os
import signal
import subprocess
import sys

from conftest import REPO


def test_a_closed_pipe_stops_a_dry_run_quietly(tmp_path):
    env = dict(os.environ, PYTHONPATH=str(REPO))
    proc = subprocess.Popen(
        [sys.executable, "-m", "hsavctl", "sweep", str(REPO / "scenarios" / "sweeps" / "fig1-monte-carlo.yaml"),
         "--dry-run"],
        cwd=tmp_path, env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    first = proc.stdout.readline()
    proc.stdout.close()  # the reader leaves while 1500 runs are still to be printed
    _, err = proc.communicate(timeout=120)
    assert first.startswith(b"fig1-monte-carlo: 1500 requested")
    assert proc.returncode == 128 + signal.SIGPIPE
    assert err.decode() == ""
