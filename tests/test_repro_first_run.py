"""The same input gives the same numbers on a user's first run (the code compiled in the process,
into an empty cache) as on every later one (the code loaded from numba's cache), for every
controller kind, integrator and optional part of the right-hand side (docs/architecture.md,
"Reproducibility of the last bits"). The runs are tests/conftest.py's cold-cache fixture's."""

from __future__ import annotations

import numpy as np
import pyarrow.parquet as pq
import pytest

import core_golden as G
from hsavctl.control.registry import BUILTIN_KINDS
from hsavctl.sim.rhs import PARTS

pytestmark = pytest.mark.compile


def test_the_runs_reach_every_kind_integrator_and_optional_part(cold_cache):
    variants = cold_cache.first["variants"].values()  # (kind, right-hand side, integrator) of each run
    assert {kind for kind, _, _ in variants} == set(BUILTIN_KINDS)
    for part in PARTS:
        assert any(part in rhs for _, rhs, _ in variants), part
    assert {integrator for _, _, integrator in variants} == {"tsit5", "dopri5", "rk4"}


def test_a_first_run_equals_the_cached_run_bit_for_bit(cold_cache):
    first, cached = cold_cache.first["runs"], cold_cache.cached["runs"]
    assert list(first) == list(cached)
    differ = {name: [c for c, col in first[name]["columns"].items()
                     if cached[name]["columns"][c]["sha256"] != col["sha256"]]
              for name in first}
    assert {name: cols for name, cols in differ.items() if cols} == {}
    counts = {name: (r["steps"], r["rhs_evaluations"], r["rejected_steps"]) for name, r in first.items()}
    assert counts == {name: (r["steps"], r["rhs_evaluations"], r["rejected_steps"]) for name, r in cached.items()}


def test_the_cli_first_run_equals_the_cached_run_bit_for_bit(cold_cache):
    assert cold_cache.cli.returncode == 0, cold_cache.cli.stderr
    table = pq.read_table(cold_cache.cli_folder / "timeseries.parquet")
    probe = cold_cache.cached["runs"][G.PROBE[0]]
    assert table.num_rows == probe["rows"] == 101
    compared = 0
    for name, want in probe["columns"].items():
        if name in table.column_names:
            got = np.ascontiguousarray(table.column(name).to_numpy(), dtype=np.float64)
            assert G.hashlib.sha256(got.tobytes()).hexdigest() == want["sha256"], name
            compared += 1
    assert compared == len(probe["columns"])
