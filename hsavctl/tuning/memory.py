"""The memory a tune needs, estimated when its file is loaded and refused (exit 2) when it cannot fit,
by the policy of a sweep (:mod:`hsavctl.sweep.memory`: half of the physical memory).

What the tune process holds at once (measured with ``tracemalloc`` on CPython 3.11 for the 2 kB
scenario of Fig. 1, numbers rounded up):

* one generation's batch: a sweep of ``population x vehicles.per_generation`` runs (the sweep's own
  estimate, :func:`~hsavctl.sweep.memory.estimate_sweep_bytes`: plan, tasks, summaries, summary
  rows), plus the run ids and the summary rows read back to cost the candidates: ~1.2 kB a run;
* the history, one row per candidate of every generation (``population x optimizer.generations``),
  kept for the whole search and rewritten to history.parquet after each generation: ~250 B plus
  ~70 B per column (a row of 17 columns measured 964 B, plus its copy while it is written);
* after the search, one validation sweep at a time of ``validation.vehicles`` runs (the sweep's
  estimate), while the history is still held.

The peak is the history plus the larger of a generation and a validation sweep. The workers are
other processes; each holds one run, checked per batch by the sweep (``--workers``).
"""

from __future__ import annotations

import math

from hsavctl.config.feasibility import gib, memory_budget_bytes
from hsavctl.sweep.memory import MARGIN, estimate_sweep_bytes
from hsavctl.sweep.schema import Parameter, Sweep

__all__ = ["estimate_tune_bytes", "peak_bytes", "tune_memory_problem"]

_LOOKUP_BYTES = 1_200  # per run of a generation: its run id, and its summary row read back
_ROW_BYTES, _COLUMN_BYTES = 250, 70  # per history row, and per column of it


def _history_columns(tune) -> int:
    """The columns of history.parquet: generation, candidate, the gains, cost, pass_rate, passed, runs,
    failure_upper, a mean per objective term, cma_sigma, cma_axis_ratio, the search's mean of each
    gain, cma_evaluations and vehicles_seed (hsavctl/tuning/search.py)."""
    return 2 + len(tune.parameters) + 5 + len(tune.objective.metrics) + 2 + len(tune.parameters) + 2


def _sweep(tune, samples: int) -> Sweep:
    """A monte-carlo sweep of ``samples`` vehicles with the tune's axes (the tuned gains and the
    drawn vehicle keys), as a generation runs them (hsavctl/tuning/generation.py)."""
    axes = {name: Parameter(values=[g.low]) for name, g in tune.parameters.items()}
    return Sweep(name=tune.name, base=tune.base, method="monte-carlo", samples=max(samples, 1),
                 parameters={**axes, **tune.vehicles.parameters})


def estimate_tune_bytes(tune, scenario) -> dict[str, int]:
    """Memory [bytes] of each part a tune holds: ``generation`` (one batch), ``history`` (every
    candidate's row) and ``validation`` (one validation sweep); ``scenario`` is the base scenario."""
    opt, per = tune.optimizer, tune.vehicles.per_generation
    runs = opt.population * per
    generation = (estimate_sweep_bytes(_sweep(tune, per), scenario, runs=runs)
                  + math.ceil(MARGIN * _LOOKUP_BYTES * runs))
    row = _ROW_BYTES + _COLUMN_BYTES * _history_columns(tune)
    history = math.ceil(MARGIN * row * opt.population * opt.generations)
    vehicles = tune.validation.vehicles
    validation = estimate_sweep_bytes(_sweep(tune, vehicles), scenario, runs=vehicles) if vehicles else 0
    return {"generation": generation, "history": history, "validation": validation}


def peak_bytes(parts: dict[str, int]) -> int:
    """What the tune holds at once, of the parts :func:`estimate_tune_bytes` gives: the history plus
    the larger of a generation and a validation sweep."""
    return parts["history"] + max(parts["generation"], parts["validation"])


def tune_memory_problem(tune, scenario) -> tuple[str, str] | None:
    """``(key, message)`` when the tune cannot fit in memory (:func:`estimate_tune_bytes`), else None;
    the key is the largest factor of the largest part."""
    parts, budget = estimate_tune_bytes(tune, scenario), memory_budget_bytes()
    need = peak_bytes(parts)
    if need <= budget:
        return None
    opt, per, vehicles = tune.optimizer, tune.vehicles.per_generation, tune.validation.vehicles
    factors = {  # part -> its factors, as (key, value)
        "generation": (("vehicles.per_generation", per), ("optimizer.population", opt.population)),
        "history": (("optimizer.generations", opt.generations), ("optimizer.population", opt.population)),
        "validation": (("validation.vehicles", vehicles),),
    }
    largest = max(parts, key=parts.__getitem__)
    key = max(factors[largest], key=lambda kv: kv[1])[0]
    what = (f"a generation's {opt.population * per:,} runs (optimizer.population x vehicles.per_generation) "
            f"{gib(parts['generation'])}, the history's {opt.population * opt.generations:,} candidates "
            f"(optimizer.population x optimizer.generations) {gib(parts['history'])}, a validation sweep's "
            f"{vehicles:,} runs {gib(parts['validation'])}")
    hint = " or ".join(f"{k} ({v:,})" for k, v in sorted(factors[largest], key=lambda kv: -kv[1]))
    return key, (f"the tune needs about {gib(need)} of memory at once, more than the {gib(budget)} it may use "
                 f"(half the physical memory): {what}; lower {hint}")
