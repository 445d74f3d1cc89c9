"""One interface for every controller law, dispatched at compile time.

Each law module (control/dsc_nn.py, dsc_nominal.py, dsc_nn_cf.py, backstepping.py, linear_law.py, open_loop.py)
has a record ``Data`` (a NamedTuple of what the law needs beyond the parameter vector c, with a
class name of its own: numba names compiled functions by their argument types' names) and a
compiled ``controls(law, y, u, c, h_cmd, v_cmd, dy, aux, s)`` that returns the (elevator [rad],
throttle [-]) commands before saturation, writes the derivatives of its own states into ``dy``
and its signals into ``aux``. :func:`controls` picks the law by the type of ``law``: numba
compiles the core once per type, so a run compiles its own law only, and each kind is cached
on its own.

Adding a law: a module with ``Data`` and ``controls``, its line in ``KINDS`` of
hsavctl/declarations.py (its code and its line in ``LAWS`` follow), and its scenario model
(docs/architecture.md, "Adding a controller kind").
"""

from __future__ import annotations

import importlib

from numba import types
from numba.extending import overload

from hsavctl.control import layout as L

LAWS = L.LAW_MODULES  # code -> module, from declarations.KINDS


def law_module(kind: int):
    """The module of controller kind ``kind`` (a ``KIND_*`` code)."""
    return importlib.import_module(LAWS[kind])


def controls(law, y, u, c, h_cmd, v_cmd, dy, aux, s):
    """The commands of the law whose ``Data`` ``law`` is (compiled code only; see above)."""
    raise NotImplementedError("controls() is compiled only: call it from a numba function")


@overload(controls, inline="always")
def _controls(law, y, u, c, h_cmd, v_cmd, dy, aux, s):
    if not isinstance(law, types.BaseNamedTuple):
        return None
    cls = law.instance_class
    module = importlib.import_module(cls.__module__)
    if cls.__module__ not in LAWS.values() or getattr(module, "Data", None) is not cls:
        return None
    law_controls = module.controls

    def impl(law, y, u, c, h_cmd, v_cmd, dy, aux, s):
        return law_controls(law, y, u, c, h_cmd, v_cmd, dy, aux, s)

    return impl
