"""Every module of hsavctl that compiles imports hsavctl/numba_link.py, so that each compiled
library runs its own copies of its callees whichever module compiles first (the reason is in
that module's docstring); tests/test_repro_first_run.py shows the numbers that follow."""

from __future__ import annotations

import re

from llvmlite.binding import Linkage

from hsavctl import numba_cache, numba_link

USES_NUMBA = re.compile(r"^(from numba|import numba)\b", re.M)


def test_every_compiling_module_installs_the_link_rule_before_it_compiles():
    compiling = [p for p in numba_cache.PACKAGE.rglob("*.py") if USES_NUMBA.search(p.read_text())]
    assert len(compiling) >= 10
    missing = [p.relative_to(numba_cache.PACKAGE).as_posix() for p in compiling
               if p.name != "numba_link.py" and "from hsavctl import numba_link" not in p.read_text()]
    assert missing == []


def test_a_compiled_library_holds_its_callees_as_local_copies():
    from numba import njit

    @njit
    def callee(n):  # recursive: LLVM keeps a copy of it in its caller's library
        if n < 2:
            return n
        return callee(n - 1) + callee(n - 2)

    @njit
    def caller(n):
        return callee(n) + 1

    assert caller(10) == 56
    lib = caller.overloads[caller.signatures[0]].library
    linkage = {fn.name: fn.linkage for fn in lib._final_module.functions if not fn.is_declaration}
    callee_name = callee.overloads[callee.signatures[0]].fndesc.mangled_name
    own = caller.overloads[caller.signatures[0]].fndesc.mangled_name
    assert linkage[callee_name] == Linkage.internal  # its own copy, not a weak symbol
    assert linkage[own] == Linkage.external
    assert Linkage.linkonce_odr not in linkage.values()
    shared = {fn.name: fn.linkage for fn in lib._get_module_for_linking().functions if not fn.is_declaration}
    assert shared[own] == Linkage.linkonce_odr  # what callers link is numba's own form
    assert numba_link._installed
