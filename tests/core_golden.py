"""Golden values of the compiled core: every shipped scenario, the CI smoke sweep's members and a
few variants that reach the other integrators, sensors, actuators and the open loop.

``python tests/core_golden.py --record`` records them into tests/data/core_golden.json, with the
target they were computed for (:func:`target`); ``--update NAME...`` re-records the named runs after
a deliberate change (say why in the commit); ``--check [NAME...]`` lists the runs that differ now;
tests/test_core_golden.py compares each run against them. Each run keeps a SHA-256 of every
column's bytes (bit for bit, on the recording's target) and every 200th row of each column with its
round-off tolerance (elsewhere: :data:`TOL_FACTOR`, measured against a peer compiled for
:data:`PEER_CPU` when recorded).
"""

from __future__ import annotations

import hashlib
import json
import math
import platform
import sys
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parent.parent
GOLDEN = REPO / "tests" / "data" / "core_golden.json"
SAMPLE_EVERY = 200

# Variants of Fig. 1 (short) that reach what the shipped scenarios do not.
VARIANTS = {
    "fig1-rk4": ["simulation.duration_s=8", "simulation.integrator=rk4"],
    "fig1-dopri5": ["simulation.duration_s=8", "simulation.integrator=dopri5"],
    "fig1-tsit5-steps": ["simulation.duration_s=8", "simulation.dense_output=false"],
    "fig1-sensors-actuators": ["simulation.duration_s=8", "sensors.noise.velocity_ft_s=0.5",
                               "sensors.noise.pitch_rate_deg_s=0.01", "sensors.sample_rate_hz=50",
                               "sensors.seed=7", "sensors.delay_s=0.02", "actuators.elevator_rate_max_deg_s=20",
                               "actuators.throttle_rate_max_1_s=0.5"],
    "fig1-sensors": ["simulation.duration_s=8", "sensors.noise.altitude_ft=0.5", "sensors.noise.pitch_rate_deg_s=0.002",
                     "sensors.sample_rate_hz=50", "sensors.seed=3", "sensors.delay_s=0.01"],
    "fig1-rate-limits": ["simulation.duration_s=8", "actuators.elevator_rate_max_deg_s=60",
                         "actuators.throttle_rate_max_1_s=2"],
    "fig1-uncertain": ["simulation.duration_s=8", "uncertainty.mass=0.04", "uncertainty.c_d=-0.03"],
    "open-loop": ["simulation.duration_s=8", "controller={kind: open-loop, elevator: [{time_s: 1, delta_deg: 0.5}, "
                  "{time_s: 2, delta_deg: -0.5}], throttle: [{time_s: 3, delta: 0.05}]}"],
    "fig1-linear-rk4": ["simulation.duration_s=8", "simulation.integrator=rk4"],
    "fig1-backstepping-dopri5": ["simulation.duration_s=8", "simulation.integrator=dopri5"],
}
VARIANT_BASE = {"fig1-linear-rk4": "fig1-linear.yaml", "fig1-backstepping-dopri5": "fig1-backstepping.yaml"}


def target() -> dict:
    """What the bits depend on: the CPU numba compiles for (its name and a hash of its features,
    after NUMBA_CPU_NAME and NUMBA_CPU_FEATURES), the numba and llvmlite versions, and NumPy's
    BLAS with the kernel it chose for the CPU (the networks' fit sums with it: control/rbf.py).
    Bit for bit holds where all of them match the recording's."""
    import llvmlite
    import llvmlite.binding as llvm
    import numba
    from numba.core import config

    name = config.CPU_NAME or llvm.get_host_cpu_name()
    features = config.CPU_FEATURES if config.CPU_FEATURES is not None else llvm.get_host_cpu_features().flatten()
    return {"cpu": name, "cpu_features_sha256": hashlib.sha256(features.encode()).hexdigest()[:12],
            "numba": numba.__version__, "llvmlite": llvmlite.__version__, "blas": numpy_blas()}


def numpy_blas() -> str:
    """NumPy's BLAS: its library, version and kernel (``openblas 0.3.31.188.0 Haswell``)."""
    from threadpoolctl import threadpool_info

    blas = [lib for lib in threadpool_info() if lib.get("user_api") == "blas"]
    lib = next((x for x in blas if "numpy" in x.get("filepath", "")), blas[0] if blas else None)
    if lib is None:
        return "none"
    return " ".join(str(lib.get(k)) for k in ("internal_api", "version", "architecture") if lib.get(k))


# A run outside the golden set: 1 s of Fig. 1, as tests/conftest.py's cold-cache fixture first flies
# it through `hsavctl run` (compiled in that process); every dump flies it too.
PROBE = ("probe-fig1-1s", "fig1-altitude-step.yaml", ["simulation.duration_s=1"])


def cases():
    """(name, scenario, vehicle) of every golden run."""
    from hsavctl.config.loader import load_scenario_and_vehicle
    from hsavctl.sweep.expand import load_sweep

    out = []
    for path in sorted((REPO / "scenarios").glob("*.yaml")):
        scen, veh = load_scenario_and_vehicle(path)
        out.append((path.stem, scen, veh))
    for name, overrides in VARIANTS.items():
        base = REPO / "scenarios" / VARIANT_BASE.get(name, "fig1-altitude-step.yaml")
        scen, veh = load_scenario_and_vehicle(base, overrides)
        out.append((name, scen, veh))
    plan = load_sweep(REPO / "scenarios" / "sweeps" / "ci-smoke.yaml")
    for spec in plan.runs:
        out.append((f"ci-smoke-{spec.index}", spec.scenario, plan.vehicles[spec.scenario.vehicle]))
    return out


def record(result) -> dict:
    """What a run is compared on."""
    cols = {}
    for name, col in result.columns.items():
        a = np.ascontiguousarray(col, dtype=np.float64)
        cols[name] = {"sha256": hashlib.sha256(a.tobytes()).hexdigest(),
                      "samples": [float(v) for v in a[::SAMPLE_EVERY]] + [float(a[-1])]}
    return {
        "status": result.status, "reason": result.reason, "stop_time_s": result.stop_time_s,
        "steps": result.steps, "elevator_saturated_s": result.elevator_saturated_s,
        "throttle_saturated_s": result.throttle_saturated_s,
        "rejected_steps": result.info["rejected_steps"], "rhs_evaluations": result.info["rhs_evaluations"],
        "rows": len(result.columns["time_s"]), "columns": cols,
    }


def compute() -> dict:
    from hsavctl.sim.driver import simulate_scenario

    return {name: record(simulate_scenario(scen, veh)) for name, scen, veh in cases()}


# Runs whose closed-loop right-hand side is linearised from Python (analysis/closed_loop.py) by a dump:
# after its runs, or with --linearize-first before them (loading that entry point from the cache first).
LINEARIZED = ("fig1-altitude-step", "fig1-backstepping", "fig1-linear")


def _linearize() -> None:
    from hsavctl.analysis.closed_loop import linearize_closed_loop

    cs = {name: (scen, veh) for name, scen, veh in cases()}
    for name in LINEARIZED:
        linearize_closed_loop(*cs[name])


def dump(path: str, linearize_first: bool = False) -> None:
    """Every golden run and the probe, as this process computes them, with the target, to ``path``
    (JSON); the compile notice is on, so stderr says whether this process compiled. The closed
    loops of LINEARIZED are linearised after the runs, or before them."""
    from hsavctl import compile_notice
    from hsavctl.config.loader import load_scenario_and_vehicle
    from hsavctl.sim.driver import simulate_scenario

    from hsavctl.sim.driver import build_problem
    from hsavctl.sim.rhs import variant

    compile_notice.install()
    if linearize_first:
        _linearize()
    runs = compute()
    name, base, overrides = PROBE
    runs[name] = record(simulate_scenario(*load_scenario_and_vehicle(REPO / "scenarios" / base, overrides)))
    variants = {}  # each run's controller kind, the right-hand side it compiles and its integrator
    for case, scen, veh in cases():
        prob = build_problem(scen, veh)
        variants[case] = [scen.controller.kind, variant(prob.law, prob.ctrl), scen.simulation.integrator]
    if not linearize_first:
        _linearize()
    Path(path).write_text(json.dumps({"target": target(), "runs": runs, "variants": variants}, allow_nan=True))


def check(names=None) -> list[str]:
    """The golden runs (all, or ``names`` in that order) whose columns or counts differ now."""
    from hsavctl.sim.driver import simulate_scenario

    want = json.loads(GOLDEN.read_text())["runs"]
    cs = {name: (scen, veh) for name, scen, veh in cases()}
    differ = []
    for name in names or list(cs):
        got = record(simulate_scenario(*cs[name]))
        if {k: v for k, v in got.items() if k != "columns"} != {k: want[name].get(k) for k in got if k != "columns"} \
                or list(got["columns"]) != list(want[name]["columns"]) \
                or any(got["columns"][c]["sha256"] != w["sha256"] for c, w in want[name]["columns"].items()):
            differ.append(name)
    return differ


USAGE = """usage: python tests/core_golden.py --check [NAME...]    list the runs that differ now
       python tests/core_golden.py --dump FILE [--linearize-first]   write every run as computed now (tests)
       python tests/core_golden.py --update NAME...   re-record the named runs (a deliberate change)
       python tests/core_golden.py --record           record every run anew (before a restructuring)"""


def main() -> None:
    args = sys.argv[1:]
    if args[:1] not in (["--check"], ["--update"], ["--record"], ["--dump"]) or (args[0] == "--record" and args[1:]) \
            or (args[0] == "--dump" and args[2:] not in ([], ["--linearize-first"])):
        sys.exit(USAGE)  # anything else (--help, a typo) records nothing
    import hsavctl  # noqa: F401  (sets numba's cache folder: before numba is imported)

    if args[0] == "--dump":
        dump(args[1], linearize_first=args[2:] == ["--linearize-first"])
        return

    if args[0] == "--check":
        differ = check(args[1:])
        print("differ:", " ".join(differ) or "none")
        sys.exit(1 if differ else 0)
    data = json.loads(GOLDEN.read_text()) if args[0] == "--update" else {"runs": {}}
    cs = {name: (scen, veh) for name, scen, veh in cases()}
    names = args[1:] if args[0] == "--update" else list(cs)
    from hsavctl.sim.driver import simulate_scenario

    runs = {name: record(simulate_scenario(*cs[name])) for name in names}
    peer = peer_runs()
    for name, run in runs.items():
        add_tolerances(name, run, peer[name])
    data["runs"].update(runs)
    data.update({"target": target(), "peer_target": PEER_CPU, "python": platform.python_version(),
                 "numpy": np.__version__})
    GOLDEN.parent.mkdir(parents=True, exist_ok=True)
    GOLDEN.write_text(json.dumps(data, indent=0, allow_nan=True) + "\n")
    print(f"{len(runs)} runs -> {GOLDEN}", file=sys.stderr)


# The round-off tier's tolerance of a column, relative to its range (largest |value| of its samples):
# TOL_FACTOR times how far the same run compiled for PEER_CPU (no vector extensions, no fused
# multiply-add) was from this one when recorded, and at least the floor (1e-6 for the sliding
# surfaces, which hover near 0; 1e-7 otherwise). A run whose saturations switch, or whose sensors
# sample and hold, amplifies round-off more than a smooth one; the peer shows by how much.
PEER_CPU = "generic"
TOL_FACTOR = 10.0


def relative_spread(a: list[float], b: list[float]) -> float:
    """max |a - b| over the samples, relative to the range of ``a`` (NaN where both are NaN)."""
    x, y = np.array(a, dtype=float), np.array(b, dtype=float)
    span = float(np.nanmax(np.abs(x))) if np.isfinite(x).any() else 1.0
    both = np.isfinite(x) & np.isfinite(y)
    if not np.array_equal(np.isfinite(x), np.isfinite(y)):
        return math.inf
    return float(np.max(np.abs(x[both] - y[both]), initial=0.0)) / max(span, 1e-9)


def tolerance_floor(column: str) -> float:
    return 1e-6 if column.startswith(("s1_", "s2_", "s3_")) else 1e-7


def add_tolerances(name: str, run: dict, peer: dict) -> None:
    """Each column's round-off tolerance (``tol``) from the peer's run of the same case."""
    if (run["status"], run["reason"], run["rows"]) != (peer["status"], peer["reason"], peer["rows"]):
        raise SystemExit(f"{name}: its outcome depends on the CPU ({run['status']}, {run['rows']} rows here; "
                         f"{peer['status']}, {peer['rows']} compiled for {PEER_CPU}): not a golden case")
    for column, col in run["columns"].items():
        spread = relative_spread(col["samples"], peer["columns"][column]["samples"])
        col["tol"] = max(tolerance_floor(column), TOL_FACTOR * spread)
    # a run that diverges stops when round-off has grown past the envelope: the peer shows how early
    run["stop_time_tol_s"] = max(1e-6, TOL_FACTOR * abs(run["stop_time_s"] - peer["stop_time_s"]))


def peer_runs() -> dict:
    """Every run as a process compiling for PEER_CPU computes it (a cache of its own)."""
    import os
    import subprocess
    import tempfile

    with tempfile.TemporaryDirectory() as tmp:
        env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
        env.update(HSAVCTL_CACHE_DIR=os.path.join(tmp, "cache"), NUMBA_CPU_NAME=PEER_CPU)
        out = os.path.join(tmp, "peer.json")
        subprocess.run([sys.executable, __file__, "--dump", out], env=env, check=True)
        return json.loads(Path(out).read_text())["runs"]


if __name__ == "__main__":
    main()
