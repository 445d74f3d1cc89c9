"""The on-disk cache of the networks' initial weights (hsavctl/control/weights.py): an entry is
reused only when everything the least-squares fit depends on is the same (the network
configuration, the nominal vehicle, the trim point, the code the fit runs and the versions of
hsavctl and its numerical libraries), so an edited vehicle model or vehicle file fits afresh."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

import hsavctl
from hsavctl.config.schema import Networks
from hsavctl.control import weights as W
from hsavctl.vehicle.params import pack
from hsavctl.vehicle.trim import trim

PACKAGE = Path(W.__file__).resolve().parent.parent
SMALL = Networks.model_validate({"fit_points": 256})  # a fit of a few hundred points: fast


@pytest.fixture
def counted_fits(tmp_path, monkeypatch):
    """An empty disk cache and memo; returns the list of (cfg, nominal, trim) actually fitted."""
    monkeypatch.setenv("HSAVCTL_CACHE_DIR", str(tmp_path / "cache"))
    monkeypatch.setattr(W, "_MEMO", {})
    fits = []
    real = W._build_networks

    def counting(cfg, nominal_p, tr):
        fits.append((cfg, nominal_p, tr))
        return real(cfg, nominal_p, tr)

    monkeypatch.setattr(W, "_build_networks", counting)
    return fits


def _fit(vehicle, altitude_ft=110000.0, velocity_ft_s=15060.0, cfg=SMALL):
    p = pack(vehicle)
    return W.build_networks(cfg, p, trim(p, altitude_ft, velocity_ft_s))


def test_same_inputs_reuse_the_disk_entry(counted_fits, winged_cone, monkeypatch):
    first = _fit(winged_cone)
    monkeypatch.setattr(W, "_MEMO", {})  # as a new process would: only the disk entry is left
    again = _fit(winged_cone)
    assert len(counted_fits) == 1
    for n in W.NETWORK_NAMES:
        np.testing.assert_array_equal(again.weights[n], first.weights[n])


def test_a_changed_vehicle_value_fits_afresh(counted_fits, winged_cone):
    first = _fit(winged_cone)
    aero = winged_cone.aerodynamics.model_copy(update={"elevator_effectiveness": 0.9 * 0.0292})
    edited = _fit(winged_cone.model_copy(update={"aerodynamics": aero, "mass_slug": 9500.0}))
    assert len(counted_fits) == 2
    # g3 = qbar S cbar c_e / I_yy (paper eq. 4): 1/g3 grows as c_e shrinks, so its weights differ.
    assert not np.array_equal(edited.weights["g3"], first.weights["g3"])
    assert not np.array_equal(edited.weights["g1"], first.weights["g1"])  # the mass enters g1


def test_a_changed_trim_point_or_network_configuration_fits_afresh(counted_fits, winged_cone):
    _fit(winged_cone)
    _fit(winged_cone, altitude_ft=109000.0)
    _fit(winged_cone, cfg=SMALL.model_copy(update={"pitch_angle_range_deg": 8.0}))
    assert len(counted_fits) == 3


def test_the_fit_is_the_same_whatever_the_blas_thread_count(counted_fits, winged_cone, monkeypatch):
    """The default fit (4096 points; g1's 201 nodes give a ridge system of condition about 1e8) has
    the same bits with one BLAS thread as with two: a run's numbers do not depend on the machine's
    core count, or on whether a sweep's worker (one thread) or the main process fitted first."""
    from threadpoolctl import threadpool_limits

    monkeypatch.setattr(W, "_load", lambda key: None)  # fit every time
    fits = {}
    for threads in (1, 2):
        monkeypatch.setattr(W, "_MEMO", {})
        with threadpool_limits(threads, user_api="blas"):
            fits[threads] = _fit(winged_cone, cfg=Networks())
    assert len(counted_fits) == 2
    for n in W.NETWORK_NAMES:
        np.testing.assert_array_equal(fits[2].weights[n], fits[1].weights[n], err_msg=n)


def test_fit_sources_are_the_modules_the_fit_imports():
    """The statically found sources equal the hsavctl modules a fresh interpreter loads to run the fit."""
    # What the package itself imports (hsavctl/__init__.py: the numba cache folder) is loaded before
    # the fit, so it is left out of the comparison (the fit's sources may name it: its jit options).
    script = ("import sys, hsavctl\n"
              "own = set(sys.modules)\n"
              "import hsavctl.control.weights\n"
              "print(' '.join(sorted(m for m in sys.modules if m.startswith('hsavctl.') and m not in own)))\n"
              "print(' '.join(sorted(m for m in own if m.startswith('hsavctl.'))))")
    done = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120,
                          check=True)
    loaded_line, own_line = done.stdout.splitlines()
    loaded, own = set(loaded_line.split()), set(own_line.split())
    found = {".".join(("hsavctl",) + p.relative_to(PACKAGE).with_suffix("").parts).removesuffix(".__init__")
             for p in W.fit_sources()}
    assert found - own == loaded
    assert {"hsavctl.vehicle.model", "hsavctl.vehicle.layout", "hsavctl.control.rbf", "hsavctl.control.sobol",
            "hsavctl.control.weights", "hsavctl.config.schema"} <= found


def test_code_hash_covers_the_sources_and_nothing_else(tmp_path, monkeypatch):
    copy = tmp_path / "hsavctl"
    shutil.copytree(PACKAGE, copy, ignore=shutil.ignore_patterns("__pycache__"))
    assert W.fit_code_hash(copy) == W.fit_code_hash(PACKAGE)  # a hash of contents, not of paths
    (copy / "cli" / "view.py").write_text("# not part of the fit\n", encoding="utf-8")
    assert W.fit_code_hash.__wrapped__(copy) == W.fit_code_hash(PACKAGE)
    for rel in ("vehicle/model.py", "vehicle/layout.py", "control/rbf.py", "control/sobol.py"):
        path = copy / rel
        original = path.read_bytes()
        path.write_bytes(original + b"\n# edited\n")
        assert W.fit_code_hash.__wrapped__(copy) != W.fit_code_hash(PACKAGE), rel
        path.write_bytes(original)
    monkeypatch.setattr(hsavctl, "__version__", hsavctl.__version__ + ".post1")
    assert W.fit_code_hash.__wrapped__(copy) != W.fit_code_hash(PACKAGE)  # the version


# Run in a fresh interpreter on a copy of the package: fit at the paper's trim, say whether the fit
# ran (or the disk entry was used) and print the gf1 weights.
_FIT_SCRIPT = textwrap.dedent("""
    import json, sys
    import yaml
    import hsavctl.control.weights as W
    from hsavctl.config.schema import Networks
    from hsavctl.vehicle.params import Vehicle, pack
    from hsavctl.vehicle.trim import trim

    fitted = []
    real = W._build_networks
    W._build_networks = lambda *a: fitted.append(1) or real(*a)
    with open(sys.argv[1]) as f:
        p = pack(Vehicle.model_validate(yaml.safe_load(f)))
    nets = W.build_networks(Networks(fit_points=256), p, trim(p, 110000.0, 15060.0))
    print(json.dumps({"package": W.__file__, "fitted": bool(fitted), "gf1": nets.weights["gf1"].tolist()}))
""")

# A modelling change planted at the end of the vehicle model: f1 (paper eq. 4) 10% larger.
_MODEL_EDIT = textwrap.dedent("""

    _as_written = strict_feedback_terms


    def strict_feedback_terms(*args):
        _as_written(*args)
        args[-1][0] *= 1.1
""")


def test_an_edited_vehicle_model_fits_afresh(tmp_path):
    src = tmp_path / "src"
    shutil.copytree(PACKAGE, src / "hsavctl", ignore=shutil.ignore_patterns("__pycache__"))
    env = {**os.environ, "PYTHONPATH": str(src), "HSAVCTL_CACHE_DIR": str(tmp_path / "cache")}
    env.pop("NUMBA_CACHE_DIR", None)
    vehicle = PACKAGE.parent / "configs" / "vehicles" / "winged-cone.yaml"

    def fit() -> dict:
        done = subprocess.run([sys.executable, "-c", _FIT_SCRIPT, str(vehicle)], env=env, cwd=tmp_path,
                              capture_output=True, text=True, timeout=300)
        assert done.returncode == 0, done.stderr
        out = json.loads(done.stdout.splitlines()[-1])
        assert Path(out["package"]).is_relative_to(src)  # the copy ran, not the installed package
        return out

    first, again = fit(), fit()
    assert (first["fitted"], again["fitted"]) == (True, False)
    model = src / "hsavctl" / "vehicle" / "model.py"
    assert "def strict_feedback_terms(" in model.read_text(encoding="utf-8")
    with model.open("a", encoding="utf-8") as f:
        f.write(_MODEL_EDIT)
    edited = fit()
    assert edited["fitted"], "the weights fitted to the model as it was were reused"
    assert edited["gf1"] != first["gf1"]
