"""Named indices of the plant state and of the packed vehicle parameter vector, built at import from
the tables of hsavctl/declarations.py.

The compiled core works on flat float64 arrays; these module-level integers are read by numba as
compile-time constants. The plant state's indices (``V, GAMMA, H, ALPHA, Q, BETA, BETA_DOT``:
velocity [ft/s], flight-path angle [rad], altitude [ft], angle of attack [rad], pitch rate
[rad/s], throttle setting [-], throttle rate [1/s]) come from the closed-loop state's table in
hsavctl/declarations.py, where the plant comes first.
"""

from hsavctl.declarations import PLANT as _PLANT
from hsavctl.declarations import STATE as _STATE
from hsavctl.declarations import VEHICLE as _VEHICLE
from hsavctl.declare import Layout as _Layout

globals().update({k: v for k, v in _Layout(_STATE).constants().items() if k in _PLANT})
N_PLANT = len(_PLANT)

# The packed vehicle parameters p: MASS, IYY, ..., SOS2, from the table VEHICLE in
# hsavctl/declarations.py (name, unit, description and the vehicle file's field of each).
_P = _Layout(_VEHICLE)
globals().update(_P.constants())
N_PARAMS = _P.end
