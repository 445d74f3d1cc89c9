"""Shared fixtures. Others may add fixtures here; keep each one small and documented."""

from __future__ import annotations

import subprocess
import sys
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
    """Run the real CLI (``python -m hsavctl ARGS``) in ``cwd``; capture text output."""
    return subprocess.run([sys.executable, "-m", "hsavctl", *args], cwd=cwd,
                          capture_output=True, text=True, timeout=120)


@pytest.fixture
def hsavctl(tmp_path):
    """``hsavctl(*args)`` runs the real CLI in ``tmp_path`` and returns the CompletedProcess."""
    return lambda *args: run_hsavctl(*args, cwd=tmp_path)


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
