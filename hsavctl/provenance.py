"""What the bits of a result depend on besides its inputs, recorded beside ``hsavctl_version`` in
summary.json, the Parquet metadata, a sweep's manifest.json and tune.json.

numba compiles the core for the CPU it runs on with the LLVM that llvmlite ships, and numpy sums
the networks; another numba, llvmlite, numpy or Python, or another CPU, may change the last bits
of a run (README: reproducibility).
"""

from __future__ import annotations

import functools
import platform
import sys

__all__ = ["provenance", "cpu_model"]


@functools.lru_cache(maxsize=1)
def cpu_model() -> str:
    """The CPU's model name (``/proc/cpuinfo`` on Linux, else what :mod:`platform` knows)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as fh:
            for line in fh:
                key, _, value = line.partition(":")
                if key.strip() in ("model name", "Hardware", "cpu model") and value.strip():
                    return value.strip()
    except OSError:
        pass
    return platform.processor() or platform.machine() or "unknown"


@functools.lru_cache(maxsize=1)
def provenance() -> dict[str, str]:
    """``hsavctl_version``, ``python_version``, ``numpy_version``, ``numba_version``,
    ``llvmlite_version`` (``"none"`` when not installed) and ``cpu_model``, read without importing
    numba."""
    from importlib import metadata

    from hsavctl import __version__

    out = {"hsavctl_version": __version__, "python_version": sys.version.split()[0]}
    for name in ("numpy", "numba", "llvmlite"):
        try:
            out[f"{name}_version"] = metadata.version(name)
        except metadata.PackageNotFoundError:
            out[f"{name}_version"] = "none"
    out["cpu_model"] = cpu_model()
    return dict(out)
