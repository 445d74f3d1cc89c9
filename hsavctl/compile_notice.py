"""Say on stderr, once per process, that numba is compiling the simulation core.

The first run with a new hsavctl (or an empty cache) compiles for 5-20 s; later runs load the
compiled code from the cache in well under a second and say nothing. numba broadcasts a
``numba:compile`` event for every real compilation and none for a load from its cache, so a
listener on that event prints exactly when compiling happens.
"""

from __future__ import annotations

import sys
import threading

MESSAGE = ("hsavctl: compiling the simulation core (first run with this version or cache; "
           "takes 5-20 s, later runs load it from the cache)")

_lock = threading.Lock()
_installed = False
_said = False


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
                if not _said:
                    _said = True
                    print(MESSAGE, file=sys.stderr, flush=True)

            def on_end(self, ev) -> None:
                pass

        event.register("numba:compile", _Notice())
        _installed = True
