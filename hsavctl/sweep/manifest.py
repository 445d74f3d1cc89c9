"""A finished sweep's judgement and manifest.json: the per-arm results and gates of its summary
rows (:mod:`hsavctl.sweep.arms`), and what manifest.json holds."""

from __future__ import annotations

from typing import TYPE_CHECKING

from hsavctl.provenance import provenance
from hsavctl.sweep.bookkeeping import _utc, _versions

if TYPE_CHECKING:
    from hsavctl.sweep.loop import Progress, SweepOutcome


def _judge(plan, rows):
    """``(per-arm results, gates)`` of the summary rows (:mod:`hsavctl.sweep.arms`)."""
    from hsavctl.sweep import arms as A
    from hsavctl.sweep.folder import row_passes

    sweep = plan.sweep
    passes = lambda r: row_passes(r, sweep.criteria)  # noqa: E731
    results = A.arm_results(rows, list(sweep.criteria), sweep.arm_names, passed=passes)
    return results, A.gates(A.gate_spec(sweep), results, rows, passed=passes)


def _manifest(plan, executor, outcome: SweepOutcome, progress: Progress, metrics, rate, rows, stale: int,
              started_utc: str, run_wall_s: float, sim_wall_s: float) -> dict:
    """What manifest.json holds."""
    sweep, n, interval, passed = plan.sweep, outcome.runs, rate.interval_95, rate.passed
    pass_rate, by_status, wall_s = outcome.pass_rate, outcome.by_status, outcome.wall_s
    manifest = {
        "name": sweep.name,
        "sweep_file": str(plan.path),
        "sweep_yaml": plan.text,
        "base": str(plan.base_path),
        "method": sweep.method,
        "samples": sweep.samples,
        "seed": sweep.seed,
        "seeding": ("random/monte-carlo: sample s draws from SeedSequence(seed, spawn_key=(s,)); "
                    "sobol/latin-hypercube: one scrambled sequence seeded with SeedSequence(seed)"),
        "parameters": plan.parameter_names,
        "arms": dict(sweep.arms) if sweep.arms else None,
        "vehicles": sweep.vehicles,
        "metrics": metrics,
        "criteria": {k: v.model_dump(exclude_none=True) for k, v in sweep.criteria.items()},
        "outputs": {"timeseries": sweep.timeseries_policy, "decimate": sweep.outputs.decimate},
        "require_pass_rate": sweep.required_rate(None),
        "pass_rate": pass_rate,
        "pass_rate_wilson_95": list(interval),
        "passed": outcome.exit_code == 0,
        "exit_code": outcome.exit_code,
        "gates": [g.to_dict() for g in outcome.gates],
        "counts": {"requested": plan.requested, "runs": n, "duplicates": plan.requested - n,
                   "reused": progress.reused, "computed": progress.computed, "passed": passed,
                   **by_status, "stale_partial_removed": stale},
        "duplicates": plan.duplicates,
        "unique_runs": plan.unique_runs,
        "executor": {"kind": executor.kind, "workers": executor.workers,
                     "scheduler": getattr(executor, "scheduler", None)},
        **provenance(),
        "versions": _versions(executor.kind),
        "timings": {"started_utc": started_utc, "finished_utc": _utc(), "wall_s": wall_s,
                    "run_wall_s_total": run_wall_s, "simulation_wall_s_total": sim_wall_s,
                    "runs_per_s": progress.computed / wall_s if wall_s > 0 else None},
    }
    if sweep.arms:
        from hsavctl.sweep.arms import comparisons
        from hsavctl.sweep.folder import row_passes

        manifest["require_pass_rate_per_arm"] = (dict(sweep.require_pass_rate)
                                                 if isinstance(sweep.require_pass_rate, dict) else None)
        manifest["require"] = sweep.require.model_dump() if sweep.require is not None else None
        manifest["per_arm"] = {r.arm: r.to_dict() for r in outcome.arms}
        manifest["pairs"] = [c.to_dict() for c in comparisons(
            rows, sweep.compared_pairs(), passed=lambda r: row_passes(r, sweep.criteria), metrics=list(sweep.criteria))]
    return manifest
