"""Named indices of the closed-loop state beyond the plant, the controller parameter vector c, the
auxiliary (algebraic) signals, the scratch space, the input vector and the divergence envelope,
and the core's status codes, read by numba as constants. Every one comes
from its table in hsavctl/declarations.py and is written out in hsavctl/control/layout_constants.py
by tools/generate_layout_constants.py: edit the table and regenerate (tests/test_declarations.py
checks that it is current; docs/architecture.md)."""

from hsavctl import declarations as _D
from hsavctl.control.layout_constants import *  # noqa: F403  (every name is defined there, one a line)
from hsavctl.control.layout_constants import N_CTRL
from hsavctl.declare import Layout as _Layout
from hsavctl.vehicle.layout import N_PARAMS

STATE = _Layout(_D.STATE)
CTRL = _Layout(_D.CTRL)
SCRATCH = _Layout(_D.SCRATCH)
INPUT = _Layout(_D.INPUT)
ENVELOPE = _Layout(_D.ENVELOPE)
OPTIONAL = _Layout(_D.OPTIONAL)

# Closed-loop state y = [plant (7) | command filters | delay | actuators | optional block | law]:
# H_REF ... THR_ACT, DELAY0 (the first of the N_MEAS Pade states, channels in the order of MEAS_STATE),
# N_FIXED, then the per-run blocks (the second-order actuators' rates, the law's own states).
# Controller parameter vector c: ELEV_MIN ... THR_ZETA (N_CTRL scalars), then the block C_NOMINAL,
# then the per-run blocks (profiles, noise) whose offsets the law's record carries (control/contract.py
# Sizes). Auxiliary signals A_*, A_MEAS0, N_AUX; scratch S_TRUE, S_REF; inputs U_H_CMD ... U_NOISE_IDX;
# envelope E_ALPHA_MAX ... E_V_MAX; the optional block X_ELEV_RATE, X_THR_RATE, N_EXT; the status
# codes OK ... LAW_NONFINITE (RunStats.status: diverged, then failed): all in layout_constants.py.
assert CTRL.offset["C_NOMINAL"] == N_CTRL
assert CTRL.end - CTRL.offset["C_NOMINAL"] == N_PARAMS

# Actuator model codes (c[ELEV_MODEL], c[THR_MODEL]; declarations.ACTUATOR_MODELS).
ACT_IDEAL = _D.ACTUATOR_MODELS["ideal"]
ACT_FIRST_ORDER = _D.ACTUATOR_MODELS["first-order"]
ACT_SECOND_ORDER = _D.ACTUATOR_MODELS["second-order"]
