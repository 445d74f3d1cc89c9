"""Named indices of the closed-loop state beyond the plant, the controller parameter vector c, the
auxiliary (algebraic) signals, the scratch space, the input vector and the divergence envelope,
the controller kinds' codes and the core's status codes, read by numba as constants. Every one is
derived at import from its table in hsavctl/declarations.py: edit the table, not this module
(docs/architecture.md)."""

from hsavctl import declarations as _D
from hsavctl.declare import Layout as _Layout
from hsavctl.declare import aux_constants as _aux_constants
from hsavctl.declare import kind_constants as _kind_constants
from hsavctl.declare import status_constants as _status_constants
from hsavctl.vehicle.layout import N_PARAMS, N_PLANT

STATE = _Layout(_D.STATE)
CTRL = _Layout(_D.CTRL)
SCRATCH = _Layout(_D.SCRATCH)
INPUT = _Layout(_D.INPUT)

# Closed-loop state y = [plant (7) | command filters | controller states | delay | actuators | weights]:
# H_REF ... THR_ACT, DELAY0 (the first of the N_MEAS Pade states, channels in the order of MEAS_STATE).
globals().update({k: v for k, v in STATE.constants().items() if k not in _D.PLANT})
N_FIXED = STATE.end  # the network weights follow: W_gf1, W_g1, W_gf3, W_g3
N_MEAS = len(_D.MEASURED)

# Controller parameter vector c: K1 ... ACT_TAU, then the blocks C_NOMINAL, C_LQR_K, C_X_TRIM, then
# the per-run blocks (profiles, noise) whose offsets the law's record carries (sim/records.py Sizes).
globals().update(CTRL.constants())
N_CTRL = CTRL.offset["C_NOMINAL"]  # the scalars
N_LQR = 9  # LQR state: the 7 plant states and the two error integrals
assert CTRL.offset["C_LQR_K"] - CTRL.offset["C_NOMINAL"] == N_PARAMS
assert CTRL.offset["C_X_TRIM"] - CTRL.offset["C_LQR_K"] == 2 * N_LQR

# Auxiliary signals written by the right-hand side (A_*, A_MEAS0, N_AUX).
globals().update(_aux_constants(_D.SIGNALS))

# Scratch space of one right-hand-side evaluation (S_NET_IN, S_TERMS, S_TRUE).
globals().update(SCRATCH.constants())
N_SCRATCH = SCRATCH.end
assert S_NET_IN == 0  # noqa: F821  (control/rbf.py reads the scaled inputs from the scratch's start)

# Input vector u (U_H_CMD ... U_NOISE_IDX).
globals().update(INPUT.constants())
N_INPUT = INPUT.end

# Divergence envelope (E_ALPHA_MAX ... E_V_MAX).
ENVELOPE = _Layout(_D.ENVELOPE)
globals().update(ENVELOPE.constants())
N_ENVELOPE = ENVELOPE.end

# Controller kinds (declarations.KINDS): KIND_OPEN_LOOP ... KIND_DSC_NN_CF, each its position in the
# table; CODE_OF_KIND (controller.kind -> code) and LAW_MODULES (code -> its law's module, control/laws.py).
globals().update(_kind_constants(_D.KINDS))
CODE_OF_KIND = {k.name: code for code, k in enumerate(_D.KINDS)}
LAW_MODULES = {code: f"hsavctl.control.{k.module}" for code, k in enumerate(_D.KINDS)}

# Actuator model codes (c[ELEV_MODEL], c[THR_MODEL]; declarations.ACTUATOR_MODELS).
ACT_IDEAL = _D.ACTUATOR_MODELS["ideal"]
ACT_FIRST_ORDER = _D.ACTUATOR_MODELS["first-order"]
ACT_SECOND_ORDER = _D.ACTUATOR_MODELS["second-order"]

# The optional state block (X_ELEV_RATE ... X_XI3), relative to its start Sizes.ext (sim/records.py).
OPTIONAL = _Layout(_D.OPTIONAL)
globals().update(OPTIONAL.constants())
N_EXT = OPTIONAL.end

# Status codes returned by the core (RunStats.status; declarations.STATUS): OK, NONFINITE, ALPHA_OUT,
# ALTITUDE_OUT, VELOCITY_OUT (diverged), STEP_FLOOR, STEP_BUDGET, STOPPED (failed).
globals().update(_status_constants(_D.STATUS))
