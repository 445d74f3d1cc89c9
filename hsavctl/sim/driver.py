"""Build the core's arrays from a validated scenario, run the compiled core, and return the
outcome as a value: the time series as named columns, a status and its reason."""

from __future__ import annotations

import math
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hsavctl.config.schema import Scenario
from hsavctl.control import layout as L, plugin
from hsavctl.control.registry import FoundLaw, LawError, find_law, where_in
from hsavctl.declarations import STATUS
from hsavctl.law import Signal, State
from hsavctl.sim import core
from hsavctl.sim.inputs import events, noise_block, profile_block
from hsavctl.sim.records import Arrays, Events, LawRecord, RunStats, Settings, Sizes
from hsavctl.vehicle.params import Vehicle, pack
from hsavctl.vehicle.trim import Trim, trim

INTEGRATORS = {"rk4": core.INTEGRATOR_RK4, "dopri5": core.INTEGRATOR_DOPRI5, "tsit5": core.INTEGRATOR_TSIT5,
               "ark324": core.INTEGRATOR_ARK324, "ark436": core.INTEGRATOR_ARK436,
               "bs3": core.INTEGRATOR_BS3}


def typical_sizes(n: int) -> np.ndarray:
    """A typical size of each state, times the tolerance the absolute error allowed for it
    (declarations.STATE ``typical``; the per-run blocks take the optional block's value, and the
    law's states their own: build_problem)."""
    sz = np.full(n, L.STATE.variable[0].typical)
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

    found: FoundLaw  # the run's law (control/registry.py)
    y0: np.ndarray
    plant: np.ndarray  # packed plant parameters, uncertainty applied
    nominal: np.ndarray  # packed nominal parameters (the controller's design model)
    ctrl: np.ndarray
    law: LawRecord  # the law's record (control/plugin.py): its type selects the compiled law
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
    states: plugin.StateLayout  # the law's states laid out for this run
    law_columns: tuple[str, ...] = ()  # the law's states' and signals' columns, in order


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


def check_trim(scenario: Scenario, vehicle: Vehicle) -> Trim:
    """The plant's trim at the scenario's initial condition; raises TrimError where none exists."""
    ini = scenario.initial
    return trim(pack(vehicle, scenario.uncertainty), ini.altitude_ft, ini.velocity_ft_s,
                math.radians(ini.flight_path_angle_deg))


@dataclass(frozen=True)
class BuildContext:
    """What the tables' ``fill`` functions read (hsavctl/declarations.py): the scenario and its
    sections, the plant's trim ``tr`` and the nominal trim ``trn`` (the controller's design point),
    the initial plant state, the nominal vehicle's packed parameters, whether the run has the
    optional block, the packed per-run blocks and the law's own initial states."""

    scenario: Scenario
    ctl: Any  # the scenario's controller block (the law's Parameters: hsavctl/law.py LawParameters)
    act: Any
    sens: Any
    cmd: Any
    tr: Trim
    trn: Trim
    x0: np.ndarray
    nominal: np.ndarray
    extended: bool  # the optional block EXT: a second-order actuator
    prof_h: np.ndarray
    prof_v: np.ndarray
    noise: np.ndarray
    law_y0: np.ndarray  # the law's states' initial values


def build_problem(scenario: Scenario, vehicle: Vehicle) -> CoreProblem:
    """Trim the simulated plant at the initial condition, design the law on the nominal model at
    its own trim (hsavctl/law.py ``Law.design``), and lay out the initial state."""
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
    found = find_law(ctl.kind)  # hsavctl's, a file's (its kind is recorded absolute) or an entry point's
    values = _designed(found, ctl, nominal, tr_nominal, tr, scenario)
    states = plugin.state_layout(found.cls, values)
    x = BuildContext(
        scenario=scenario, ctl=ctl, act=scenario.actuators, sens=scenario.sensors, cmd=cmd, tr=tr,
        trn=tr_nominal, x0=tr.state(), nominal=nominal,
        extended="second-order" in (scenario.actuators.elevator_model, scenario.actuators.throttle_model),
        prof_h=prof_h, prof_v=prof_v, noise=noise, law_y0=states.initial)
    c, c_blocks = _pack(L.CTRL, x)
    y0, y_blocks = _pack(L.STATE, x)
    sizes = Sizes(**L.CTRL.record_values(c_blocks), **L.STATE.record_values(y_blocks),  # declarations' record=
                  law_signals=len(found.cls.signals))
    law = plugin.record(found, sizes, plugin.k_values(found.cls, values), plugin.trim_point(tr_nominal), states)
    if not found.builtin:  # hsavctl's own laws: their tests check them
        plugin.dry_run(found, law, states, tr.state(), nominal)

    h_t, h_v = events(cmd.altitude, "time_s", "step_ft")
    v_t, v_v = events(cmd.velocity, "time_s", "step_ft_s")
    plan = found.cls.schedule(ctl)
    e_t, e_v = (np.array(a, dtype=np.float64) for a in (plan.elevator_times_s, plan.elevator_delta_rad))
    t_t, t_v = (np.array(a, dtype=np.float64) for a in (plan.throttle_times_s, plan.throttle_delta))
    sample_times = (np.arange(1, noise.size // L.N_MEAS) / scenario.sensors.sample_rate_hz
                    if noise.size else np.zeros(0))
    breaks = np.unique(np.concatenate([h_t, v_t, e_t, t_t, knots_h, knots_v, sample_times]))
    breaks = breaks[(breaks > 0.0) & (breaks < scenario.simulation.duration_s)]

    sim = scenario.simulation
    env, _ = _pack(L.ENVELOPE, x)

    out_dt = 1.0 / sim.output_rate_hz
    n_rows = round(sim.duration_s * sim.output_rate_hz) + 1
    atol = sim.tolerance * typical_sizes(y0.size)
    atol[sizes.law_y:sizes.law_y + sizes.law_n] = sim.tolerance * states.typical
    law_columns = states.columns() + tuple(sg.name for sg in found.cls.signals)
    return CoreProblem(
        found=found, y0=y0, plant=plant, nominal=nominal, ctrl=c, law=law,
        events=Events(h_t, h_v, v_t, v_v, e_t, e_v, t_t, t_v), breaks=breaks, envelope=env,
        duration_s=sim.duration_s, integrator=INTEGRATORS[sim.integrator],
        dense_output=sim.dense_output, step_s=sim.step_s,
        rtol=sim.tolerance, atol=atol, output_dt_s=out_dt, n_rows=n_rows, trim=tr, states=states,
        law_columns=law_columns)


def _designed(found, params, nominal: np.ndarray, trn: Trim, tr: Trim, scenario: Scenario) -> dict:
    """``k``'s values of a law of hsavctl/law.py: its parameters, then its design step's numbers;
    an exception of the design step is a LawError at its line in the law's file."""
    try:
        designed = found.cls.design(params, plugin.design_point(nominal, trn, scenario, tr))
    except LawError:
        raise
    except Exception as exc:
        if found.builtin:
            raise  # hsavctl's own law: the scenario's trim or network fit failed, raised as it is
        raise LawError(f"{where_in(exc, found.source)}: {found.cls.__name__}.design failed: "
                       f"{type(exc).__name__}: {exc}") from None
    if not isinstance(designed, dict):
        raise LawError(f"{found.kind}: {found.cls.__name__}.design must return a dict of names to numbers, "
                       f"got {type(designed).__name__}")
    return plugin.parameter_values(found.cls, params, designed)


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
        if type(exc).__module__.startswith("numba"):  # the law's code did not compile
            raise plugin.compile_error(exc, prob.found) from None
        raise
    status = STATUS_OUTCOME[code]
    reason = STATUS_REASON[code]
    if code != L.OK:
        reason = f"{reason} at t = {stats.stop_time_s:.3f} s"
    info: dict[str, float | dict[str, float]] = {
        "rejected_steps": stats.rejected_steps, "rhs_evaluations": stats.rhs_evaluations,
        "ns_per_rhs_evaluation": wall / max(stats.rhs_evaluations, 1.0) * 1e9}
    info.update(prob.found.cls.run_info(prob.law.k))
    return SimulationResult(
        columns=name_columns(rows, prob.law_columns), status=status, reason=reason, stop_time_s=stats.stop_time_s,
        steps=stats.steps, elevator_saturated_s=stats.elevator_saturated_s,
        throttle_saturated_s=stats.throttle_saturated_s,
        trim=prob.trim, sim_wall_time_s=wall, info=info, law_columns=_law_column_info(prob))


def _law_column_info(prob: CoreProblem) -> dict[str, tuple[str, str]]:
    """(unit, description) of each of the law's columns (hsavctl/law.py State, Signal): a block of
    states is recorded as its Euclidean norm."""
    cls = prob.found.cls
    declared: tuple[State | Signal, ...] = (*cls.states, *cls.signals)
    return {name: (d.unit, d.description if name == d.name else f"Euclidean norm of the {d.description}")
            for name, d in zip(prob.law_columns, declared, strict=True)}
