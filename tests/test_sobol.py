"""hsavctl's scrambled Sobol generator (hsavctl/control/sobol.py) against scipy.stats.qmc.Sobol,
whose points it must equal bit for bit: the network centres and fit points, hence every run's
numbers, were first made with scipy's (docs/design-choices.md, "Network centres and widths")."""

from __future__ import annotations

import math
import os
import subprocess
import sys
import warnings
from pathlib import Path

import numpy as np
import pytest

import hsavctl
from hsavctl.control.rbf import sobol_centres
from hsavctl.control.sobol import MAX_DIM, MAX_POINTS, scrambled_sobol
from hsavctl.control.weights import NETWORK_DIMS, NETWORK_NAMES

qmc = pytest.importorskip("scipy.stats.qmc")

SEEDS = (0, 7, 2010, 2013, 987654321)


def scipy_random(n: int, dim: int, seed: int) -> np.ndarray:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # n not a power of two
        return qmc.Sobol(d=dim, scramble=True, seed=seed).random(n)


def assert_same(got: np.ndarray, want: np.ndarray) -> None:
    assert got.dtype == want.dtype == np.float64 and got.shape == want.shape
    assert np.array_equal(got, want)


def test_the_dimensions_hsavctl_uses_are_shipped():
    assert max(NETWORK_DIMS.values()) <= MAX_DIM and 3 <= MAX_DIM  # the fit points are 3-D


@pytest.mark.parametrize("dim", range(1, MAX_DIM + 1))
def test_random_n_equals_scipy(dim):
    for seed in SEEDS:
        for n in (0, 1, 5, 16, 100, 1000):
            assert_same(scrambled_sobol(n, dim, seed), scipy_random(n, dim, seed))


@pytest.mark.parametrize("dim", range(1, MAX_DIM + 1))
def test_random_base2_equals_scipy(dim):
    for seed in SEEDS:
        for m in range(11):
            assert_same(scrambled_sobol(2**m, dim, seed), qmc.Sobol(d=dim, scramble=True, seed=seed).random_base2(m))


def test_the_network_centres_and_fit_points_equal_the_scipy_expressions_they_replace():
    for k, name in enumerate(NETWORK_NAMES):
        d = NETWORK_DIMS[name]
        for nodes in (1, 5, 41, 201, 5000):  # 5000: the most the configuration allows
            m = max(0, math.ceil(math.log2(nodes)))
            want = 2.0 * qmc.Sobol(d=d, scramble=True, seed=2010 + k).random_base2(m)[:nodes] - 1.0
            assert_same(sobol_centres(nodes, d, 2010 + k), want)
    for fit_points in (16, 4096, 5000):
        assert_same(scrambled_sobol(fit_points, 3, seed=7), scipy_random(fit_points, 3, 7))


def test_points_are_multiples_of_two_to_the_minus_30_and_balanced():
    pts = scrambled_sobol(1024, 3, seed=2010)
    assert np.array_equal(pts * MAX_POINTS, np.floor(pts * MAX_POINTS)) and pts.min() >= 0.0 and pts.max() < 1.0
    for axis in range(3):  # a (t, m, s)-net: every dyadic interval of length 1/32 holds 1024/32 points
        assert np.array_equal(np.bincount((pts[:, axis] * 32).astype(int), minlength=32), np.full(32, 32))


def test_dimensions_and_counts_outside_the_shipped_range_are_refused():
    with pytest.raises(ValueError, match=rf"^scrambled Sobol points: dimension {MAX_DIM + 1} is outside "
                                         rf"1\.\.{MAX_DIM}, the dimensions whose direction numbers hsavctl ships"):
        scrambled_sobol(4, MAX_DIM + 1, seed=0)
    with pytest.raises(ValueError, match=r"dimension 0 is outside"):
        scrambled_sobol(4, 0, seed=0)
    with pytest.raises(ValueError, match=r"^scrambled Sobol points: n = 1073741825 is outside 0\.\.2\*\*30$"):
        scrambled_sobol(MAX_POINTS + 1, 1, seed=0)


# A first run: an empty hsavctl cache (so the networks are built and fitted), the compiled core
# taken from this session's numba cache (so that the test does not compile). The CLI itself runs;
# at exit the interpreter writes which modules it loaded.
_FIRST_RUN = """
import atexit, runpy, sys
out = sys.argv.pop(1)
atexit.register(lambda: open(out, "w").write("\\n".join(sorted(sys.modules))))
runpy.run_module("hsavctl", run_name="__main__")
"""


def test_a_first_run_does_not_import_scipy_stats(tmp_path):
    from hsavctl.numba_cache import numba_cache_dir

    env = {**os.environ, "HSAVCTL_CACHE_DIR": str(tmp_path / "cache"),
           "NUMBA_CACHE_DIR": os.environ.get("NUMBA_CACHE_DIR") or numba_cache_dir(hsavctl.__version__)}
    scenario = Path(__file__).resolve().parent.parent / "scenarios" / "fig1-altitude-step.yaml"
    modules = tmp_path / "modules.txt"
    done = subprocess.run([sys.executable, "-c", _FIRST_RUN, str(modules), "run", scenario, "--set",
                           "simulation.duration_s=0.5", "--out", str(tmp_path / "out"), "--no-recording", "-q"],
                          env=env, cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert len(list((tmp_path / "cache" / "networks").rglob("*.npz"))) == 1  # the networks were built here
    loaded = set(modules.read_text().split())
    assert "hsavctl.control.sobol" in loaded
    assert not {m for m in loaded if m == "scipy.stats" or m.startswith("scipy.stats.")}
