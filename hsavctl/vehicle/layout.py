"""Named indices of the plant state and of the packed vehicle parameter vector.

The compiled core works on flat float64 arrays; these module-level integers are read by numba as
compile-time constants. The plant state's indices (``V, GAMMA, H, ALPHA, Q, BETA, BETA_DOT``:
velocity [ft/s], flight-path angle [rad], altitude [ft], angle of attack [rad], pitch rate
[rad/s], throttle setting [-], throttle rate [1/s]) come from the closed-loop state's table in
hsavctl/declarations.py, where the plant comes first; the parameters' (``MASS ... SOS2``, and
``N_PLANT``, ``N_PARAMS``) from hsavctl/vehicle/table.py. Both are written out in
hsavctl/vehicle/layout_constants.py by tools/generate_layout_constants.py: edit the tables and
regenerate (tests/test_declarations.py checks that it is current).
"""

from hsavctl.vehicle.layout_constants import *  # noqa: F403  (every name is defined there, one a line)
