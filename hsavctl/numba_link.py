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

A library of hsavctl's that only compiled code calls (compiled with ``INTERNAL``,
hsavctl/numba_cache.py: no Python or C entry point) is *link-only*: its callers link its shared
module, and nothing runs its own machine code, so none is made. numba would make it when the
library is finalised, each library's with a copy of every callee below it: for Fig. 1's first run
about 0.3 s of CPU, 3 % of it (Intel Xeon, AVX-512). A link-only library is cached as its shared
module's bitcode, the part of numba's own cache entry (object code and that bitcode) that a caller
compiled later reads, so callers link the same IR as before and compute the same numbers.
"""

from __future__ import annotations

from llvmlite import binding as ll
from numba.core import codegen

from hsavctl import numba_options  # noqa: F401  (numba's option comparisons, faster)

_installed = False

LINK_ONLY = "hsavctl-link-only"  # the cache's serialisation kind of a link-only library

# What link-only libraries use of numba's internals (numba 0.59 to 0.68 have all of it). A numba
# without one of them finalises every library as it always did: only a first run's speed differs.
LINK_ONLY_SUPPORTED = all(hasattr(cls, name) for cls, names in (
    (codegen.CPUCodeLibrary, ("_finalize_dynamic_globals", "_verify_declare_only_symbols", "_get_module_for_linking",
                              "serialize_using_object_code", "_unserialize")),
    (codegen.JITCPUCodegen, ("set_env",))) for name in names)


def _own_functions(module) -> list[str]:
    """The functions a library compiled itself: numba gives them external linkage and the copies
    it links of its callees ``linkonce_odr``."""
    return [fn.name for fn in module.functions if not fn.is_declaration and fn.linkage == ll.Linkage.external]


def _is_link_only(names: list[str]) -> bool:
    """hsavctl's own compiled functions and no entry point (``_ZN7cpython`` wrapper for Python,
    ``cfunc.`` for C): nothing outside compiled code can call them."""
    return bool(names) and all(name.startswith("_ZN7hsavctl") for name in names)


def _shared_module_of(module):
    """The module callers link, as numba makes it (``_get_module_for_linking``, which cannot run
    while the library is being finalised): a copy whose own functions are ``linkonce_odr``."""
    mod = module.clone()
    for fn in mod.functions:
        if not fn.is_declaration and fn.linkage == ll.Linkage.external:
            fn.linkage = "linkonce_odr"
    return mod


def _localise_linked_copies(module) -> None:
    """Turn the module's linked copies (``linkonce_odr``, not its own exported functions) into
    local definitions."""
    for fn in module.functions:
        if not fn.is_declaration and fn.linkage == ll.Linkage.linkonce_odr:
            fn.linkage = "internal"


def install() -> None:
    """Patch numba's code libraries (idempotent). ``_finalize_final_module``: a library being
    finalised after its optimisation (not one loaded from the cache, whose shared module is given)
    has its linked copies made local first, and a link-only one is not handed to the JIT;
    ``serialize_using_object_code`` / ``_unserialize``: a link-only library is cached as its
    shared module's bitcode; ``JITCPUCodegen.set_env``: only for an environment in the JIT."""
    global _installed
    if _installed:
        return
    original = codegen.CPUCodeLibrary._finalize_final_module

    def _finalize_final_module(self):
        compiled_here = self._shared_module is None and any(True for _ in self._final_module.functions)
        if compiled_here:
            self._link_only = LINK_ONLY_SUPPORTED and _is_link_only(_own_functions(self._final_module))
            self._shared_module = _shared_module_of(self._final_module)
        if self._link_only:
            # numba's finalisation, less adding the module to the JIT (which makes machine code)
            self._finalize_dynamic_globals()
            self._verify_declare_only_symbols()
            self._finalized = True
            return None
        if compiled_here:
            _localise_linked_copies(self._final_module)
        return original(self)

    serialize = getattr(codegen.CPUCodeLibrary, "serialize_using_object_code", None)

    def serialize_using_object_code(self):
        if self._link_only:
            self._ensure_finalized()
            return (self.name, LINK_ONLY, self._get_module_for_linking().as_bitcode())
        return serialize(self)

    unserialize = getattr(getattr(codegen.CPUCodeLibrary, "_unserialize", None), "__func__", None)

    def _unserialize(cls, codegen_, state):
        name, kind, data = state
        if kind != LINK_ONLY:
            return unserialize(cls, codegen_, state)
        self = codegen_.create_library(name)
        self._shared_module = ll.parse_bitcode(data)
        self._final_module = self._shared_module
        self._link_only = True
        self._finalize_final_module()
        return self

    set_env = getattr(codegen.JITCPUCodegen, "set_env", None)

    def _set_env(self, env_name, env):
        # A link-only library's environment is not in the JIT: its callers' copies hold it.
        if self._engine.is_symbol_defined(env_name):
            set_env(self, env_name, env)

    codegen.CPUCodeLibrary._link_only = False  # set on a library found link-only
    codegen.CPUCodeLibrary._finalize_final_module = _finalize_final_module
    if LINK_ONLY_SUPPORTED:
        codegen.CPUCodeLibrary.serialize_using_object_code = serialize_using_object_code
        codegen.CPUCodeLibrary._unserialize = classmethod(_unserialize)
        codegen.JITCPUCodegen.set_env = _set_env
    _installed = True


install()
