"""The sweep loop: resume bookkeeping, running the tasks on an executor, then summary.parquet and
manifest.json (through :mod:`hsavctl.sweep.folder`).

The folder lock is :mod:`hsavctl.sweep.bookkeeping`'s, the early stop's bookkeeping
:mod:`hsavctl.sweep.early_stop`'s, the per-arm judgement and manifest.json's content
:mod:`hsavctl.sweep.manifest`'s."""

from __future__ import annotations

import contextlib
import logging
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

from hsavctl import logs
from hsavctl.errors import InputError, OutputError
from hsavctl.provenance import provenance
from hsavctl.sweep.bookkeeping import _folder_lock, _utc
from hsavctl.sweep.early_stop import _look, _point_order, _prefix_counter, _stopped
from hsavctl.sweep.executors import SweepInterrupted
from hsavctl.sweep.manifest import _judge, _manifest
from hsavctl.sweep.tasks import UNWRITABLE, RunResult, RunTask

__all__ = ["Progress", "SweepOutcome", "run_sweep"]

_LOG = logs.get_logger("sweep")


@dataclass
class Progress:
    """Counts as the sweep goes; ``done`` includes runs reused from an earlier, resumed sweep."""

    total: int
    done: int = 0
    ok: int = 0
    diverged: int = 0
    failed: int = 0
    reused: int = 0
    started: float = field(default_factory=time.monotonic)
    last: RunResult | None = None

    def add(self, status: str) -> None:
        self.done += 1
        if status == "ok":
            self.ok += 1
        elif status == "diverged":
            self.diverged += 1
        else:
            self.failed += 1

    @property
    def computed(self) -> int:
        return self.done - self.reused

    @property
    def elapsed_s(self) -> float:
        return time.monotonic() - self.started

    @property
    def rate_per_s(self) -> float:
        """Runs computed per second in this process (reused ones excluded)."""
        return self.computed / self.elapsed_s if self.elapsed_s > 0 else 0.0

    @property
    def remaining_s(self) -> float | None:
        rate = self.rate_per_s
        return (self.total - self.done) / rate if rate > 0 else None


@dataclass(frozen=True)
class SweepOutcome:
    sweep_dir: Path
    runs: int
    passed: int
    pass_rate: float
    interval_95: tuple[float, float]
    require_pass_rate: float | None
    by_status: dict[str, int]
    reused: int
    computed: int
    duplicates: int
    wall_s: float
    arms: tuple = ()
    """Per-arm :class:`~hsavctl.sweep.arms.ArmResult` (one, arm None, without arms)."""
    gates: tuple = ()
    """The :class:`~hsavctl.sweep.arms.Gate` list and whether each is met."""

    @property
    def exit_code(self) -> int:
        """0 every gate met; 1 a pass-rate gate failed; 3 the paired gate failed; 4 both
        (:func:`hsavctl.sweep.arms.exit_code`). An outcome built without gates: 0 when the pass
        rate reaches ``require_pass_rate``, else 1."""
        from hsavctl.sweep.arms import exit_code

        if not self.gates:
            return 0 if self.require_pass_rate is None or self.pass_rate >= self.require_pass_rate else 1
        return exit_code(self.gates)


def run_sweep(plan, *, out: Path, executor, resume: bool = False, recording: bool | None = None,
              on_progress: Callable[[Progress], None] | None = None) -> SweepOutcome:
    """Run every run of ``plan`` not already done into ``out/<sweep>/`` and summarise the sweep.

    Args:
        plan: the :class:`~hsavctl.sweep.expand.SweepPlan`.
        out: the folder receiving ``<sweep name>/``.
        executor: a :class:`LocalExecutor` or :class:`DaskExecutor`.
        resume: reuse complete, verified run directories that hold what the sweep's ``outputs``
            ask for (and remove leftovers of killed runs); without it the sweep's folder must not
            hold runs yet.
        recording: False for no recording.rrd in any run; None as each scenario says.
        on_progress: called at the start and after every run with the counts.

    Returns:
        The outcome; summary.parquet and manifest.json (last) are written atomically at the end.
        With ``stop_when``, the sweep stops at the first point (in point order, all arms flown) at
        which the rule holds (:mod:`hsavctl.sweep.sequential`): its runs in flight are abandoned,
        and summary.parquet holds the points judged; manifest.json's ``stopped`` says why.

    Raises:
        InputError: runs already there and not ``resume``.
        SweepInterrupted: Ctrl-C (finished runs are kept; ``resume`` finishes the sweep).
        SweepError: the folder is in use, or workers cannot start.
    """
    from hsavctl.sweep import folder as S
    from hsavctl.sweep.expand import metric_names
    from hsavctl.sweep.outputs import policy_of
    from hsavctl.sweep.sequential import StopRule

    sweep = plan.sweep
    policy = policy_of(sweep)
    rule = StopRule.of(sweep)
    counter = _prefix_counter(plan) if rule is not None else None
    stop: dict | None = None
    _check_memory(plan, executor)
    sweep_dir = Path(out) / sweep.name
    runs_dir = sweep_dir / S.RUNS
    started_utc, t0 = _utc(), time.monotonic()
    from hsavctl.io.ownership import claim

    claim(sweep_dir, "sweep", sweep.name, legacy=S.wrote_sweep, hint="rename the sweep or choose another --out")
    with _folder_lock(sweep_dir):
        # hidden entries are leftovers of runs killed before they finished, not runs
        present = sorted(p.name for p in runs_dir.iterdir() if not p.name.startswith(".")) if runs_dir.is_dir() else []
        if present and not resume:
            raise InputError(f"{sweep_dir} already holds runs of a sweep; pass --resume to continue it, "
                             "or remove the folder (or choose another --out) to start again")
        S.remove_outputs(sweep_dir)
        stale = S.clean_stale(runs_dir)
        try:
            runs_dir.mkdir(exist_ok=True)
        except OSError as exc:
            raise OutputError(f"{runs_dir}: cannot write the sweep folder there: {exc.strerror or exc}") from None

        summaries: dict[str, dict] = {}
        vehicle_data = {ref: v.model_dump(mode="json") for ref, v in plan.vehicles.items()}
        progress = Progress(total=plan.unique_runs)
        tasks = []
        runs_abs = str(runs_dir.resolve())
        queued: set[str] = set()
        for run in plan.runs:
            if run.run_id in queued:  # two arms fly the same run: it is made once
                continue
            queued.add(run.run_id)
            found = S.verify_run_dir(S.run_dir(sweep_dir, run.run_id), run.run_id) if resume else None
            if found is not None and not policy.conforms(found, scenario_writes=run.scenario.outputs.timeseries):
                found = None  # complete, but not what this sweep's outputs ask for: made again
            if found is not None:
                summaries[run.run_id] = found
                progress.add(found.get("status", "failed"))
                progress.reused += 1
                if counter is not None:
                    counter.finish(run.run_id, policy.passes(found.get("status", "failed"), found.get("metrics") or {}))
            else:
                tasks.append(RunTask(run.index, run.run_id, run.scenario.model_dump(mode="json"),
                                     vehicle_data[run.scenario.vehicle], runs_abs, recording, policy))
        if counter is not None:
            order = _point_order(plan)
            if order is not None:
                tasks.sort(key=lambda t: order[t.run_id])
            stop = _look(rule, counter)
        progress.started = time.monotonic()
        logs.event(_LOG, logging.INFO, "sweep %s: %d runs, %d to compute, %d reused%s", sweep.name, progress.total,
                   len(tasks), progress.reused,
                   f" (resumed; {stale} leftovers of killed runs removed)" if resume else "",
                   sweep=sweep.name, runs=progress.total, to_compute=len(tasks), reused=progress.reused, resumed=resume)
        if on_progress:
            on_progress(progress)
        run_wall_s = sim_wall_s = 0.0
        try:
            with contextlib.closing(executor.map(tasks if stop is None else [])) as results:
                for result in results:
                    if result.status == UNWRITABLE:
                        raise OutputError(f"{result.reason}; the sweep stopped: {progress.done} of {progress.total} "
                                          "runs are kept, free space and run the same command with --resume")
                    summaries[result.run_id] = result.summary or {"status": result.status,
                                                                  "reason": result.reason}
                    run_wall_s += result.wall_s
                    sim_wall_s += ((result.summary or {}).get("integrator") or {}).get(
                        "simulation_wall_time_s") or 0.0
                    progress.add(result.status)
                    progress.last = result
                    logs.event(_LOG, logging.INFO, "run %s: %s (%d of %d)", result.run_id, result.status, progress.done,
                               progress.total, run_id=result.run_id, status=result.status, done=progress.done)
                    if on_progress:
                        on_progress(progress)
                    if counter is not None:
                        s = summaries[result.run_id]
                        counter.finish(result.run_id, policy.passes(s.get("status", "failed"), s.get("metrics") or {}))
                        if (stop := _look(rule, counter)) is not None:
                            break  # closing the map abandons the runs in flight
        except KeyboardInterrupt:
            raise SweepInterrupted(
                f"interrupted: {progress.done} of {progress.total} runs are finished and kept in {runs_dir}; "
                "run the same command with --resume to finish the sweep") from None

        columns, rows, metrics = S.summary_rows(plan, summaries, metric_names=metric_names())
        if stop is not None and counter is not None:  # (a stop is looked for with a counter only)
            # the runs the sequence judged: the finished prefix, in point order
            judged = set(counter.points)
            rows = [row for run, row in zip(plan.runs, rows, strict=True) if run.pair_key in judged]  # a row per run
        n = len(rows)
        rate = S.pass_rate(rows, sweep.criteria)
        passed, interval = rate.passed, rate.interval_95
        by_status = {k: sum(1 for r in rows if r["status"] == k) for k in ("ok", "diverged", "failed")}
        pass_rate = rate.rate if n else 1.0
        wall_s = time.monotonic() - t0
        logs.event(_LOG, logging.INFO, "sweep %s: %d of %d runs pass (%.1f %%)", sweep.name, passed, n,
                   100.0 * pass_rate, sweep=sweep.name, passed=passed, runs=n, pass_rate=pass_rate)
        arm_list, gate_list = _judge(plan, rows)
        outcome = SweepOutcome(sweep_dir=sweep_dir, runs=n, passed=passed, pass_rate=pass_rate,
                               interval_95=interval, require_pass_rate=sweep.required_rate(None),
                               by_status=by_status, reused=progress.reused, computed=progress.computed,
                               duplicates=plan.requested - len(plan.runs), wall_s=wall_s, arms=tuple(arm_list),
                               gates=tuple(gate_list))
        try:
            S.write_summary_table(sweep_dir / S.SUMMARY_TABLE, columns, rows, metric_names=metrics,
                                  metadata={"hsavctl_sweep": sweep.name, "sweep_yaml": plan.text, **provenance()})
            manifest = _manifest(plan, executor, outcome, progress, metrics, rate, rows, stale, started_utc, run_wall_s,
                                 sim_wall_s)
            if rule is not None:
                manifest["stopped"] = _stopped(rule, counter, stop)
            S.write_manifest(sweep_dir / S.MANIFEST, manifest)
        except OSError as exc:  # e.g. a full disk: no summary that looks finished, --resume finishes
            S.remove_outputs(sweep_dir)
            raise OutputError(f"{sweep_dir}: cannot write the sweep's summary: {exc.strerror or exc}; free space and "
                              "run the same command with --resume") from None
    return outcome


def _check_memory(plan, executor) -> None:
    """Refuse (InputError, nothing written) a sweep whose tasks, summaries and rows (and, on Dask,
    its task graph), or whose runs in flight on this machine's workers, cannot fit in memory."""
    from hsavctl.sweep.memory import sweep_memory_problem, workers_memory_problem

    if not plan.runs:
        return
    problem = sweep_memory_problem(plan.sweep, plan.runs[0].scenario, dask=executor.kind == "dask", runs=len(plan.runs))
    if problem is not None:
        raise InputError(f"{plan.path}: {problem[0]}: {problem[1]}")
    local = getattr(executor, "scheduler", None) is None  # a remote cluster's workers have their own memory
    workers_problem = workers_memory_problem(plan.runs, executor.workers) if local else None
    if workers_problem is not None:
        raise InputError(f"{plan.path}: {workers_problem}")

