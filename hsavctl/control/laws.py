"""One interface for every controller law, chosen in Python and compiled in (sim/rhs.py ``rhs_of``).

Each law module (control/dsc_nn.py, dsc_nominal.py, dsc_nn_cf.py, backstepping.py, linear_law.py, open_loop.py)
has a record ``Data`` (a NamedTuple of what the law needs beyond the parameter vector c, with a
class name of its own: numba names compiled functions by their argument types' names) and a
compiled ``controls(law, y, u, c, h_cmd, v_cmd, dy, aux, s)`` that returns the (elevator [rad],
throttle [-]) commands before saturation, writes the derivatives of its own states into ``dy``
and its signals into ``aux``. :func:`module_of` finds the law by the type of ``law``, in
Python, and the right-hand side and the core are compiled with that law's ``controls`` bound
(sim/rhs.py ``rhs_of``): a run compiles its own law only, and each kind is cached on its own.

Adding a law: a module with ``Data`` and ``controls``, its line in ``KINDS`` of
hsavctl/declarations.py (its code and its line in ``LAWS`` follow), and its scenario model
(docs/architecture.md, "Adding a controller kind").
"""

from __future__ import annotations

import importlib

from hsavctl.control import layout as L

LAWS = L.LAW_MODULES  # code -> module, from declarations.KINDS


def law_module(kind: int):
    """The module of controller kind ``kind`` (a ``KIND_*`` code)."""
    return importlib.import_module(LAWS[kind])


def binding(law) -> tuple[str, object]:
    """(the name of the run's law in its compiled variants, its compiled ``controls``) for the law
    record ``law``: one of hsavctl's law modules (:func:`module_of`), or a law of hsavctl/law.py
    (control/plugin.py)."""
    from hsavctl.control import plugin

    found = plugin.binding_of(law)
    if found is not None:
        return found[1].name, found[1].controls
    module = module_of(law)
    return module.__name__.rsplit(".", 1)[-1], module.controls


def module_of(law):
    """The law module whose record ``Data`` ``law`` is (an instance or its class)."""
    cls = law if isinstance(law, type) else type(law)
    name = cls.__module__
    module = importlib.import_module(name) if name in LAWS.values() else None
    if module is None or getattr(module, "Data", None) is not cls:
        raise TypeError(f"{cls.__name__} is not the record of a controller law (control/laws.py LAWS)")
    return module
