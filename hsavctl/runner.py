"""One run: from a validated scenario to a :class:`~hsavctl.results.Run` (:func:`simulate`), and from
a Run to a complete run folder (:func:`write_run`, through :mod:`hsavctl.io.run_folder`).
:func:`execute` does both, as ``hsavctl run`` and the sweep workers need.
"""

from __future__ import annotations

import dataclasses
import importlib
import logging
import threading
import time
import traceback
from collections.abc import Callable
from pathlib import Path

from hsavctl import __version__, logs
from hsavctl.config.loader import resolved_yaml, scenario_hash
from hsavctl.config.schema import Scenario
from hsavctl.errors import LawError, TrimError
from hsavctl.io import run_folder as RF
from hsavctl.io import run_folder_read as RR
from hsavctl.provenance import provenance
from hsavctl.results import Run, RunStatus
from hsavctl.vehicle.params import Vehicle

EXIT_OK, EXIT_RUN_FAILED = 0, 1


def _preload_recording() -> None:
    try:
        importlib.import_module("hsavctl.io.recording").preload()
    except Exception:  # the real import, later, reports any problem
        pass


_PRELOAD: threading.Thread | None = None


def start_preload() -> threading.Thread:
    """Start importing rerun (~0.3 s) on a thread, once per process: it overlaps with the work
    that releases the GIL (loading compiled code, the simulation core)."""
    global _PRELOAD
    if _PRELOAD is None:
        _PRELOAD = threading.Thread(target=_preload_recording, daemon=True)
        _PRELOAD.start()
    return _PRELOAD


def simulate(scenario: Scenario, vehicle: Vehicle) -> Run:
    """Trim, simulate the closed loop and compute the metrics of one scenario. No files are written.

    A numerical failure or a bug inside the simulation gives a Run with status ``failed`` and the
    error as its reason; a divergence gives ``diverged`` and the columns up to that time.

    Raises:
        TrimError: no trim exists at the scenario's initial condition (invalid input).
    """
    from hsavctl import compile_notice

    compile_notice.install()
    importlib.import_module("hsavctl.sim.driver")  # loaded before the clock starts: imports are not the run's time
    importlib.import_module("hsavctl.sim.metrics")
    t_start = time.perf_counter()
    c_start = compile_notice.compile_seconds()
    with logs.collect() as collected:
        run = _simulate(scenario, vehicle, t_start, c_start)
    run.log = collected.lines
    return run


def _simulate(scenario: Scenario, vehicle: Vehicle, t_start: float, c_start: float) -> Run:
    """:func:`simulate`'s work; its facts (:func:`hsavctl.logs.fact`) are the run's run.log."""
    from hsavctl import compile_notice
    from hsavctl.sim.columns import COLUMNS
    from hsavctl.sim.driver import simulate_scenario
    from hsavctl.sim.metrics import compute_metrics

    s_hash = scenario_hash(scenario, vehicle)
    details = {"scenario_name": scenario.name, **provenance(), "scenario_hash": s_hash,
               "created_utc": RF.utc_now()}
    for key, value in (("hsavctl_version", __version__), ("scenario_name", scenario.name), ("scenario_hash", s_hash)):
        _fact(key, value)
    units = {k: v[0] for k, v in COLUMNS.items()}
    descriptions = {k: v[1] for k, v in COLUMNS.items()}
    try:
        result = simulate_scenario(scenario, vehicle)
    except (TrimError, LawError):  # no trim, or a law that cannot fly: the input's fault
        raise
    except Exception as exc:  # a bug or a numerical failure: record it as the run's outcome
        reason = f"{type(exc).__name__}: {exc}"
        _fact("simulation_failed", reason, level=logging.ERROR,
              trailer=traceback.format_exc().rstrip().splitlines())
        return Run(scenario=scenario, vehicle=vehicle, status=RunStatus.FAILED, reason=reason, metrics={},
                   trim={}, columns={}, units=units, descriptions=descriptions, details=details)
    units.update((k, v[0]) for k, v in result.law_columns.items())
    descriptions.update((k, v[1]) for k, v in result.law_columns.items())
    trim = result.trim.as_dict()
    integrator = {"steps": result.steps, **{k: v for k, v in result.info.items() if k != "network_fit_relative_rms"},
                  "simulation_wall_time_s": result.sim_wall_time_s}
    integrator = {k: (v.item() if hasattr(v, "item") else v) for k, v in integrator.items()}
    details.update(stop_time_s=float(result.stop_time_s), integrator=integrator)
    if "network_fit_relative_rms" in result.info:
        details["network_fit_relative_rms"] = result.info["network_fit_relative_rms"]
    for key in ("alpha_rad", "throttle", "elevator_rad"):
        _fact(f"trim.{key}", trim[key])
    for key, value in integrator.items():
        _fact(f"integrator.{key}", value)
    _fact("status", result.status, level=logging.INFO if result.status == "ok" else logging.WARNING)
    _fact("reason", result.reason or "-")
    _fact("stop_time_s", result.stop_time_s)
    compile_s = compile_notice.compile_seconds() - c_start
    details["compile_time_s"] = compile_s
    _fact("compile_time_s", compile_s)
    metrics = compute_metrics(result.columns, elevator_saturated_s=result.elevator_saturated_s,
                              throttle_saturated_s=result.throttle_saturated_s,
                              wall_time_s=time.perf_counter() - t_start - compile_s)
    metrics = {k: float(v) for k, v in metrics.items()}
    return Run(scenario=scenario, vehicle=vehicle, status=RunStatus(result.status), reason=result.reason,
               metrics=metrics, trim=trim, columns=result.columns, units=units, descriptions=descriptions,
               details=details)


_LOG = logs.get_logger("run")


def _fact(key: str, value, *, level: int = logging.INFO, trailer=()) -> None:
    logs.fact(_LOG, level, key, value, trailer=trailer)


def write_run(run: Run, out_root: Path, *, run_id: str | None = None, recording: bool | None = None,
              timeseries: bool | None = None, recording_writer=None, decimate: int = 1) -> Path:
    """Write ``run`` into ``out_root/<run_id or scenario name>/`` and return that folder.

    ``recording`` / ``timeseries`` override the scenario's ``outputs`` block when not None (a run
    without columns, a failed one, writes neither). ``recording_writer`` (a
    :class:`hsavctl.io.recording_worker.RecordingWriter`) writes the recording in a helper process
    that imported rerun while this one simulated; without it, or if it fails, it is written here.
    ``decimate`` > 1 keeps every ``decimate``-th sample (and the last) of what is written, and
    records the factor as ``timeseries_decimate`` in summary.json and the Parquet metadata; the
    metrics are the run's own, computed on every sample.
    """
    scenario = run.scenario
    rid = run_id or scenario.name
    final = Path(out_root) / rid
    want_ts = (scenario.outputs.timeseries if timeseries is None else timeseries) and bool(run.columns)
    want_rec = (scenario.outputs.recording if recording is None else recording) and bool(run.columns)
    scen_yaml = resolved_yaml(saved_scenario(scenario))
    meta = {**provenance(), "scenario_yaml": scen_yaml, "scenario_hash": run.details.get("scenario_hash", ""),
            "status": run.status.value, "reason": run.reason, "created_utc": run.details.get("created_utc", ""),
            "run_id": rid}
    series = run
    if decimate > 1 and (want_ts or want_rec):
        from hsavctl.sweep.outputs import DECIMATE_KEY, decimate_columns

        series = dataclasses.replace(run, columns=decimate_columns(run.columns, decimate))
        meta[DECIMATE_KEY] = str(decimate)
    writers = []
    if want_ts:
        def _timeseries(work: Path) -> None:
            from hsavctl.io.parquet import write_timeseries

            write_timeseries(work / RF.TIMESERIES, series.columns, units=run.units, descriptions=run.descriptions,
                             metadata=meta)
        writers.append((RF.TIMESERIES, _timeseries))
    if want_rec:
        writers.append((RF.RECORDING, lambda work: _recording(series, work, rid, scen_yaml, want_ts, recording_writer)))
    summary = {"scenario_name": scenario.name, "run_id": rid, **run.summary}
    if series is not run:
        summary[DECIMATE_KEY] = decimate
    summary = {k: summary[k] for k in _SUMMARY_ORDER if k in summary} | summary
    with logs.collect() as collected:
        _fact("run_id", rid)
    RF.write_run_folder(final, summary=summary, scenario_yaml=scen_yaml, vehicle_yaml=resolved_yaml(run.vehicle),
                        log=[*run.log, *collected.lines], writers=writers)
    run.path = final
    run.details["run_id"] = rid
    return final


def saved_scenario(scenario: Scenario) -> Scenario:
    """The scenario as scenario.yaml saves it: a vehicle given by a path is the run folder's own
    vehicle.yaml (found beside scenario.yaml wherever it is run from); a vehicle name stays."""
    from hsavctl.config.vehicles import looks_like_path

    if looks_like_path(scenario.vehicle):
        return scenario.model_copy(update={"vehicle": RF.VEHICLE})
    return scenario


_SUMMARY_ORDER = ("scenario_name", "run_id", "status", "reason", "hsavctl_version", "python_version", "numpy_version",
                  "numba_version", "llvmlite_version", "cpu_model", "scenario_hash", "created_utc",
                  "stop_time_s", "trim", "integrator", "network_fit_relative_rms", "metrics",
                  "metric_units")


def _recording(run: Run, work: Path, rid: str, scen_yaml: str, have_ts: bool, writer) -> None:
    import numpy as np

    title = run.scenario.description or run.scenario.name
    if writer is not None:
        cols_path = work / RF.TIMESERIES
        if not have_ts:
            cols_path = work / ".columns.npz"
            np.savez(cols_path, **run.columns)
        done = writer.write(columns_path=cols_path, out=work / RF.RECORDING, run_id=rid,
                            scenario_yaml_path=work / RF.SCENARIO, title=title)
        if not have_ts:
            cols_path.unlink(missing_ok=True)
        if done:
            return
    if _PRELOAD is not None:
        _PRELOAD.join()
    from hsavctl.io.recording import write_recording

    write_recording(work / RF.RECORDING, run.columns, run_id=rid, scenario_yaml=scen_yaml, title=title)


def execute(scenario: Scenario, vehicle: Vehicle, *, out_root: Path, run_id: str | None = None,
            recording: bool | None = None, timeseries: bool | None = None, recording_writer=None,
            keep_series: Callable[[Run], bool] | None = None, decimate: int = 1) -> dict:
    """Simulate ``scenario`` and write its run folder ``out_root/<run_id or name>/``; return the
    summary (also written as summary.json). See :func:`simulate` and :func:`write_run`.

    ``keep_series``, given the simulated run, says whether it writes its time series and recording
    at all (a sweep's ``outputs.timeseries``, :mod:`hsavctl.sweep.outputs`)."""
    want_rec = scenario.outputs.recording if recording is None else recording
    if want_rec and recording_writer is None:
        start_preload()
    with logs.run_id(run_id or scenario.name):
        try:
            run = simulate(scenario, vehicle)
        except TrimError as exc:  # checked before a CLI run; inside a sweep it is the run's failure
            with logs.collect() as collected:
                _fact("trim_failed", str(exc), level=logging.ERROR)
            run = Run(scenario=scenario, vehicle=vehicle, status=RunStatus.FAILED, reason=f"TrimError: {exc}",
                      metrics={}, trim={}, columns={}, units={},
                      details={"scenario_name": scenario.name, **provenance(),
                               "scenario_hash": scenario_hash(scenario, vehicle), "created_utc": RF.utc_now()},
                      log=collected.lines)
        if keep_series is not None and not keep_series(run):
            recording = timeseries = False
        folder = write_run(run, out_root, run_id=run_id, recording=recording, timeseries=timeseries,
                           recording_writer=recording_writer, decimate=decimate)
        logs.event(_LOG, logging.INFO, "run %s: %s%s -> %s", run_id or scenario.name, run.status.value,
                   f" ({run.reason})" if run.reason else "", folder, status=run.status.value, folder=str(folder))
    return RR.read_summary(folder)


def exit_code(summary: dict) -> int:
    return EXIT_OK if summary.get("status") == "ok" else EXIT_RUN_FAILED


__all__ = ["simulate", "write_run", "execute", "exit_code", "start_preload", "EXIT_OK", "EXIT_RUN_FAILED"]
