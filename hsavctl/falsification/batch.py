"""One batch of a falsification: some vehicles of the box, run as one sweep folder on the
falsification's executor, and graded.

A batch is the sweep folder ``batches/<label>/`` written by :func:`hsavctl.sweep.loop.run_sweep`
with ``resume=True`` (a batch killed half way reruns only its missing runs): run ``index`` = the
vehicle's place in the batch; the runs keep ``summary.json`` only (no time series, no recording).
Each run's margin comes from its ``summary.json`` (:func:`hsavctl.falsification.margin.grade`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

from hsavctl.falsification.margin import Grade, grade
from hsavctl.falsification.plan import FalsifyPlan

__all__ = ["BATCHES", "run_batch"]

BATCHES = "batches"




def _sweep_plan(plan: FalsifyPlan, label: str, vehicles: Sequence[Mapping[str, float]]):
    """The batch as a SweepPlan (runs in index order, identical runs kept once) and every run's id."""
    import yaml

    from hsavctl.config.loader import scenario_hash
    from hsavctl.sweep.expand import RunSpec, SweepPlan, unique_runs
    from hsavctl.sweep.schema import Parameter, Sweep

    f = plan.falsify
    axes = {n: Parameter(values=[v[n] for v in vehicles]) for n in plan.names}
    sweep = Sweep(name=label, base=str(plan.base_path), method="grid", parameters=axes,
                  overrides=list(f.overrides), criteria=dict(f.criteria))
    specs = []
    for index, values in enumerate(vehicles):
        scenario = plan.scenario(values)
        specs.append(RunSpec(index=index, sample=None, values=dict(values), scenario=scenario,
                             run_id=scenario_hash(scenario, plan.vehicle)))  # the worker checks it
    runs, duplicates, ids = unique_runs(specs)
    text = yaml.safe_dump({"falsify": f.name, "batch": label, "vehicles": [dict(v) for v in vehicles]},
                          sort_keys=False)
    sweep_plan = SweepPlan(sweep=sweep, path=plan.path, text=text, base_path=plan.base_path, runs=tuple(runs),
                           requested=len(ids), duplicates=duplicates,
                           vehicles={runs[0].scenario.vehicle: plan.vehicle})
    return sweep_plan, ids


def run_batch(plan: FalsifyPlan, label: str, vehicles: Sequence[Mapping[str, float]], *, falsify_dir: Path,
              executor, on_progress=None) -> tuple[list[tuple[str, dict, Grade]], int]:
    """Run the batch ``label`` (reusing the finished runs of a killed attempt) and grade its runs.

    Returns:
        ``([(run_id, summary, grade) per vehicle in order], runs computed in this process)``.
    """
    from hsavctl.io import run_folder_read as RR
    from hsavctl.sweep import folder as S
    from hsavctl.sweep.loop import run_sweep

    sweep_plan, ids = _sweep_plan(plan, label, vehicles)
    outcome = run_sweep(sweep_plan, out=falsify_dir / BATCHES, executor=executor, resume=True,
                        recording=False, on_progress=on_progress)
    out = []
    durations = {r.run_id: r.scenario.simulation.duration_s for r in sweep_plan.runs}
    for run_id in ids:
        summary = RR.verify_run_dir(S.run_dir(outcome.sweep_dir, run_id), run_id) or {
            "status": "failed", "reason": "the worker died while running it"}
        out.append((run_id, summary, grade(summary, plan.falsify.criteria, plan.scales, durations[run_id])))
    return out, outcome.computed
