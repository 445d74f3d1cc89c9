"""The same input gives the same numbers on a user's first run (the core compiled in the process,
into an empty cache) as on every later one (the core loaded from numba's cache).

numba links a copy of every compiled callee into each caller's code and optimises it again there;
the copies of a function compiled with reassociation can round differently. Left as weak symbols,
a call went to the copy the process loaded first, so a first run, a cached run and a cached run
after a call into the closed loop's right-hand side (the closed-loop linearisation) differed:
backstepping's generated law was such a function. hsavctl/numba_link.py makes each library run its
own copies (docs/architecture.md, "Reproducibility of the last bits").
tests/test_core_golden.py checks from a warm cache and so does not see it."""

from __future__ import annotations

import os
import subprocess
import sys

import numpy as np

from conftest import REPO

# A 1 s Fig. 1 step flown by backstepping: the first rows already differed when the law's copies rounded differently.
CHILD = """
import sys
import numpy as np
import hsavctl
first, out = sys.argv[1], sys.argv[2]
scenario = hsavctl.load_scenario(sys.argv[3], ["simulation.duration_s=1"])
runs = {}
if first == "linearize":  # the closed loop's right-hand side, loaded from the cache, before the core
    from hsavctl.analysis.closed_loop import linearize_closed_loop
    linearize_closed_loop(scenario, hsavctl.vehicle_of(scenario))
for i in range(2 if first == "compile" else 1):
    run = hsavctl.simulate(scenario)
    assert run.status == "ok", run.reason
    runs.update({f"{i}/{k}": np.asarray(v, dtype=np.float64) for k, v in run.columns.items()})
np.savez(out, **runs)
"""


def _passes(tmp_path, first: str) -> dict[str, dict[str, np.ndarray]]:
    """{pass name: columns} of the child run in a process of its own, with the cache under tmp_path."""
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["HSAVCTL_CACHE_DIR"] = str(tmp_path / "cache")
    out = tmp_path / f"{first}.npz"
    proc = subprocess.run([sys.executable, "-c", CHILD, first, str(out), str(REPO / "scenarios/fig1-backstepping.yaml")],
                          capture_output=True, text=True, timeout=600, env=env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    data = np.load(out)
    passes: dict[str, dict[str, np.ndarray]] = {}
    for key in data.files:
        i, col = key.split("/", 1)
        passes.setdefault(f"{first} pass {i}", {})[col] = data[key]
    return passes


def test_first_run_equals_the_cached_runs_bit_for_bit(tmp_path):
    runs = _passes(tmp_path, "compile")  # empty cache: compiles the core, runs twice in that process
    assert len(runs) == 2
    runs |= _passes(tmp_path, "cached")  # the core from the cache the first process filled
    runs |= _passes(tmp_path, "linearize")  # the closed loop's right-hand side loaded before the core
    ref_name, ref = next(iter(runs.items()))
    assert len(ref["time_s"]) == 101 and "elevator_rad" in ref
    for name, cols in runs.items():
        assert list(cols) == list(ref)
        differ = {c: float(np.nanmax(np.abs(cols[c] - ref[c]))) for c in ref if cols[c].tobytes() != ref[c].tobytes()}
        assert differ == {}, f"{name} differs from {ref_name} (max abs difference per column): {differ}"
