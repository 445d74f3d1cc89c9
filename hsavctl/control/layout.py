"""Named indices of the closed-loop state beyond the plant, the controller parameter vector c, the
auxiliary (algebraic) signals, the scratch space, the input vector and the divergence envelope,
the controller kinds' codes and the core's status codes, read by numba as constants. Every one comes
from its table in hsavctl/declarations.py and is written out in hsavctl/control/layout_constants.py
by tools/generate_layout_constants.py: edit the table and regenerate (tests/test_declarations.py
checks that it is current; docs/architecture.md)."""

from hsavctl import declarations as _D
from hsavctl.control.layout_constants import *  # noqa: F403  (every name is defined there, one a line)
from hsavctl.control.layout_constants import N_CTRL, S_NET_IN
from hsavctl.declare import Layout as _Layout
from hsavctl.vehicle.layout import N_PARAMS

STATE = _Layout(_D.STATE)
CTRL = _Layout(_D.CTRL)
SCRATCH = _Layout(_D.SCRATCH)
INPUT = _Layout(_D.INPUT)
ENVELOPE = _Layout(_D.ENVELOPE)
OPTIONAL = _Layout(_D.OPTIONAL)

# Closed-loop state y = [plant (7) | command filters | controller states | delay | actuators | weights]:
# H_REF ... THR_ACT, DELAY0 (the first of the N_MEAS Pade states, channels in the order of MEAS_STATE),
# N_FIXED. Controller parameter vector c: K1 ... ACT_TAU (N_CTRL scalars), then the blocks C_NOMINAL,
# C_LQR_K, C_X_TRIM, then the per-run blocks (profiles, noise) whose offsets the law's record carries
# (control/contract.py Sizes). Auxiliary signals A_*, A_MEAS0, N_AUX; scratch S_NET_IN ...; inputs U_H_CMD
# ... U_NOISE_IDX; envelope E_ALPHA_MAX ... E_V_MAX; the optional block X_ELEV_RATE ... X_XI3, N_EXT;
# the kinds' codes KIND_OPEN_LOOP ... (each its position in declarations.KINDS); the status codes OK ...
# STOPPED (RunStats.status: diverged, then failed): all in layout_constants.py.
N_LQR = 9  # LQR state: the 7 plant states and the two error integrals
assert CTRL.offset["C_NOMINAL"] == N_CTRL
assert CTRL.offset["C_LQR_K"] - CTRL.offset["C_NOMINAL"] == N_PARAMS
assert CTRL.offset["C_X_TRIM"] - CTRL.offset["C_LQR_K"] == 2 * N_LQR
assert S_NET_IN == 0  # control/rbf.py reads the scaled inputs from the scratch's start

# controller.kind -> code, and code -> its law's module (control/laws.py).
CODE_OF_KIND = {k.name: code for code, k in enumerate(_D.KINDS)}
LAW_MODULES = {code: f"hsavctl.control.{k.module}" for code, k in enumerate(_D.KINDS)}

# Actuator model codes (c[ELEV_MODEL], c[THR_MODEL]; declarations.ACTUATOR_MODELS).
ACT_IDEAL = _D.ACTUATOR_MODELS["ideal"]
ACT_FIRST_ORDER = _D.ACTUATOR_MODELS["first-order"]
ACT_SECOND_ORDER = _D.ACTUATOR_MODELS["second-order"]
