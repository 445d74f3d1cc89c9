"""The compiled core gives the same numbers as the golden values recorded from the code before
its restructuring (tests/core_golden.py): every shipped scenario, the CI smoke sweep's members
and variants reaching each integrator, controller kind, sensors, actuators and the open loop.

On the CPU the values were recorded on, every column must agree bit for bit, and the step
counts and saturation times exactly, when the core is loaded from numba's cache (the state the
values were recorded in) and when it is compiled in the process: the check runs in a process of
its own with an empty cache, and again in one that loads what the first compiled
(docs/architecture.md, "Reproducibility of the last bits"). numba compiles for the host CPU, so on another CPU the
columns are compared at every 200th row to 1e-7 of each column's range instead."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys

import numpy as np
import pytest

import core_golden as G

GOLDEN = json.loads(G.GOLDEN.read_text())
SAME_CPU = GOLDEN["cpu"] == G.host_cpu()


def test_the_golden_file_covers_every_case():
    names = [name for name, _, _ in G.cases()]
    assert sorted(names) == sorted(GOLDEN["runs"])
    assert len(names) >= 20


@pytest.mark.skipif(not SAME_CPU, reason="bit for bit holds on the CPU the golden values were recorded on")
def test_every_run_matches_bit_for_bit(tmp_path):
    # A cache of its own, filled in the order of the golden cases: which kind is compiled first
    # into an empty cache can change the last bits of the dsc-nn and dsc-nominal runs
    # (docs/architecture.md), and the golden values were recorded with dsc-nn compiled first.
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env["HSAVCTL_CACHE_DIR"] = str(tmp_path / "cache")
    cmd = [sys.executable, str(G.REPO / "tests" / "core_golden.py"), "--check"]
    for state in ("compiled in the process", "loaded from the cache the first filled"):
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=1200, env=env)
        differ = set(out.stdout.split("differ:")[-1].split()) - {"none"}
        assert out.returncode == 0 and differ == set(), f"{state}: " + out.stdout + out.stderr


@pytest.mark.skipif(SAME_CPU, reason="checked bit for bit above")
@pytest.mark.parametrize("name", sorted(GOLDEN["runs"]))
def test_run_matches_to_round_off(name):
    from hsavctl.sim.driver import simulate_scenario

    want = GOLDEN["runs"][name]
    scen, veh = {n: (s, v) for n, s, v in G.cases()}[name]
    got = G.record(simulate_scenario(scen, veh))
    assert list(got["columns"]) == list(want["columns"])
    assert (got["status"], got["reason"], got["rows"]) == (want["status"], want["reason"], want["rows"])
    for c, w in want["columns"].items():
        a = np.array(got["columns"][c]["samples"])
        b = np.array(w["samples"])
        span = np.nanmax(np.abs(b)) if np.isfinite(b).any() else 1.0
        tol = 1e-6 if c.startswith(("s1_", "s2_", "s3_")) else 1e-7  # surfaces hover near 0
        np.testing.assert_allclose(a, b, rtol=0, atol=tol * max(span, 1e-9), equal_nan=True, err_msg=c)
    assert math.isclose(got["stop_time_s"], want["stop_time_s"], abs_tol=1e-6)
