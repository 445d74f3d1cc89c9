"""One generation of a tune: its candidates on its vehicles, run as one sweep batch, and their costs.

A generation is a sweep folder ``generations/gNNNN/`` written by
:func:`hsavctl.sweep.executors.run_sweep` on the tune's executor: run ``index = candidate *
per_generation + vehicle``; every candidate flies the same vehicles (common random numbers),
drawn as a monte-carlo sweep draws its samples, with the generation's seed
``SeedSequence(vehicles.seed, spawn_key=(g,))`` (docs/tuning.md).

The cost of a candidate (docs/tuning.md)::

    cost = sum_k weight_k * mean_j(metric_k of run j) + failure_penalty * p_fail_upper

where ``p_fail_upper`` is the upper bound of the Wilson interval of the failure probability
(a run fails when it is not ok or misses a criterion), and a term's mean leaves out the runs
without the metric unless the term has a ``cap``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hsavctl.sweep.stats import wilson_interval
from hsavctl.tuning.plan import RUN_OUTPUTS, TunePlan

__all__ = ["generation_seed", "Evaluation", "evaluate", "run_generation", "GENERATIONS"]

GENERATIONS = "generations"


def generation_seed(seed: int, generation: int) -> int:
    """The seed of generation ``generation``'s vehicles: 63 bits of ``SeedSequence(seed, spawn_key=(g,))``."""
    import numpy as np

    state = np.random.SeedSequence(seed, spawn_key=(generation,)).generate_state(1, dtype=np.uint64)
    return int(state[0] >> np.uint64(1))


def generation_name(generation: int) -> str:
    return f"g{generation:04d}"


@dataclass(frozen=True)
class Evaluation:
    """A candidate's cost and the numbers it is made of."""

    cost: float
    runs: int
    passed: int
    pass_rate: float
    failure_upper: float
    """Upper bound of the Wilson interval of the failure probability."""
    means: dict[str, float]
    """Metric -> its mean over the vehicles (NaN when no run has it)."""


def evaluate(plan: TunePlan, rows: Sequence[Mapping[str, Any]]) -> Evaluation:
    """The cost of one candidate from its runs' summary rows (``pass`` and the metrics)."""
    objective = plan.tune.objective
    n = len(rows)
    passed = sum(1 for r in rows if r.get("pass"))
    low, _ = wilson_interval(passed, n, objective.confidence)
    failure_upper = 1.0 - low
    cost = objective.failure_penalty * failure_upper
    means: dict[str, float] = {}
    for metric, term in objective.terms().items():
        values = []
        for r in rows:
            v = r.get(metric)
            x = float(v) if isinstance(v, (int, float)) and math.isfinite(v) else None  # None: not finite
            if term.cap is not None:
                values.append(min(x, term.cap) if x is not None else term.cap)
            elif x is not None:
                values.append(x)
        mean = sum(values) / len(values) if values else math.nan
        means[metric] = mean
        cost += term.weight * mean if values else math.inf
    return Evaluation(cost=cost, runs=n, passed=passed, pass_rate=passed / n if n else 0.0,
                      failure_upper=failure_upper, means=means)


def _sweep_plan(plan: TunePlan, generation: int, candidates: Sequence[Mapping[str, float]]):
    """The generation as a SweepPlan (runs in index order, identical runs kept once)."""
    import yaml

    from hsavctl.config.loader import scenario_hash
    from hsavctl.sweep.draws import draw_samples
    from hsavctl.sweep.expand import RunSpec, SweepPlan, unique_runs
    from hsavctl.sweep.schema import Parameter

    per = plan.per_generation
    seed = generation_seed(plan.tune.vehicles.seed, generation)
    vehicles = plan.vehicle_sweep(seed=seed, samples=per, name=generation_name(generation))
    draws = [dict(r) for r in plan.vehicle_set] if plan.vehicle_set is not None else draw_samples(vehicles)
    gains_axes = {n: Parameter(values=[c[n] for c in candidates]) for n in plan.names}
    sweep = vehicles.model_copy(update={"parameters": {**gains_axes, **vehicles.parameters}})
    specs = []
    for c, gains in enumerate(candidates):
        for s, draw in enumerate(draws):
            scenario = plan.scenario(gains, draw, extra=RUN_OUTPUTS)
            specs.append(RunSpec(index=c * per + s, sample=s, values={**gains, **draw}, scenario=scenario,
                                 run_id=scenario_hash(scenario, plan.vehicle)))  # the worker checks it
    runs, duplicates, ids = unique_runs(specs)
    text = yaml.safe_dump({"tune": plan.tune.name, "generation": generation, "vehicles_seed": seed,
                           "candidates": [dict(c) for c in candidates]}, sort_keys=False)
    sweep_plan = SweepPlan(sweep=sweep, path=plan.path, text=text, base_path=plan.base_path,
                           runs=tuple(runs), requested=len(ids), duplicates=duplicates,
                           vehicles={runs[0].scenario.vehicle: plan.vehicle}, vehicle_set=plan.vehicle_set)
    return sweep_plan, ids, seed


def run_generation(plan: TunePlan, generation: int, candidates: Sequence[Mapping[str, float]], *,
                   tune_dir: Path, executor, on_progress=None) -> tuple[list[Evaluation], int, dict]:
    """Run the generation's batch (reusing the finished runs of a killed attempt) and evaluate it.

    Returns:
        ``(evaluations, vehicles_seed, sweep manifest)``, the evaluations in candidate order.
    """
    import json

    import pyarrow.parquet as pq

    from hsavctl.sweep.loop import run_sweep

    sweep_plan, ids, seed = _sweep_plan(plan, generation, candidates)
    outcome = run_sweep(sweep_plan, out=tune_dir / GENERATIONS, executor=executor, resume=True,
                        recording=False, on_progress=on_progress)
    by_id = {r["run_id"]: r for r in pq.read_table(outcome.sweep_dir / "summary.parquet").to_pylist()}
    per = plan.per_generation
    evaluations = [evaluate(plan, [by_id[i] for i in ids[c * per:(c + 1) * per]])
                   for c in range(len(candidates))]
    manifest = json.loads((outcome.sweep_dir / "manifest.json").read_text(encoding="utf-8"))
    return evaluations, seed, manifest
