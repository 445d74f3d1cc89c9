"""Shared fixtures. Others may add fixtures here; keep each one small and documented."""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent

# A minimal valid scenario; its lines are 1..4, so a line appended to it is line 5.
MINIMAL_SCENARIO = """\
name: demo
initial:
  altitude_ft: 85000
  velocity_ft_s: 15060
"""


def run_hsavctl(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    """Run ``hsavctl ARGS`` in ``cwd``, in this process (tests/hostile_support.py ``cli``: the exit
    code, stdout and stderr a ``python -m hsavctl`` process gives, without starting one)."""
    from hostile_support import cli

    return cli(*args, cwd=cwd, timeout=600)


def run_hsavctl_process(*args: str, cwd: Path) -> subprocess.CompletedProcess:
    """Run the real entry point (``python -m hsavctl ARGS``) in ``cwd``, for what a process of its
    own is the point of: exit codes through the interpreter, stdin, signals."""
    return subprocess.run([sys.executable, "-m", "hsavctl", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=600)


@pytest.fixture
def hsavctl(tmp_path):
    """``hsavctl(*args)`` runs the CLI in ``tmp_path`` (in this process) and returns the CompletedProcess."""
    return lambda *args: run_hsavctl(*args, cwd=tmp_path)


@pytest.fixture
def hsavctl_process(tmp_path):
    """``hsavctl_process(*args)``: the real entry point in a process of its own, in ``tmp_path``."""
    return lambda *args: run_hsavctl_process(*args, cwd=tmp_path)


@pytest.fixture(scope="session")
def winged_cone():
    """The winged-cone vehicle file, validated."""
    import yaml

    from hsavctl.vehicle.params import Vehicle

    return Vehicle.model_validate(yaml.safe_load((REPO / "configs/vehicles/winged-cone.yaml").read_text()))


def make_scenario(**sections):
    """A Scenario at the paper's cruise with the given top-level sections (dicts) merged in."""
    from hsavctl.config.schema import Scenario

    data = {"name": "test", "initial": {"altitude_ft": 110000, "velocity_ft_s": 15060}}
    data.update(sections)
    return Scenario.model_validate(data)


@dataclass(frozen=True)
class ColdCache:
    """What one empty compile cache gave, filled once per test session (tests/core_golden.py)."""

    cli: subprocess.CompletedProcess  # `hsavctl run` of 1 s of Fig. 1 into the empty cache (compiles it)
    cli_folder: Path  # its run folder
    first: dict  # every golden run and the probe, in a process compiling everything else they use
    first_stderr: str
    cached: dict  # the same, loaded from the cache, closed loops linearised from Python first (LINEARIZED)
    cached_stderr: str
    warm_cli: subprocess.CompletedProcess  # `hsavctl run` of the same 1 s again, all from the cache


def _env_with_cache(cache: Path, **extra: str) -> dict[str, str]:
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}  # derived from HSAVCTL_CACHE_DIR
    env["HSAVCTL_CACHE_DIR"] = str(cache)
    env.update(extra)
    return env


def golden_dump(root: Path, label: str, env: dict[str, str], *flags: str) -> tuple[dict, str]:
    """(runs, stderr) of ``tests/core_golden.py --dump`` in a process of its own with ``env``."""
    import json

    out = root / f"{label}.json"
    proc = subprocess.run([sys.executable, str(REPO / "tests" / "core_golden.py"), "--dump", str(out), *flags],
                          capture_output=True, text=True, timeout=1800, env=env, cwd=root)
    assert proc.returncode == 0, f"{label}: {proc.stdout}{proc.stderr[-3000:]}"
    return json.loads(out.read_text()), proc.stderr


@pytest.fixture(scope="session")
def cold_cache(tmp_path_factory) -> ColdCache:
    """One empty compile cache shared by the golden, first-run and compile-notice checks."""
    root = tmp_path_factory.mktemp("cold-cache")
    env = _env_with_cache(root / "cache")
    fig1 = str(REPO / "scenarios" / "fig1-altitude-step.yaml")
    cli = [sys.executable, "-m", "hsavctl", "run", fig1, "--no-recording", "--set", "simulation.duration_s=1", "--out"]
    cold = subprocess.run(cli + [str(root / "cli")], cwd=root, env=env, capture_output=True, text=True, timeout=1200)
    first, first_stderr = golden_dump(root, "first", env)
    cached, cached_stderr = golden_dump(root, "cached", env, "--linearize-first")
    warm = subprocess.run(cli + [str(root / "warm")], cwd=root, env=env, capture_output=True, text=True, timeout=1200)
    return ColdCache(cli=cold, cli_folder=root / "cli" / "fig1-altitude-step", first=first, first_stderr=first_stderr,
                     cached=cached, cached_stderr=cached_stderr, warm_cli=warm)
