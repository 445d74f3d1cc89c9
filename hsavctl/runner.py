"""One run, from a validated scenario to a complete run directory.

The directory is built under a temporary name beside its final place and renamed when every file
is written, ``summary.json`` last: a killed run never leaves a folder that looks complete, and a
re-run replaces the old folder only once the new one is whole.
"""

from __future__ import annotations

import datetime as _dt
import importlib
import json
import logging
import math
import os
import shutil
import threading
import time
import traceback
import uuid
from pathlib import Path

import numpy as np

from hsavctl import __version__
from hsavctl.config.loader import resolved_yaml, scenario_hash
from hsavctl.config.schema import Scenario
from hsavctl.vehicle.params import Vehicle

TIMESERIES = "timeseries.parquet"
RECORDING = "recording.rrd"
SUMMARY = "summary.json"
SCENARIO = "scenario.yaml"
VEHICLE = "vehicle.yaml"
LOG = "run.log"

EXIT_OK, EXIT_RUN_FAILED = 0, 1


def _json_safe(value):
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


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

def _logger(path: Path) -> logging.Logger:
    log = logging.getLogger(f"hsavctl.run.{uuid.uuid4().hex}")
    log.setLevel(logging.INFO)
    log.propagate = False
    handler = logging.FileHandler(path, encoding="utf-8")
    handler.setFormatter(logging.Formatter("%(asctime)s %(levelname)s %(message)s"))
    log.addHandler(handler)
    return log


def _close(log: logging.Logger) -> None:
    for h in list(log.handlers):
        h.close()
        log.removeHandler(h)


def run_dir_for(out_root: Path, scenario: Scenario, run_id: str | None = None) -> Path:
    return Path(out_root) / (run_id or scenario.name)


def execute(scenario: Scenario, vehicle: Vehicle, *, out_root: Path, run_id: str | None = None,
            recording: bool | None = None, timeseries: bool | None = None, recording_writer=None) -> dict:
    """Simulate ``scenario`` and write its run directory ``out_root/<run_id or name>/``.

    Returns the summary (also written as summary.json): status ``ok`` / ``diverged`` / ``failed``,
    the reason, metrics, trim, integrator statistics, version and scenario hash.
    ``recording`` / ``timeseries`` override the scenario's ``outputs`` block when not None.
    ``recording_writer`` (a :class:`hsavctl.io.recording_worker.RecordingWriter`) writes the
    recording in a helper process that imported rerun while this one simulated; without it, or
    if it fails, the recording is written here.
    """
    from hsavctl.sim.columns import COLUMNS
    from hsavctl.sim.driver import simulate_scenario
    from hsavctl.sim.metrics import compute_metrics

    t_start = time.perf_counter()
    rid = run_id or scenario.name
    final = run_dir_for(out_root, scenario, run_id)
    final.parent.mkdir(parents=True, exist_ok=True)
    work = final.parent / f".{final.name}.partial-{os.getpid()}-{uuid.uuid4().hex[:8]}"
    work.mkdir()
    want_ts = scenario.outputs.timeseries if timeseries is None else timeseries
    want_rec = scenario.outputs.recording if recording is None else recording
    scen_yaml = resolved_yaml(scenario)
    s_hash = scenario_hash(scenario)
    created = _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")
    log = _logger(work / LOG)
    preload = start_preload() if want_rec and recording_writer is None else None
    summary: dict = {
        "scenario_name": scenario.name, "run_id": rid, "status": "failed", "reason": "",
        "hsavctl_version": __version__, "scenario_hash": s_hash, "created_utc": created,
    }
    try:
        (work / SCENARIO).write_text(scen_yaml, encoding="utf-8")
        (work / VEHICLE).write_text(resolved_yaml(vehicle), encoding="utf-8")
        log.info("hsavctl %s run %s (scenario hash %s)", __version__, rid, s_hash)
        try:
            result = simulate_scenario(scenario, vehicle)
        except Exception as exc:  # a bug or a numerical failure: record it, keep the folder
            summary["reason"] = f"{type(exc).__name__}: {exc}"
            log.error("simulation failed: %s\n%s", exc, traceback.format_exc())
            result = None
        if result is not None:
            tr = result.trim
            log.info("trim: alpha_rad=%.9g throttle=%.9g elevator_rad=%.9g", tr.alpha_rad, tr.throttle,
                     tr.elevator_rad)
            log.info("integration: %d steps, %s, core wall time %.4f s", result.steps, result.info,
                     result.sim_wall_time_s)
            log.info("status %s %s (stopped at %.3f s)", result.status, result.reason, result.stop_time_s)
            summary["status"] = result.status
            summary["reason"] = result.reason
            summary["stop_time_s"] = result.stop_time_s
            summary["trim"] = tr.as_dict()
            summary["integrator"] = {"steps": result.steps, **{k: v for k, v in result.info.items()
                                                               if k != "network_fit_relative_rms"},
                                     "simulation_wall_time_s": result.sim_wall_time_s}
            if "network_fit_relative_rms" in result.info:
                summary["network_fit_relative_rms"] = result.info["network_fit_relative_rms"]
            meta = {"hsavctl_version": __version__, "scenario_yaml": scen_yaml, "scenario_hash": s_hash,
                    "status": result.status, "reason": result.reason, "created_utc": created,
                    "run_id": rid}
            if want_ts:
                from hsavctl.io.parquet import write_timeseries

                write_timeseries(work / TIMESERIES, result.columns, units={k: v[0] for k, v in COLUMNS.items()},
                                 descriptions={k: v[1] for k, v in COLUMNS.items()}, metadata=meta)
                log.info("wrote %s (%d rows)", TIMESERIES, len(result.columns["time_s"]))
            if want_rec:
                title = scenario.description or scenario.name
                done = False
                if recording_writer is not None:
                    cols_path = work / TIMESERIES
                    if not want_ts:
                        cols_path = work / ".columns.npz"
                        np.savez(cols_path, **result.columns)
                    done = recording_writer.write(columns_path=cols_path, out=work / RECORDING, run_id=rid,
                                                  scenario_yaml_path=work / SCENARIO, title=title)
                    if not want_ts:
                        cols_path.unlink(missing_ok=True)
                if not done:
                    if preload is not None:
                        preload.join()
                    from hsavctl.io.recording import write_recording

                    write_recording(work / RECORDING, result.columns, run_id=rid, scenario_yaml=scen_yaml,
                                    title=title)
                log.info("wrote %s", RECORDING)
            summary["metrics"] = compute_metrics(
                result.columns, elevator_saturated_s=result.elevator_saturated_s,
                throttle_saturated_s=result.throttle_saturated_s,
                wall_time_s=time.perf_counter() - t_start)
        summary["files"] = sorted(p.name for p in work.iterdir()) + [SUMMARY]
        _close(log)
        (work / SUMMARY).write_text(json.dumps(_json_safe(summary), indent=2) + "\n", encoding="utf-8")
        _replace_dir(work, final)
    except BaseException:
        _close(log)
        shutil.rmtree(work, ignore_errors=True)
        raise
    return summary


def _replace_dir(src: Path, dst: Path) -> None:
    """Move the finished ``src`` to ``dst``, replacing an older run there."""
    if dst.exists():
        trash = dst.parent / f".{dst.name}.old-{os.getpid()}-{uuid.uuid4().hex[:8]}"
        os.replace(dst, trash)
        os.replace(src, dst)
        shutil.rmtree(trash, ignore_errors=True)
    else:
        os.replace(src, dst)


def exit_code(summary: dict) -> int:
    return EXIT_OK if summary.get("status") == "ok" else EXIT_RUN_FAILED
