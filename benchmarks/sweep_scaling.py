"""Wall time of a Monte-Carlo sweep of the robustness study's vehicles (fig1-tuned, 60 s runs) on
1 and 2 workers, per ``simulation.accuracy``.

    python benchmarks/sweep_scaling.py                    # 1000 runs, batch and reference, 1 and 2 workers
    python benchmarks/sweep_scaling.py --runs 200 --accuracy batch --workers 2
    python benchmarks/sweep_scaling.py --against /tmp/main-cbee148 --accuracy reference
    python benchmarks/sweep_scaling.py --recording        # also write recording.rrd
    python benchmarks/sweep_scaling.py --timeseries all   # every run keeps its time series

The vehicles are those of scenarios/sweeps/robustness-fig1-tuned.yaml (mass, I_yy, C_L, C_D,
C_M_alpha, c_e within +-10 %, density +-15 %, uniform), as many as ``--runs``. Runs the real
``hsavctl sweep`` (process start, spawn of the workers and all) into a temporary folder, once per
accuracy and worker count (with ``--against DIR``, also the hsavctl of that source tree, e.g. an
exported older commit, interleaved: each configuration runs with this tree, then with that one),
and prints per configuration: the wall time, the efficiency (summed integrator time over wall x
workers), the median steps and right-hand-side evaluations per run, and the per-run cost split into

* simulation: the integrator's ``simulation_wall_time_s`` (summary.json ``integrator``);
* in-run overhead: the run's ``wall_time_s`` metric (from the start of the run to its metrics)
  minus the simulation: trim, network fit, problem build, the core's thread, naming the columns,
  and a worker's first-run loads (numba cache, network fits), averaged over the runs;
* sweep overhead: ``wall x workers / runs`` minus the run's ``wall_time_s``: the worker's
  validation of the task, the metrics and the writing of the run folder, CLI start, expansion,
  worker start, dispatch, summary.parquet;

and the bytes the sweep folder's files hold (``outputs.timeseries``: ``failed`` by default).
``--parts N`` also times, in this process, N runs of the same vehicles through the worker's own
function (``run_task``) and splits the in-run overhead by part: scenario validation and hash,
trim and problem build, the core, metrics, writing the run folder, reading its summary back.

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
BASE = REPO / "scenarios" / "fig1-tuned.yaml"

SWEEP = """\
name: scaling
base: {base}
method: monte-carlo
samples: {runs}
seed: 2000
overrides: [{overrides}]
outputs: {{timeseries: {timeseries}}}
parameters:
  uncertainty.mass: {{uniform: [-0.1, 0.1]}}
  uncertainty.pitch_inertia: {{uniform: [-0.1, 0.1]}}
  uncertainty.c_l: {{uniform: [-0.1, 0.1]}}
  uncertainty.c_d: {{uniform: [-0.1, 0.1]}}
  uncertainty.c_m_alpha: {{uniform: [-0.1, 0.1]}}
  uncertainty.c_e: {{uniform: [-0.1, 0.1]}}
  uncertainty.density: {{uniform: [-0.15, 0.15]}}
criteria:
  altitude_final_error_ft: {{max: 20}}
  altitude_overshoot_pct: {{max: 5}}
  elevator_max_abs_after_1s_deg: {{max: 5}}
  velocity_max_abs_error_ft_s: {{max: 25}}
"""


def run_once(folder: Path, sweep_file: Path, workers: int, source: Path | None = None) -> dict:
    out = folder / f"w{workers}-{sweep_file.stem}-{'this' if source is None else 'other'}"
    env = None
    if source is not None:  # the other tree's hsavctl, first on the path
        import os

        env = {**os.environ, "PYTHONPATH": str(source)}
    t0 = time.perf_counter()
    proc = subprocess.run([sys.executable, "-m", "hsavctl", "sweep", str(sweep_file), "--out", str(out),
                           "--workers", str(workers), "--quiet"], capture_output=True, text=True, env=env)
    wall_s = time.perf_counter() - t0
    if proc.returncode not in (0, 1):
        sys.exit(f"hsavctl sweep failed ({proc.returncode}):\n{proc.stderr}")
    sim, run_wall, steps, nfev = [], [], [], []
    for summary_file in (out / "scaling" / "runs").glob("*/summary.json"):
        s = json.loads(summary_file.read_text())
        sim.append(s["integrator"]["simulation_wall_time_s"])
        run_wall.append(s["metrics"]["wall_time_s"])
        steps.append(s["integrator"]["steps"])
        nfev.append(s["integrator"].get("rhs_evaluations", 0))
    n = len(sim)
    written = sum(p.stat().st_size for p in (out / "scaling").rglob("*") if p.is_file())
    per_run_s = wall_s * workers / n
    return {"workers": workers, "runs": n, "wall_s": wall_s, "per_run_s": per_run_s, "bytes": written,
            "efficiency": sum(sim) / (wall_s * workers), "steps": statistics.median(steps),
            "nfev": statistics.median(nfev),
            "simulation_s": statistics.fmean(sim), "run_wall_s": statistics.fmean(run_wall),
            "in_run_overhead_s": statistics.fmean(run_wall) - statistics.fmean(sim),
            "sweep_overhead_s": per_run_s - statistics.fmean(run_wall),
            "overhead_s": per_run_s - statistics.fmean(sim)}


def parts(runs: int, accuracy: str) -> dict[str, float]:
    """Seconds per run of each part of a sweep worker's run (``run_task``), timed in this process."""
    import tempfile as tf

    from hsavctl import runner
    from hsavctl.io import run_folder_read
    from hsavctl.sim import driver, metrics
    from hsavctl.sweep import tasks as sweep_tasks
    from hsavctl.sweep.expand import load_sweep
    from hsavctl.sweep.outputs import policy_of

    spent: dict[str, float] = {}

    def timed(module, name: str, part: str) -> None:
        fn = getattr(module, name)

        def wrapper(*a, **k):
            t0 = time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                spent[part] = spent.get(part, 0.0) + time.perf_counter() - t0
        setattr(module, name, wrapper)

    with tf.TemporaryDirectory(prefix="hsavctl-parts-") as tmp:
        sweep_file = Path(tmp) / "parts.yaml"
        sweep_file.write_text(SWEEP.format(base=BASE, runs=runs + 2, overrides=f"simulation.accuracy={accuracy}",
                                           timeseries="failed"))
        plan = load_sweep(sweep_file)
        policy = policy_of(plan.sweep)
        tasks = [sweep_tasks.RunTask(r.index, r.run_id, r.scenario.model_dump(mode="json"),
                                   plan.vehicles[r.scenario.vehicle].model_dump(mode="json"), tmp, False, policy)
                 for r in plan.runs]
        for task in tasks[:2]:  # warm: numba cache, imports
            sweep_tasks.run_task(task)
        timed(driver, "build_problem", "trim, fit, build")
        timed(driver, "run_problem", "core (thread)")
        timed(metrics, "compute_metrics", "metrics")
        timed(runner, "write_run", "write run folder")
        timed(runner, "resolved_yaml", "(of which scenario and vehicle YAML)")
        timed(run_folder_read, "read_summary", "read summary back")
        sim = 0.0
        t0 = time.perf_counter()
        for task in tasks[2:]:
            sim += sweep_tasks.run_task(task).summary["integrator"]["simulation_wall_time_s"]
        total = time.perf_counter() - t0
    out = {"run_task total": total / runs, "integrator": sim / runs,
           "core thread beyond integrator": spent.get("core (thread)", 0.0) / runs - sim / runs}
    out.update({k: v / runs for k, v in spent.items() if k != "core (thread)"})
    out["rest (validation, hash, log, names)"] = out["run_task total"] - sum(
        v for k, v in out.items() if k != "run_task total" and not k.startswith("("))
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000, help="Monte-Carlo samples (default 1000)")
    ap.add_argument("--workers", default="1,2", help="comma-separated worker counts (default 1,2)")
    ap.add_argument("--accuracy", default="batch,reference", help="comma-separated simulation.accuracy values")
    ap.add_argument("--against", type=Path, default=None,
                    help="another hsavctl source tree (e.g. git archive of main) run interleaved, reference only")
    ap.add_argument("--parts", type=int, default=0, help="also split the in-run overhead over N in-process runs")
    ap.add_argument("--recording", action="store_true", help="write recording.rrd in every run")
    ap.add_argument("--timeseries", default="failed", choices=("all", "failed", "none"),
                    help="the sweep's outputs.timeseries (default failed)")
    args = ap.parse_args()
    counts = [int(w) for w in args.workers.split(",")]
    accuracies = args.accuracy.split(",")
    results = []
    with tempfile.TemporaryDirectory(prefix="hsavctl-scaling-") as tmp:
        folder = Path(tmp)
        for accuracy in accuracies:
            overrides = ", ".join(([] if args.recording else ["outputs.recording=false"])
                                  + ([f"simulation.accuracy={accuracy}"] if accuracy != "reference" else []))
            sweep_file = folder / f"{accuracy}.yaml"
            sweep_file.write_text(SWEEP.format(base=BASE, runs=args.runs, overrides=overrides,
                                                timeseries=args.timeseries))
            for w in counts:
                results.append({"tree": "this", "accuracy": accuracy, **run_once(folder, sweep_file, w)})
                if args.against is not None and accuracy == "reference":
                    results.append({"tree": "other", "accuracy": accuracy,
                                    **run_once(folder, sweep_file, w, args.against)})
    print(f"{args.runs}-run Monte-Carlo of fig1-tuned on the robustness study's vehicles (60 s), recording "
          f"{'on' if args.recording else 'off'}, time series of {args.timeseries} runs")
    print(f"{'tree':>5} {'accuracy':>9} {'workers':>7} {'wall s':>7} {'effic.':>6} {'steps':>6} {'evals':>6} "
          f"{'s/run':>6} {'sim s':>6} {'in-run':>6} {'sweep':>6} {'MB':>7}")
    for r in results:
        print(f"{r['tree']:>5} {r['accuracy']:>9} {r['workers']:>7} {r['wall_s']:>7.1f} {r['efficiency']:>6.2f} "
              f"{r['steps']:>6.0f} {r['nfev']:>6.0f} {r['per_run_s']:>6.3f} {r['simulation_s']:>6.3f} "
              f"{r['in_run_overhead_s']:>6.3f} {r['sweep_overhead_s']:>6.3f} {r['bytes'] / 1e6:>7.2f}")
    print("efficiency = summed integrator time / (wall x workers); s/run = wall x workers / runs; in-run = the "
          "run's wall_time_s - sim s (trim, fit, build, first-run loads); sweep = s/run - the run's wall_time_s "
          "(validation, metrics, writing the run folder, start-up, expansion, dispatch, summary)")
    for accuracy in accuracies if args.parts else ():
        split = parts(args.parts, accuracy)
        print(f"per-run parts of run_task, {accuracy}, {args.parts} runs in one process [ms]: "
              + ", ".join(f"{k} {v * 1e3:.1f}" for k, v in split.items()))


if __name__ == "__main__":
    main()
