"""Each executor module imports on its own, first, in a fresh interpreter: no import circle between
the executors (hsavctl/sweep/dask_executor.py imports hsavctl/sweep/executors.py, not back)."""

from __future__ import annotations

import subprocess
import sys

import pytest


@pytest.mark.parametrize("module", ["hsavctl.sweep.dask_executor", "hsavctl.sweep.executors"])
def test_the_module_imports_first_on_its_own(module):
    proc = subprocess.run([sys.executable, "-c", f"import {module}"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
