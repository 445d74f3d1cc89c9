"""Named indices of the closed-loop state beyond the plant, the controller parameter vector and
the auxiliary (algebraic) signals the right-hand side reports. Read by numba as constants."""

from hsavctl.vehicle.layout import N_PARAMS, N_PLANT

# Closed-loop state y = [plant (7) | command filters | controller states | network weights].
H_REF = N_PLANT + 0  # filtered altitude command h_d [ft]
H_REF_D1 = N_PLANT + 1  # h_d' [ft/s]
H_REF_D2 = N_PLANT + 2  # h_d'' [ft/s^2]
V_REF = N_PLANT + 3  # filtered velocity command V_d [ft/s]
V_REF_D1 = N_PLANT + 4
V_REF_D2 = N_PLANT + 5
Z2 = N_PLANT + 6  # DSC filter state z2 [rad] (paper eq. 20)
Z3 = N_PLANT + 7  # DSC filter state z3 [rad/s] (paper eq. 24)
V_INT = N_PLANT + 8  # integral of the scaled velocity error [s]
H_INT = N_PLANT + 9  # integral of the altitude error h_d - h (linear controller) [ft s]
DELAY0 = N_PLANT + 10  # Pade states of the measurement delay, one per measured channel (5)
ELEV_ACT = N_PLANT + 15  # rate-limited elevator actuator position [rad]
THR_ACT = N_PLANT + 16  # rate-limited throttle command [-]
N_FIXED = N_PLANT + 17  # network weights follow: W_gf1, W_g1, W_gf3, W_g3

# The measured channels: plant state indices (V, gamma, h, alpha, q), in the order of DELAY0...
N_MEAS = 5

# Controller kinds.
KIND_OPEN_LOOP = 0
KIND_DSC_NN = 1
KIND_DSC_NOMINAL = 2  # the same DSC with the nominal model's f1, g1, f3, g3 in place of the networks
KIND_LINEAR = 3  # LQR with integral action, designed at trim
KIND_BACKSTEPPING = 4  # the three DSC steps without filters, virtual controls differentiated analytically
KIND_DSC_NN_CF = 5  # dsc-nn with command-filtered saturation compensation (control/dsc_nn_cf.py)

# Input vector u: the piecewise-constant commands of the current step.
U_H_CMD = 0  # altitude command [ft]
U_V_CMD = 1  # velocity command [ft/s]
U_ELEV_DELTA = 2  # open-loop elevator change from trim [rad]
U_THR_DELTA = 3  # open-loop throttle change from trim [-]
U_NOISE_IDX = 4  # index of the current sensor-noise sample
N_INPUT = 5

# Controller parameter vector c.
K1 = 0
K2 = 1
K3 = 2
TAU2 = 3  # [s]
TAU3 = 4  # [s]
K_H = 5  # guidance gain [1/s]
GAMMA_GF1 = 6  # adaptation gains Gamma (scalar multiples of identity)
GAMMA_G1 = 7
GAMMA_GF3 = 8
GAMMA_G3 = 9
SIGMA1 = 10
SIGMA2 = 11
SIGMA3 = 12
SIGMA4 = 13
KP = 14  # PI velocity loop
KI = 15
V_ERR_SCALE = 16  # [ft/s] e = (V_d - V) / scale
THROTTLE_FF = 17  # throttle feed-forward (trim throttle or 0)
ELEV_MIN = 18  # [rad]
ELEV_MAX = 19
THR_MIN = 20
THR_MAX = 21
FILTER_WN = 22  # command filter [rad/s]
FILTER_ZETA = 23
X1_CENTRE = 24  # network input scaling: s = (x - centre) / half_range
X2_CENTRE = 25
X3_CENTRE = 26
X1_HALF = 27
X2_HALF = 28
X3_HALF = 29
INV_ETA2_GF1 = 30  # 1 / eta^2 in scaled units
INV_ETA2_G1 = 31
INV_ETA2_GF3 = 32
INV_ETA2_G3 = 33
N_GF1 = 34  # node counts (stored as floats)
N_G1 = 35
N_GF3 = 36
N_G3 = 37
ELEV_TRIM = 38  # [rad]
THR_TRIM = 39
H_TRIM = 40  # [ft]
V_TRIM = 41  # [ft/s]
GAMMA_D_MAX = 42  # |k_h (h_d - h) / V| clamp, as sin of the largest gamma_d
PROF_H = 43  # offset in c of the altitude command profile block (see below)
PROF_V = 44  # offset in c of the velocity command profile block
NOISE_OFF = 45  # offset in c of the sensor noise samples (N_MEAS per sample, held 1/NOISE_RATE s)
NOISE_N = 46  # number of noise samples (0: no noise)
NOISE_RATE = 47  # sensor sample rate [Hz]
DELAY_S = 48  # measurement delay [s] (0: none), first-order Pade
ELEV_RATE_MAX = 49  # elevator rate limit [rad/s] (0: none)
THR_RATE_MAX = 50  # throttle command rate limit [1/s] (0: none)
ACT_TAU = 51  # time constant of the first-order actuators [s]
# -- actuator models and dsc-nn-cf (control/actuators.py, control/dsc_nn_cf.py), appended:
ELEV_MODEL = 52  # elevator actuator model: ACT_IDEAL, ACT_FIRST_ORDER or ACT_SECOND_ORDER
THR_MODEL = 53  # throttle command channel's model
ELEV_WN = 54  # natural frequency of the second-order elevator [rad/s]
ELEV_ZETA = 55  # its damping [-]
THR_WN = 56  # the same for the throttle command channel [rad/s]
THR_ZETA = 57
EXT_OFF = 58  # offset in y of the optional state block (X_* below); 0: no block
CF_THETA_RANGE = 59  # dsc-nn-cf: half range of z2 about X2_CENTRE [rad]
CF_Q_MAX = 60  # dsc-nn-cf: limit on |z2'| and |z3| [rad/s]
CF_A_MAX = 61  # dsc-nn-cf: limit on |z3'| [rad/s^2]
K_AW = 62  # dsc-nn-cf: anti-windup gain of the PI integrator [1/s]
N_CTRL = 63

# Actuator model codes (c[ELEV_MODEL], c[THR_MODEL]).
ACT_IDEAL = 0
ACT_FIRST_ORDER = 1
ACT_SECOND_ORDER = 2

# The optional state block, after the network weights at y[c[EXT_OFF]:], present only when a run
# uses it (a second-order channel, or kind dsc-nn-cf): states always present would count in the
# adaptive integrators' RMS error norm and change every other run's steps.
X_ELEV_RATE = 0  # rate of the second-order elevator [rad/s]
X_THR_RATE = 1  # rate of the second-order throttle command channel [1/s]
X_XI1 = 2  # dsc-nn-cf's compensating signals xi1 [rad], xi2 [rad], xi3 [rad/s]
X_XI2 = 3
X_XI3 = 4
N_EXT = 5

# Blocks after the scalars of c:
C_NOMINAL = N_CTRL  # the nominal vehicle's packed parameters (the controller's design model)
C_LQR_K = C_NOMINAL + N_PARAMS  # linear controller gain K, 2 x N_LQR, row-major
N_LQR = 9  # LQR state: the 7 plant states and the two error integrals
C_X_TRIM = C_LQR_K + 2 * N_LQR  # the nominal trim state (7)
C_PROFILES = C_X_TRIM + N_PLANT  # command profiles: for each axis [n_table, t_1..t_n, v_1..v_n,
#   n_sine, (t_start, t_end, amplitude, omega, phase) x n_sine], offsets in PROF_H / PROF_V

# Auxiliary signals written by the right-hand side.
A_ELEV = 0  # applied elevator [rad]
A_ELEV_CMD = 1  # elevator before saturation [rad]
A_THR_CMD = 2  # applied throttle command [-]
A_THR_CMD_RAW = 3  # throttle command before saturation [-]
A_GAMMA_D = 4  # gamma_d [rad]
A_GAMMA_D_DOT = 5  # gamma_d' [rad/s]
A_S1 = 6
A_S2 = 7
A_S3 = 8
A_X2BAR = 9
A_X3BAR = 10
A_H_CMD = 11  # unfiltered altitude command [ft]
A_V_CMD = 12  # unfiltered velocity command [ft/s]
A_V_ERR = 13  # V_d - V [ft/s]
A_ELEV_SAT = 14  # 1 when the elevator is saturated
A_THR_SAT = 15
A_MEAS0 = 16  # measured V, gamma, h, alpha, q (what the controller sees)
# -- actuator rates and dsc-nn-cf's compensating signals, appended:
A_ELEV_RATE = 21  # elevator rate applied [rad/s] (0 for the ideal model)
A_THR_CMD_RATE = 22  # throttle command rate applied [1/s] (0 for the ideal model)
A_XI1 = 23  # dsc-nn-cf's xi1 [rad], xi2 [rad], xi3 [rad/s] (0 for the other kinds)
A_XI2 = 24
A_XI3 = 25
N_AUX = 26

# Divergence codes returned by the core.
OK = 0
NONFINITE = 1
ALPHA_OUT = 2
ALTITUDE_OUT = 3
VELOCITY_OUT = 4
STEP_FLOOR = 5  # the adaptive step fell below 1e-12 s
STEP_BUDGET = 6  # the step budget (stats[S_MAX_STEPS]) ran out
STOPPED = 7  # stats[S_STOP] was set by another thread (wall-time budget, SIGINT, SIGTERM)

# Inputs in the core's stats array, after its outputs 0..6.
S_STOP = 7  # nonzero: stop at the next step
S_MAX_STEPS = 8  # at most this many steps (accepted and rejected); 0: no limit
N_STATS = 9
