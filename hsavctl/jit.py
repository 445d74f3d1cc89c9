"""How hsavctl's numba code is compiled: one decorator, :func:`compiled`, holds the policy.

- ``cache=True`` (the folder is hsavctl/numba_cache.py's) and ``error_model="numpy"`` (a division
  by zero gives inf or NaN, which the step-size control and the run's checks see, not an exception).
- Arithmetic (``math``):
  - ``"strict"``: IEEE arithmetic, nothing fused or reordered (the plant model, the integrators'
    bookkeeping);
  - ``"fma"``: a multiply and an add may be fused (LLVM's ``contract``); the order of operations is
    the source's, so an expression rounds the same wherever LLVM re-optimises a copy of it;
  - ``"vector"``: also ``reassoc`` and ``nsz``, for loops that LLVM vectorises only when a sum may
    be reordered: the networks' loops over their nodes (paper eq. 9) and the error norm's sum over
    the states. Nowhere else: reassociation of scalar code buys no speed, and a copy of such a
    function that LLVM re-optimises inside a caller may round differently from its own library.
  The flags are always set, never left to numba's default: a function without fastmath of its own
  inherits the flags of the first caller that compiles it, and the cache keeps that version.
- Entry points (``called_from``): ``"compiled"`` builds neither a Python nor a C entry point (only
  compiled code calls it; part of a first run's compile time), ``"python"`` no C entry point.
  A function inlined into its callers (``inline=True``, numba IR) keeps both, for tests.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, Literal

from numba import njit

MATH = {"strict": False, "fma": {"contract"}, "vector": {"reassoc", "contract", "nsz"}}
ENTRY = {"compiled": {"no_cpython_wrapper": True, "no_cfunc_wrapper": True},
         "python": {"no_cfunc_wrapper": True}, "any": {}}


def options(math: Literal["strict", "fma", "vector"] = "strict", *, inline: bool = False,
            called_from: Literal["compiled", "python", "any"] | None = None, nogil: bool = False,
            cache: bool = True) -> dict[str, Any]:
    """The njit options of the policy above."""
    if math not in MATH:
        raise ValueError(f"math must be one of {sorted(MATH)}, got {math!r}")
    entry = called_from or ("any" if inline else "compiled")
    out: dict[str, Any] = {"cache": cache, "error_model": "numpy", "fastmath": MATH[math], **ENTRY[entry]}
    if inline:
        out["inline"] = "always"
    if nogil:
        out["nogil"] = True
    return out


def compiled(math: Literal["strict", "fma", "vector"] = "strict", *, inline: bool = False,
             called_from: Literal["compiled", "python", "any"] | None = None, nogil: bool = False,
             cache: bool = True) -> Callable[[Callable], Any]:
    """``@compiled("fma")``: the function compiled by numba with :func:`options`."""
    return njit(**options(math, inline=inline, called_from=called_from, nogil=nogil, cache=cache))
