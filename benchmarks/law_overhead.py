"""What the controller-law interface (hsavctl/law.py) costs per right-hand-side evaluation.

    python benchmarks/law_overhead.py                       # both parts below, this checkout
    python benchmarks/law_overhead.py --against /path/to/other/venv/bin/python --rounds 5

1. Fig. 1 (dsc-nn), the simulation alone (``run_problem`` on a problem built beforehand, after a
   first call has loaded the compiled code): the median time per RHS evaluation over ``--reps``
   runs in one process. With ``--against``, processes of this interpreter and of the other one
   (another checkout's venv) alternate, A B A B, ``--rounds`` times each: every built-in kind goes
   through the law interface now, and the other checkout is the one before it.
2. The ``linear`` kind against a copy of it loaded from a file of one's own
   (benchmarks/peers/linear_law_copy.py: the same gain and arithmetic), alternated in one process:
   per RHS evaluation of a whole run, and the compiled right-hand side alone, called from a
   compiled loop. Both are laws of hsavctl/law.py with two states of their own; they differ in
   where the law's file is and in the copy's gain and trim state passed as arrays of ``k`` the
   same way.

Prints the CPU and one line per figure.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
FIG1 = REPO / "scenarios" / "fig1-altitude-step.yaml"


def cpu() -> str:
    try:
        with open("/proc/cpuinfo") as fh:
            return next(ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name"))
    except (OSError, StopIteration):
        return "?"


def ns_per_rhs(scenario, vehicle, reps: int) -> tuple[float, int]:
    """(median ns per RHS evaluation over ``reps`` runs, evaluations per run) of one scenario."""
    from hsavctl.sim.driver import build_problem, run_problem

    prob = build_problem(scenario, vehicle)
    run_problem(prob)  # compiles or loads the compiled code
    times, evals = [], 0
    for _ in range(reps):
        _, _, stats, wall = run_problem(prob)
        evals = stats.rhs_evaluations
        times.append(wall / evals * 1e9)
    return statistics.median(times), evals


def fig1(reps: int) -> dict:
    from hsavctl.config.loader import load_scenario_and_vehicle

    ns, evals = ns_per_rhs(*load_scenario_and_vehicle(FIG1), reps)
    return {"ns_per_rhs_evaluation": ns, "rhs_evaluations": evals}


def rhs_only(scenario, vehicle, evaluations: int = 200_000) -> float:
    """ns per call of the run's compiled right-hand side alone, called ``evaluations`` times at the
    initial state from a compiled loop (no integrator around it)."""
    import time

    import numpy as np
    from numba import njit

    from hsavctl.control import layout as L
    from hsavctl.sim import core
    from hsavctl.sim.driver import build_problem
    from hsavctl.sim.rhs import rhs_of

    prob = build_problem(scenario, vehicle)
    rhs = rhs_of(prob.law, prob.ctrl)
    loop = _loop(rhs)
    y, dy = prob.y0.copy(), np.zeros_like(prob.y0)
    aux = np.zeros(L.N_AUX + prob.law.sizes.law_signals)
    s, u = np.zeros(L.N_SCRATCH), np.zeros(core.N_INPUT)
    u[core.U_H_CMD], u[core.U_V_CMD] = prob.ctrl[L.H_TRIM] + 100.0, prob.ctrl[L.V_TRIM]
    loop(prob.law, 10, y, u, prob.plant, prob.ctrl, dy, aux, s)  # compiles
    t0 = time.perf_counter()
    loop(prob.law, evaluations, y, u, prob.plant, prob.ctrl, dy, aux, s)
    return (time.perf_counter() - t0) / evaluations * 1e9


_LOOPS: dict = {}


def _loop(rhs):
    from numba import njit

    if rhs not in _LOOPS:
        def loop(law, n, y, u, p, c, dy, aux, s):
            acc = 0.0
            for i in range(n):
                rhs(law, 1e-3 * i, y, u, p, c, dy, aux, s)
                acc += dy[0]
            return acc

        _LOOPS[rhs] = njit(loop)
    return _LOOPS[rhs]


def linear_copy(reps: int, rounds: int) -> dict:
    """The built-in linear kind and its copy from a file, alternated ``rounds`` times."""
    from hsavctl.config.loader import load_scenario_and_vehicle

    built_in = load_scenario_and_vehicle(REPO / "scenarios" / "fig1-linear.yaml")
    copy = load_scenario_and_vehicle(REPO / "scenarios" / "fig1-linear.yaml",
                                     [f"controller.kind={HERE / 'peers' / 'linear_law_copy.py'}:LinearCopy"])
    out: dict[str, list] = {"built-in": [], "copy": []}
    alone: dict[str, list] = {"built-in": [], "copy": []}
    for _ in range(rounds):
        for name, (scen, veh) in (("built-in", built_in), ("copy", copy)):
            out[name].append(ns_per_rhs(scen, veh, reps))
            alone[name].append(rhs_only(scen, veh))
    med = {k: statistics.median(v[0] for v in vals) for k, vals in out.items()}
    rhs = {k: statistics.median(vals) for k, vals in alone.items()}
    return {"run_ns_per_rhs": med, "run_copy_over_built_in": med["copy"] / med["built-in"],
            "rhs_alone_ns": rhs, "rhs_alone_copy_over_built_in": rhs["copy"] / rhs["built-in"],
            "rhs_evaluations": {k: v[0][1] for k, v in out.items()}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--reps", type=int, default=9, help="runs per figure in one process")
    ap.add_argument("--rounds", type=int, default=5, help="alternations (A B A B ...)")
    ap.add_argument("--against", help="another checkout's python: Fig. 1 alternated between the two")
    ap.add_argument("--fig1-only", action="store_true", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.fig1_only:
        print(json.dumps(fig1(args.reps)))
        return
    print(f"cpu: {cpu()}")
    if args.against:
        me = Path(sys.executable)
        runs: dict[str, list[float]] = {"this": [], "other": []}
        for _ in range(args.rounds):
            for name, python in (("this", me), ("other", Path(args.against))):
                done = subprocess.run([str(python), __file__, "--fig1-only", "--reps", str(args.reps)],
                                      capture_output=True, text=True, check=True, cwd=REPO)
                runs[name].append(json.loads(done.stdout.strip().splitlines()[-1])["ns_per_rhs_evaluation"])
        this, other = statistics.median(runs["this"]), statistics.median(runs["other"])
        print(f"Fig. 1 ns per RHS evaluation, medians of {args.rounds} processes: this {this:.1f}, "
              f"other {other:.1f}, ratio {this / other:.3f}")
        print(f"  this:  {', '.join(f'{v:.1f}' for v in runs['this'])}")
        print(f"  other: {', '.join(f'{v:.1f}' for v in runs['other'])}")
    else:
        print(f"Fig. 1: {json.dumps(fig1(args.reps))}")
    print(f"linear, built in against a copy from a file: {json.dumps(linear_copy(args.reps, args.rounds))}")


if __name__ == "__main__":
    main()
