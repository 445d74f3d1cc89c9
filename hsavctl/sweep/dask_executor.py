"""The Dask executor of sweeps: an existing ``dask.distributed`` cluster or a LocalCluster (docs/sweeps.md)."""

from __future__ import annotations

import contextlib
from collections.abc import Iterable, Iterator

from hsavctl.errors import InputError
from hsavctl.sweep.executors import SweepError
from hsavctl.sweep.tasks import PIN_THREADS, RunResult, RunTask, died, run_task


@contextlib.contextmanager
def _quiet_logger(name: str):
    """The in-process LocalCluster scheduler logs every dead worker as an ERROR; the sweep records
    it as the run's reason instead."""
    import logging

    log = logging.getLogger(name)
    old = log.level
    log.setLevel(logging.CRITICAL)
    try:
        yield
    finally:
        log.setLevel(old)


class DaskExecutor:
    """``dask.distributed``: an existing cluster (``scheduler``) or a LocalCluster of ``workers``
    single-threaded processes. Workers write their run directories themselves; only the small
    :class:`RunResult` travels back. On a multi-machine cluster the output folder must be the same
    path on every machine (a shared filesystem).

    With ``keep_alive``, the client (and the LocalCluster with its worker processes, which keep
    their imported modules and loaded numba code) stays up after a :meth:`map` for the next one, as
    a tune's generations need; :meth:`close` (``close_executor``) shuts them down. Without it each
    map starts and stops its own."""

    kind = "dask"

    def __init__(self, workers: int, scheduler: str | None = None, *, keep_alive: bool = False):
        from hsavctl.workers import check_workers, worker_count

        check_workers(workers)
        if scheduler is None:  # a LocalCluster on this machine: at most one worker per core
            workers = worker_count(workers)
        try:
            import distributed  # noqa: F401
        except ImportError:
            raise InputError("--executor dask needs dask.distributed; install it with "
                             "pip install 'hsavctl[dask]'") from None
        self.workers = workers
        self.scheduler = scheduler
        self.keep_alive = keep_alive
        self._kept: contextlib.ExitStack | None = None  # the client (and cluster) kept between maps
        self._client = None

    def close(self) -> None:
        """Shut down the client and cluster kept between maps (nothing without ``keep_alive``)."""
        kept, self._kept, self._client = self._kept, None, None
        if kept is not None:
            kept.close()

    def _connect(self, stack: contextlib.ExitStack, n_workers: int):
        """A client: on the scheduler, or on a LocalCluster of ``n_workers`` this stack closes."""
        import logging

        from distributed import Client, LocalCluster

        if self.scheduler is None:
            stack.enter_context(_quiet_logger("distributed"))
            cluster = stack.enter_context(LocalCluster(
                n_workers=n_workers, threads_per_worker=1, processes=True,
                dashboard_address=None, silence_logs=logging.ERROR))
            return stack.enter_context(Client(cluster))
        try:
            return stack.enter_context(Client(self.scheduler, timeout="30s"))
        except (OSError, TimeoutError) as exc:
            raise SweepError(f"--scheduler {self.scheduler}: cannot connect: {exc}") from None

    def map(self, tasks: Iterable[RunTask]) -> Iterator[RunResult]:
        import dask
        from distributed import as_completed
        from distributed.scheduler import KilledWorker

        tasks = list(tasks)
        if not tasks:
            return
        environ = {**(dask.config.get("distributed.nanny.pre-spawn-environ", {}) or {}), **PIN_THREADS}
        settings = {"distributed.scheduler.allowed-failures": 0,  # a crash is the run's, not retried
                    # one task per worker thread at a time, so that a dying worker takes only its run
                    "distributed.scheduler.worker-saturation": 1.0,
                    "distributed.nanny.pre-spawn-environ": environ}
        futures: dict = {}
        with contextlib.ExitStack() as stack:
            stack.enter_context(dask.config.set(settings))
            if not self.keep_alive:
                client = self._connect(stack, min(self.workers, len(tasks)))
            else:
                if self._client is None:  # the first map starts what the later ones reuse
                    kept = contextlib.ExitStack()
                    try:
                        kept.enter_context(dask.config.set(settings))
                        self._client = self._connect(kept, self.workers)
                    except BaseException:
                        kept.close()
                        raise
                    self._kept = kept
                client = self._client

            @stack.callback
            def _cancel():  # runs first: abandon what is left before the client closes
                with contextlib.suppress(Exception):
                    client.cancel([f for f in futures if not f.done()], force=True)

            for task in tasks:
                futures[client.submit(run_task, task, pure=False)] = task
            for future in as_completed(list(futures)):
                task = futures[future]
                try:
                    result = future.result()
                except KilledWorker as exc:
                    where = getattr(exc, "last_worker", None)
                    result = died(task, "dask KilledWorker" + (f" on {where.address}" if where else "")
                                   + "; see that worker's log")
                except Exception as exc:  # noqa: BLE001 - any failure of a future is that run's failure, reported
                    result = RunResult(task.index, task.run_id, "failed", f"{type(exc).__name__}: {exc}",
                                       None, 0.0)
                yield result
