"""A pool of threads (the compiled core releases the GIL: ``nogil``) against a pool of processes,
for the runs of a Monte-Carlo batch: the same runs, the same worker count, wall time of each.

    python benchmarks/threads_vs_processes.py                  # 16 runs of fig1-tuned, batch accuracy, 2 workers
    python benchmarks/threads_vs_processes.py --runs 40 --accuracy reference

Each run is what a sweep's worker does short of writing its folder: validate the scenario, build
the problem (trim, network fit), run the core, name the columns and compute the metrics
(``hsavctl.api.simulate``). Threads share one process, so the Python parts (trim, fit,
metrics) take turns on the GIL while the cores run side by side; processes pay their start and
numba's cache load once each (both pools are started, and warmed by one run per worker, before
the clock starts). The pools alternate for ``--rounds`` rounds; prints every wall time and the
ratio of the best of each.
"""

from __future__ import annotations

import argparse
import concurrent.futures as cf
import multiprocessing as mp
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
TUNED = REPO / "scenarios" / "fig1-tuned.yaml"


def _scenarios(runs: int, accuracy: str) -> list[dict]:
    import numpy as np

    from hsavctl.config.loader import load_scenario_and_vehicle

    base, _ = load_scenario_and_vehicle(TUNED, [f"simulation.accuracy={accuracy}", "outputs.recording=false"])
    rng = np.random.default_rng(2000)
    out = []
    for _ in range(runs):
        d = base.model_dump(mode="json")
        for key in ("mass", "pitch_inertia", "c_l", "c_d", "c_m_alpha", "c_e"):
            d["uncertainty"][key] = float(rng.uniform(-0.1, 0.1))
        d["uncertainty"]["density"] = float(rng.uniform(-0.15, 0.15))
        out.append(d)
    return out


def one_run(data: dict) -> float:
    """Simulate one scenario (no files); returns the integrator's wall time [s]."""
    from hsavctl.api import simulate
    from hsavctl.config.schema import Scenario

    run = simulate(Scenario.model_validate(data))
    return float(run.details["integrator"]["simulation_wall_time_s"]) if "integrator" in run.details else 0.0


def timed(pool: cf.Executor, scenarios: list[dict], workers: int) -> tuple[float, float]:
    list(pool.map(one_run, scenarios[:workers]))  # warm: imports, numba cache, first trim
    t0 = time.perf_counter()
    sims = list(pool.map(one_run, scenarios))
    return time.perf_counter() - t0, sum(sims)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=16)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--accuracy", default="batch", choices=("reference", "batch"))
    ap.add_argument("--rounds", type=int, default=2, help="interleaved rounds of each pool (default 2)")
    args = ap.parse_args()
    scenarios = _scenarios(args.runs, args.accuracy)
    one_run(scenarios[0])  # compile or load the core in this process (the threads' process)
    results: dict[str, list[tuple[float, float]]] = {"threads": [], "processes": []}
    for _ in range(args.rounds):  # interleaved, so that a change of the machine's load hits both
        for name in results:
            pool = (cf.ThreadPoolExecutor(args.workers) if name == "threads"
                    else cf.ProcessPoolExecutor(args.workers, mp_context=mp.get_context("spawn")))
            with pool:
                results[name].append(timed(pool, scenarios, args.workers))
    print(f"{args.runs} runs of fig1-tuned ({args.accuracy} accuracy), {args.workers} workers, "
          f"{args.rounds} interleaved rounds")
    for name, rounds in results.items():
        for wall, sim in rounds:
            print(f"{name:>10}: wall {wall:6.2f} s, integrator {sim:6.2f} s summed, "
                  f"efficiency {sim / (wall * args.workers):.2f}")
    best = {name: min(w for w, _ in rounds) for name, rounds in results.items()}
    print(f"best wall: threads {best['threads']:.2f} s, processes {best['processes']:.2f} s, "
          f"processes / threads {best['processes'] / best['threads']:.2f}")


if __name__ == "__main__":
    main()
