"""Every vector of the compiled core, declared once: the closed-loop state, the controller
parameters c, the auxiliary signals with the recorded columns, the scratch space, the inputs and the
divergence envelope; and the controller kinds and the status codes the core returns.

From these tables come the index constants (vehicle/layout.py, control/layout.py build them at
import), ``typical_sizes`` and the packing of the state and of c (sim/driver.py), the output
rows (sim/recorder.py), the Parquet columns with their units (sim/columns.py) and the extra
Rerun series (io/recording.py), the law's record ``Sizes`` (sim/records.py), the kinds' codes with
the laws' modules and the status codes with their reasons. Adding a recorded signal is one line in
``SIGNALS``, a controller kind one in ``KINDS``, a status code one in ``STATUS``
(docs/architecture.md). Each ``fill`` reads the build context ``x`` of
``hsavctl.sim.driver.build_problem`` (scenario parts, the plant's trim ``tr``, the nominal trim
``trn``, the networks); unit strings use ``1`` for dimensionless.

The state's order is part of the results: the adaptive step's error norm is an RMS over all
states in order. The order of c, of the auxiliary slots and of the columns is free.
"""

from __future__ import annotations

import math

from hsavctl.declare import Entry, Kind, Signal, Status

_MEAS = ("V", "GAMMA", "H", "ALPHA", "Q")  # the measured plant states, in channel order
ACTUATOR_MODELS = {"ideal": 0, "first-order": 1, "second-order": 2}  # actuators.*_model -> c[ELEV_MODEL] etc.
_NETS = ("gf1", "g1", "gf3", "g3")
# What each network stands for in the strict-feedback form (paper eqs. 8-10): name, unit suffix, unit.
_TERMS = (("gf1", "rad", "rad", "f1/g1"), ("g1", "s", "s", "1/g1"), ("gf3", "rad", "rad", "f3/g3"),
          ("g3", "s2", "s^2", "1/g3"))


def _pick(dsc=None, linear=None, nn=None, other=0.0):
    """A fill: the value for the DSC-like kinds (dsc-nn, dsc-nn-cf, dsc-nominal, backstepping), the
    linear kind, the kinds with networks (dsc-nn, dsc-nn-cf), or ``other``."""
    def fill(x):
        if nn is not None and x.nn:
            return nn(x)
        if dsc is not None and x.dsc:
            return dsc(x)
        if linear is not None and x.linear:
            return linear(x)
        return other
    return fill


def _net(name: str, attr: str):
    return _pick(nn=lambda x: getattr(getattr(x.ctl.networks, name), attr))


def _inv_eta2(name: str):
    def inv(x):
        w = getattr(x.ctl.networks, name).width
        return 1.0 / (w * w)
    return _pick(nn=inv)


# The closed-loop state y: the plant (vehicle/model.py), the command filters, the controller's
# states, the sensors' delay, the actuators, then the networks' weights (their sizes per run).
# A new state: one Entry where it belongs, before the weights (its index constant appears in
# control/layout.py; its initial value is its fill, 0 without one). Record it with a Signal below.
STATE = (
    Entry("V", "ft/s", "velocity", fill=lambda x: x.x0[0], typical=1.0,
          label="velocity_ft_s", mode="phugoid / height", scale=10.0),
    Entry("GAMMA", "rad", "flight-path angle", fill=lambda x: x.x0[1],
          label="flight_path_angle_rad", mode="phugoid / height", scale=0.001),
    Entry("H", "ft", "altitude", fill=lambda x: x.x0[2], typical=1.0,
          label="altitude_ft", mode="phugoid / height", scale=100.0),
    Entry("ALPHA", "rad", "angle of attack", fill=lambda x: x.x0[3],
          label="angle_of_attack_rad", mode="short period", scale=0.001),
    Entry("Q", "rad/s", "pitch rate", fill=lambda x: x.x0[4],
          label="pitch_rate_rad_s", mode="short period", scale=0.001),
    Entry("BETA", "1", "throttle setting", fill=lambda x: x.x0[5],
          label="throttle", mode="engine", scale=0.01),
    Entry("BETA_DOT", "1/s", "throttle rate", fill=lambda x: x.x0[6],
          label="throttle_rate_1_s", mode="engine", scale=0.01),
    Entry("H_REF", "ft", "filtered altitude command h_d", fill=lambda x: x.tr.altitude_ft, typical=1.0,
          label="altitude_ref_ft", mode="command filter", scale=100.0),
    Entry("H_REF_D1", "ft/s", "h_d'", typical=1.0,
          label="altitude_ref_d1_ft_s", mode="command filter", scale=10.0),
    Entry("H_REF_D2", "ft/s^2", "h_d''", typical=1.0,
          label="altitude_ref_d2_ft_s2", mode="command filter", scale=1.0),
    Entry("V_REF", "ft/s", "filtered velocity command V_d", fill=lambda x: x.tr.velocity_ft_s, typical=1.0,
          label="velocity_ref_ft_s", mode="command filter", scale=10.0),
    Entry("V_REF_D1", "ft/s^2", "V_d'", typical=1.0,
          label="velocity_ref_d1_ft_s2", mode="command filter", scale=1.0),
    Entry("V_REF_D2", "ft/s^3", "V_d''", typical=1.0,
          label="velocity_ref_d2_ft_s3", mode="command filter", scale=0.1),
    Entry("Z2", "rad", "DSC filter state z2 (paper eq. 20), z2(0) = x2(0)", fill=lambda x: x.tr.pitch_angle_rad,
          label="z2_rad", mode="DSC filters", scale=0.001),
    Entry("Z3", "rad/s", "DSC filter state z3 (paper eq. 24), z3(0) = x3(0) = q(0) = 0",
          label="z3_rad_s", mode="DSC filters", scale=0.001),
    Entry("V_INT", "s", "integral of the scaled velocity error (starts at 0: without trim feed-forward the "
          "integrator builds the trim throttle up from zero)",
          label="velocity_error_integral_s", mode="velocity integrator", scale=1.0),
    Entry("H_INT", "ft*s", "integral of the altitude error h_d - h (linear controller)", typical=1.0,
          label="altitude_error_integral_ft_s", mode="altitude integrator", scale=100.0),
    # Pade states of the measurement delay, one per measured channel; the line starts in trim.
    Entry("DELAY_V", "ft/s", "delay state of the measured velocity", fill=lambda x: x.x0[0], typical=1.0,
          group="DELAY", label="delay_velocity_ft_s", mode="sensor delay", scale=10.0),
    Entry("DELAY_GAMMA", "rad", "delay state of the measured flight-path angle", fill=lambda x: x.x0[1],
          group="DELAY", label="delay_flight_path_angle_rad", mode="sensor delay", scale=0.001),
    Entry("DELAY_H", "ft", "delay state of the measured altitude", fill=lambda x: x.x0[2], typical=1.0,
          group="DELAY", label="delay_altitude_ft", mode="sensor delay", scale=100.0),
    Entry("DELAY_ALPHA", "rad", "delay state of the measured angle of attack", fill=lambda x: x.x0[3],
          group="DELAY", label="delay_angle_of_attack_rad", mode="sensor delay", scale=0.001),
    Entry("DELAY_Q", "rad/s", "delay state of the measured pitch rate", fill=lambda x: x.x0[4],
          group="DELAY", label="delay_pitch_rate_rad_s", mode="sensor delay", scale=0.001),
    Entry("ELEV_ACT", "rad", "rate-limited elevator actuator position", fill=lambda x: x.tr.elevator_rad,
          label="elevator_actuator_rad", mode="actuators", scale=0.001),
    Entry("THR_ACT", "1", "rate-limited throttle command", fill=lambda x: x.tr.throttle,
          label="throttle_actuator", mode="actuators", scale=0.01),
    # The networks' weights (dsc-nn), W_gf1, W_g1, W_gf3, W_g3; empty for the other kinds.
    *(Entry(f"W_{n.upper()}", "1", f"weights of the {n} network", size=None, fill=lambda x, n=n: x.weights[n],
            label=f"{n}_weight", mode=f"network {n}", scale=1e-3, record=((f"n_{n}", "length"),)) for n in _NETS),
    # -- actuators and dsc-nn-cf: the optional block (OPTIONAL below), after the weights and only in
    # the runs that use it (a second-order channel, or kind dsc-nn-cf): states always present would
    # count in the adaptive step's RMS error norm and change every other run's steps.
    Entry("EXT", "", "the optional block: second-order actuator rates, dsc-nn-cf's xi1..xi3 (start at 0)",
          size=None, fill=lambda x: [0.0] * len(OPTIONAL) if x.extended else [],
          label="optional", mode="actuators / compensation", scale=1e-3, record=(("ext", "offset or 0"),)),
)
PLANT = ("V", "GAMMA", "H", "ALPHA", "Q", "BETA", "BETA_DOT")  # the vehicle's own states, first

# The optional state block EXT, indices relative to its start (sim/records.py Sizes.ext).
OPTIONAL = (
    Entry("X_ELEV_RATE", "rad/s", "rate of the second-order elevator (control/actuators.py)",
          label="elevator_actuator_rate_rad_s"),
    Entry("X_THR_RATE", "1/s", "rate of the second-order throttle command channel", label="throttle_actuator_rate_1_s"),
    Entry("X_XI1", "rad", "dsc-nn-cf's compensating signal xi1 (control/dsc_nn_cf.py)", label="xi1_rad"),
    Entry("X_XI2", "rad", "dsc-nn-cf's compensating signal xi2", label="xi2_rad"),
    Entry("X_XI3", "rad/s", "dsc-nn-cf's compensating signal xi3", label="xi3_rad_s"),
)

# The controller parameter vector c: scalars, then blocks of fixed size, then blocks whose size
# is known per run (their offsets are integers in the law's record: each block's ``record`` names
# its fields of sim/records.py Sizes, the NamedTuple built from them, c's blocks' first).
# A new parameter: one Entry among the scalars, its fill reading the scenario; read it as c[L.NAME].
CTRL = (
    Entry("K1", "1/s", "DSC gain k1", fill=_pick(dsc=lambda x: x.ctl.altitude.k1)),
    Entry("K2", "1/s", "DSC gain k2", fill=_pick(dsc=lambda x: x.ctl.altitude.k2)),
    Entry("K3", "1/s", "DSC gain k3", fill=_pick(dsc=lambda x: x.ctl.altitude.k3)),
    Entry("TAU2", "s", "DSC filter time constant tau2", fill=_pick(dsc=lambda x: x.ctl.altitude.tau2_s)),
    Entry("TAU3", "s", "DSC filter time constant tau3", fill=_pick(dsc=lambda x: x.ctl.altitude.tau3_s)),
    Entry("K_H", "1/s", "guidance gain k_h", fill=_pick(dsc=lambda x: x.ctl.altitude.k_h)),
    *(Entry(f"GAMMA_{n.upper()}", "1", f"adaptation gain of {n} (a multiple of identity)", fill=_net(n, "gain"))
      for n in _NETS),
    *(Entry(f"SIGMA{i + 1}", "1", f"sigma-modification of {n}", fill=_net(n, "sigma")) for i, n in enumerate(_NETS)),
    Entry("KP", "1", "PI velocity loop: proportional gain", fill=_pick(dsc=lambda x: x.ctl.velocity.kp)),
    Entry("KI", "1/s", "PI velocity loop: integral gain", fill=_pick(dsc=lambda x: x.ctl.velocity.ki)),
    Entry("V_ERR_SCALE", "ft/s", "e = (V_d - V) / scale", fill=_pick(
        dsc=lambda x: x.ctl.velocity.error_scale_ft_s, linear=lambda x: x.ctl.velocity_error_scale_ft_s, other=1.0)),
    Entry("THROTTLE_FF", "1", "throttle feed-forward (nominal trim throttle or 0)", fill=_pick(
        dsc=lambda x: x.trn.throttle if x.ctl.velocity.trim_feedforward else 0.0)),
    Entry("ELEV_MIN", "rad", "elevator lower limit", fill=lambda x: math.radians(x.act.elevator_min_deg)),
    Entry("ELEV_MAX", "rad", "elevator upper limit", fill=lambda x: math.radians(x.act.elevator_max_deg)),
    Entry("THR_MIN", "1", "throttle command lower limit", fill=lambda x: x.act.throttle_min),
    Entry("THR_MAX", "1", "throttle command upper limit", fill=lambda x: x.act.throttle_max),
    Entry("FILTER_WN", "rad/s", "command filter natural frequency", fill=lambda x: x.cmd.filter.natural_frequency_rad_s),
    Entry("FILTER_ZETA", "1", "command filter damping", fill=lambda x: x.cmd.filter.damping),
    # Network input scaling s = (x - centre) / half_range.
    *(Entry(f"X{i + 1}_CENTRE", "rad" if i < 2 else "rad/s", f"centre of network input x{i + 1}",
            fill=_pick(nn=lambda x, i=i: x.nets.scale_centre[i])) for i in range(3)),
    *(Entry(f"X{i + 1}_HALF", "rad" if i < 2 else "rad/s", f"half range of network input x{i + 1}",
            fill=_pick(nn=lambda x, i=i: x.nets.scale_half[i], other=1.0)) for i in range(3)),
    *(Entry(f"INV_ETA2_{n.upper()}", "1", f"1 / eta^2 of {n} in scaled units", fill=_inv_eta2(n)) for n in _NETS),
    Entry("ELEV_TRIM", "rad", "trim elevator (the linear law's: its design point's)", fill=lambda x: (
        x.trn if x.linear else x.tr).elevator_rad),
    Entry("THR_TRIM", "1", "trim throttle (the linear law's: its design point's)", fill=lambda x: (
        x.trn if x.linear else x.tr).throttle),
    Entry("H_TRIM", "ft", "trim altitude", fill=lambda x: x.tr.altitude_ft),
    Entry("V_TRIM", "ft/s", "trim velocity", fill=lambda x: x.tr.velocity_ft_s),
    Entry("GAMMA_D_MAX", "1", "|k_h (h_d - h) / V| clamp, the sine of the largest gamma_d", fill=_pick(
        dsc=lambda x: math.sin(math.radians(x.ctl.altitude.max_flight_path_angle_ref_deg)), other=0.5)),
    Entry("NOISE_RATE", "Hz", "sensor sample rate", fill=lambda x: x.sens.sample_rate_hz),
    Entry("DELAY_S", "s", "measurement delay (0: none), first-order Pade", fill=lambda x: x.sens.delay_s),
    Entry("ELEV_RATE_MAX", "rad/s", "elevator rate limit (0: none)", fill=lambda x: (
        math.radians(x.act.elevator_rate_max_deg_s) if x.act.elevator_rate_max_deg_s else 0.0)),
    Entry("THR_RATE_MAX", "1/s", "throttle command rate limit (0: none)", fill=lambda x: x.act.throttle_rate_max_1_s or 0.0),
    Entry("ACT_TAU", "s", "time constant of the first-order actuators", fill=lambda x: x.act.rate_limit_time_constant_s),
    # -- actuator models (control/actuators.py) and dsc-nn-cf (control/dsc_nn_cf.py)
    Entry("ELEV_MODEL", "1", "elevator actuator model (ACTUATOR_MODELS)", fill=lambda x: ACTUATOR_MODELS[x.act.elevator_model]),
    Entry("THR_MODEL", "1", "throttle command channel's model", fill=lambda x: ACTUATOR_MODELS[x.act.throttle_model]),
    Entry("ELEV_WN", "rad/s", "natural frequency of the second-order elevator",
          fill=lambda x: x.act.elevator_natural_frequency_rad_s),
    Entry("ELEV_ZETA", "1", "damping of the second-order elevator", fill=lambda x: x.act.elevator_damping),
    Entry("THR_WN", "rad/s", "natural frequency of the second-order throttle command channel",
          fill=lambda x: x.act.throttle_natural_frequency_rad_s),
    Entry("THR_ZETA", "1", "damping of the second-order throttle command channel", fill=lambda x: x.act.throttle_damping),
    Entry("CF_THETA_RANGE", "rad", "dsc-nn-cf: half range of z2 about X2_CENTRE",
          fill=lambda x: math.radians(x.ctl.compensation.pitch_angle_range_deg) if x.cf else 0.0),
    Entry("CF_Q_MAX", "rad/s", "dsc-nn-cf: limit on |z2'| and |z3|",
          fill=lambda x: math.radians(x.ctl.compensation.pitch_rate_max_deg_s) if x.cf else 0.0),
    Entry("CF_A_MAX", "rad/s^2", "dsc-nn-cf: limit on |z3'|",
          fill=lambda x: math.radians(x.ctl.compensation.pitch_acceleration_max_deg_s2) if x.cf else 0.0),
    Entry("K_AW", "1/s", "dsc-nn-cf: anti-windup gain of the PI integrator",
          fill=lambda x: x.ctl.velocity.anti_windup_gain_1_s if x.cf else 0.0),
    # Blocks.
    Entry("C_NOMINAL", "", "the nominal vehicle's packed parameters (the controller's design model)", size=29,  # vehicle/layout.py N_PARAMS
          fill=lambda x: x.nominal),
    Entry("C_LQR_K", "", "linear controller gain K, 2 x N_LQR, row-major", size=2 * 9,
          fill=lambda x: x.lqr_k if x.linear else None),
    Entry("C_X_TRIM", "", "the nominal trim state (the plant's 7)", size=7, fill=lambda x: x.trn.state()),
    # Per axis [n_table, t_1..t_n, v_1..v_n, n_sine, (t_start, t_end, amplitude, omega, phase) x n_sine].
    Entry("PROF_H", "", "altitude command profile", size=None, fill=lambda x: x.prof_h,
          record=(("prof_h", "offset"),)),
    Entry("PROF_V", "", "velocity command profile", size=None, fill=lambda x: x.prof_v,
          record=(("prof_v", "offset"),)),
    Entry("NOISE", "", "sensor noise samples, N_MEAS per sample, each held 1/NOISE_RATE s", size=None,
          fill=lambda x: x.noise, record=(("noise_off", "offset"), ("noise_n", f"length/{len(_MEAS)}"))),
)

# The recorded columns, in the Parquet file's order, and the auxiliary signals that the
# right-hand side writes (a Signal with ``aux`` declares the slot; its column records it).
# A new recorded signal: one Signal here (aux="A_NAME", written as aux[L.A_NAME] = ...; or
# state="NAME" for a state of STATE); rerun=True also puts it in the recording.
SIGNALS = (
    Signal("time_s", "s", "simulated time", computed="time"),
    Signal("altitude_ft", "ft", "altitude h", state="H"),
    Signal("velocity_ft_s", "ft/s", "velocity V", state="V"),
    Signal("flight_path_angle_rad", "rad", "flight-path angle gamma", state="GAMMA"),
    Signal("angle_of_attack_rad", "rad", "angle of attack alpha", state="ALPHA"),
    Signal("pitch_angle_rad", "rad", "pitch angle theta = gamma + alpha",
           computed="sum:flight_path_angle_rad,angle_of_attack_rad"),
    Signal("pitch_rate_rad_s", "rad/s", "pitch rate q", state="Q"),
    Signal("throttle", "1", "engine throttle setting beta", state="BETA"),
    Signal("throttle_rate_1_s", "1/s", "engine throttle rate betadot", state="BETA_DOT"),
    Signal("elevator_rad", "rad", "applied elevator deflection delta_e (what the actuator delivers, inside its limits)",
           aux="A_ELEV"),
    Signal("elevator_cmd_rad", "rad", "elevator commanded by the controller (before saturation)", aux="A_ELEV_CMD"),
    Signal("throttle_cmd", "1", "applied throttle command beta_c (what the throttle channel delivers, inside its limits)",
           aux="A_THR_CMD"),
    Signal("throttle_cmd_raw", "1", "throttle command before saturation", aux="A_THR_CMD_RAW", rerun=True),
    Signal("altitude_cmd_ft", "ft", "unfiltered altitude command", aux="A_H_CMD"),
    Signal("velocity_cmd_ft_s", "ft/s", "unfiltered velocity command", aux="A_V_CMD"),
    Signal("altitude_ref_ft", "ft", "filtered altitude reference h_d", state="H_REF"),
    Signal("altitude_ref_rate_ft_s", "ft/s", "derivative of the filtered altitude reference", state="H_REF_D1"),
    Signal("velocity_ref_ft_s", "ft/s", "filtered velocity reference V_d", state="V_REF"),
    Signal("flight_path_angle_ref_rad", "rad", "flight-path angle demand gamma_d from guidance (paper eq. 7)",
           aux="A_GAMMA_D"),
    Signal("flight_path_angle_ref_rate_rad_s", "rad/s", "time derivative of gamma_d", aux="A_GAMMA_D_DOT"),
    Signal("velocity_error_ft_s", "ft/s", "velocity tracking error V_d - V", aux="A_V_ERR"),
    Signal("s1_rad", "rad", "DSC surface error S1 = x1 - gamma_d", aux="A_S1"),
    Signal("s2_rad", "rad", "DSC surface error S2 = x2 - z2", aux="A_S2"),
    Signal("s3_rad_s", "rad/s", "DSC surface error S3 = x3 - z3", aux="A_S3"),
    Signal("z2_rad", "rad", "first DSC filter state z2", state="Z2"),
    Signal("z3_rad_s", "rad/s", "second DSC filter state z3", state="Z3"),
    Signal("virtual_pitch_angle_rad", "rad", "virtual control x2_bar (paper eq. 17)", aux="A_X2BAR"),
    Signal("virtual_pitch_rate_rad_s", "rad/s", "virtual control x3_bar (paper eq. 23)", aux="A_X3BAR"),
    Signal("velocity_error_integral_s", "s", "integral of the scaled velocity error e_V", state="V_INT"),
    Signal("altitude_error_integral_ft_s", "ft*s", "integral of the altitude error h_d - h (linear controller)",
           state="H_INT"),
    Signal("mach", "1", "Mach number V / a(h)", computed="mach"),
    Signal("elevator_saturated", "1", "1 while the elevator command exceeds its limits", aux="A_ELEV_SAT"),
    Signal("throttle_saturated", "1", "1 while the throttle command exceeds its limits", aux="A_THR_SAT"),
    # What the controller sees (after delay and noise), one per measured channel (group A_MEAS).
    Signal("velocity_measured_ft_s", "ft/s", "velocity the controller sees (after delay and noise)",
           aux="A_MEAS_V", group="A_MEAS"),
    Signal("flight_path_angle_measured_rad", "rad", "flight-path angle the controller sees", aux="A_MEAS_GAMMA",
           group="A_MEAS"),
    Signal("altitude_measured_ft", "ft", "altitude the controller sees", aux="A_MEAS_H", group="A_MEAS"),
    Signal("angle_of_attack_measured_rad", "rad", "angle of attack the controller sees", aux="A_MEAS_ALPHA",
           group="A_MEAS"),
    Signal("pitch_rate_measured_rad_s", "rad/s", "pitch rate the controller sees", aux="A_MEAS_Q", group="A_MEAS"),
    *(Signal(f"{n}_weight_norm", "1", f"Euclidean norm of the W_{n} weights", computed=f"weight_norm:{k}")
      for k, n in enumerate(_NETS)),
    # -- the actuators' rates (control/actuators.py) and dsc-nn-cf's compensating signals
    Signal("elevator_rate_rad_s", "rad/s", "elevator rate the actuator delivers (0 for the ideal model)",
           aux="A_ELEV_RATE", rerun=True),
    Signal("throttle_cmd_rate_1_s", "1/s", "rate of the throttle command the throttle channel delivers "
           "(0 for the ideal model)", aux="A_THR_CMD_RATE", rerun=True),
    Signal("xi1_rad", "rad", "dsc-nn-cf compensating signal xi1 (S1 - xi1 is what the update laws see)",
           aux="A_XI1", rerun=True),
    Signal("xi2_rad", "rad", "dsc-nn-cf compensating signal xi2", aux="A_XI2", rerun=True),
    Signal("xi3_rad_s", "rad/s", "dsc-nn-cf compensating signal xi3 (S3 - xi3 is what the update laws see)",
           aux="A_XI3", rerun=True),
    # -- the networks judged (docs/design-choices.md, "Do the networks learn?"): the terms the DSC
    # kinds use for f1/g1, 1/g1, f3/g3, 1/g3 (the networks' outputs; dsc-nominal: the nominal model's;
    # 0 for the other kinds), the simulated plant's own (every kind), their differences, and the
    # parts of x2_bar and of the elevator command that those terms make (the rest is -k1 S1, -k3 S3).
    *(Signal(f"{n}_output_{u}", unit, f"the DSC's {what} term: the {n} network's output (dsc-nominal: the "
             f"nominal model's; 0 for other kinds)", aux=f"A_OUT_{n.upper()}") for n, u, unit, what in _TERMS),
    *(Signal(f"{n}_true_{u}", unit, f"{what} of the simulated plant at the state (what the {n} network stands for)",
             computed=f"true_term:{k}") for k, (n, u, unit, what) in enumerate(_TERMS)),
    *(Signal(f"{n}_error_{u}", unit, f"{n}_output_{u} - {n}_true_{u}: the approximation error",
             computed=f"diff:{n}_output_{u},{n}_true_{u}") for n, u, unit, what in _TERMS),
    Signal("z3_rate_rad_s2", "rad/s^2", "z3' = (x3_bar - z3) / tau3, the filtered virtual control's rate (DSC kinds)",
           aux="A_Z3_DOT"),
    Signal("virtual_pitch_angle_terms_rad", "rad", "the part of x2_bar the terms make: -gf1 + g1 gamma_d' "
           "(the rest, -k1 S1, is feedback)", computed="terms:gf1_output_rad,g1_output_s,flight_path_angle_ref_rate_rad_s"),
    Signal("elevator_cmd_terms_rad", "rad", "the part of the elevator command the terms make: -gf3 + g3 z3' "
           "(the rest, -k3 S3, is feedback)", computed="terms:gf3_output_rad,g3_output_s2,z3_rate_rad_s2"),
)

# The 16-slot scratch space of one right-hand-side evaluation (no allocation in the core).
SCRATCH = (
    Entry("S_NET_IN", "1", "the networks' scaled inputs (x - centre) / half_range; first: "
          "control/rbf.py's rbf_eval_update reads them from the start", size=3),
    Entry("S_SPARE", "", "unused", size=1),
    Entry("S_TERMS", "", "the nominal model's f1, g1, f3, g3 (dsc-nominal)", size=4),
    Entry("S_TRUE", "", "the true measured plant states, restored after the controller's call", size=len(_MEAS)),
    Entry("S_FREE", "", "free for a law's own use", size=3),
)

# The input vector u: the piecewise-constant commands of the current step.
INPUT = (
    Entry("U_H_CMD", "ft", "altitude command"),
    Entry("U_V_CMD", "ft/s", "velocity command"),
    Entry("U_ELEV_DELTA", "rad", "open-loop elevator change from trim"),
    Entry("U_THR_DELTA", "1", "open-loop throttle change from trim"),
    Entry("U_NOISE_IDX", "1", "index of the current sensor-noise sample"),
)

# The divergence envelope: the run stops "diverged" outside it (sim/integrators.py _check).
ENVELOPE = (
    Entry("E_ALPHA_MAX", "rad", "largest |angle of attack|",
          fill=lambda x: math.radians(x.scenario.simulation.divergence.max_abs_angle_of_attack_deg)),
    Entry("E_H_MIN", "ft", "lowest altitude",
          fill=lambda x: x.tr.altitude_ft - x.scenario.simulation.divergence.altitude_band_ft),
    Entry("E_H_MAX", "ft", "highest altitude",
          fill=lambda x: x.tr.altitude_ft + x.scenario.simulation.divergence.altitude_band_ft),
    Entry("E_V_MIN", "ft/s", "lowest velocity",
          fill=lambda x: x.tr.velocity_ft_s - x.scenario.simulation.divergence.velocity_band_ft_s),
    Entry("E_V_MAX", "ft/s", "highest velocity",
          fill=lambda x: x.tr.velocity_ft_s + x.scenario.simulation.divergence.velocity_band_ft_s),
)


def _v(path: str, factor: str | None = None, k: int | None = None):
    """A vehicle parameter's fill: the vehicle file's value at ``path`` (element ``k`` of a list),
    times (1 + delta) of the uncertainty ``factor`` when there is one."""
    def fill(x):
        value = x.vehicle
        for part in path.split("."):
            value = getattr(value, part)
        if k is not None:
            value = value[k]
        return value * x.factors[factor] if factor else value
    return fill


# The packed vehicle parameters p (vehicle/params.py pack; read by vehicle/model.py): the simulated
# plant, with the uncertainty applied, and the controller's nominal model (the C_NOMINAL block of
# c, without it). ``x`` is (vehicle, factors).
VEHICLE = (
    Entry("MASS", "slug", "mass m", fill=_v("mass_slug", "mass")),
    Entry("IYY", "slug*ft^2", "pitch moment of inertia I_yy", fill=_v("pitch_inertia_slug_ft2", "pitch_inertia")),
    Entry("AREA", "ft^2", "reference area S", fill=_v("reference_area_ft2")),
    Entry("CHORD", "ft", "mean aerodynamic chord cbar", fill=_v("mean_chord_ft")),
    Entry("R_EARTH", "ft", "radius of the Earth R_E", fill=_v("earth_radius_ft")),
    Entry("MU", "ft^3/s^2", "gravitational parameter mu", fill=_v("gravitational_parameter_ft3_s2")),
    Entry("RHO0", "slug/ft^3", "sea-level density", fill=_v("atmosphere.sea_level_density_slug_ft3", "density")),
    Entry("SCALE_HEIGHT", "ft", "density scale height", fill=_v("atmosphere.scale_height_ft")),
    # C_L = CL0 + CL1 alpha
    *(Entry(f"CL{k}", "1", f"lift coefficient, alpha^{k} term", fill=_v("aerodynamics.lift_alpha", "c_l", k))
      for k in range(2)),
    # C_D = CD0 + CD1 alpha + CD2 alpha^2
    *(Entry(f"CD{k}", "1", f"drag coefficient, alpha^{k} term", fill=_v("aerodynamics.drag_alpha", "c_d", k))
      for k in range(3)),
    # C_T = CT_LO0 + CT_LO1 beta for beta < 1, CT_HI0 + CT_HI1 beta for beta >= 1
    *(Entry(f"CT_LO{k}", "1", f"thrust coefficient below beta = 1, beta^{k} term",
            fill=_v("aerodynamics.thrust_below_one", "c_t", k)) for k in range(2)),
    *(Entry(f"CT_HI{k}", "1", f"thrust coefficient from beta = 1, beta^{k} term",
            fill=_v("aerodynamics.thrust_above_one", "c_t", k)) for k in range(2)),
    # C_M(alpha) = CMA0 + CMA1 alpha + CMA2 alpha^2
    *(Entry(f"CMA{k}", "1", f"pitching moment, alpha^{k} term", fill=_v("aerodynamics.moment_alpha", "c_m_alpha", k))
      for k in range(3)),
    # C_M(q) = cbar / (2 V) q (CMQ0 + CMQ1 alpha + CMQ2 alpha^2)
    *(Entry(f"CMQ{k}", "1", f"pitch-damping moment, alpha^{k} term",
            fill=_v("aerodynamics.moment_pitch_rate", "c_m_q", k)) for k in range(3)),
    # C_M(delta_e) = CE (delta_e - alpha)
    Entry("CE", "1", "elevator effectiveness c_e", fill=_v("aerodynamics.elevator_effectiveness", "c_e")),
    Entry("ENGINE_ZETA", "1", "engine damping", fill=_v("engine.damping")),
    Entry("ENGINE_WN", "rad/s", "engine natural frequency", fill=_v("engine.natural_frequency_rad_s")),
    # a(h) = SOS0 + SOS1 h + SOS2 h^2
    *(Entry(f"SOS{k}", "ft/s" if k == 0 else f"ft^{1 - k}/s", f"speed of sound, h^{k} term",
            fill=_v("atmosphere.speed_of_sound_ft_s", None, k)) for k in range(3)),
)

# The controller kinds: the scenario's controller.kind, the module of its law under hsavctl/control
# (control/laws.py), what it is. A kind's code KIND_<NAME> (control/layout.py) is its position:
# add a kind at the end (the scenario's model of it: config/controllers.py).
KINDS = (
    Kind("open-loop", "open_loop", "trim elevator and throttle plus scheduled changes"),
    Kind("dsc-nn", "dsc_nn", "the paper's dynamic surface controller with four RBF networks, PI velocity loop"),
    Kind("dsc-nominal", "dsc_nominal", "the same DSC with the nominal model's f1, g1, f3, g3 in place of the networks"),
    Kind("linear", "linear_law", "LQR with integral action, designed at trim"),
    Kind("backstepping", "backstepping", "the three DSC steps without filters, virtual controls differentiated "
         "analytically"),
    Kind("dsc-nn-cf", "dsc_nn_cf", "dsc-nn with command-filtered saturation compensation"),
)

# The status codes that the compiled core returns (RunStats.status; constants in control/layout.py,
# returned by sim/integrators.py), the reason a result gives, and whether the run diverged or failed.
STATUS = (
    Status("OK", 0, "", "ok"),
    Status("NONFINITE", 1, "the state became non-finite", "diverged"),
    Status("ALPHA_OUT", 2, "the angle of attack left the envelope", "diverged"),
    Status("ALTITUDE_OUT", 3, "the altitude left the envelope", "diverged"),
    Status("VELOCITY_OUT", 4, "the velocity left the envelope", "diverged"),
    Status("STEP_FLOOR", 5, "the step size fell below its floor of 1e-12 s (the tolerance cannot be met)", "failed"),
    Status("STEP_BUDGET", 6, "the step budget simulation.max_steps ran out", "failed"),
    Status("STOPPED", 7, "the wall-time budget simulation.max_wall_time_s ran out", "failed"),  # the stop flag
)

MEASURED = _MEAS
NETWORKS = _NETS
