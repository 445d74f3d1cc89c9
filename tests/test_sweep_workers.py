"""A keep-alive LocalExecutor (docs/sweeps.md, "Executors"): the same worker processes serve
consecutive maps (a tune's generations) until it is closed; an early close still abandons them."""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from hsavctl.sweep.executors import LocalExecutor, close_executor
from hsavctl.sweep.tasks import RunTask


def _tasks(tmp_path: Path, n: int) -> list[RunTask]:
    """Tasks that fail at once in the worker (an invalid scenario): the worker and its pid are the point."""
    return [RunTask(i, f"{i:016x}", {"name": "x"}, {}, str(tmp_path)) for i in range(n)]


def _pids(results) -> set[int]:
    return {int(r.worker.rsplit(":", 1)[1]) for r in results}


def _gone(pids: set[int], timeout_s: float = 15.0) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if not any(Path(f"/proc/{p}").exists() for p in pids):
            return True
        time.sleep(0.05)
    return False


def test_keep_alive_reuses_the_processes_across_maps_until_closed(tmp_path):
    with LocalExecutor(2, keep_alive=True) as ex:
        first = list(ex.map(_tasks(tmp_path, 6)))
        assert [r.status for r in first] == ["failed"] * 6 and "validation error" in first[0].reason
        pids = ex.idle_pids  # both started; one may have taken every task before the other was ready
        assert len(pids) == 2 and _pids(first) <= pids and all(Path(f"/proc/{p}").exists() for p in pids)
        second = list(ex.map(_tasks(tmp_path, 4)))
        assert _pids(second) <= pids and ex.idle_pids == pids  # no new process started
    assert _gone(pids) and ex.idle_pids == set()
    assert os.listdir(tmp_path) == []  # no task wrote anything


def test_without_keep_alive_each_map_has_its_own_processes(tmp_path):
    ex = LocalExecutor(1)
    first = _pids(ex.map(_tasks(tmp_path, 2)))
    assert _gone(first)  # stopped when the map ended
    second = _pids(ex.map(_tasks(tmp_path, 2)))
    assert first.isdisjoint(second)
    close_executor(ex)  # nothing kept: a no-op


def test_an_early_close_of_a_keep_alive_map_stops_its_processes(tmp_path):
    ex = LocalExecutor(1, keep_alive=True)
    results = ex.map(_tasks(tmp_path, 5))
    pid = _pids([next(results)])
    results.close()  # e.g. stop_when: the runs in flight are abandoned
    assert _gone(pid)
    again = _pids(ex.map(_tasks(tmp_path, 1)))
    assert again.isdisjoint(pid)
    ex.close()
    assert _gone(again)


def test_a_keep_alive_dask_executor_reuses_its_cluster_across_maps_until_closed(tmp_path):
    pytest.importorskip("distributed")
    from hsavctl.sweep.dask_executor import DaskExecutor

    ex = DaskExecutor(1, keep_alive=True)
    try:
        first = _pids(ex.map(_tasks(tmp_path, 2)))
        assert all(Path(f"/proc/{p}").exists() for p in first)  # still up between the maps
        second = _pids(ex.map(_tasks(tmp_path, 2)))
        assert second == first  # the same worker process: no new cluster
    finally:
        close_executor(ex)
    assert _gone(first)


# A worker (executors._worker_main) whose sweep sends it None (it leaves its loop) or SIGTERM (during a
# task); then a SIGTERM arrives while its interpreter runs its exit handlers, as the sweep's
# terminate or the sweep's own end (PR_SET_PDEATHSIG) can send one.
LATE_SIGTERM = textwrap.dedent("""
    import atexit, os, signal, sys, time
    from hsavctl.sweep import executors

    class Conn:
        def send(self, message):
            pass

        def recv(self):
            if sys.argv[1] == "task":
                os.kill(os.getpid(), signal.SIGTERM)
                time.sleep(5.0)  # the handler runs here
            return None

    def late_sigterm():
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(0.2)

    atexit.register(late_sigterm)
    executors._worker_main(Conn(), os.getppid())
""")


@pytest.mark.parametrize(("how", "code"), [("none", 0), ("task", 128 + 15)])
def test_a_sigterm_while_a_worker_exits_is_ignored_without_a_traceback(how, code):
    done = subprocess.run([sys.executable, "-c", LATE_SIGTERM, how], capture_output=True, text=True, timeout=120)
    assert (done.returncode, done.stderr) == (code, "")
