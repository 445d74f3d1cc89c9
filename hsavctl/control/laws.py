"""One interface for every controller law, chosen in Python and compiled in (sim/rhs.py ``rhs_of``).

Every law, hsavctl's six kinds (control/dsc_nn.py, dsc_nominal.py, dsc_nn_cf.py, backstepping.py,
linear_law.py, open_loop.py) and a user's, is a law of hsavctl/law.py: found by its kind
(control/registry.py), its record built by control/plugin.py, its ``control`` compiled into
control/plugin.py's ``controls`` and bound into the right-hand side in Python: a run compiles
its own law only, and each law is cached on its own (docs/architecture.md, "Adding a controller
kind").
"""

from __future__ import annotations


def binding(law) -> tuple[str, object]:
    """(the name of the run's law in its compiled variants, its compiled ``controls``) for the law
    record ``law`` (control/plugin.py ``record``)."""
    from hsavctl.control import plugin

    found = plugin.binding_of(law)
    return found[1].name, found[1].controls
