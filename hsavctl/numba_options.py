"""numba's compile options compared as numba compares them, faster: a first run types thousands
of calls, and each call's typing looks its implementation up in a cache keyed by the compile's
options (``numba.core.targetconfig.TargetConfig``).

numba hashes those options by their names only (every set of options of a class hashes alike),
and compares two sets by building the dict of all ~40 options of each, defaults filled in: about
35,000 comparisons, 0.4-0.5 s of a first Fig. 1 run (5 % of it; Intel Xeon, AVX-512). The
comparison here looks only at the options that either side has set (any other is the default on
both sides), and the hash is the same value, computed once per class. Results are unchanged:
equal, unequal and the hash are exactly as numba's own (tests/test_numba_link.py checks them).
Installed by hsavctl/numba_link.py, which every module of hsavctl that compiles imports.
"""

from __future__ import annotations

from numba.core import targetconfig

_installed = False


def options_equal(a: targetconfig.TargetConfig, b: targetconfig.TargetConfig) -> bool:
    """``a.values() == b.values()`` for two options of one class, from the options set in either."""
    va, vb = a._values, b._values
    options = a.options
    for name in va.keys() | vb.keys():
        default = options[name].default
        x, y = va.get(name, default), vb.get(name, default)
        if x is not y and not x == y:
            return False
    return True


def install() -> None:
    """Replace ``TargetConfig.__eq__`` and ``__hash__`` (idempotent)."""
    global _installed
    cls = targetconfig.TargetConfig
    if _installed or "_values" not in getattr(cls, "__slots__", ()) or not hasattr(cls, "options"):
        return  # (another numba, whose options are kept otherwise: its own comparison stays)
    eq, hash_ = cls.__eq__, cls.__hash__
    hashes: dict[type, int] = {}

    def __eq__(self, other):
        if type(self) is not type(other):
            return eq(self, other)
        return options_equal(self, other)

    def __hash__(self):
        # numba's hash: of the sorted option names (the keys of values()), the same for every instance
        kind = type(self)
        if kind not in hashes:
            hashes[kind] = hash_(self)
        return hashes[kind]

    cls.__eq__, cls.__hash__ = __eq__, __hash__
    cls._numba_eq, cls._numba_hash = eq, hash_  # numba's own, for tests
    _installed = True


install()
