"""The task one sweep worker does, whichever executor runs it (hsavctl/sweep/executors.py,
hsavctl/sweep/dask_executor.py): :func:`run_task` runs one :class:`RunTask` with
:func:`hsavctl.runner.execute` (the worker writes its own run directory) and returns a small
:class:`RunResult`."""

from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path

from hsavctl.errors import OutputError
from hsavctl.sweep.outputs import OutputPolicy

__all__ = ["PIN_THREADS", "CRASH_HOOK", "UNWRITABLE", "RunTask", "RunResult", "run_task", "died"]

PIN_THREADS = {"OMP_NUM_THREADS": "1", "OPENBLAS_NUM_THREADS": "1", "MKL_NUM_THREADS": "1",
               "NUMBA_NUM_THREADS": "1"}
"""Set in every worker's environment before it imports numpy or numba: one process per core,
not one process times N library threads per core."""

CRASH_HOOK = "HSAVCTL_TEST_CRASH_RUN"
"""Test hook: a worker that is handed the run of this index exits at once with os._exit(9)."""

UNWRITABLE = "unwritable"
"""The status of a task whose run folder could not be written: it stops the sweep."""



@dataclass(frozen=True)
class RunTask:
    index: int
    run_id: str
    scenario: dict
    """The resolved scenario, ``Scenario.model_dump(mode="json")``: plain data travels to any
    worker (and any pickler) alike; the worker validates it again and checks its hash."""
    vehicle: dict
    """The vehicle, ``Vehicle.model_dump(mode="json")``."""
    runs_dir: str
    """Absolute folder receiving ``<run_id>/``."""
    recording: bool | None = None
    """False: no recording.rrd whatever the scenario says; None: as the scenario's outputs say."""
    outputs: OutputPolicy | None = None
    """Which runs keep their time series, decimated how (the sweep's ``outputs``); None: every run, whole."""


@dataclass(frozen=True)
class RunResult:
    index: int
    run_id: str
    status: str
    reason: str
    summary: dict | None
    """The run's summary (what summary.json holds); None when no run directory was written."""
    wall_s: float
    """Wall time of the task in the worker [s]."""
    worker: str = ""


def run_task(task: RunTask) -> RunResult:
    """Run one task in this process; the run directory is written by the worker itself."""
    if os.environ.get(CRASH_HOOK) == str(task.index):
        os._exit(9)
    from hsavctl.config.loader import LoadedScenario
    from hsavctl.config.schema import Scenario
    from hsavctl.io.run_folder_read import read_summary
    from hsavctl.runner import execute
    from hsavctl.vehicle.params import Vehicle

    t0 = time.perf_counter()
    where = f"{os.uname().nodename}:{os.getpid()}" if hasattr(os, "uname") else str(os.getpid())
    try:
        loaded = LoadedScenario(Scenario.model_validate(task.scenario), Vehicle.model_validate(task.vehicle))
        if loaded.hash != task.run_id:
            raise RuntimeError(f"the scenario reached the worker with hash {loaded.hash}, "
                               f"not {task.run_id}; is the worker's hsavctl the same version?")
        policy = task.outputs
        keep = None if policy is None else (lambda run: policy.keeps(run.status.value, run.metrics))
        run = execute(loaded, out_root=Path(task.runs_dir), run_id=task.run_id, recording=task.recording,
                      keep_series=keep, decimate=policy.decimate if policy else 1, on_error="record")
        if run.path is None:  # execute returns a Run with the folder it wrote as its path
            raise RuntimeError(f"run {task.run_id}: execute wrote no run folder")
        summary = read_summary(run.path)
    except OutputError as exc:  # the folder cannot be written (a full disk): the sweep stops, not the run fails
        return RunResult(task.index, task.run_id, UNWRITABLE, str(exc), None, time.perf_counter() - t0, where)
    except Exception as exc:  # noqa: BLE001 - a bug: the worker reports any failure to the sweep, no run directory
        return RunResult(task.index, task.run_id, "failed", f"{type(exc).__name__}: {exc}", None,
                         time.perf_counter() - t0, where)
    return RunResult(task.index, task.run_id, summary["status"], summary.get("reason") or "", summary,
                     time.perf_counter() - t0, where)


def died(task: RunTask, how: str) -> RunResult:
    """The result of a task whose worker process died holding it (no run directory)."""
    return RunResult(task.index, task.run_id, "failed", f"the worker process died while running it ({how})",
                     None, 0.0)
