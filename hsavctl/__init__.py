"""hsavctl: simulate and study the DSC + RBF-network controller of a generic hypersonic vehicle."""

import hashlib as _hashlib
import os as _os
from pathlib import Path as _Path

__version__ = "0.1.0"

# numba caches each compiled function beside its own source file and invalidates it only when
# that file changes, not when a function it calls (in another module) does. The compiled core
# spans several modules, so the cache lives in a folder named after a hash of all of them: any
# change to any compiled source starts a fresh cache. Set before numba is first imported.
_COMPILED_SOURCES = ("vehicle/model.py", "vehicle/layout.py", "control/layout.py", "control/rbf.py",
                     "control/dsc_nn.py", "control/backstepping_generated.py", "sim/core.py")


def cache_root() -> str:
    """hsavctl's cache folder: $HSAVCTL_CACHE_DIR, else $XDG_CACHE_HOME/hsavctl, else ~/.cache/hsavctl."""
    if _os.environ.get("HSAVCTL_CACHE_DIR"):
        return _os.environ["HSAVCTL_CACHE_DIR"]
    base = _os.environ.get("XDG_CACHE_HOME") or _os.path.join(_os.path.expanduser("~"), ".cache")
    return _os.path.join(base, "hsavctl")


def _numba_cache_dir() -> str:
    here = _Path(__file__).parent
    h = _hashlib.sha256(__version__.encode())
    for rel in _COMPILED_SOURCES:
        try:
            h.update((here / rel).read_bytes())
        except OSError:
            pass
    return _os.path.join(cache_root(), "numba", h.hexdigest()[:16])


if "NUMBA_CACHE_DIR" not in _os.environ:
    _os.environ["NUMBA_CACHE_DIR"] = _numba_cache_dir()
