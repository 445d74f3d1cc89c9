"""How tests/test_hostile.py calls hsavctl: in this process (fast) or through the real entry point.

* :func:`cli` runs the typer application in this process (``typer.testing.CliRunner``), with the
  same outcome a ``python -m hsavctl`` process would give: the exit code (``typer.Exit``,
  ``SystemExit``), stdout and stderr, and for an exception that escapes the application, the
  traceback the interpreter would print on stderr with exit 1. It runs in ``cwd``, is stopped
  after ``timeout`` seconds (a SIGALRM in the main thread, which also stops the compiled core: it
  runs on a thread that the main thread watches), may run under an address-space limit, and
  fails the test when a child process it started outlives it. The compiled core is loaded once
  for the whole module instead of once per process.
* :func:`cli_process` runs ``python -m hsavctl`` in its own session: for what needs a process of
  its own (signals, stdin, memory limits of a whole process) and, once per kind of case, to
  exercise the real entry point.
"""

from __future__ import annotations

import contextlib
import os
import resource
import signal
import subprocess
import sys
import time
import traceback
from pathlib import Path

import pytest

PIN_THREADS = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
               "NUMBA_NUM_THREADS": "1"}
"""A process started with these holds no numeric-library threads: a second thread is the core's."""


# ---------------------------------------------------------------- a process of its own


def group_gone(pgid: int, wait_s: float = 3.0) -> bool:
    """Whether every process of the group ``pgid`` has ended (waiting up to ``wait_s``)."""
    deadline = time.monotonic() + wait_s
    while True:
        try:
            os.killpg(pgid, 0)
        except ProcessLookupError:
            return True
        except PermissionError:
            return False
        if time.monotonic() > deadline:
            return False
        time.sleep(0.05)


def limit_memory(gib: float):
    """A ``preexec_fn`` limiting the child's address space to ``gib`` GiB."""
    def apply():
        limit = int(gib * 2**30)
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))
    return apply


def default_sigint() -> None:
    """A ``preexec_fn``: SIGINT handled by default, as from a terminal, even when pytest itself was
    started with it ignored (a background job of a non-interactive shell), which a child inherits."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def cli_process(*args: str, cwd: Path, timeout: float = 60, stdin: str | None = None,
                memory_gib: float | None = None, env: dict | None = None) -> subprocess.CompletedProcess:
    """Run ``python -m hsavctl ARGS`` in its own session; fail the test if it hangs past ``timeout``
    or leaves a process of its group behind."""
    proc = subprocess.Popen([sys.executable, "-m", "hsavctl", *args], cwd=cwd, text=True,
                            stdin=subprocess.PIPE if stdin is not None else subprocess.DEVNULL,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, start_new_session=True,
                            preexec_fn=limit_memory(memory_gib) if memory_gib else None,
                            env={**os.environ, **(env or {})})
    try:
        out, err = proc.communicate(stdin, timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        pytest.fail(f"hsavctl {' '.join(args)} did not finish in {timeout} s")
    leftover = not group_gone(proc.pid)
    if leftover:
        os.killpg(proc.pid, signal.SIGKILL)
    assert not leftover, f"hsavctl {' '.join(args)} left a process behind"
    return subprocess.CompletedProcess(proc.args, proc.returncode, out, err)


def wait_for_second_thread(proc: subprocess.Popen, timeout: float = 60, lasting_s: float = 0.3) -> None:
    """Wait until ``proc`` (started with :data:`PIN_THREADS`) has run a second thread for
    ``lasting_s``: the compiled core's, which :func:`hsavctl.sim.driver.run_problem` starts once the
    run is under way (a thread that lives a moment while the interpreter starts does not count)."""
    deadline = time.monotonic() + timeout
    seen: dict[str, float] = {}  # thread id -> when first seen
    main = str(proc.pid)
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            pytest.fail(f"hsavctl ended before its run was under way: {proc.communicate()}")
        try:
            tids = set(os.listdir(f"/proc/{proc.pid}/task")) - {main}
        except (FileNotFoundError, ProcessLookupError):
            tids = set()
        now = time.monotonic()
        seen = {tid: seen.get(tid, now) for tid in tids}
        if any(now - first >= lasting_s for first in seen.values()):
            return
        time.sleep(0.02)
    pytest.fail(f"the run did not get under way in {timeout} s")


# ---------------------------------------------------------------- in this process


class _Hung(BaseException):
    """Raised by the watchdog's SIGALRM in the main thread (a BaseException: nothing catches it)."""


def _children() -> dict[int, str]:
    """This process's live descendants: pid -> command line (zombies, already ended, left out)."""
    import psutil

    found = {}
    for child in psutil.Process().children(recursive=True):
        with contextlib.suppress(psutil.NoSuchProcess):
            if child.status() != psutil.STATUS_ZOMBIE:
                found[child.pid] = " ".join(child.cmdline())
    return found


def _is_resource_tracker(cmdline: str) -> bool:
    # multiprocessing's own helper: started by the first spawned worker, it lives as long as the
    # process that started it (here pytest; in a real run, the hsavctl process it ends with)
    return "multiprocessing.resource_tracker" in cmdline


def _leftovers(before: dict[int, str], wait_s: float = 3.0) -> dict[int, str]:
    deadline = time.monotonic() + wait_s
    while True:
        new = {pid: cmd for pid, cmd in _children().items() if pid not in before and not _is_resource_tracker(cmd)}
        if not new or time.monotonic() > deadline:
            return new
        time.sleep(0.05)


@contextlib.contextmanager
def address_space_limit(gib: float | None):
    """This process's address space limited to what it maps now plus ``gib`` GiB (the soft limit;
    restored afterwards). Workers it starts inherit the limit."""
    if gib is None:
        yield
        return
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    with open("/proc/self/status") as fh:
        mapped = next(int(line.split()[1]) * 1024 for line in fh if line.startswith("VmSize:"))
    limit = mapped + int(gib * 2**30)
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    try:
        yield
    finally:
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))


@contextlib.contextmanager
def _watchdog(timeout: float, what: str):
    def expire(signum, frame):
        raise _Hung()

    previous = signal.signal(signal.SIGALRM, expire)
    signal.setitimer(signal.ITIMER_REAL, timeout)
    try:
        yield
    except _Hung:
        pytest.fail(f"{what} did not finish in {timeout} s")
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)


def cli(*args: str, cwd: Path, timeout: float = 60, memory_gib: float | None = None) -> subprocess.CompletedProcess:
    """Run ``hsavctl ARGS`` in this process, in ``cwd``: exit code, stdout and stderr as a
    ``python -m hsavctl`` process gives them (an exception that escapes: its traceback on stderr,
    exit 1). Fails the test past ``timeout`` or when a process it started is left behind."""
    from typer.testing import CliRunner

    from hsavctl.cli.main import app

    what = f"hsavctl {' '.join(args)}"
    handlers = {s: signal.getsignal(s) for s in (signal.SIGINT, signal.SIGTERM)}  # the CLI sets its own
    before, here = _children(), os.getcwd()
    os.chdir(cwd)
    try:
        with _watchdog(timeout, what), address_space_limit(memory_gib):
            res = CliRunner().invoke(app, list(args), catch_exceptions=True)
    finally:
        os.chdir(here)
        for s, handler in handlers.items():
            signal.signal(s, handler)
    left = _leftovers(before)
    for pid in left:
        with contextlib.suppress(ProcessLookupError):
            os.kill(pid, signal.SIGKILL)
    assert not left, f"{what} left processes behind: {left}"
    code, err = res.exit_code, res.stderr
    if res.exception is not None and not isinstance(res.exception, SystemExit):
        err += "".join(traceback.format_exception(res.exception))  # what the interpreter would print
        code = 1
    return subprocess.CompletedProcess(["hsavctl", *args], code, res.stdout, err)
