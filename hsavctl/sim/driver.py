"""Build the core's arrays from a validated scenario, run the compiled core, and return the
outcome as a value: the time series as named columns, a status and its reason."""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field

import numpy as np

from hsavctl.config.schema import (BacksteppingController, DscNnCfController, DscNnController, DscNominalController,
                                   LinearController, OpenLoopController, Profile, Scenario)
from hsavctl.control import layout as L
from hsavctl.control import laws
from hsavctl.control.weights import NetworkSet, build_networks
from hsavctl.sim import core
from hsavctl.vehicle import layout as P
from hsavctl.vehicle.params import Vehicle, pack
from hsavctl.vehicle.trim import Trim, trim

KINDS = {"open-loop": L.KIND_OPEN_LOOP, "dsc-nn": L.KIND_DSC_NN, "dsc-nominal": L.KIND_DSC_NOMINAL,
         "linear": L.KIND_LINEAR, "backstepping": L.KIND_BACKSTEPPING, "dsc-nn-cf": L.KIND_DSC_NN_CF}

ACTUATOR_MODELS = {"ideal": L.ACT_IDEAL, "first-order": L.ACT_FIRST_ORDER, "second-order": L.ACT_SECOND_ORDER}

INTEGRATORS = {"rk4": core.INTEGRATOR_RK4, "dopri5": core.INTEGRATOR_DOPRI5, "tsit5": core.INTEGRATOR_TSIT5}


def typical_sizes(n: int) -> np.ndarray:
    """A typical size of each state, times the tolerance the absolute error allowed for it."""
    sz = np.full(n, 1e-2)  # angles [rad], rates [rad/s], throttle, filter states, weights
    sz[[P.V, P.H, L.H_REF, L.H_REF_D1, L.H_REF_D2, L.V_REF, L.V_REF_D1, L.V_REF_D2, L.H_INT,
        L.DELAY0 + 0, L.DELAY0 + 2]] = 1.0  # ft, ft/s, ft s
    return sz


STATUS_REASON = {
    L.OK: "",
    L.NONFINITE: "the state became non-finite",
    L.ALPHA_OUT: "the angle of attack left the envelope",
    L.ALTITUDE_OUT: "the altitude left the envelope",
    L.VELOCITY_OUT: "the velocity left the envelope",
    L.STEP_FLOOR: "the step size fell below its floor of 1e-12 s (the tolerance cannot be met)",
    L.STEP_BUDGET: "the step budget simulation.max_steps ran out",
    L.STOPPED: "the wall-time budget simulation.max_wall_time_s ran out",
}
FAILED_CODES = (L.STEP_FLOOR, L.STEP_BUDGET, L.STOPPED)  # the run did not finish: failed, not diverged
_POLL_S = 0.05  # how often the waiting thread checks the wall-time budget and takes signals


@dataclass
class CoreProblem:
    """Everything the compiled core needs, as arrays (built once per run, outside the loop)."""

    kind: int
    y0: np.ndarray
    plant: np.ndarray  # packed plant parameters, uncertainty applied
    nominal: np.ndarray  # packed nominal parameters (the controller's design model)
    ctrl: np.ndarray
    centres: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]  # each (d, N), transposed
    law: tuple  # the law's Data record (control/laws.py): its type selects the compiled law
    events: tuple[np.ndarray, ...]  # h_t, h_v, V_t, V_v, el_t, el_v, th_t, th_v
    breaks: np.ndarray
    envelope: np.ndarray
    duration_s: float
    integrator: int
    dense_output: bool  # the scenario's request; the core applies it to tsit5 only
    step_s: float
    rtol: float
    atol: np.ndarray
    output_dt_s: float
    n_rows: int
    trim: Trim
    networks: NetworkSet | None = None


@dataclass
class SimulationResult:
    columns: dict[str, np.ndarray]
    status: str  # "ok" | "diverged" | "failed" (a budget ran out, the step size fell below its floor)
    reason: str
    stop_time_s: float
    steps: int
    elevator_saturated_s: float
    throttle_saturated_s: float
    trim: Trim
    sim_wall_time_s: float
    info: dict = field(default_factory=dict)


def _events(items, time_attr: str, value_attr: str, scale: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    t = np.array([getattr(e, time_attr) for e in items], dtype=np.float64)
    v = np.array([getattr(e, value_attr) * scale for e in items], dtype=np.float64)
    return t, v


def _transposed(centres: np.ndarray) -> np.ndarray:
    """Centres (N, d) as the core wants them: (d, N), each coordinate contiguous."""
    return np.ascontiguousarray(centres.T)


def _noise_block(scenario: Scenario) -> np.ndarray:
    """Sensor noise samples (n x 5, flattened) drawn from the scenario's seed, or empty."""
    sens = scenario.sensors
    if not sens.noise.any():
        return np.zeros(0)
    n = int(math.floor(scenario.simulation.duration_s * sens.sample_rate_hz + 1e-9)) + 1
    sd = sens.noise
    sigma = np.array([sd.velocity_ft_s, math.radians(sd.flight_path_angle_deg), sd.altitude_ft,
                      math.radians(sd.angle_of_attack_deg), math.radians(sd.pitch_rate_deg_s)])
    rng = np.random.default_rng(sens.seed)
    return (rng.standard_normal((n, L.N_MEAS)) * sigma).ravel()


def _profile_block(profile: Profile) -> tuple[np.ndarray, np.ndarray]:
    """The profile packed for the core (see control/layout.py), and its kinks (step boundaries)."""
    pieces = []  # piecewise-linear parts as (times, values), each 0 before and held after
    for r in profile.ramps:
        pieces.append((np.array([r.time_s, r.time_s + r.duration_s]), np.array([0.0, r.change])))
    if profile.table:
        tab = np.asarray(profile.table, dtype=np.float64)
        t, v = tab[:, 0], tab[:, 1]
        if v[0] != 0.0:  # a jump from 0 to the first value at the first time
            t, v = np.concatenate([[t[0]], t]), np.concatenate([[0.0], v])
        pieces.append((t, v))
    if pieces:
        knots = np.unique(np.concatenate([p[0] for p in pieces]))
        # Where a table jumps (repeated time), keep both sides: evaluate just before and at the knot.
        times, values = [], []
        for k in knots:
            before = sum(_pl(pt, pv, k, left=True) for pt, pv in pieces)
            at = sum(_pl(pt, pv, k, left=False) for pt, pv in pieces)
            if before != at:
                times.append(k)
                values.append(before)
            times.append(k)
            values.append(at)
        table_t, table_v = np.array(times), np.array(values)
    else:
        knots = table_t = table_v = np.zeros(0)
    sines = []
    for sn in profile.sinusoids:
        end = math.inf if sn.duration_s is None else sn.time_s + sn.duration_s
        sines.append([sn.time_s, end, sn.amplitude, sn.frequency_rad_s, math.radians(sn.phase_deg)])
    sine_knots = [v for sn in sines for v in sn[:2] if math.isfinite(v)]
    block = np.concatenate([[float(table_t.size)], table_t, table_v, [float(len(sines))],
                            np.array(sines, dtype=np.float64).ravel()])
    block[~np.isfinite(block)] = 1e300  # an open end
    return block, np.concatenate([knots, np.array(sine_knots)])


def _pl(t: np.ndarray, v: np.ndarray, x: float, left: bool) -> float:
    """Value of the piecewise-linear (t, v) at x, 0 before t[0] and held after t[-1]: the limit
    from the left or from the right (they differ where a time repeats: a jump)."""
    n = len(t)
    if left:
        if x <= t[0]:
            return 0.0
        i = int(np.searchsorted(t, x, side="left"))  # t[i-1] < x <= t[i]
    else:
        if x < t[0]:
            return 0.0
        i = int(np.searchsorted(t, x, side="right"))  # t[i-1] <= x < t[i]
    if i >= n:
        return float(v[-1])
    ta, tb = t[i - 1], t[i]
    return float(v[i - 1] + (v[i] - v[i - 1]) * (x - ta) / (tb - ta))


def check_trim(scenario: Scenario, vehicle: Vehicle) -> Trim:
    """The plant's trim at the scenario's initial condition; raises TrimError where none exists."""
    ini = scenario.initial
    return trim(pack(vehicle, scenario.uncertainty), ini.altitude_ft, ini.velocity_ft_s,
                math.radians(ini.flight_path_angle_deg))


def build_problem(scenario: Scenario, vehicle: Vehicle) -> CoreProblem:
    """Trim the simulated plant at the initial condition, pack the controller (designed on the
    nominal model at its own trim), fit the networks, and lay out the initial state."""
    nominal = pack(vehicle)
    plant = pack(vehicle, scenario.uncertainty)
    ini = scenario.initial
    gamma0 = math.radians(ini.flight_path_angle_deg)
    tr = trim(plant, ini.altitude_ft, ini.velocity_ft_s, gamma0)  # the real vehicle starts trimmed
    tr_nominal = trim(nominal, ini.altitude_ft, ini.velocity_ft_s, gamma0)  # the controller's design point

    ctl = scenario.controller
    act = scenario.actuators
    cmd = scenario.commands
    prof_h, knots_h = _profile_block(cmd.altitude_profile)
    prof_v, knots_v = _profile_block(cmd.velocity_profile)
    noise = _noise_block(scenario)
    c = np.zeros(L.C_PROFILES + prof_h.size + prof_v.size + noise.size)
    c[L.C_NOMINAL:L.C_NOMINAL + P.N_PARAMS] = nominal
    c[L.C_X_TRIM:L.C_X_TRIM + P.N_PLANT] = tr_nominal.state()
    c[L.PROF_H] = L.C_PROFILES
    c[L.PROF_V] = L.C_PROFILES + prof_h.size
    c[L.C_PROFILES:L.C_PROFILES + prof_h.size] = prof_h
    c[L.C_PROFILES + prof_h.size:L.C_PROFILES + prof_h.size + prof_v.size] = prof_v
    sens = scenario.sensors
    c[L.NOISE_OFF] = L.C_PROFILES + prof_h.size + prof_v.size
    c[L.NOISE_N] = noise.size // L.N_MEAS
    c[L.NOISE_RATE] = sens.sample_rate_hz
    c[int(c[L.NOISE_OFF]):] = noise
    c[L.DELAY_S] = sens.delay_s
    act = scenario.actuators
    c[L.ELEV_RATE_MAX] = math.radians(act.elevator_rate_max_deg_s) if act.elevator_rate_max_deg_s else 0.0
    c[L.THR_RATE_MAX] = act.throttle_rate_max_1_s or 0.0
    c[L.ACT_TAU] = act.rate_limit_time_constant_s
    c[L.ELEV_MODEL] = ACTUATOR_MODELS[act.elevator_model]
    c[L.THR_MODEL] = ACTUATOR_MODELS[act.throttle_model]
    c[L.ELEV_WN], c[L.ELEV_ZETA] = act.elevator_natural_frequency_rad_s, act.elevator_damping
    c[L.THR_WN], c[L.THR_ZETA] = act.throttle_natural_frequency_rad_s, act.throttle_damping
    c[L.ELEV_MIN] = math.radians(act.elevator_min_deg)
    c[L.ELEV_MAX] = math.radians(act.elevator_max_deg)
    c[L.THR_MIN] = act.throttle_min
    c[L.THR_MAX] = act.throttle_max
    c[L.FILTER_WN] = scenario.commands.filter.natural_frequency_rad_s
    c[L.FILTER_ZETA] = scenario.commands.filter.damping
    c[L.ELEV_TRIM] = tr.elevator_rad
    c[L.THR_TRIM] = tr.throttle
    c[L.H_TRIM] = tr.altitude_ft
    c[L.V_TRIM] = tr.velocity_ft_s
    c[L.V_ERR_SCALE] = 1.0
    c[L.X1_HALF] = c[L.X2_HALF] = c[L.X3_HALF] = 1.0
    c[L.GAMMA_D_MAX] = 0.5

    nets = None
    weights0 = np.zeros(0)
    centres = tuple(np.zeros((d, 1)) for d in (2, 2, 3, 2))
    if isinstance(ctl, (DscNnController, DscNominalController, BacksteppingController, DscNnCfController)):
        a, vl = ctl.altitude, ctl.velocity
        c[L.K1], c[L.K2], c[L.K3] = a.k1, a.k2, a.k3
        c[L.TAU2], c[L.TAU3], c[L.K_H] = a.tau2_s, a.tau3_s, a.k_h
        c[L.GAMMA_D_MAX] = math.sin(math.radians(a.max_flight_path_angle_ref_deg))
        c[L.KP], c[L.KI] = vl.kp, vl.ki
        c[L.V_ERR_SCALE] = vl.error_scale_ft_s
        c[L.THROTTLE_FF] = tr_nominal.throttle if vl.trim_feedforward else 0.0
    if isinstance(ctl, LinearController):
        from hsavctl.control.linear import lqr_gain

        c[L.V_ERR_SCALE] = ctl.velocity_error_scale_ft_s
        c[L.ELEV_TRIM] = tr_nominal.elevator_rad  # the design point, not the (unknown) plant trim
        c[L.THR_TRIM] = tr_nominal.throttle
        k = lqr_gain(ctl, nominal, tr_nominal)
        c[L.C_LQR_K:L.C_LQR_K + 2 * L.N_LQR] = k.ravel()
    if isinstance(ctl, DscNnCfController):  # its limits (docs/actuators-and-saturation.md, section 3)
        cp = ctl.compensation
        c[L.CF_THETA_RANGE] = math.radians(cp.pitch_angle_range_deg)
        c[L.CF_Q_MAX] = math.radians(cp.pitch_rate_max_deg_s)
        c[L.CF_A_MAX] = math.radians(cp.pitch_acceleration_max_deg_s2)
        c[L.K_AW] = ctl.velocity.anti_windup_gain_1_s
    if isinstance(ctl, (DscNnController, DscNnCfController)):
        nw = ctl.networks
        for i, name in enumerate(("gf1", "g1", "gf3", "g3")):
            net = getattr(nw, name)
            c[L.GAMMA_GF1 + i] = net.gain
            c[L.SIGMA1 + i] = net.sigma
            c[L.INV_ETA2_GF1 + i] = 1.0 / (net.width * net.width)
            c[L.N_GF1 + i] = net.nodes
        nets = build_networks(nw, nominal, tr_nominal)
        c[L.X1_CENTRE:L.X3_CENTRE + 1] = nets.scale_centre
        c[L.X1_HALF:L.X3_HALF + 1] = nets.scale_half
        centres = tuple(_transposed(nets.centres[n]) for n in ("gf1", "g1", "gf3", "g3"))
        weights0 = np.concatenate([nets.weights[n] for n in ("gf1", "g1", "gf3", "g3")])

    # The optional block after the weights (control/layout.py, X_*): only for a run that uses it,
    # so that every other run keeps its state vector, and with it its steps, bit for bit.
    extended = isinstance(ctl, DscNnCfController) or "second-order" in (act.elevator_model, act.throttle_model)
    y0 = np.zeros(L.N_FIXED + weights0.size + (L.N_EXT if extended else 0))
    c[L.EXT_OFF] = L.N_FIXED + weights0.size if extended else 0.0
    y0[: P.N_PLANT] = tr.state()
    y0[L.H_REF] = tr.altitude_ft
    y0[L.V_REF] = tr.velocity_ft_s
    y0[L.Z2] = tr.pitch_angle_rad  # z2(0) = x2(0) (paper eq. 20)
    y0[L.Z3] = 0.0  # z3(0) = x3(0) = q(0)
    # V_INT starts at 0: without trim feed-forward the integrator builds the trim throttle up
    # from zero (the paper's command filter).
    y0[L.N_FIXED:L.N_FIXED + weights0.size] = weights0  # the optional block starts at rest: rates and xi 0
    for ch, i in enumerate(core.MEAS_STATE):
        y0[L.DELAY0 + ch] = y0[i]  # the delay line starts in trim
    y0[L.ELEV_ACT] = tr.elevator_rad
    y0[L.THR_ACT] = tr.throttle

    h_t, h_v = _events(cmd.altitude, "time_s", "step_ft")
    v_t, v_v = _events(cmd.velocity, "time_s", "step_ft_s")
    if isinstance(ctl, OpenLoopController):
        e_t, e_v = _events(ctl.elevator, "time_s", "delta_deg", math.pi / 180.0)
        t_t, t_v = _events(ctl.throttle, "time_s", "delta")
    else:
        e_t = e_v = t_t = t_v = np.zeros(0)
    sample_times = (np.arange(1, noise.size // L.N_MEAS) / scenario.sensors.sample_rate_hz
                    if noise.size else np.zeros(0))
    breaks = np.unique(np.concatenate([h_t, v_t, e_t, t_t, knots_h, knots_v, sample_times]))
    breaks = breaks[(breaks > 0.0) & (breaks < scenario.simulation.duration_s)]

    sim = scenario.simulation
    dv = sim.divergence
    env = np.zeros(core.N_ENVELOPE)
    env[core.E_ALPHA_MAX] = math.radians(dv.max_abs_angle_of_attack_deg)
    env[core.E_H_MIN] = tr.altitude_ft - dv.altitude_band_ft
    env[core.E_H_MAX] = tr.altitude_ft + dv.altitude_band_ft
    env[core.E_V_MIN] = tr.velocity_ft_s - dv.velocity_band_ft_s
    env[core.E_V_MAX] = tr.velocity_ft_s + dv.velocity_band_ft_s

    out_dt = 1.0 / sim.output_rate_hz
    n_rows = int(round(sim.duration_s * sim.output_rate_hz)) + 1
    kind = KINDS[ctl.kind]
    data = laws.law_module(kind).Data
    if kind in (L.KIND_DSC_NN, L.KIND_DSC_NOMINAL, L.KIND_DSC_NN_CF):
        law = data(*centres)
    else:
        law = data(kind)
    return CoreProblem(
        kind=kind, y0=y0, plant=plant, nominal=nominal, ctrl=c, centres=centres, law=law,
        events=(h_t, h_v, v_t, v_v, e_t, e_v, t_t, t_v), breaks=breaks, envelope=env,
        duration_s=sim.duration_s, integrator=INTEGRATORS[sim.integrator],
        dense_output=sim.dense_output, step_s=sim.step_s,
        rtol=sim.tolerance, atol=sim.tolerance * typical_sizes(y0.size), output_dt_s=out_dt, n_rows=n_rows, trim=tr,
        networks=nets)


def run_problem(prob: CoreProblem, *, max_steps: int = 0,
                max_wall_time_s: float | None = None) -> tuple[np.ndarray, int, np.ndarray, float]:
    """Run the compiled core; returns (output (N_COLS x rows), status code, stats, wall time [s]).

    The core runs on a thread (it releases the GIL) while this one waits in steps of 50 ms: past
    ``max_wall_time_s``, or when a signal's handler raises here (Ctrl-C's KeyboardInterrupt, or
    what a SIGTERM handler raises), it sets the core's stop flag, which the core reads every step,
    waits for it and lets the exception go on.
    """
    out = np.full((core.N_COLS, prob.n_rows), np.nan)  # signal-major: each column a contiguous row
    stats = np.zeros(L.N_STATS)
    stats[L.S_MAX_STEPS] = max_steps
    result: list[int] = []

    def call() -> None:
        result.append(core.simulate(prob.law, prob.integrator, prob.dense_output, prob.y0, prob.duration_s,
                                    prob.step_s, prob.output_dt_s, prob.rtol, prob.atol, prob.plant, prob.ctrl,
                                    *prob.events, prob.breaks, prob.envelope, out, stats))

    t0 = time.perf_counter()
    deadline = t0 + max_wall_time_s if max_wall_time_s is not None else math.inf
    worker = threading.Thread(target=call, name="hsavctl-core", daemon=True)
    worker.start()
    try:
        while worker.is_alive():
            worker.join(_POLL_S)
            if time.perf_counter() > deadline:
                stats[L.S_STOP] = 1.0
    except BaseException:
        stats[L.S_STOP] = 1.0
        worker.join()
        raise
    wall = time.perf_counter() - t0
    if not result:  # the core raised (a bug): run it here to raise the same error
        call()
    return out[:, : int(stats[0])], int(result[0]), stats, wall


def simulate_scenario(scenario: Scenario, vehicle: Vehicle) -> SimulationResult:
    """Trim, simulate and name the columns of one scenario. Pure: no I/O."""
    from hsavctl.sim.columns import name_columns

    prob = build_problem(scenario, vehicle)
    from hsavctl.config.feasibility import max_steps

    sim = scenario.simulation
    rows, code, stats, wall = run_problem(prob, max_steps=max_steps(sim), max_wall_time_s=sim.max_wall_time_s)
    status = "ok" if code == L.OK else "failed" if code in FAILED_CODES else "diverged"
    reason = STATUS_REASON[code]
    if code != L.OK:
        reason = f"{reason} at t = {stats[1]:.3f} s"
    info = {"rejected_steps": int(stats[5]), "rhs_evaluations": int(stats[6]),
            "ns_per_rhs_evaluation": wall / max(stats[6], 1.0) * 1e9}
    if prob.networks is not None:
        info["network_fit_relative_rms"] = prob.networks.fit_rms
    return SimulationResult(
        columns=name_columns(rows), status=status, reason=reason, stop_time_s=float(stats[1]),
        steps=int(stats[2]), elevator_saturated_s=float(stats[3]), throttle_saturated_s=float(stats[4]),
        trim=prob.trim, sim_wall_time_s=wall, info=info)
