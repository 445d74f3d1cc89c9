"""The memory a sweep needs, estimated before anything is allocated and refused (exit 2) when it
cannot fit, by the policy of a single run (:func:`hsavctl.config.feasibility.memory_budget_bytes`:
half of the physical memory).

What the sweep process holds per run, measured with ``tracemalloc`` on CPython 3.11 for a scenario
whose resolved JSON is about 2 kB (numbers rounded up):

* the expansion, ``(index, sample, values)`` with its draw: ~350 B, plus ~100 B per parameter;
* the run's validated :class:`~hsavctl.config.schema.Scenario` in the plan: ~6 x its JSON size;
* the task sent to a worker (the scenario as plain data): ~3 x its JSON size;
* the run's summary (summary.json as a dict) once its result is back: ~9 kB;
* its row of summary.parquet: ~1 kB;
* on Dask, the pickled task held by the in-process scheduler and its future: ~1 x the JSON + ~10 kB.

The workers are other processes; each holds one run at a time (its own estimate,
:func:`~hsavctl.config.feasibility.estimate_run_bytes`), so ``workers`` runs are in flight at once.
"""

from __future__ import annotations

import json
import math

from hsavctl.config.feasibility import estimate_run_bytes, gib, memory_budget_bytes
from hsavctl.sweep.schema import SAMPLED_METHODS, Sweep

__all__ = ["expansion_size", "estimate_sweep_bytes", "sweep_memory_problem", "workers_memory_problem"]

_EXPAND_BYTES, _PARAMETER_BYTES = 350, 100
_SCENARIO_COPIES = 6 + 3  # the plan's Scenario and the worker's task, per byte of the scenario's JSON
_SUMMARY_BYTES, _ROW_BYTES = 9_000, 1_000
_DASK_BYTES = 10_000  # plus one copy of the scenario's JSON (the pickled task)
MARGIN = 1.25  # the measurement's spread across Python versions and allocators


def expansion_size(sweep: Sweep, samples: int | None = None) -> int:
    """How many runs the expansion produces (duplicates included), without producing it:
    arms x grid points x samples (``samples``: the rows of a frozen vehicle set, if any)."""
    if samples is None:
        samples = sweep.samples if sweep.method in SAMPLED_METHODS and sweep.samples else 1
    n = samples * max(1, len(sweep.arms or {}))
    for p in sweep.parameters.values():
        if p.kind == "values":
            n *= len(p.grid_values)
    return n


def estimate_sweep_bytes(sweep: Sweep, scenario, *, whole: bool = True, dask: bool = False,
                         runs: int | None = None, samples: int | None = None) -> int:
    """Memory the sweep process needs [bytes]: its expansion only (``whole`` False, a streamed dry
    run), or the whole sweep (plan, tasks, summaries, summary rows; Dask's task graph if ``dask``).
    ``scenario``: a representative (the base) scenario; ``runs``: the number of runs where it is
    known (a built plan), else the expansion's (:func:`expansion_size`)."""
    per_run = _EXPAND_BYTES + _PARAMETER_BYTES * len(sweep.parameters)
    if whole:
        size = len(json.dumps(scenario.model_dump(mode="json")))
        per_run += _SCENARIO_COPIES * size + _SUMMARY_BYTES + _ROW_BYTES + ((_DASK_BYTES + size) if dask else 0)
    return math.ceil(MARGIN * per_run * (expansion_size(sweep, samples) if runs is None else runs))


def _largest_key(sweep: Sweep) -> tuple[str, str]:
    """``(key, how to shrink it)``: samples, or the grid axis of the most values."""
    axes = {name: len(p.grid_values) for name, p in sweep.parameters.items() if p.kind == "values"}
    sizes = " x ".join(f"parameters.{name} ({n} values)" for name, n in axes.items())
    if sweep.method in SAMPLED_METHODS:
        return "samples", f"lower samples ({sweep.samples})" + (f" or the grid axes {sizes}" if axes else "")
    if sweep.vehicles is not None:
        return "vehicles", "use a smaller vehicle set" + (f" or fewer values on the grid axes {sizes}" if axes else "")
    if not axes:
        return "arms", "use fewer arms"
    name = max(axes, key=lambda axis: axes[axis])
    return f"parameters.{name}", f"use fewer values: the grid is {sizes}"


def sweep_memory_problem(sweep: Sweep, scenario, *, whole: bool = True, dask: bool = False,
                         runs: int | None = None, samples: int | None = None) -> tuple[str, str] | None:
    """``(key, message)`` when the sweep cannot fit in memory (:func:`estimate_sweep_bytes`), else None."""
    need = estimate_sweep_bytes(sweep, scenario, whole=whole, dask=dask, runs=runs, samples=samples)
    budget = memory_budget_bytes()
    if need <= budget:
        return None
    key, hint = _largest_key(sweep)
    what = ("its expansion" if not whole else "the runs' scenarios, tasks, summaries and summary rows"
            + (", Dask's task graph" if dask else ""))
    count = expansion_size(sweep, samples) if runs is None else runs
    return key, (f"the sweep's {count:,} runs need about {gib(need)} of memory ({what}), "
                 f"more than the {gib(budget)} it may use (half the physical memory); {hint}")


def workers_memory_problem(runs, workers: int) -> str | None:
    """A message when ``workers`` of the largest of ``runs`` (RunSpecs) at once cannot fit, else None."""
    if not runs:
        return None
    largest = max(estimate_run_bytes(r.scenario) for r in runs)
    need, budget = min(workers, len(runs)) * largest, memory_budget_bytes()
    if need <= budget:
        return None
    return (f"--workers {workers}: {min(workers, len(runs))} runs at once need about {gib(need)} of memory "
            f"({gib(largest)} each), more than the {gib(budget)} the sweep may use (half the physical memory); "
            "use fewer workers")
