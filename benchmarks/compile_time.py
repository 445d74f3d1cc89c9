"""The first run's compile time: `hsavctl run` of a scenario in a fresh process with an empty cache.

    python benchmarks/compile_time.py                       # Fig. 1, 3 cold runs of this checkout
    python benchmarks/compile_time.py --peer /path/to/other # interleaved A/B against another checkout
    python benchmarks/compile_time.py --then scenarios/fig1-backstepping.yaml --reps 5

Each measurement is a whole `python -m hsavctl run SCENARIO --no-recording -q` in a subprocess
whose HSAVCTL_CACHE_DIR is a new empty folder (so numba's cache and the network fit's cache
start empty) and whose PYTHONPATH is the checkout measured. CPU time (user + system, from the
child's rusage) and wall time are printed; CPU time is the steadier figure on a shared machine.
With ``--then``, each scenario given runs next in the same cache, one after the other: the first
run of another controller kind shows what that kind alone costs to compile. A last run of the
first scenario shows the warm cache. With peers, the checkouts alternate within each repetition
(and the order flips every repetition), so that drift of the machine falls on all of them alike;
the ratio to each peer is printed for the medians and within each repetition.
"""

from __future__ import annotations

import argparse
import os
import platform
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent
FIG1 = REPO / "scenarios" / "fig1-altitude-step.yaml"


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as fh:
            names = {ln.split(":", 1)[1].strip() for ln in fh if ln.startswith("model name")}
        return ", ".join(sorted(names)) or platform.processor() or "?"
    except OSError:
        return platform.processor() or "?"


def run_once(checkout: Path, scenario: Path, cache: Path, out: Path) -> tuple[float, float]:
    """(CPU s, wall s) of one `hsavctl run` of ``scenario`` from ``checkout`` with cache folder ``cache``."""
    env = dict(os.environ)
    env["PYTHONPATH"] = str(checkout)
    env["HSAVCTL_CACHE_DIR"] = str(cache)
    env.pop("NUMBA_CACHE_DIR", None)
    cmd = [sys.executable, "-m", "hsavctl", "run", str(scenario), "--out", str(out), "--no-recording", "-q"]
    t0 = time.perf_counter()
    proc = subprocess.Popen(cmd, env=env, cwd=str(out), stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    _, status, usage = os.wait4(proc.pid, 0)
    wall = time.perf_counter() - t0
    err = proc.stderr.read().decode(errors="replace") if proc.stderr else ""
    proc.returncode = os.waitstatus_to_exitcode(status)
    if proc.returncode != 0:
        raise SystemExit(f"{checkout}: `hsavctl run {scenario.name}` exited {proc.returncode}: {err.strip()[-400:]}")
    return usage.ru_utime + usage.ru_stime, wall


def measure(checkout: Path, scenarios: list[Path]) -> list[tuple[float, float]]:
    """A cold run of each scenario in turn in one new cache, then a warm run of the first."""
    tmp = Path(tempfile.mkdtemp(prefix="hsavctl-compile-"))
    try:
        cache = tmp / "cache"
        cache.mkdir()
        out = tmp / "out"
        out.mkdir()
        figures = [run_once(checkout, sc, cache, out) for sc in scenarios]
        figures.append(run_once(checkout, scenarios[0], cache, out))
        return figures
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", type=Path, default=FIG1, help="the first run's scenario (default Fig. 1)")
    ap.add_argument("--then", type=Path, action="append", default=[],
                    help="a scenario run next in the same cache (repeatable)")
    ap.add_argument("--peer", type=Path, action="append", default=[], help="another checkout to compare (repeatable)")
    ap.add_argument("--reps", type=int, default=3, help="repetitions per checkout (default 3)")
    args = ap.parse_args(argv)

    checkouts = [REPO] + [p.resolve() for p in args.peer]
    scenarios = [args.scenario.resolve()] + [p.resolve() for p in args.then]
    labels = [f"cold {sc.stem}" for sc in scenarios] + [f"warm {scenarios[0].stem}"]
    print(f"cpu: {cpu_model()}; cores: {os.cpu_count()}; python {platform.python_version()}")
    print("load average at start: " + " ".join(f"{x:.2f}" for x in os.getloadavg()))
    results: dict[Path, list[list[tuple[float, float]]]] = {c: [] for c in checkouts}
    for rep in range(args.reps):
        order = checkouts if rep % 2 == 0 else checkouts[::-1]
        for c in order:
            figs = measure(c, scenarios)
            results[c].append(figs)
            row = ", ".join(f"{lab} {cpu:.1f} s CPU / {wall:.1f} s wall" for lab, (cpu, wall) in zip(labels, figs))
            print(f"rep {rep + 1} {c}: {row}", flush=True)
    print("load average at end: " + " ".join(f"{x:.2f}" for x in os.getloadavg()))
    print()
    print("| checkout | run | CPU s (each rep) | median CPU s | median wall s |")
    print("|---|---|---|---|---|")
    for c in checkouts:
        for i, lab in enumerate(labels):
            cpus = [r[i][0] for r in results[c]]
            walls = [r[i][1] for r in results[c]]
            each = " / ".join(f"{x:.1f}" for x in cpus)
            print(f"| {c} | {lab} | {each} | {statistics.median(cpus):.1f} | {statistics.median(walls):.1f} |")
    if len(checkouts) > 1:
        base = statistics.median(r[0][0] for r in results[REPO])
        for c in checkouts[1:]:
            peer = statistics.median(r[0][0] for r in results[c])
            # The machine's speed drifts between repetitions (a shared host): the ratio within each
            # repetition, whose runs were back to back, is the steadier figure.
            paired = [a[0][0] / b[0][0] for a, b in zip(results[REPO], results[c])]
            each = " / ".join(f"{x:.2f}" for x in paired)
            print(f"\n{labels[0]}: this checkout / {c} = {base / peer:.2f} (median CPU); "
                  f"within each repetition {each} (median {statistics.median(paired):.2f})")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
