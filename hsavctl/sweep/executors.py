"""Running a sweep's tasks (hsavctl/sweep/tasks.py :func:`~hsavctl.sweep.tasks.run_task`): two executors.

* :class:`LocalExecutor`: a pool of our own worker processes (spawn), one pipe each, with
  numeric-library threads pinned to one. ``concurrent.futures.ProcessPoolExecutor`` is not used
  because one dying worker marks *every* pending future broken; here a dead worker (segfault,
  ``os._exit``, OOM kill) loses only the run it held, recorded as failed, and is restarted.
* :class:`~hsavctl.sweep.dask_executor.DaskExecutor` (its own module, which imports this one):
  ``dask.distributed``, on a LocalCluster or an existing scheduler.
The sweep loop itself (resume bookkeeping, execution, summary.parquet and manifest.json) is
:func:`hsavctl.sweep.loop.run_sweep`.
"""

from __future__ import annotations

import contextlib
import logging
import os
import signal
import sys
import threading
import time
from collections import deque
from collections.abc import Iterable, Iterator
from typing import TYPE_CHECKING

from hsavctl import logs
from hsavctl.errors import HsavError
from hsavctl.sweep.tasks import PIN_THREADS, RunResult, RunTask, died, run_task

if TYPE_CHECKING:
    from multiprocessing.connection import Connection
    from multiprocessing.process import BaseProcess

_LOG = logs.get_logger("sweep")

__all__ = ["LocalExecutor", "SweepInterrupted", "SweepError", "close_executor"]

_STARTUP_FAILURES = 3  # a worker that dies this many times in a row before it is ready: give up


class SweepError(HsavError):
    """The sweep could not go on (its workers cannot start, the output folder is busy)."""


class SweepInterrupted(HsavError):
    """Ctrl-C: in-flight runs abandoned, finished ones kept (exit code 130)."""

    exit_code = 130


# ---------------------------------------------------------------- local processes


def _exit_text(code: int | None) -> str:
    if code is None:
        return "exit status unknown"
    if code < 0:
        try:
            return f"killed by signal {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


def _die_with_parent() -> None:
    """Ask Linux to send SIGTERM when the sweep process dies (even by SIGKILL): no orphan runs on."""
    if not sys.platform.startswith("linux"):
        return
    try:
        import ctypes

        ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGTERM))  # PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        pass


def _terminate(signum, frame):
    # SystemExit unwinds through runner.execute, which removes its .partial folder. The worker is
    # then leaving (:func:`_leaving`): a second SIGTERM is ignored.
    _leaving()
    raise SystemExit(128 + signum)


def _leaving() -> None:
    """The worker is exiting: a SIGTERM now (the parent's terminate, or the parent's end through
    PR_SET_PDEATHSIG) would only raise SystemExit inside the unwinding or an exit handler, which
    Python prints as a traceback and otherwise ignores. A worker that hangs while exiting is
    killed by the sweep (:meth:`LocalExecutor._stop`)."""
    signal.signal(signal.SIGTERM, signal.SIG_IGN)


def _worker_main(conn, parent_pid: int) -> None:
    os.environ.update(PIN_THREADS)
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the sweep process's to handle
    signal.signal(signal.SIGTERM, _terminate)
    try:
        _serve(conn, parent_pid)
    finally:
        _leaving()


def _serve(conn, parent_pid: int) -> None:
    """Run the tasks the sweep sends until it sends None or the pipe closes."""
    _die_with_parent()
    if os.getppid() != parent_pid:
        return
    import hsavctl.runner  # noqa: F401  -- import once; numba compiles (or loads its cache) on the first run

    conn.send(("ready", os.getpid()))
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        result = run_task(task)
        try:
            conn.send(("done", result))
        except (BrokenPipeError, OSError):
            return


@contextlib.contextmanager
def _worker_environment():
    """Pin threads in the environment the worker inherits, and start it with SIGINT ignored (so a
    Ctrl-C during its start-up does not print a traceback); both restored afterwards."""
    saved = {k: os.environ.get(k) for k in PIN_THREADS}
    os.environ.update(PIN_THREADS)
    main = threading.current_thread() is threading.main_thread()
    old = signal.signal(signal.SIGINT, signal.SIG_IGN) if main else None
    try:
        yield
    finally:
        if main:
            signal.signal(signal.SIGINT, old)
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


class _Slot:
    """One worker process, its pipe and the task it holds."""

    def __init__(self, number: int):
        self.number = number
        self.process: BaseProcess | None = None
        self.conn: Connection | None = None
        self.task: RunTask | None = None
        self.ready = False
        self.failures = 0  # deaths before becoming ready, in a row

    def start(self, ctx) -> None:
        parent_conn, child_conn = ctx.Pipe(duplex=True)
        process = ctx.Process(target=_worker_main, args=(child_conn, os.getpid()), daemon=True,
                              name=f"hsavctl-sweep-worker-{self.number}")
        with _worker_environment():
            process.start()
        child_conn.close()
        self.process, self.conn, self.task, self.ready = process, parent_conn, None, False

    def close(self) -> None:
        if self.conn is not None:
            self.conn.close()
        self.process = self.conn = None
        self.task, self.ready = None, False

    @property
    def live_process(self) -> BaseProcess:
        """The started worker process."""
        if self.process is None:
            raise RuntimeError(f"sweep worker {self.number} is not started")
        return self.process

    @property
    def live_conn(self) -> Connection:
        """The pipe to the started worker process."""
        if self.conn is None:
            raise RuntimeError(f"sweep worker {self.number} is not started")
        return self.conn


class LocalExecutor:
    """``workers`` processes on this machine (multiprocessing spawn context), each running many tasks
    (None: one per core; at most one per core: :func:`hsavctl.workers.worker_count`).

    With ``keep_alive``, the processes that finish a :meth:`map` stay up, idle, for the next one
    (a tune's generations: no new processes, imports and compiled-code loads per generation) until
    :meth:`close` (or the ``with`` block ends); otherwise each :meth:`map` starts and stops its own.
    """

    kind = "local"

    def __init__(self, workers: int | None = None, *, keep_alive: bool = False):
        from hsavctl.workers import worker_count

        self.workers = worker_count(workers)  # at most one per core; map() starts at most one per task
        self.keep_alive = keep_alive
        self._idle: list[_Slot] = []

    def __enter__(self) -> LocalExecutor:
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    @property
    def idle_pids(self) -> set[int]:
        """The process ids of the workers kept alive between maps (empty without ``keep_alive``).

        A map with few, fast tasks may finish before every started worker has taken one: the
        worker that took none is kept too, and is here."""
        return {s.process.pid for s in self._idle if s.process is not None and s.process.pid is not None}

    def close(self) -> None:
        """Stop the processes kept alive between maps (none without ``keep_alive``)."""
        idle, self._idle = self._idle, []
        self._stop(idle, abort=False)

    def _slots(self, ctx, wanted: int) -> list[_Slot]:
        """The live idle processes of earlier maps, topped up with new ones to ``wanted``."""
        slots = [s for s in self._idle if s.process is not None and s.process.is_alive()]
        self._stop([s for s in self._idle if s not in slots], abort=True)
        self._idle = []
        for number in range(len(slots), wanted):
            slot = _Slot(number)
            slot.start(ctx)
            slots.append(slot)
        return slots

    def map(self, tasks: Iterable[RunTask]) -> Iterator[RunResult]:
        """Run ``tasks``; yield each result as it completes (a dead worker's task as failed).

        Closing the generator early (or an exception, e.g. KeyboardInterrupt) terminates the workers:
        their in-flight runs are abandoned and leave no run directory.
        """
        import multiprocessing as mp
        from multiprocessing.connection import wait

        pending = deque(tasks)
        if not pending:
            return
        ctx = mp.get_context("spawn")
        slots: list[_Slot] = []
        abort = True
        try:
            slots = self._slots(ctx, min(self.workers, len(pending)))
            while pending or any(s.task is not None for s in slots):
                for slot in slots:
                    if slot.process is not None and slot.ready and slot.task is None and pending:
                        task = pending.popleft()
                        try:
                            slot.live_conn.send(task)
                        except (BrokenPipeError, OSError):  # died while idle: the task goes back
                            pending.appendleft(task)
                        else:
                            slot.task = task
                live = [s for s in slots if s.process is not None]
                if not live:
                    break
                wait([s.live_conn for s in live] + [s.live_process.sentinel for s in live], timeout=5.0)
                for slot in live:
                    dead = False
                    while True:  # messages first: a worker may send its result and then die
                        try:
                            if not slot.live_conn.poll():
                                break
                            kind, payload = slot.live_conn.recv()
                        except (EOFError, OSError):
                            dead = True
                            break
                        if kind == "ready":
                            slot.ready, slot.failures = True, 0
                        elif kind == "done":
                            slot.task = None
                            yield payload
                    if dead or not slot.live_process.is_alive():
                        slot.live_process.join(timeout=5.0)
                        code = slot.live_process.exitcode
                        lost = slot.task
                        if not slot.ready:
                            slot.failures += 1
                        failures = slot.failures
                        slot.close()
                        if lost is not None:
                            logs.event(_LOG, logging.WARNING, "sweep worker died (%s) holding run %s: recorded as "
                                       "failed, a new worker takes the remaining runs", _exit_text(code), lost.run_id,
                                       run_id=lost.run_id)
                            yield died(lost, _exit_text(code))
                        if failures >= _STARTUP_FAILURES:
                            raise SweepError(f"sweep workers die while starting ({_exit_text(code)}); "
                                             f"check that 'python -c \"import hsavctl.runner\"' works")
                        if pending:
                            slot.start(ctx)
            abort = False
        finally:
            if self.keep_alive and not abort:  # every task is done: the processes wait for the next map
                self._idle = [s for s in slots if s.process is not None]
            else:  # an early close or an error: the runs in flight are abandoned
                self._stop(slots, abort=abort)

    @staticmethod
    def _stop(slots: list[_Slot], *, abort: bool) -> None:
        procs = [s.process for s in slots if s.process is not None]
        for slot in slots:
            if slot.process is None:
                continue
            if abort:
                slot.process.terminate()  # SIGTERM: runner.execute removes its .partial folder
            else:
                with contextlib.suppress(OSError, ValueError):
                    slot.live_conn.send(None)
        deadline = time.monotonic() + 10.0
        for p in procs:
            p.join(timeout=max(0.1, deadline - time.monotonic()))
            if p.is_alive():
                p.kill()
                p.join(timeout=5.0)
        for slot in slots:
            slot.close()


def close_executor(executor) -> None:
    """Stop what an executor keeps between maps (a keep-alive :class:`LocalExecutor`'s idle
    processes); an executor that keeps nothing has no ``close``."""
    close = getattr(executor, "close", None)
    if close is not None:
        close()
