"""Benchmarks of hsavctl's closed-loop simulation, printed as a Markdown table.

    python benchmarks/bench.py             # the full set (a few minutes on 2 cores)
    python benchmarks/bench.py --quick     # a smoke version: fewer repetitions, smaller batches
    python benchmarks/bench.py --profile   # also: where the compiled core's time goes
    python benchmarks/bench.py --profile-only

Every time is the median of several runs (the number is in the "runs" column). The peer
(benchmarks/peers/scipy_peer.py: the same loop in numpy + scipy.integrate.solve_ivp RK45, rtol 1e-6)
is timed in the same invocation, and each hsavctl figure that does the peer's work (Fig. 1, 60 s,
100 Hz output) is given as a speed-up over it. See benchmarks/README.md for what each row means.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(REPO))

FIG1 = REPO / "scenarios" / "fig1-altitude-step.yaml"
PAPER_NETWORKS = {"gf1": (41, 0.6, 2), "g1": (201, 0.4, 2), "gf3": (41, 0.8, 3), "g3": (5, 1.2, 2)}  # nodes, width, inputs


# ---------------------------------------------------------------- helpers


def machine() -> dict[str, str]:
    cpu = platform.processor() or "?"
    try:
        with open("/proc/cpuinfo") as fh:
            names = {ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name")}
        cpu = ", ".join(sorted(names)) or cpu
    except OSError:
        pass
    import numba
    import scipy
    try:
        usable = len(os.sched_getaffinity(0))
    except AttributeError:
        usable = os.cpu_count()
    load = " ".join(f"{x:.2f}" for x in os.getloadavg()) if hasattr(os, "getloadavg") else "?"
    return {"cpu": cpu, "cores": f"{os.cpu_count()} ({usable} usable)", "load average at start": load,
            "python": platform.python_version(), "numpy": np.__version__, "numba": numba.__version__,
            "scipy": scipy.__version__, "platform": platform.platform()}


def timed(fn, reps: int, budget_s: float = 20.0) -> tuple[float, int, object]:
    """(median wall time [s], runs made, last result) of ``fn()``: ``reps`` runs, fewer if the
    runs so far have used ``budget_s``."""
    times, result = [], None
    start = time.perf_counter()
    for _ in range(reps):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
        if time.perf_counter() - start > budget_s:
            break
    return statistics.median(times), len(times), result


def load(*overrides: str):
    from hsavctl.config.loader import load_scenario_and_vehicle
    return load_scenario_and_vehicle(FIG1, list(overrides))


def network_overrides(factor: int) -> list[str]:
    """Nodes of all four networks times ``factor``; widths times factor^(-1/d) so that each point
    sees about as many Gaussians as with the paper's sizes (with the widths kept, x5 and x10 make
    the closed loop leave the angle-of-attack envelope)."""
    ov = []
    for name, (nodes, width, dim) in PAPER_NETWORKS.items():
        ov += [f"controller.networks.{name}.nodes={nodes * factor}",
               f"controller.networks.{name}.width={width * factor ** (-1.0 / dim):.6g}"]
    return ov


def sim_only(*overrides: str, reps: int, budget_s: float = 20.0) -> dict:
    """Build the problem once (not timed), then time the core call ``driver.run_problem``."""
    from hsavctl.sim import driver
    scen, veh = load(*overrides)
    prob = driver.build_problem(scen, veh)
    driver.run_problem(prob)  # compile / load the cache
    med, n, (rows, code, stats, _) = timed(lambda: driver.run_problem(prob), reps, budget_s)
    return {"time_s": med, "runs": n, "status": code, "steps": int(stats[2]), "rejected": int(stats[5]),
            "nfev": int(stats[6]), "stop_s": float(stats[1]), "duration_s": prob.duration_s, "rows": rows,
            "prob": prob, "scenario": scen, "vehicle": veh}


def run_subprocess(args: list[str], env: dict | None = None, cwd: Path | None = None) -> subprocess.CompletedProcess:
    return subprocess.run(args, capture_output=True, text=True, env=env, cwd=cwd, timeout=900)


def py(code: str, env: dict | None = None) -> dict:
    """Run ``code`` in a fresh interpreter; it prints one JSON object as its last line."""
    cp = run_subprocess([sys.executable, "-c", code], env=env)
    if cp.returncode != 0:
        raise RuntimeError(f"subprocess failed:\n{cp.stderr[-2000:]}")
    return json.loads(cp.stdout.strip().splitlines()[-1])


# ---------------------------------------------------------------- the measurements


class Table:
    def __init__(self):
        self.rows: list[tuple[str, str, str, str, str]] = []
        self.peer_s: float | None = None  # peer time of Fig. 1 60 s [s]

    def add(self, section: str, what: str, value: str, runs: int | str, vs_peer_s: float | None = None):
        ratio = f"{self.peer_s / vs_peer_s:,.0f}x" if (vs_peer_s and self.peer_s) else ""
        self.rows.append((section, what, value, str(runs), ratio))

    def markdown(self) -> str:
        head = "| # | measurement | value | runs | speed-up vs peer |\n|---|---|---|---|---|\n"
        return head + "\n".join("| " + " | ".join(r) + " |" for r in self.rows)


def ms(t: float) -> str:
    return f"{t * 1e3:,.1f} ms"


def bench_peer(table: Table, reps: int) -> dict:
    """(5) The peer on Fig. 1, 60 s; and its agreement with hsavctl's default run."""
    from benchmarks.peers.scipy_peer import run_peer
    from hsavctl.sim.columns import name_columns
    from hsavctl.sim import driver
    base = sim_only(reps=1)
    # Paired: each peer run is followed at once by hsavctl runs, so that both see the same minute
    # of this machine's drifting speed; the ratio of each pair is reported beside the medians.
    peer_times, ratios, cols = [], [], None
    start = time.perf_counter()
    for _ in range(reps):
        t0 = time.perf_counter()
        cols = run_peer(base["scenario"], base["vehicle"], rtol=1e-6, prob=base["prob"])
        peer_times.append(time.perf_counter() - t0)
        for _ in range(2):  # untimed: caches and branch predictors back from the peer's numpy work
            driver.run_problem(base["prob"])
        ours = statistics.median(driver.run_problem(base["prob"])[3] for _ in range(9))
        ratios.append(peer_times[-1] / ours)
        if time.perf_counter() - start > 30:
            break
    med, n = statistics.median(peer_times), len(peer_times)
    table.peer_s = med
    h = name_columns(base["rows"], base["prob"].law_columns)
    diff_h = float(np.max(np.abs(h["altitude_ft"] - cols["altitude_ft"])))
    diff_el = float(np.max(np.abs(h["elevator_rad"] - cols["elevator_rad"])))
    table.add("5", "peer (numpy + solve_ivp RK45, rtol 1e-6): Fig. 1, 60 s", f"{med:,.2f} s "
              f"({med / 60 * 1e3:,.1f} ms per simulated s, {int(cols['nfev'][0]):,} RHS evaluations)", n)
    table.add("5", "speed-up, paired: each peer run / the median of 9 hsavctl runs (Fig. 1 default, simulation "
              "only) right after it", f"{statistics.median(ratios):,.0f}x (pairs: "
              f"{', '.join(f'{r:,.0f}x' for r in ratios)})", n)
    table.add("5", "peer vs hsavctl default: max altitude / elevator difference",
              f"{diff_h:.2g} ft / {diff_el:.2g} rad", 1)
    base["peer_cols"] = cols
    return base


def bench_equal_footing(table: Table, reps: int, base: dict) -> None:
    """(5) Accuracy of each against a reference run (hsavctl at tolerance 1e-12), and hsavctl at
    the peer's own tolerance, so that the speed-up can be read at equal accuracy settings too."""
    from hsavctl.sim.columns import name_columns

    fine = sim_only("simulation.tolerance=1e-12", "simulation.step_s=0.0025", reps=1)
    ref = name_columns(fine["rows"], fine["prob"].law_columns)
    span = float(np.ptp(ref["elevator_rad"]))

    def err(cols) -> str:
        e = float(np.max(np.abs(cols["elevator_rad"] - ref["elevator_rad"])))
        h = float(np.max(np.abs(cols["altitude_ft"] - ref["altitude_ft"])))
        return f"elevator {e / span:.1e} of its range, altitude {h:.1e} ft"

    table.add("5", "error against a reference run (tolerance 1e-12): the peer at rtol 1e-6", err(base["peer_cols"]), 1)
    table.add("5", "error against the reference: hsavctl default (tsit5, tolerance 1e-9)",
              err(name_columns(base["rows"], base["prob"].law_columns)), 1)
    for label, ov in (("hsavctl at the peer's tolerance (tsit5, 1e-6)", ("simulation.tolerance=1e-6",)),
                      ("hsavctl with dopri5, the peer's method, at 1e-9", ("simulation.integrator=dopri5",))):
        r = sim_only(*ov, reps=reps)
        table.add("5", f"{label}: Fig. 1, 60 s", f"{ms(r['time_s'])} ({r['steps']:,} steps; "
                  f"{err(name_columns(r['rows'], r['prob'].law_columns))})", r["runs"], r["time_s"])


def bench_core(table: Table, reps: int, quick: bool) -> dict:
    """(1), (3): the core call on a prebuilt problem."""
    r60 = sim_only(reps=reps)
    table.add("1", "Fig. 1 closed loop, 60 s, simulation only (run_problem, compiled)",
              f"{ms(r60['time_s'])} ({r60['steps']:,} steps, {r60['nfev']:,} RHS evaluations)", r60["runs"],
              r60["time_s"])
    table.add("1", "  per simulated second", ms(r60["time_s"] / 60), r60["runs"], r60["time_s"])
    table.add("1", "  per RHS evaluation (whole core time / evaluations)",
              f"{r60['time_s'] / r60['nfev'] * 1e6:.2f} us", r60["runs"])
    r600 = sim_only("simulation.duration_s=600", reps=max(1, reps // 2))
    r10 = sim_only("simulation.duration_s=10", reps=reps)
    runs = {10: r10, 60: r60, 600: r600}
    # Fig. 1 at its defaults: the adaptive step follows the dynamics (small through the ~30 s
    # transient, large in the cruise after it), so the work per simulated second falls with the
    # duration. The core's cost per unit of work (a step, an RHS evaluation) is the flat figure.
    for dur, r in runs.items():
        table.add("3", f"Fig. 1 default, {dur} s run: cost per simulated second",
                  f"{ms(r['time_s'] / dur)} (total {ms(r['time_s'])}; {r['steps'] / dur:,.0f} steps and "
                  f"{(r['nfev']) / dur:,.0f} RHS evaluations per simulated s)", r["runs"],
                  r["time_s"] * 60 / dur if dur != 60 else r["time_s"])
    table.add("3", "  the same per RHS evaluation, 10 s / 60 s / 600 s",
              " / ".join(f"{r['time_s'] / r['nfev'] * 1e9:,.0f} ns" for r in runs.values()), "")
    # Fixed work per simulated second (rk4, 10 ms steps, one row per step): what is left of
    # start-up and of any cost that grows with the run shows here.
    fixed = {dur: sim_only(f"simulation.duration_s={dur}", "simulation.integrator=rk4",
                           reps=reps if dur < 600 else max(1, reps // 2)) for dur in (10, 60, 600)}
    table.add("3", "rk4 at 10 ms (the same work every simulated second): cost per simulated second, "
              "10 s / 60 s / 600 s",
              " / ".join(ms(r["time_s"] / dur) for dur, r in fixed.items()), fixed[60]["runs"])
    return {"r10": r10, "r60": r60, "r600": r600}


def bench_process(table: Table, reps: int) -> None:
    """(2) Whole processes: hsavctl run (with and without recording), import, --help."""
    exe = [sys.executable, "-m", "hsavctl"]
    with tempfile.TemporaryDirectory() as tmp:
        for label, extra in (("with recording", []), ("--no-recording", ["--no-recording"])):
            def go():
                cp = run_subprocess(exe + ["run", str(FIG1), "-o", tmp, "-q", *extra])
                if cp.returncode != 0:
                    raise RuntimeError(cp.stderr[-2000:])
            go()  # warm the file cache and numba's cache
            med, n, _ = timed(go, reps, budget_s=40)
            table.add("2", f"`hsavctl run` Fig. 1 (60 s, 100 Hz), whole process, {label}", ms(med), n, med)
    med, n, _ = timed(lambda: run_subprocess([sys.executable, "-c", "import hsavctl.cli.main"]), reps)
    base, _, _ = timed(lambda: run_subprocess([sys.executable, "-c", "pass"]), reps)
    table.add("2", "`python -c 'import hsavctl.cli.main'` (bare interpreter in brackets)",
              f"{ms(med)} ({ms(base)})", n)
    med, n, _ = timed(lambda: run_subprocess(exe + ["--help"]), reps)
    table.add("2", "`hsavctl --help`", ms(med), n)


def bench_monte_carlo(table: Table, n_runs: int) -> None:
    """(4) A batch of Monte-Carlo runs in one process, simulation only."""
    from hsavctl.config.schema import Uncertainty
    from hsavctl.sim import driver
    scen, veh = load()
    rng = np.random.default_rng(2010)
    draws = rng.uniform(-0.05, 0.05, size=(n_runs, 3))
    t0 = time.perf_counter()
    probs = [driver.build_problem(scen.model_copy(update={"uncertainty": Uncertainty(mass=m, c_l=cl, c_d=cd)}), veh)
             for m, cl, cd in draws]
    t_build = time.perf_counter() - t0
    driver.run_problem(probs[0])
    t0 = time.perf_counter()
    codes = [driver.run_problem(p)[1] for p in probs]
    t_run = time.perf_counter() - t0
    ok = sum(c == 0 for c in codes)
    table.add("4", f"Monte Carlo, {n_runs} runs of Fig. 1 (60 s), mass/C_L/C_D uniform +-5%, simulation only",
              f"{n_runs / t_run:,.2f} runs/s ({ms(t_run / n_runs)} per run; {ok}/{n_runs} ok)", 1, t_run / n_runs)
    table.add("4", "  building the problems (trim; the network fit is memoised by hsavctl), per run", ms(t_build / n_runs), 1)


def bench_scaling(table: Table, reps: int, quick: bool, core: dict) -> None:
    """(6) Cost as the work grows: network size, duration, output rate (one at a time)."""
    factors = (1, 2, 5) if quick else (1, 2, 5, 10)
    for k in factors:
        r = core["r60"] if k == 1 else sim_only(*network_overrides(k), reps=reps)
        n_nodes = sum(v[0] for v in PAPER_NETWORKS.values()) * k
        stat = "" if r["status"] == 0 else f", diverged at {r['stop_s']:.1f} s"
        table.add("6", f"networks x{k} ({n_nodes} nodes), 60 s",
                  f"{ms(r['time_s'])}; {r['time_s'] / r['nfev'] * 1e6:.2f} us/RHS; {r['steps']:,} steps, "
                  f"{r['rejected']:,} rejected{stat}", r["runs"], r["time_s"] if k == 1 else None)
    for dur in (10, 60, 600):
        r = core[f"r{dur}"]
        table.add("6", f"duration {dur} s", f"{ms(r['time_s'])} ({ms(r['time_s'] / dur)} per simulated s)",
                  r["runs"])
    for hz in (10, 100, 1000):
        r = core["r60"] if hz == 100 else sim_only(f"simulation.output_rate_hz={hz}", reps=reps)
        table.add("6", f"output rate {hz} Hz, 60 s", f"{ms(r['time_s'])} ({r['steps']:,} steps)", r["runs"])


_COMPILE_CODE = """
import json, time
t0 = time.perf_counter()
from hsavctl.config.loader import load_scenario_and_vehicle
from hsavctl.sim import driver
t1 = time.perf_counter()
scen, veh = load_scenario_and_vehicle({fig1!r})
prob = driver.build_problem(scen, veh)
t2 = time.perf_counter()
first = driver.run_problem(prob)[3]
second = driver.run_problem(prob)[3]
print(json.dumps({{"import": t1 - t0, "build": t2 - t1, "first": first, "second": second}}))
"""

_MEMORY_CODE = """
import json, resource
from hsavctl.config.loader import load_scenario_and_vehicle
from hsavctl.sim import driver
from hsavctl.sim.columns import name_columns
scen, veh = load_scenario_and_vehicle({fig1!r}, ["simulation.duration_s=600", "simulation.output_rate_hz=1000"])
prob = driver.build_problem(scen, veh)
before = int(open("/proc/self/statm").read().split()[1]) * resource.getpagesize() // 1024
rows, code, stats, wall = driver.run_problem(prob)
cols = name_columns(rows, prob.law_columns)
# VmHWM, not ru_maxrss: Linux carries a process's ru_maxrss across fork and exec, so a child
# started by a large parent (this script, after its other sections) would report the parent's.
after = int([l.split()[1] for l in open("/proc/self/status") if l.startswith("VmHWM:")][0])
print(json.dumps({{"rss_before_kib": before, "after_kib": after, "rows": rows.shape[1], "code": code, "wall": wall}}))
"""


def bench_compile_and_memory(table: Table, quick: bool) -> None:
    with tempfile.TemporaryDirectory() as tmp:
        # Nested like hsavctl's own default (<cache>/hsavctl/numba/<hash>): hsavctl keeps its
        # memoised network fits beside it (NUMBA_CACHE_DIR/../../networks), so both start empty
        # and stay inside the temporary folder.
        cache = Path(tmp) / "hsavctl" / "numba" / "cold"
        cache.mkdir(parents=True)
        env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
        cold = py(_COMPILE_CODE.format(fig1=str(FIG1)), env=env)
    py(_COMPILE_CODE.format(fig1=str(FIG1)))  # fills the default cache if a source changed meanwhile
    warm = py(_COMPILE_CODE.format(fig1=str(FIG1)))
    table.add("7", "first run, empty NUMBA_CACHE_DIR (and network cache): import / build_problem / "
              "first simulate (steady simulate)",
              f"{cold['import']:.2f} s / {cold['build']:.2f} s / {cold['first']:.2f} s ({cold['second']:.2f} s)", 1)
    table.add("7", "  compile time of the core (first - steady simulate, cold cache)",
              f"{cold['first'] - cold['second']:.2f} s", 1)
    table.add("7", "  the same with the warm cache: import / build_problem / first simulate",
              f"{warm['import']:.2f} s / {warm['build']:.2f} s / {warm['first']:.2f} s", 1)
    if quick:
        return
    # VmHWM is a high-water mark and compiling takes more memory than the run: the cache is warm
    # here (just above), so the mark is the run's. VmRSS before the run is printed beside it.
    mem = py(_MEMORY_CODE.format(fig1=str(FIG1)))
    table.add("7", f"peak memory (VmHWM), 600 s at 1 kHz output ({mem['rows']:,} rows), simulate + columns",
              f"{mem['after_kib'] / 1024:,.0f} MiB (RSS {mem['rss_before_kib'] / 1024:,.0f} MiB before the run; "
              f"simulate {mem['wall']:.1f} s)", 1)
    with tempfile.TemporaryDirectory() as tmp:
        code = ("import json, resource, subprocess, sys; "
                f"cp = subprocess.run([sys.executable, '-m', 'hsavctl', 'run', {str(FIG1)!r}, '-o', {tmp!r}, '-q', "
                "'--no-recording', '--set', 'simulation.duration_s=600', '--set', 'simulation.output_rate_hz=1000'], "
                "capture_output=True, text=True); "
                "print(json.dumps({'rc': cp.returncode, 'err': cp.stderr.strip()[-300:], "
                "'kib': resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss}))")
        r = py(code)
        note = "" if r["rc"] == 0 else f"; exit {r['rc']}: {r['err']}"
        table.add("7", "peak memory, `hsavctl run --no-recording`, 600 s at 1 kHz (whole process, writes Parquet)",
                  f"{r['kib'] / 1024:,.0f} MiB{note}", 1)


# ---------------------------------------------------------------- profile of the compiled core


def profile(prob, reps: int = 5) -> list[tuple[str, float]]:
    """Per-call cost [s] of the pieces of the right-hand side, each in its own compiled loop, and
    of the whole core per RHS evaluation. The state is the initial (trim) state with the Fig. 1
    command; the cost does not depend on the values (the exp is branch-free)."""
    from numba import njit

    from hsavctl.control import dsc_nn
    from hsavctl.jit import options
    from hsavctl.control import layout as L
    from hsavctl.control.rbf import rbf_eval_update
    from hsavctl.control.references import H_D, N_REF, V_D
    from hsavctl.sim import core, driver
    from hsavctl.vehicle.model import plant_derivatives

    rows, code, stats, wall = driver.run_problem(prob)
    total_s = statistics.median(driver.run_problem(prob)[3] for _ in range(reps))
    nfev, steps = int(stats[6]), int(stats[2])
    y = prob.y0.copy()

    rhs = core.rhs_of(prob.law, prob.ctrl)

    @njit
    def loop_rhs(n, law, y, u, p, c, dy, aux, s):
        acc = 0.0
        for i in range(n):
            y[0] += 1e-12  # defeat hoisting
            rhs(law, 0.0, y, u, p, c, dy, aux, s)
            acc += dy[0]
        return acc

    @njit
    def loop_plant(n, y, p, dy):
        acc = 0.0
        for i in range(n):
            y[0] += 1e-12
            plant_derivatives(y, -0.007, 0.18, p, dy)
            acc += dy[0]
        return acc

    # rbf_eval_update is compiled on its own with reassociation (its own flags); the loop around it
    # has the flags of its caller in the core (dsc_elevator), so that it is measured as called there.
    @njit(**options("fma", called_from="python", cache=False))
    def loop_network(n, w, centres, inv, s, dw):
        acc = 0.0
        for i in range(n):
            s[0] += 1e-12
            acc += rbf_eval_update(w, centres, inv, s[0], s[1], s[2], 1.0, 0.05, 1e-3, dw)
        return acc

    @njit(**options("fma", called_from="python", cache=False))  # closed_loop_rhs's flags
    def loop_dsc(n, x, ref, k, z, dz, out, model):
        acc = 0.0
        for i in range(n):
            x[1] += 1e-15
            acc += dsc_nn.dsc_elevator(x, ref, k, z, dz, out, model)
        return acc

    n = y.size
    sizes = prob.law.sizes
    dy, aux = np.zeros(n), np.zeros(L.N_AUX + sizes.law_signals)
    c = prob.ctrl
    # Workspaces sized as core.simulate sizes them: s of N_SCRATCH, u of N_INPUT.
    s = np.zeros(L.N_SCRATCH)
    ref = np.zeros(N_REF)
    ref[H_D], ref[V_D] = prob.trim.altitude_ft + 2000.0, prob.trim.velocity_ft_s
    law_z = slice(sizes.law_y, sizes.law_y + sizes.law_n)
    k = prob.law.k
    u = np.zeros(core.N_INPUT)
    u[core.U_H_CMD] = prob.trim.altitude_ft + 2000.0
    u[core.U_V_CMD] = prob.trim.velocity_ft_s
    args = (prob.law, y, u, prob.plant, c, dy, aux, s)

    def per_call(fn, *a, n_calls=200_000):
        fn(10, *a)
        best = math.inf
        for _ in range(reps):
            t0 = time.perf_counter()
            fn(n_calls, *a)
            best = min(best, (time.perf_counter() - t0) / n_calls)
        return best

    rhs_alone = per_call(loop_rhs, *args)
    out = [("whole core, per RHS evaluation (simulate time / nfev)", total_s / nfev),
           ("closed_loop_rhs alone", rhs_alone),
           ("  DSC elevator (guidance + 4 networks + update laws)",
            per_call(loop_dsc, y[:7].copy(), ref, k, y[law_z].copy(), dy[law_z].copy(), aux[L.N_AUX:].copy(),
                     prob.nominal)),
           ("  plant_derivatives", per_call(loop_plant, y.copy(), prob.plant, dy))]
    for name in ("gf1", "g1", "gf3", "g3"):
        cen, inv = getattr(k, f"c_{name}"), getattr(k, f"inv_eta2_{name}")
        nodes = cen.shape[1]
        out.append((f"    rbf_eval_update {name} ({nodes} nodes, {cen.shape[0]} inputs: basis, W^T xi, update law)",
                    per_call(loop_network, np.ones(nodes), cen, inv, np.array([0.1, -0.2, 0.05]), np.zeros(nodes))))
    # The integrator's own work (stage sums, error norm, copies, dense output, rows): the core's
    # time minus its evaluations at the cost of one evaluation alone.
    own = max(total_s - nfev * rhs_alone, 0.0)
    out.append(("integrator's own work per step (simulate time - evaluations x closed_loop_rhs alone)", own / steps))
    out.append(("  the same per RHS evaluation", own / nfev))
    out.append(("steps, RHS evaluations, simulate time", (steps, nfev, total_s)))
    return out


# ---------------------------------------------------------------- main


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--quick", action="store_true", help="a fast smoke version")
    ap.add_argument("--profile", action="store_true", help="also profile the compiled core")
    ap.add_argument("--reps", type=int, default=None, help="repetitions of each timing (default 7, quick 2)")
    ap.add_argument("--profile-only", action="store_true", help="only the profile (no table)")
    args = ap.parse_args(argv)
    if args.profile_only:
        from hsavctl.sim import driver
        scen, veh = load()
        print_profile(driver.build_problem(scen, veh))
        return 0
    reps = args.reps or (2 if args.quick else 7)
    table = Table()
    info = machine()

    t_all = time.perf_counter()
    base = bench_peer(table, reps=1 if args.quick else 3)
    core = bench_core(table, reps, args.quick)
    bench_equal_footing(table, reps, base)
    bench_process(table, reps=2 if args.quick else 5)
    bench_monte_carlo(table, 10 if args.quick else 100)
    bench_scaling(table, max(1, reps // 2), args.quick, core)
    bench_compile_and_memory(table, args.quick)

    print("## hsavctl benchmarks" + (" (--quick)" if args.quick else ""))
    print()
    for k, v in info.items():
        print(f"- {k}: {v}")
    print(f"- load average at end: {' '.join(f'{x:.2f}' for x in os.getloadavg())}")
    print(f"- benchmark wall time: {time.perf_counter() - t_all:.0f} s")
    print()
    print(table.markdown())
    if args.profile:
        print()
        print_profile(base["prob"])
    return 0


def print_profile(prob) -> None:
    print("### Where the compiled core's time goes (Fig. 1, 60 s, default settings)")
    print()
    print("| piece | per call |\n|---|---|")
    for name, v in profile(prob):
        if isinstance(v, tuple):
            print(f"| {name} | {v[0]:,} / {v[1]:,} / {v[2] * 1e3:.1f} ms |")
        else:
            print(f"| {name} | {v * 1e9:,.0f} ns |")


if __name__ == "__main__":
    raise SystemExit(main())
