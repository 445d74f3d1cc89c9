"""The compiled core gives the golden values (tests/core_golden.py): every shipped scenario, the CI
smoke sweep's members and variants reaching each integrator, controller kind, sensors, actuators
and the open loop.

Two tiers, and every machine runs both that apply to it:

- **bits**: where the target the golden file was recorded for (the CPU numba compiles for, with
  its features, and the numba and llvmlite versions) is this process's, every column agrees bit
  for bit and the step counts and saturation times exactly;
- **tolerance**: everywhere, every column agrees at every 200th row to its recorded tolerance, with
  the same status, reason and row count. A column's tolerance, relative to its range, is ten times
  how far the run compiled for ``NUMBA_CPU_NAME=generic`` (no vector extensions, no fused
  multiply-add) was from the recording, and at least 1e-7 (1e-6 for the sliding surfaces, which
  hover near 0): saturations that switch and sensors that sample and hold amplify round-off, and
  the peer shows by how much (tests/core_golden.py ``add_tolerances``). The tier runs once more in a
  process compiling for ``generic``, so that it is exercised whatever this CPU is.

A column the run writes and the golden file lacks fails in both tiers: re-record
(``python tests/core_golden.py --update NAME...``) and say why in the commit."""

from __future__ import annotations

import json
import math
import os

import numpy as np
import pytest

import core_golden as G
from conftest import _env_with_cache, golden_dump

GOLDEN = json.loads(G.GOLDEN.read_text())
pytestmark = pytest.mark.compile


def test_the_golden_file_covers_every_case_and_says_what_its_bits_depend_on():
    names = [name for name, _, _ in G.cases()]
    assert sorted(names) == sorted(GOLDEN["runs"])
    assert len(names) >= 20
    assert set(GOLDEN["target"]) == {"cpu", "cpu_features_sha256", "numba", "llvmlite", "blas"}
    assert len(GOLDEN["target"]["blas"].split()) >= 2  # the library and its version, e.g. "openblas 0.3.31 Haswell"
    for name, run in GOLDEN["runs"].items():
        assert all(G.tolerance_floor(c) <= col["tol"] <= 0.1 for c, col in run["columns"].items()), name


def _same_columns(got: dict, want: dict, name: str) -> None:
    extra = [c for c in got["columns"] if c not in want["columns"]]
    missing = [c for c in want["columns"] if c not in got["columns"]]
    assert not extra and not missing, (
        f"{name}: the run writes columns the golden file lacks {extra} or lacks columns it has {missing}: "
        "re-record (python tests/core_golden.py --update NAME) and say why in the commit")


def within_tolerance(got: dict, want: dict, name: str) -> None:
    """``got`` agrees with ``want`` (records of tests/core_golden.py) to the tolerance tier."""
    _same_columns(got, want, name)
    assert (got["status"], got["reason"], got["rows"]) == (want["status"], want["reason"], want["rows"]), name
    for c, w in want["columns"].items():
        a = np.array(got["columns"][c]["samples"], dtype=float)
        b = np.array(w["samples"], dtype=float)
        span = np.nanmax(np.abs(b)) if np.isfinite(b).any() else 1.0
        np.testing.assert_allclose(a, b, rtol=0, atol=w["tol"] * max(span, 1e-9), equal_nan=True,
                                   err_msg=f"{name}: {c}")
    assert abs(got["stop_time_s"] - want["stop_time_s"]) <= want["stop_time_tol_s"], name


def test_every_run_matches_bit_for_bit_where_the_target_is_the_recordings(cold_cache):
    here = cold_cache.first["target"]
    if here != GOLDEN["target"]:
        pytest.skip(f"bits hold for {GOLDEN['target']}; this process compiles for {here} (tolerance tier below)")
    differ = []
    for name, want in GOLDEN["runs"].items():
        got = cold_cache.first["runs"][name]
        _same_columns(got, want, name)
        if {k: v for k, v in got.items() if k != "columns"} != {k: want.get(k) for k in got if k != "columns"} \
                or any(got["columns"][c]["sha256"] != w["sha256"] for c, w in want["columns"].items()):
            differ.append(name)
    assert differ == []


@pytest.mark.parametrize("name", sorted(GOLDEN["runs"]))
def test_every_run_matches_to_round_off(cold_cache, name):
    within_tolerance(cold_cache.first["runs"][name], GOLDEN["runs"][name], name)


@pytest.fixture(scope="module")
def generic_runs(cold_cache, tmp_path_factory) -> dict:
    """The golden runs compiled for NUMBA_CPU_NAME=generic (this session's own runs if it already is)."""
    if os.environ.get("NUMBA_CPU_NAME", "").lower() == "generic":
        return cold_cache.first
    root = tmp_path_factory.mktemp("generic")
    runs, _ = golden_dump(root, "generic", _env_with_cache(root / "cache", NUMBA_CPU_NAME="generic"))
    assert runs["target"]["cpu"] == "generic"
    return runs


@pytest.mark.slow
def test_every_run_matches_to_round_off_compiled_for_a_generic_cpu(generic_runs):
    failures = []
    for name, want in GOLDEN["runs"].items():
        try:
            within_tolerance(generic_runs["runs"][name], want, name)
        except AssertionError as exc:
            failures.append(str(exc).splitlines()[0] if str(exc) else name)
    assert failures == []
