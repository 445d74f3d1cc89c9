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

import numpy as np

from hsavctl.vehicle.layout_constants import *  # noqa: F403  (every name is defined there, one a line)
from hsavctl.vehicle.layout_constants import ALPHA, BETA, GAMMA, N_PLANT, H, V


def trim_state(velocity_ft_s: float, flight_path_angle_rad: float, altitude_ft: float, alpha_rad: float,
               throttle: float) -> np.ndarray:
    """The plant state at a trim: level in pitch rate and throttle rate, the rest as given."""
    x = np.zeros(N_PLANT)
    x[V], x[GAMMA], x[H], x[ALPHA], x[BETA] = velocity_ft_s, flight_path_angle_rad, altitude_ft, alpha_rad, throttle
    return x
