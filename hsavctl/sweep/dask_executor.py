"""The Dask executor of sweeps: an existing ``dask.distributed`` cluster or a LocalCluster (docs/sweeps.md)."""

from __future__ import annotations

import contextlib
from collections.abc import Iterable, Iterator

from hsavctl.sweep.executors import PIN_THREADS, InputError, RunResult, RunTask, SweepError, _died, run_task  # noqa: F401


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
    path on every machine (a shared filesystem)."""

    kind = "dask"

    def __init__(self, workers: int, scheduler: str | None = None):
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

    def map(self, tasks: Iterable[RunTask]) -> Iterator[RunResult]:
        import logging

        import dask
        from distributed import Client, LocalCluster, as_completed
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
            if self.scheduler is None:
                stack.enter_context(_quiet_logger("distributed"))
                cluster = stack.enter_context(LocalCluster(
                    n_workers=min(self.workers, len(tasks)), threads_per_worker=1, processes=True,
                    dashboard_address=None, silence_logs=logging.ERROR))
                client = stack.enter_context(Client(cluster))
            else:
                try:
                    client = stack.enter_context(Client(self.scheduler, timeout="30s"))
                except (OSError, TimeoutError) as exc:
                    raise SweepError(f"--scheduler {self.scheduler}: cannot connect: {exc}") from None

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
                    result = _died(task, "dask KilledWorker" + (f" on {where.address}" if where else "")
                                   + "; see that worker's log")
                except Exception as exc:
                    result = RunResult(task.index, task.run_id, "failed", f"{type(exc).__name__}: {exc}",
                                       None, 0.0)
                yield result
