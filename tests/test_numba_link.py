"""Every module of hsavctl that compiles imports hsavctl/numba_link.py, so that each compiled
library runs its own copies of its callees whichever module compiles first (the reason is in
that module's docstring); tests/test_repro_first_run.py shows the numbers that follow. A library
that only compiled code calls gets no machine code of its own, and the cache keeps the IR its
callers link."""

from __future__ import annotations

import re

import numpy as np
from llvmlite.binding import Linkage, parse_bitcode

from hsavctl import numba_cache, numba_link

USES_NUMBA = re.compile(r"^(from numba|import numba)\b", re.M)


def test_every_compiling_module_installs_the_link_rule_before_it_compiles():
    compiling = [p for p in numba_cache.PACKAGE.rglob("*.py") if USES_NUMBA.search(p.read_text())]
    assert len(compiling) >= 10
    missing = [p.relative_to(numba_cache.PACKAGE).as_posix() for p in compiling
               if p.name not in ("numba_link.py", "numba_options.py")  # the rule itself, and what it imports
               and "from hsavctl import numba_link" not in p.read_text()]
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


def test_a_function_only_compiled_code_calls_has_no_machine_code_and_caches_its_linked_ir():
    from numba import njit
    from numba.core.registry import cpu_target

    from hsavctl.control import layout as L
    from hsavctl.sim import integrators
    from hsavctl.vehicle.layout import H

    @njit
    def check(y, env):  # a caller of a link-only library: it runs the copy it links
        return integrators._check(y, env)

    env = np.zeros(L.N_ENVELOPE)
    env[[L.E_ALPHA_MAX, L.E_H_MAX, L.E_V_MAX]] = 1.0
    env[[L.E_H_MIN, L.E_V_MIN]] = -1.0
    y = np.zeros(L.N_FIXED)
    assert check(y, env) == L.OK
    y[H] = 2.0
    assert check(y, env) == L.ALTITUDE_OUT

    assert numba_link.LINK_ONLY_SUPPORTED  # this numba has what link-only libraries use
    cres = integrators._check.overloads[integrators._check.signatures[0]]
    lib = cres.library
    assert lib._link_only  # INTERNAL: no entry point for Python or C
    assert not lib._final_module._owned  # never handed to the JIT: no machine code made
    kind_name, kind, data = lib.serialize_using_object_code()  # what numba's cache stores
    assert kind == numba_link.LINK_ONLY
    again = cpu_target.target_context.codegen().unserialize_library((kind_name, kind, data))
    # what callers link: the shared module's bitcode, as numba's own cache keeps it beside the object code
    assert data == lib._get_module_for_linking().as_bitcode()
    assert again._link_only and str(again._get_module_for_linking()) == str(parse_bitcode(data))

    caller = check.overloads[check.signatures[0]].library
    assert not caller._link_only and caller._final_module._owned  # an entry point: machine code
