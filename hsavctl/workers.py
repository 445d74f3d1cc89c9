"""How many worker processes a command starts: one rule for ``run_sweep``, ``tune`` and ``envelope``
(and their ``--workers``).

:func:`worker_count` refuses anything but a whole number of at least 1, chooses one per core when
none is given, and starts no more than there are cores (more processes than cores only share them)
or pieces of work (an idle worker still costs its start-up: importing numpy, scipy and the compiled
core). Imports nothing but the standard library and :mod:`hsavctl.errors`.
"""

from __future__ import annotations

import os

from hsavctl.errors import InputError

__all__ = ["cores", "worker_count", "check_workers"]


def cores() -> int:
    """The cores this process may run on (its CPU affinity, else the machine's count)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


def check_workers(requested) -> None:
    """Raise :class:`InputError` unless ``requested`` is None or a whole number of at least 1."""
    if requested is None:
        return
    if isinstance(requested, bool) or not isinstance(requested, int):
        raise InputError(f"--workers {requested!r}: must be a whole number of worker processes, at least 1")
    if requested < 1:
        raise InputError(f"--workers {requested}: must be at least 1")


def worker_count(requested: int | None, work: int | None = None) -> int:
    """The worker processes to start: ``requested`` (None: one per core), at most :func:`cores`,
    and at most ``work`` (the pieces of work there are; at least 1).

    Raises:
        InputError: ``requested`` is not a whole number of at least 1 (:func:`check_workers`).
    """
    check_workers(requested)
    n = min(requested or cores(), cores())
    if work is not None:
        n = min(n, max(1, work))
    return n
