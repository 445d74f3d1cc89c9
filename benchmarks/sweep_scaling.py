"""Wall time of a Monte-Carlo sweep of Fig. 1 (60 s runs) on 1 and 2 workers.

    python benchmarks/sweep_scaling.py                    # 200 runs on 1 and on 2 workers
    python benchmarks/sweep_scaling.py --runs 20 --workers 1,2,4
    python benchmarks/sweep_scaling.py --recording        # also write recording.rrd
    python benchmarks/sweep_scaling.py --timeseries all   # every run keeps its time series

Runs the real ``hsavctl sweep`` (process start, spawn of the workers and all) into a temporary
folder, once per worker count, and prints per count: the wall time, the speed-up over the first
count, and the per-run cost split into

* simulation: the integrator's ``simulation_wall_time_s`` (summary.json ``integrator``);
* in-run overhead: the run's ``wall_time_s`` metric minus the simulation (trim, network fit,
  metrics, writing Parquet / the recording);
* sweep overhead: ``wall x workers / runs`` minus the run's ``wall_time_s`` (CLI start, expansion,
  worker start and first-run numba cache load, dispatch, summary.parquet);

and the bytes the sweep folder's files hold (``outputs.timeseries``: ``failed`` by default).

The numba cache should be warm (run any scenario once first); the machine should be otherwise idle.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
BASE = REPO / "scenarios" / "fig1-altitude-step.yaml"

SWEEP = """\
name: scaling
base: {base}
method: monte-carlo
samples: {runs}
seed: 20101
overrides: [{overrides}]
outputs: {{timeseries: {timeseries}}}
parameters:
  uncertainty.mass: {{uniform: [-0.05, 0.05]}}
  uncertainty.c_l: {{uniform: [-0.05, 0.05]}}
"""


def run_once(folder: Path, sweep_file: Path, workers: int) -> dict:
    out = folder / f"w{workers}"
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "hsavctl", "sweep", str(sweep_file), "--out", str(out),
                           "--workers", str(workers), "--quiet"], capture_output=True, text=True)
    wall_s = time.perf_counter() - t0
    if proc.returncode not in (0, 1):
        sys.exit(f"hsavctl sweep failed ({proc.returncode}):\n{proc.stderr}")
    sim, run_wall = [], []
    for summary_file in (out / "scaling" / "runs").glob("*/summary.json"):
        s = json.loads(summary_file.read_text())
        sim.append(s["integrator"]["simulation_wall_time_s"])
        run_wall.append(s["metrics"]["wall_time_s"])
    n = len(sim)
    written = sum(p.stat().st_size for p in (out / "scaling").rglob("*") if p.is_file())
    per_run_s = wall_s * workers / n
    return {"workers": workers, "runs": n, "wall_s": wall_s, "per_run_s": per_run_s, "bytes": written,
            "simulation_s": statistics.fmean(sim), "run_wall_s": statistics.fmean(run_wall),
            "in_run_overhead_s": statistics.fmean(run_wall) - statistics.fmean(sim),
            "sweep_overhead_s": per_run_s - statistics.fmean(run_wall),
            "overhead_s": per_run_s - statistics.fmean(sim)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=200, help="Monte-Carlo samples (default 200)")
    ap.add_argument("--workers", default="1,2", help="comma-separated worker counts (default 1,2)")
    ap.add_argument("--recording", action="store_true", help="write recording.rrd in every run")
    ap.add_argument("--timeseries", default="failed", choices=("all", "failed", "none"),
                    help="the sweep's outputs.timeseries (default failed)")
    args = ap.parse_args()
    counts = [int(w) for w in args.workers.split(",")]
    overrides = "" if args.recording else "outputs.recording=false"
    with tempfile.TemporaryDirectory(prefix="hsavctl-scaling-") as tmp:
        folder = Path(tmp)
        sweep_file = folder / "scaling.yaml"
        sweep_file.write_text(SWEEP.format(base=BASE, runs=args.runs, overrides=overrides,
                                            timeseries=args.timeseries))
        results = [run_once(folder, sweep_file, w) for w in counts]
    first = results[0]
    print(f"{args.runs}-run Monte-Carlo of Fig. 1 (60 s), recording {'on' if args.recording else 'off'}, "
          f"time series of {args.timeseries} runs")
    print(f"{'workers':>7} {'wall s':>8} {'speed-up':>8} {'s/run':>7} {'sim s':>7} {'in-run':>7} "
          f"{'sweep':>7} {'overhead':>8} {'MB':>8}")
    for r in results:
        print(f"{r['workers']:>7} {r['wall_s']:>8.1f} {first['wall_s'] / r['wall_s']:>8.2f} "
              f"{r['per_run_s']:>7.3f} {r['simulation_s']:>7.3f} {r['in_run_overhead_s']:>7.3f} "
              f"{r['sweep_overhead_s']:>7.3f} {r['overhead_s']:>8.3f} {r['bytes'] / 1e6:>8.2f}")
    print("s/run = wall x workers / runs; overhead = s/run - sim s = in-run (trim, network fit, metrics, "
          "Parquet) + sweep (start-up, dispatch, summary)")


if __name__ == "__main__":
    main()
