"""Named indices of the plant state and of the packed parameter vector.

The compiled core works on flat float64 arrays; these module-level integers are read by numba as
compile-time constants. The plant state's indices (``V, GAMMA, H, ALPHA, Q, BETA, BETA_DOT``:
velocity [ft/s], flight-path angle [rad], altitude [ft], angle of attack [rad], pitch rate
[rad/s], throttle setting [-], throttle rate [1/s]) come from the closed-loop state's table in
hsavctl/declarations.py, where the plant comes first.
"""

from hsavctl.declarations import PLANT as _PLANT
from hsavctl.declarations import STATE as _STATE
from hsavctl.declare import Layout as _Layout

globals().update({k: v for k, v in _Layout(_STATE).constants().items() if k in _PLANT})
N_PLANT = len(_PLANT)

# Packed vehicle parameters p.
MASS = 0  # m [slug]
IYY = 1  # I_yy [slug ft^2]
AREA = 2  # S [ft^2]
CHORD = 3  # cbar [ft]
R_EARTH = 4  # R_E [ft]
MU = 5  # mu [ft^3/s^2]
RHO0 = 6  # sea-level density [slug/ft^3]
SCALE_HEIGHT = 7  # [ft]
CL0 = 8  # C_L = CL0 + CL1 alpha
CL1 = 9
CD0 = 10  # C_D = CD0 + CD1 alpha + CD2 alpha^2
CD1 = 11
CD2 = 12
CT_LO0 = 13  # C_T = CT_LO0 + CT_LO1 beta, beta < 1
CT_LO1 = 14
CT_HI0 = 15  # C_T = CT_HI0 + CT_HI1 beta, beta >= 1
CT_HI1 = 16
CMA0 = 17  # C_M(alpha) = CMA0 + CMA1 alpha + CMA2 alpha^2
CMA1 = 18
CMA2 = 19
CMQ0 = 20  # C_M(q) = cbar/(2V) q (CMQ0 + CMQ1 alpha + CMQ2 alpha^2)
CMQ1 = 21
CMQ2 = 22
CE = 23  # C_M(delta_e) = CE (delta_e - alpha)
ENGINE_ZETA = 24  # engine damping [-]
ENGINE_WN = 25  # engine natural frequency [rad/s]
SOS0 = 26  # a(h) = SOS0 + SOS1 h + SOS2 h^2 [ft/s]
SOS1 = 27
SOS2 = 28
N_PARAMS = 29
