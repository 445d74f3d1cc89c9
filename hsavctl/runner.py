"""One run: from a :class:`~hsavctl.config.loader.LoadedScenario` to a :class:`~hsavctl.results.Run`
(:func:`simulate`), and from a Run to a complete run folder (:func:`write_run`, through
:mod:`hsavctl.io.run_folder`). :func:`execute` does both, as ``hsavctl run`` (through
:func:`hsavctl.api.run_to_folder`), the sweep workers and the falsification need.

``on_error`` says what an exception raised while simulating does: ``"raise"`` (the API's default)
lets it through; ``"record"`` (sweeps, tunes, falsification) makes it the outcome of a Run with
status ``failed``. A divergence, a step budget or a wall-time budget that runs out are outcomes of
the simulation in both modes, never exceptions.
"""

from __future__ import annotations

import dataclasses
import functools
import importlib
import logging
import time
import traceback
from collections.abc import Callable
from pathlib import Path
from typing import Any

from hsavctl import __version__, logs
from hsavctl.config.loader import LoadedScenario
from hsavctl.errors import LawError, TrimError
from hsavctl.io import run_folder as RF
from hsavctl.provenance import provenance
from hsavctl.results import OnError, Run, RunStatus


def simulate(loaded: LoadedScenario, *, on_error: OnError = "raise") -> Run:
    """Trim, simulate the closed loop and compute the metrics of one scenario. No files are written.

    A divergence gives status ``diverged`` and the columns up to that time; a budget that runs out
    (steps, wall time) or a step size below its floor gives ``failed`` with its reason. An exception
    (no trim, a bug) is raised with ``on_error="raise"``; with ``"record"`` it is the reason of a
    ``failed`` Run without columns, and run.log holds it.

    Raises:
        TrimError: no trim exists at the scenario's initial condition (``on_error="raise"``).
    """
    from hsavctl import compile_notice

    compile_notice.install()
    importlib.import_module("hsavctl.sim.driver")  # loaded before the clock starts: imports are not the run's time
    importlib.import_module("hsavctl.sim.metrics")
    t_start = time.perf_counter()
    c_start = compile_notice.compile_seconds()
    with logs.collect() as collected:
        run = _simulate(loaded, t_start, c_start, on_error)
    run.log = collected.lines
    return run


def _simulate(loaded: LoadedScenario, t_start: float, c_start: float, on_error: OnError) -> Run:
    """:func:`simulate`'s work; its facts (:func:`hsavctl.logs.fact`) are the run's run.log."""
    from hsavctl import compile_notice
    from hsavctl.sim.columns import COLUMNS
    from hsavctl.sim.driver import simulate_scenario
    from hsavctl.sim.metrics import compute_metrics

    scenario, vehicle = loaded.scenario, loaded.vehicle
    details: dict[str, Any] = {"scenario_name": scenario.name, **provenance(), "scenario_hash": loaded.hash,
               "created_utc": logs.utc_now()}
    for key, value in (("hsavctl_version", __version__), ("scenario_name", scenario.name),
                       ("scenario_hash", loaded.hash)):
        _fact(key, value)
    units = {k: v[0] for k, v in COLUMNS.items()}
    descriptions = {k: v[1] for k, v in COLUMNS.items()}
    try:
        result = simulate_scenario(scenario, vehicle)
    except LawError:  # a law that cannot fly (hsavctl/law.py): the input's fault, in either mode
        raise
    except Exception as exc:
        if on_error == "raise":
            raise
        reason = f"{type(exc).__name__}: {exc}"
        if isinstance(exc, TrimError):  # no trim at the initial condition: its reason says why
            _fact("trim_failed", str(exc), level=logging.ERROR)
        else:  # a bug or a numerical failure: its traceback goes to run.log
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
              timeseries: bool | None = None, recording_writer=None, decimate: int = 1,
              loaded: LoadedScenario | None = None) -> Path:
    """Write ``run`` into ``out_root/<run_id or scenario name>/`` and return that folder.

    ``loaded`` is the run's scenario as loaded, whose texts scenario.yaml and vehicle.yaml hold
    (:class:`~hsavctl.config.loader.LoadedScenario`); None: ``run.scenario`` and ``run.vehicle``.

    ``recording`` / ``timeseries`` override the scenario's ``outputs`` block when not None (a run
    without columns, a failed one, writes neither). ``recording_writer`` (a
    :class:`hsavctl.io.recording_worker.RecordingWriter`) writes the recording in a helper process
    that imported rerun while this one simulated; without it, or if it fails, it is written here
    (:func:`hsavctl.io.recording_worker.write_run_recording`).
    ``decimate`` > 1 keeps every ``decimate``-th sample (and the last) of what is written, and
    records the factor as ``timeseries_decimate`` in summary.json and the Parquet metadata; the
    metrics are the run's own, computed on every sample.
    """
    scenario = run.scenario
    rid = run_id or scenario.name
    final = Path(out_root) / rid
    want_ts = (scenario.outputs.timeseries if timeseries is None else timeseries) and bool(run.columns)
    want_rec = (scenario.outputs.recording if recording is None else recording) and bool(run.columns)
    if loaded is None:
        loaded = LoadedScenario(scenario, run.vehicle)
    scen_yaml = loaded.resolved_yaml
    meta = {**provenance(), "scenario_yaml": scen_yaml, "scenario_hash": run.details.get("scenario_hash", ""),
            "status": run.status.value, "reason": run.reason, "created_utc": run.details.get("created_utc", ""),
            "run_id": rid}
    series = run
    if decimate > 1 and (want_ts or want_rec):
        series = dataclasses.replace(run, columns=RF.decimate_columns(run.columns, decimate))
        meta[RF.DECIMATE_KEY] = str(decimate)
    writers = []
    if want_ts:
        from hsavctl.io.parquet import write_timeseries

        writers.append((RF.TIMESERIES, functools.partial(write_timeseries, columns=series.columns, units=run.units,
                                                         descriptions=run.descriptions, metadata=meta)))
    if want_rec:
        from hsavctl.io.recording_worker import write_run_recording

        writers.append((RF.RECORDING, functools.partial(
            write_run_recording, columns=series.columns, units=run.units, run_id=rid, scenario_yaml=scen_yaml,
            title=scenario.description or scenario.name, beside_timeseries=want_ts, writer=recording_writer)))
    summary = {"scenario_name": scenario.name, "run_id": rid, **run.summary}
    if series is not run:
        summary[RF.DECIMATE_KEY] = decimate
    summary = {k: summary[k] for k in _SUMMARY_ORDER if k in summary} | summary
    with logs.collect() as collected:
        _fact("run_id", rid)
    RF.write_run_folder(final, summary=summary, scenario_yaml=scen_yaml, vehicle_yaml=loaded.vehicle_yaml,
                        log=[*run.log, *collected.lines], writers=writers)
    run.path = final
    run.details["run_id"] = rid
    return final


_SUMMARY_ORDER = ("scenario_name", "run_id", "status", "reason", "hsavctl_version", "python_version", "numpy_version",
                  "numba_version", "llvmlite_version", "cpu_model", "scenario_hash", "created_utc",
                  "stop_time_s", "trim", "integrator", "network_fit_relative_rms", "metrics",
                  "metric_units")


def execute(loaded: LoadedScenario, *, out_root: Path, run_id: str | None = None,
            recording: bool | None = None, timeseries: bool | None = None, recording_writer=None,
            keep_series: Callable[[Run], bool] | None = None, decimate: int = 1,
            on_error: OnError = "raise") -> Run:
    """Simulate ``loaded`` and write its run folder ``out_root/<run_id or name>/``; return the Run,
    its ``path`` that folder. See :func:`simulate` and :func:`write_run`.

    What is at the folder's place is checked first (:func:`hsavctl.io.run_folder.check_replaceable`):
    a folder hsavctl did not write stops the run before it is simulated. A run that writes its
    recording has rerun imported meanwhile: by ``recording_writer``'s helper process
    (:class:`hsavctl.io.recording_worker.RecordingWriter`, started by ``hsavctl run`` before it
    loads the scenario), or else on a thread of this process (a sweep's worker). ``keep_series``,
    given the simulated run, says whether it writes its time series and recording at all (a
    sweep's ``outputs.timeseries``, :mod:`hsavctl.sweep.outputs`).

    Raises:
        RunFolderError: something hsavctl did not write is at the run folder's place.
        TrimError: with ``on_error="raise"``, no trim at the initial condition; nothing is written.
    """
    scenario = loaded.scenario
    rid = run_id or scenario.name
    RF.check_replaceable(Path(out_root) / rid)
    want_rec = scenario.outputs.recording if recording is None else recording
    if want_rec and recording_writer is None:
        from hsavctl.io.recording_worker import start_preload

        start_preload()
    with logs.run_id(rid):
        run = simulate(loaded, on_error=on_error)
        if keep_series is not None and not keep_series(run):
            recording = timeseries = False
        folder = write_run(run, out_root, run_id=run_id, recording=recording, timeseries=timeseries,
                           recording_writer=recording_writer, decimate=decimate, loaded=loaded)
        logs.event(_LOG, logging.INFO, "run %s: %s%s -> %s", rid, run.status.value,
                   f" ({run.reason})" if run.reason else "", folder, status=run.status.value, folder=str(folder))
    return run


def open_run(run_dir: Path) -> Run:
    """Read a complete run folder back into a :class:`~hsavctl.results.Run` (same columns, metrics,
    resolved scenario and vehicle as the Run that was written). Its scenario flies the folder's
    vehicle.yaml (:func:`hsavctl.config.loader.vehicle_of`) from any current folder.

    Raises:
        RunFolderError: not a run folder, or an incomplete or damaged one.
    """
    import yaml
    from pydantic import ValidationError

    from hsavctl.config.loader import Origin
    from hsavctl.config.schema import Scenario
    from hsavctl.errors import RunFolderError
    from hsavctl.io import run_folder_read as RR
    from hsavctl.results import metrics_from_json
    from hsavctl.vehicle.params import Vehicle

    summary = RR.read_summary(run_dir)
    RR.check_intact(run_dir, summary)
    try:
        scenario = Scenario.model_validate(yaml.safe_load(RR.read_text(run_dir, RF.SCENARIO) or ""))
        vehicle = Vehicle.model_validate(yaml.safe_load(RR.read_text(run_dir, RF.VEHICLE) or ""))
        status = RunStatus(str(summary.get("status")))
    except (yaml.YAMLError, ValidationError, ValueError) as exc:
        raise RunFolderError(f"{run_dir}: cannot read the run back ({str(exc).splitlines()[0]}); "
                             "was it written by another version of hsavctl?") from None
    scenario._origin = Origin(Path(run_dir).resolve(), scenario.vehicle, vehicle)
    columns: dict = {}
    units: dict = {}
    descriptions: dict = {}
    if RF.TIMESERIES in summary.get("files", []):
        from hsavctl.io.parquet import column_to_numpy

        table, units, descriptions = RR.read_columns(run_dir)
        columns = {name: column_to_numpy(table.column(name)) for name in table.column_names}
    details = {k: v for k, v in summary.items()
               if k not in ("status", "reason", "metrics", "metric_units", "trim", "files")}
    log = (RR.read_text(run_dir, RF.LOG) or "").splitlines()
    return Run(scenario=scenario, vehicle=vehicle, status=status, reason=str(summary.get("reason") or ""),
               metrics=metrics_from_json(summary.get("metrics")), trim=summary.get("trim") or {},
               columns=columns, units=units, descriptions=descriptions, details=details, log=log, path=run_dir)


__all__ = ["simulate", "write_run", "execute", "open_run"]
