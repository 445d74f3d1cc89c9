"""Linear analysis of the plant and the closed loop: :func:`linearize` (the plant at a trim, as a
:class:`LinearModel`), :func:`linearize_closed_loop` (a scenario's controller at its trim) and
:func:`envelope` (trim and linearise over a grid). See docs/linear-models.md.

Names are imported lazily, so that ``import hsavctl.analysis`` costs nothing until one is used."""

from __future__ import annotations

import importlib

_EXPORTS = {
    "LinearModel": "hsavctl.analysis.linear",
    "linearize": "hsavctl.analysis.linear",
    "ClosedLoopModel": "hsavctl.analysis.closed_loop",
    "linearize_closed_loop": "hsavctl.analysis.closed_loop",
    "Envelope": "hsavctl.analysis.grid",
    "EnvelopeResult": "hsavctl.analysis.grid_run",
    "envelope": "hsavctl.analysis.grid_run",
}

__all__ = sorted(_EXPORTS)  # noqa: PLE0605  (the lazily imported names above)


def __getattr__(name: str):
    if name in _EXPORTS:
        return getattr(importlib.import_module(_EXPORTS[name]), name)
    raise AttributeError(f"module 'hsavctl.analysis' has no attribute {name!r}")


def __dir__():
    return __all__
