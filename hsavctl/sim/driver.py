"""Build the core's arrays from a validated scenario, run the compiled core, and return the
outcome as a value: the time series as named columns, a status and its reason."""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field

import numpy as np

from hsavctl.config.schema import DscNnController, OpenLoopController, Scenario
from hsavctl.control import layout as L
from hsavctl.control.weights import NetworkSet, build_networks
from hsavctl.sim import core
from hsavctl.vehicle import layout as P
from hsavctl.vehicle.params import Vehicle, pack
from hsavctl.vehicle.trim import Trim, trim

KINDS = {"open-loop": L.KIND_OPEN_LOOP, "dsc-nn": L.KIND_DSC_NN}

INTEGRATORS = {"rk4": core.INTEGRATOR_RK4, "dopri5": core.INTEGRATOR_DOPRI5}


def typical_sizes(n: int) -> np.ndarray:
    """A typical size of each state, times the tolerance the absolute error allowed for it."""
    sz = np.full(n, 1e-2)  # angles [rad], rates [rad/s], throttle, filter states, weights
    sz[[P.V, P.H, L.H_REF, L.H_REF_D1, L.H_REF_D2, L.V_REF, L.V_REF_D1, L.V_REF_D2]] = 1.0  # ft, ft/s
    return sz


STATUS_REASON = {
    L.OK: "",
    L.NONFINITE: "the state became non-finite",
    L.ALPHA_OUT: "the angle of attack left the envelope",
    L.ALTITUDE_OUT: "the altitude left the envelope",
    L.VELOCITY_OUT: "the velocity left the envelope",
}


@dataclass
class CoreProblem:
    """Everything the compiled core needs, as arrays (built once per run, outside the loop)."""

    kind: int
    y0: np.ndarray
    plant: np.ndarray  # packed plant parameters, uncertainty applied
    nominal: np.ndarray  # packed nominal parameters (the controller's design model)
    ctrl: np.ndarray
    centres: tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]  # each (d, N), transposed
    events: tuple[np.ndarray, ...]  # h_t, h_v, V_t, V_v, el_t, el_v, th_t, th_v
    breaks: np.ndarray
    envelope: np.ndarray
    duration_s: float
    integrator: int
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
    status: str  # "ok" | "diverged"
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


def build_problem(scenario: Scenario, vehicle: Vehicle) -> CoreProblem:
    """Trim the nominal... no: trim the simulated plant at the initial condition, pack the
    controller, fit the networks to the nominal model, and lay out the initial state."""
    nominal = pack(vehicle)
    plant = pack(vehicle, scenario.uncertainty)
    ini = scenario.initial
    gamma0 = math.radians(ini.flight_path_angle_deg)
    tr = trim(plant, ini.altitude_ft, ini.velocity_ft_s, gamma0)  # the real vehicle starts trimmed
    tr_nominal = tr if scenario.uncertainty == type(scenario.uncertainty)() else trim(
        nominal, ini.altitude_ft, ini.velocity_ft_s, gamma0)

    ctl = scenario.controller
    act = scenario.actuators
    c = np.zeros(L.N_CTRL)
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
    if isinstance(ctl, DscNnController):
        a, nw, vl = ctl.altitude, ctl.networks, ctl.velocity
        c[L.K1], c[L.K2], c[L.K3] = a.k1, a.k2, a.k3
        c[L.TAU2], c[L.TAU3], c[L.K_H] = a.tau2_s, a.tau3_s, a.k_h
        c[L.GAMMA_D_MAX] = math.sin(math.radians(a.max_flight_path_angle_ref_deg))
        for i, name in enumerate(("gf1", "g1", "gf3", "g3")):
            net = getattr(nw, name)
            c[L.GAMMA_GF1 + i] = net.gain
            c[L.SIGMA1 + i] = net.sigma
            c[L.INV_ETA2_GF1 + i] = 1.0 / (net.width * net.width)
            c[L.N_GF1 + i] = net.nodes
        c[L.KP], c[L.KI] = vl.kp, vl.ki
        c[L.V_ERR_SCALE] = vl.error_scale_ft_s
        c[L.THROTTLE_FF] = tr_nominal.throttle if vl.trim_feedforward else 0.0
        nets = build_networks(nw, nominal, tr_nominal)
        c[L.X1_CENTRE:L.X3_CENTRE + 1] = nets.scale_centre
        c[L.X1_HALF:L.X3_HALF + 1] = nets.scale_half
        centres = tuple(np.ascontiguousarray(nets.centres[n].T) for n in ("gf1", "g1", "gf3", "g3"))
        weights0 = np.concatenate([nets.weights[n] for n in ("gf1", "g1", "gf3", "g3")])

    y0 = np.zeros(L.N_FIXED + weights0.size)
    y0[: P.N_PLANT] = tr.state()
    y0[L.H_REF] = tr.altitude_ft
    y0[L.V_REF] = tr.velocity_ft_s
    y0[L.Z2] = tr.pitch_angle_rad  # z2(0) = x2(0) (paper eq. 20)
    y0[L.Z3] = 0.0  # z3(0) = x3(0) = q(0)
    if isinstance(ctl, DscNnController) and not ctl.velocity.trim_feedforward and ctl.velocity.ki > 0:
        y0[L.V_INT] = 0.0  # the integrator builds the trim throttle up from zero (spec section 6)
    y0[L.N_FIXED:] = weights0

    cmd = scenario.commands
    h_t, h_v = _events(cmd.altitude, "time_s", "step_ft")
    v_t, v_v = _events(cmd.velocity, "time_s", "step_ft_s")
    if isinstance(ctl, OpenLoopController):
        e_t, e_v = _events(ctl.elevator, "time_s", "delta_deg", math.pi / 180.0)
        t_t, t_v = _events(ctl.throttle, "time_s", "delta")
    else:
        e_t = e_v = t_t = t_v = np.zeros(0)
    breaks = np.unique(np.concatenate([h_t, v_t, e_t, t_t]))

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
    return CoreProblem(
        kind=KINDS[ctl.kind], y0=y0, plant=plant, nominal=nominal, ctrl=c, centres=centres,
        events=(h_t, h_v, v_t, v_v, e_t, e_v, t_t, t_v), breaks=breaks, envelope=env,
        duration_s=sim.duration_s, integrator=INTEGRATORS[sim.integrator], step_s=sim.step_s,
        rtol=sim.tolerance, atol=sim.tolerance * typical_sizes(y0.size), output_dt_s=out_dt, n_rows=n_rows, trim=tr,
        networks=nets)


def run_problem(prob: CoreProblem) -> tuple[np.ndarray, int, np.ndarray, float]:
    """Run the compiled core; returns (rows, status code, stats, wall time [s])."""
    out = np.full((prob.n_rows, core.N_COLS), np.nan)
    stats = np.zeros(7)
    t0 = time.perf_counter()
    code = core.simulate(prob.kind, prob.integrator, prob.y0, prob.duration_s, prob.step_s,
                         prob.output_dt_s, prob.rtol, prob.atol,
                         prob.plant, prob.ctrl, *prob.centres, *prob.events, prob.breaks,
                         prob.envelope, out, stats)
    wall = time.perf_counter() - t0
    return out[: int(stats[0])], int(code), stats, wall


def simulate_scenario(scenario: Scenario, vehicle: Vehicle) -> SimulationResult:
    """Trim, simulate and name the columns of one scenario. Pure: no I/O."""
    from hsavctl.sim.columns import name_columns

    prob = build_problem(scenario, vehicle)
    rows, code, stats, wall = run_problem(prob)
    status = "ok" if code == L.OK else "diverged"
    reason = STATUS_REASON[code]
    if code != L.OK:
        reason = f"{reason} at t = {stats[1]:.3f} s"
    info = {"rejected_steps": int(stats[5]), "rhs_evaluations": int(stats[6])}
    if prob.networks is not None:
        info["network_fit_relative_rms"] = prob.networks.fit_rms
    return SimulationResult(
        columns=name_columns(rows), status=status, reason=reason, stop_time_s=float(stats[1]),
        steps=int(stats[2]), elevator_saturated_s=float(stats[3]), throttle_saturated_s=float(stats[4]),
        trim=prob.trim, sim_wall_time_s=wall, info=info)
