"""Where a whole warm `hsavctl run` spends its time, phase by phase, in one process.

    python benchmarks/run_phases.py                                  # Fig. 1, with the recording
    python benchmarks/run_phases.py scenarios/fig1-altitude-step.yaml --no-recording

Runs `hsavctl run SCENARIO --out <temporary folder> -q [ARGS]` inside this interpreter (run it
twice first, or after any `hsavctl run`, so that numba's cache is warm) with a timer around the
functions the run passes: loading the scenario, numba loading its cached code, the trim, the
network fit, the rest of building the problem, the compiled core, the metrics, writing Parquet,
waiting for the recording helper and writing the rest of the run folder. Each phase's time leaves
out the phases timed inside it; the recording helper, a process of its own, reports its CPU time
apart. CPU time (this process, all threads) is the steadier figure on a shared machine; the wall
time waits for the CPU too when other processes run. Prints the CPU model and load average.
"""

from __future__ import annotations

import time

T0, C0 = time.perf_counter(), time.process_time()

import importlib  # noqa: E402
import os  # noqa: E402
import resource  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
from pathlib import Path  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
_TIMES: dict[str, list[float]] = {}
_STACK: list[list[float]] = []


def _timed(owner, name: str, label: str) -> None:
    """Replace ``owner.name`` by a wrapper adding its exclusive wall and CPU time to ``label``."""
    fn = getattr(owner, name)

    def wrapper(*args, **kwargs):
        t, c = time.perf_counter(), time.process_time()
        _STACK.append([0.0, 0.0])
        try:
            return fn(*args, **kwargs)
        finally:
            dt, dc = time.perf_counter() - t, time.process_time() - c
            inner = _STACK.pop()
            entry = _TIMES.setdefault(label, [0.0, 0.0, 0])
            entry[0] += dt - inner[0]
            entry[1] += dc - inner[1]
            entry[2] += 1
            if _STACK:
                _STACK[-1][0] += dt
                _STACK[-1][1] += dc

    setattr(owner, name, wrapper)


def main() -> None:
    args = sys.argv[1:] or [str(REPO / "scenarios/fig1-altitude-step.yaml")]
    import hsavctl.cli.main as cli

    rows = [("import the CLI", time.perf_counter() - T0, time.process_time() - C0, 1)]
    t, c = time.perf_counter(), time.process_time()
    for module in ("hsavctl.api", "hsavctl.runner", "hsavctl.sim.driver", "hsavctl.sim.metrics", "hsavctl.io.parquet",
                   "hsavctl.io.recording_worker", "hsavctl.config.loader"):
        importlib.import_module(module)
    rows.append(("import what the run uses (numba, pyarrow...)", time.perf_counter() - t, time.process_time() - c, 1))

    import numba.core.caching as numba_caching

    import hsavctl.config.loader as loader
    import hsavctl.io.parquet as parquet
    import hsavctl.io.recording_worker as recording_worker
    import hsavctl.io.run_folder as run_folder
    import hsavctl.sim.driver as driver
    import hsavctl.sim.metrics as metrics
    import hsavctl.vehicle.trim as trim

    _timed(loader, "load", "load the scenario (config/loader.py)")
    _timed(recording_worker.RecordingWriter, "__init__", "start the recording helper")
    _timed(numba_caching.Cache, "load_overload", "load the compiled code (numba's cache)")
    _timed(trim, "trim", "trim (vehicle/trim.py)")
    driver.trim = trim.trim
    _timed(driver, "build_networks", "network fit, or its cache (control/weights.py)")
    _timed(driver, "build_problem", "the rest of build_problem (sim/driver.py)")
    _timed(driver, "run_problem", "the simulation: compiled core (sim/integrators.py)")
    _timed(metrics, "compute_metrics", "metrics (sim/metrics.py)")
    _timed(parquet, "write_timeseries", "write timeseries.parquet (io/parquet.py)")
    _timed(recording_worker.RecordingWriter, "write", "wait for the recording helper")
    _timed(run_folder, "write_run_folder", "the other files and the rename (io/run_folder.py)")

    t_run, c_run = time.perf_counter(), time.process_time()
    with tempfile.TemporaryDirectory() as out:
        sys.argv = ["hsavctl", "run", *args, "--out", out, "-q"]
        try:
            cli.app()
        except SystemExit:
            pass
    total_t, total_c = time.perf_counter() - T0, time.process_time() - C0
    timed_t = sum(v[0] for v in _TIMES.values())
    timed_c = sum(v[1] for v in _TIMES.values())
    rows += [(k, *v) for k, v in _TIMES.items()]
    rows.append(("everything else (CLI, runner, logging, summary)", time.perf_counter() - t_run - timed_t,
                 time.process_time() - c_run - timed_c, 1))
    helper = resource.getrusage(resource.RUSAGE_CHILDREN)

    from hsavctl.provenance import cpu_model

    print(f"CPU: {cpu_model()}, {os.cpu_count()} cores; load average {os.getloadavg()[0]:.2f}")
    print(f"hsavctl run {' '.join(args)}\n")
    print("| phase | wall s | CPU s |\n|---|---:|---:|")
    for label, wall, cpu, _ in rows:
        print(f"| {label} | {wall:.3f} | {cpu:.3f} |")
    print(f"| **this process** | **{total_t:.3f}** | **{total_c:.3f}** |")
    print(f"| the recording helper process (CPU) | | {helper.ru_utime + helper.ru_stime:.3f} |")


if __name__ == "__main__":
    main()
