"""Build the core's arrays from a validated scenario, run the compiled core, and return the
outcome as a value: the time series as named columns, a status and its reason."""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hsavctl.config.schema import (
    BacksteppingController,
    DscNnCfController,
    DscNnController,
    DscNominalController,
    LinearController,
    OpenLoopController,
    Scenario,
)
from hsavctl.control import laws, layout as L, plugin
from hsavctl.control.registry import LawError, find_law, where_in
from hsavctl.control.weights import NetworkSet, build_networks
from hsavctl.declarations import NETWORKS, STATUS
from hsavctl.law import LawParameters, Signal, State
from hsavctl.sim import core
from hsavctl.sim.inputs import events, noise_block, profile_block
from hsavctl.sim.records import Arrays, Events, LawRecord, RunStats, Settings, Sizes
from hsavctl.vehicle.params import Vehicle, pack
from hsavctl.vehicle.trim import Trim, trim

KINDS = L.CODE_OF_KIND  # controller.kind -> code (declarations.KINDS)
OWN_LAW = -1  # CoreProblem.kind of a law of hsavctl/law.py

INTEGRATORS = {"rk4": core.INTEGRATOR_RK4, "dopri5": core.INTEGRATOR_DOPRI5, "tsit5": core.INTEGRATOR_TSIT5,
               "ark324": core.INTEGRATOR_ARK324, "ark436": core.INTEGRATOR_ARK436,
               "bs3": core.INTEGRATOR_BS3}


def typical_sizes(n: int) -> np.ndarray:
    """A typical size of each state, times the tolerance the absolute error allowed for it
    (declarations.STATE ``typical``; the per-run weight blocks take their entries' value)."""
    sz = np.full(n, L.STATE.variable[0].typical)  # the network weights
    for e in L.STATE.fixed:
        o = L.STATE.offset[e.name]
        assert e.size is not None  # the fixed entries: those of a size
        sz[o:o + e.size] = e.typical
    return sz


STATUS_REASON = {st.code: st.reason for st in STATUS}  # declarations.STATUS
STATUS_OUTCOME = {st.code: st.outcome for st in STATUS}  # "ok", "diverged" or "failed"
FAILED_CODES = tuple(st.code for st in STATUS if st.outcome == "failed")  # the run did not finish
_POLL_S = 0.05  # how often the waiting thread checks the wall-time budget and takes signals


@dataclass
class CoreProblem:
    """Everything the compiled core needs, as arrays (built once per run, outside the loop)."""

    kind: int
    y0: np.ndarray
    plant: np.ndarray  # packed plant parameters, uncertainty applied
    nominal: np.ndarray  # packed nominal parameters (the controller's design model)
    ctrl: np.ndarray
    centres: tuple[np.ndarray, ...]  # of each network (declarations.NETWORKS), each (d, N), transposed
    law: LawRecord  # the law's Data record (control/laws.py): its type selects the compiled law
    events: Events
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
    law_columns: tuple[str, ...] = ()  # a law of hsavctl/law.py: its states' and signals' columns, in order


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
    law_columns: dict[str, tuple[str, str]] = field(default_factory=dict)  # a law's own: name -> (unit, description)


def _transposed(centres: np.ndarray) -> np.ndarray:
    """Centres (N, d) as the core wants them: (d, N), each coordinate contiguous."""
    return np.ascontiguousarray(centres.T)


def check_trim(scenario: Scenario, vehicle: Vehicle) -> Trim:
    """The plant's trim at the scenario's initial condition; raises TrimError where none exists."""
    ini = scenario.initial
    return trim(pack(vehicle, scenario.uncertainty), ini.altitude_ft, ini.velocity_ft_s,
                math.radians(ini.flight_path_angle_deg))


@dataclass(frozen=True)
class BuildContext:
    """What the tables' ``fill`` functions read (hsavctl/declarations.py): the scenario and its
    sections, the plant's trim ``tr`` and the nominal trim ``trn`` (the controller's design point),
    the initial plant state, the nominal vehicle's packed parameters, the networks, which family of
    law the run flies, the packed per-run blocks and the law's own initial states."""

    scenario: Scenario
    ctl: Any  # the scenario's controller block (config/controllers.py, or a law's LawParameters)
    act: Any
    sens: Any
    cmd: Any
    tr: Trim
    trn: Trim
    x0: np.ndarray
    nominal: np.ndarray
    nets: NetworkSet | None
    nn: bool  # dsc-nn, dsc-nn-cf: the kinds with networks
    linear: bool
    dsc: bool  # dsc-nn, dsc-nn-cf, dsc-nominal, backstepping
    cf: bool  # dsc-nn-cf
    extended: bool  # the optional block EXT: dsc-nn-cf, or a second-order actuator
    prof_h: np.ndarray
    prof_v: np.ndarray
    noise: np.ndarray
    weights: dict[str, np.ndarray]
    lqr_k: np.ndarray | None
    law_y0: np.ndarray  # a law of hsavctl/law.py: its states' initial values (else empty)


_DSC = (DscNnController, DscNominalController, BacksteppingController, DscNnCfController)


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
    cmd = scenario.commands
    prof_h, knots_h = profile_block(cmd.altitude_profile)
    prof_v, knots_v = profile_block(cmd.velocity_profile)
    noise = noise_block(scenario)
    cf = isinstance(ctl, DscNnCfController)
    nn = isinstance(ctl, DscNnController) or cf  # the kinds with networks
    nets = (build_networks(ctl.networks, nominal, tr_nominal)
            if isinstance(ctl, DscNnController | DscNnCfController) else None)
    own = isinstance(ctl, LawParameters)  # a law of hsavctl/law.py
    found = find_law(ctl.kind) if own else None
    linear = isinstance(ctl, LinearController)
    lqr_k = None
    if isinstance(ctl, LinearController):
        from hsavctl.control.linear import lqr_gain

        lqr_k = lqr_gain(ctl, nominal, tr_nominal).ravel()
    x = BuildContext(
        scenario=scenario, ctl=ctl, act=scenario.actuators, sens=scenario.sensors, cmd=cmd, tr=tr,
        trn=tr_nominal, x0=tr.state(), nominal=nominal, nets=nets, nn=nn, linear=linear,
        dsc=isinstance(ctl, _DSC), cf=cf,
        extended=cf or "second-order" in (scenario.actuators.elevator_model, scenario.actuators.throttle_model),
        prof_h=prof_h, prof_v=prof_v, noise=noise,
        weights={n: nets.weights[n] if nets is not None else np.zeros(0) for n in NETWORKS}, lqr_k=lqr_k,
        law_y0=np.array([st.initial for st in found.cls.states], dtype=np.float64) if found else np.zeros(0))
    c, c_blocks = _pack(L.CTRL, x)
    y0, y_blocks = _pack(L.STATE, x)
    sizes = Sizes(**L.CTRL.record_values(c_blocks), **L.STATE.record_values(y_blocks),  # declarations' record=
                  law_signals=len(found.cls.signals) if found else 0)
    centres = (tuple(_transposed(nets.centres[n]) for n in NETWORKS) if nets is not None
               else tuple(np.zeros((d, 1)) for d in (2, 2, 3, 2)))

    h_t, h_v = events(cmd.altitude, "time_s", "step_ft")
    v_t, v_v = events(cmd.velocity, "time_s", "step_ft_s")
    if isinstance(ctl, OpenLoopController):
        e_t, e_v = events(ctl.elevator, "time_s", "delta_deg", math.pi / 180.0)
        t_t, t_v = events(ctl.throttle, "time_s", "delta")
    else:
        e_t = e_v = t_t = t_v = np.zeros(0)
    sample_times = (np.arange(1, noise.size // L.N_MEAS) / scenario.sensors.sample_rate_hz
                    if noise.size else np.zeros(0))
    breaks = np.unique(np.concatenate([h_t, v_t, e_t, t_t, knots_h, knots_v, sample_times]))
    breaks = breaks[(breaks > 0.0) & (breaks < scenario.simulation.duration_s)]

    sim = scenario.simulation
    env, _ = _pack(L.ENVELOPE, x)

    out_dt = 1.0 / sim.output_rate_hz
    n_rows = round(sim.duration_s * sim.output_rate_hz) + 1
    atol = sim.tolerance * typical_sizes(y0.size)
    if found is not None:
        kind = OWN_LAW
        law = plugin.record(found, sizes, _designed(found, ctl, nominal, tr_nominal, scenario),
                            plugin.trim_point(tr_nominal))
        plugin.dry_run(found, law, tr.state(), nominal)
        o = sizes.law_y
        atol[o:o + sizes.law_n] = sim.tolerance * np.array([st.typical for st in found.cls.states])
        law_columns = tuple(st.name for st in found.cls.states) + tuple(sg.name for sg in found.cls.signals)
    else:
        kind = KINDS[ctl.kind]
        data = laws.law_module(kind).Data
        # what a law's record may take
        offered = {"sizes": sizes, "kind": kind, **dict(zip(_CENTRES, centres, strict=True))}
        law = data(**{f: offered[f] for f in data._fields})
        law_columns = ()
    return CoreProblem(
        kind=kind, y0=y0, plant=plant, nominal=nominal, ctrl=c, centres=centres, law=law,
        events=Events(h_t, h_v, v_t, v_v, e_t, e_v, t_t, t_v), breaks=breaks, envelope=env,
        duration_s=sim.duration_s, integrator=INTEGRATORS[sim.integrator],
        dense_output=sim.dense_output, step_s=sim.step_s,
        rtol=sim.tolerance, atol=atol, output_dt_s=out_dt, n_rows=n_rows, trim=tr,
        networks=nets, law_columns=law_columns)


def _designed(found, params, nominal: np.ndarray, trn: Trim, scenario: Scenario) -> dict:
    """``k``'s values of a law of hsavctl/law.py: its parameters, then its design step's numbers;
    an exception of the design step is a LawError at its line in the law's file."""
    try:
        designed = found.cls.design(params, plugin.design_point(nominal, trn, scenario))
    except LawError:
        raise
    except Exception as exc:  # noqa: BLE001 - a law's own code may raise anything: a LawError at its line
        raise LawError(f"{where_in(exc, found.source)}: {found.cls.__name__}.design failed: "
                       f"{type(exc).__name__}: {exc}") from None
    if not isinstance(designed, dict):
        raise LawError(f"{found.kind}: {found.cls.__name__}.design must return a dict of names to numbers, "
                       f"got {type(designed).__name__}")
    return plugin.parameter_values(found.cls, params, designed)


_CENTRES = tuple(f"c_{n}" for n in NETWORKS)  # a law record's fields of the networks' centres


def _pack(layout, x) -> tuple[np.ndarray, dict[str, int]]:
    """A vector laid out by ``layout`` (control/layout.py, from declarations), each entry's value
    from its ``fill`` with the build context ``x``; the per-run blocks follow the fixed part.
    Returns the vector and the sizes of its per-run blocks, by name."""
    blocks = [np.zeros(0) if e.fill is None else np.asarray(e.fill(x), dtype=np.float64) for e in layout.variable]
    v = np.zeros(layout.end + sum(b.size for b in blocks))
    for e in layout.fixed:
        value = None if e.fill is None else e.fill(x)
        if value is not None:
            o = layout.offset[e.name]
            v[o:o + e.size] = value
    o = layout.end
    for b in blocks:
        v[o:o + b.size] = b
        o += b.size
    return v, {e.name: b.size for e, b in zip(layout.variable, blocks, strict=True)}


def run_problem(prob: CoreProblem, *, max_steps: int = 0,
                max_wall_time_s: float | None = None) -> tuple[np.ndarray, int, RunStats, float]:
    """Run the compiled core; returns (output (N_COLS x rows), status code, stats, wall time [s]).
    The wall time leaves out the time numba spent compiling meanwhile (compile_notice.compile_seconds).

    The core runs on a thread (it releases the GIL) while this one waits in steps of 50 ms: past
    ``max_wall_time_s``, or when a signal's handler raises here (Ctrl-C's KeyboardInterrupt, or
    what a SIGTERM handler raises), it sets the core's stop flag, which the core reads every step,
    waits for it and lets the exception go on.
    """
    # signal-major: each column a contiguous row
    out = np.full((core.N_COLS + len(prob.law_columns), prob.n_rows), np.nan)
    stop = np.zeros(1, dtype=np.int64)  # set by this thread to stop the core at its next step
    settings = Settings(integrator=prob.integrator, dense_output=prob.dense_output, duration_s=prob.duration_s,
                        step_s=prob.step_s, output_dt_s=prob.output_dt_s, rtol=prob.rtol, max_steps=int(max_steps))
    arrays = Arrays(y0=prob.y0, atol=prob.atol, p=prob.plant, c=prob.ctrl, events=prob.events, breaks=prob.breaks,
                    envelope=prob.envelope)
    result: list[RunStats] = []
    raised: list[BaseException] = []

    def call() -> None:
        try:
            result.append(core.simulate(prob.law, settings, arrays, out, stop))
        except BaseException as exc:  # noqa: BLE001 - raised again on the waiting thread, below
            raised.append(exc)

    from hsavctl.compile_notice import compile_seconds

    t0 = time.perf_counter()
    c0 = compile_seconds()
    deadline = t0 + max_wall_time_s if max_wall_time_s is not None else math.inf
    worker = threading.Thread(target=call, name="hsavctl-core", daemon=True)
    worker.start()
    try:
        while worker.is_alive():
            worker.join(_POLL_S)
            if time.perf_counter() > deadline:
                stop[0] = 1
    except BaseException:
        stop[0] = 1
        worker.join()
        raise
    wall = time.perf_counter() - t0 - (compile_seconds() - c0)  # numba's compile is not the simulation's time
    if raised:  # compiling or running the core raised: the caller sees it as its own
        raise raised[0]
    stats = result[0]
    return out[:, : stats.rows], stats.status, stats, wall


def simulate_scenario(scenario: Scenario, vehicle: Vehicle) -> SimulationResult:
    """Trim, simulate and name the columns of one scenario. Pure: no I/O."""
    from hsavctl.sim.columns import name_columns

    prob = build_problem(scenario, vehicle)
    from hsavctl.config.feasibility import max_steps

    sim = scenario.simulation
    try:
        rows, code, stats, wall = run_problem(prob, max_steps=max_steps(sim), max_wall_time_s=sim.max_wall_time_s)
    except Exception as exc:
        own = plugin.binding_of(prob.law)
        if own is not None and type(exc).__module__.startswith("numba"):  # the law's code did not compile
            raise plugin.compile_error(exc, own[0]) from None
        raise
    status = STATUS_OUTCOME[code]
    reason = STATUS_REASON[code]
    if code != L.OK:
        reason = f"{reason} at t = {stats.stop_time_s:.3f} s"
    info: dict[str, float | dict[str, float]] = {
        "rejected_steps": stats.rejected_steps, "rhs_evaluations": stats.rhs_evaluations,
        "ns_per_rhs_evaluation": wall / max(stats.rhs_evaluations, 1.0) * 1e9}
    if prob.networks is not None:
        info["network_fit_relative_rms"] = prob.networks.fit_rms
    return SimulationResult(
        columns=name_columns(rows, prob.law_columns), status=status, reason=reason, stop_time_s=stats.stop_time_s,
        steps=stats.steps, elevator_saturated_s=stats.elevator_saturated_s,
        throttle_saturated_s=stats.throttle_saturated_s,
        trim=prob.trim, sim_wall_time_s=wall, info=info, law_columns=_law_column_info(prob))


def _law_column_info(prob: CoreProblem) -> dict[str, tuple[str, str]]:
    """(unit, description) of each of a law's own columns (hsavctl/law.py State, Signal)."""
    own = plugin.binding_of(prob.law)
    if own is None:
        return {}
    cls = own[0].cls
    declared: tuple[State | Signal, ...] = (*cls.states, *cls.signals)
    return {d.name: (d.unit, d.description) for d in declared}
