"""Say on stderr, once per process, that numba is compiling the simulation core.

The first run with a new hsavctl (or an empty cache) compiles for 5-20 s; later runs load the
compiled code from the cache in well under a second and say nothing. numba broadcasts a
``numba:compile`` event for every real compilation and none for a load from its cache, so a
listener on that event prints exactly when compiling happens. The same listener adds up the time
spent compiling (:func:`compile_seconds`), so that a run's wall time can leave it out.
"""

from __future__ import annotations

import sys
import threading
import time

MESSAGE = ("hsavctl: compiling the simulation core (first run with this version or cache; "
           "takes 5-20 s, later runs load it from the cache)")

_lock = threading.Lock()
_installed = False
_said = False
_compile_s = 0.0  # seconds spent in outermost numba compilations since install(), all threads
_local = threading.local()  # per thread: depth of nested compilations and the outermost start


def compile_seconds() -> float:
    """Seconds spent compiling numba code in this process since :func:`install` (0 before)."""
    with _lock:
        return _compile_s


def _log_compiling() -> None:
    """The notice: on stderr, and as a record of logger ``hsavctl.compile``."""
    import logging

    from hsavctl import logs

    logging.getLogger("hsavctl.compile").info(MESSAGE)
    if logs.PRINT_COMPILE_NOTICE:
        print(MESSAGE, file=sys.stderr, flush=True)


def install() -> None:
    """Register the listener (idempotent). Call it before the first call of compiled code."""
    global _installed
    with _lock:
        if _installed:
            return
        from numba.core import event

        class _Notice(event.Listener):
            def on_start(self, ev) -> None:
                global _said
                depth = getattr(_local, "depth", 0)
                if depth == 0:
                    _local.start = time.perf_counter()
                _local.depth = depth + 1
                if not _said:
                    _said = True
                    _log_compiling()

            def on_end(self, ev) -> None:
                global _compile_s
                _local.depth = getattr(_local, "depth", 1) - 1
                if _local.depth == 0:
                    elapsed = time.perf_counter() - _local.start
                    with _lock:
                        _compile_s += elapsed

        event.register("numba:compile", _Notice())
        _installed = True
