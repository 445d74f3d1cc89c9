"""Each compiled library calls its own copies of its callees, so a run gives the same numbers
whether its code was compiled in the process or loaded from numba's cache.

numba links a copy of every compiled callee into each caller's LLVM module and optimises the
module again (``CPUCodeLibrary.finalize``); the copies keep ``linkonce_odr`` linkage, which the
object file turns into WEAK symbols, and the JIT binds a weak symbol to the first definition the
process loaded. A function compiled with reassociation rounds differently in each re-optimised
copy, so which copy runs used to depend on what the process had compiled or loaded before:
backstepping's generated law gave one set of numbers on a first run (its own library finalised
first), another from the cache (the core's copy) and a third after a linearisation (the
right-hand side's copy), apart by up to 1.8e-11 ft in altitude over Fig. 1's 60 s
(docs/architecture.md, "Reproducibility of the last bits").

:func:`install` makes the copies local to the library that holds them, after its optimisation
and before its machine code is made: the IR that callers link (the library's shared module) is
the same as before, so the code numba generates is unchanged, and every library runs the copies
it was optimised with, as a library loaded from the cache always did. Imported by every module
of hsavctl that compiles (tests/test_numba_link.py checks that), before anything compiles.
"""

from __future__ import annotations

from llvmlite import binding as ll
from numba.core import codegen

from hsavctl import numba_link  # noqa: F401  (each library runs its own linked copies)

_installed = False


def _localise_linked_copies(library) -> None:
    """Make the shared module for callers as numba does, then turn this module's linked copies
    (``linkonce_odr``, not its own exported functions) into local definitions."""
    if library._shared_module is None:
        mod = library._final_module.clone()
        for fn in mod.functions:
            if not fn.is_declaration and fn.linkage == ll.Linkage.external:
                fn.linkage = "linkonce_odr"
        library._shared_module = mod
    for fn in library._final_module.functions:
        if not fn.is_declaration and fn.linkage == ll.Linkage.linkonce_odr:
            fn.linkage = "internal"


def install() -> None:
    """Patch ``CPUCodeLibrary._finalize_final_module`` (idempotent): a library being finalised
    after its optimisation (not one loaded from the cache, whose shared module is given) has its
    linked copies made local first."""
    global _installed
    if _installed:
        return
    original = codegen.CPUCodeLibrary._finalize_final_module

    def _finalize_final_module(self):
        if self._shared_module is None and any(True for _ in self._final_module.functions):
            _localise_linked_copies(self)
        return original(self)

    codegen.CPUCodeLibrary._finalize_final_module = _finalize_final_module
    _installed = True


install()
