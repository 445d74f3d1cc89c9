"""The search: CMA-ES (pycma) ask/tell over the normalised gains, one batch per generation, with
the optimiser's state persisted after every generation so that a killed tune resumes exactly.

Persistence (``DIR/<tune>/``):

* ``state/gNNNN.pkl``: the pickled ``cma.CMAEvolutionStrategy`` after generation NNNN was told
  its costs. Its normal draws come from its own ``numpy.random.RandomState(seed)`` (the ``randn``
  option), which the pickle holds, so the next ``ask`` after unpickling returns what it would have
  returned in the uninterrupted process.
* ``history.parquet``: one row per candidate of every finished generation, rewritten atomically
  before the state of that generation.

On resume the last state whose generation is complete in the history is loaded, history rows of
later generations are dropped, and the search goes on; a generation killed half way reruns only
its missing runs (its sweep folder is resumed).
"""

from __future__ import annotations

import logging
import math
import pickle
import re
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from hsavctl import logs
from hsavctl.io.atomic import atomic_path
from hsavctl.tuning.generation import run_generation
from hsavctl.tuning.plan import TunePlan

__all__ = ["HISTORY", "STATE", "SearchResult", "search", "read_history"]

HISTORY = "history.parquet"
STATE = "state"
_STATE_FILE = re.compile(r"^g(\d{4,})\.pkl$")
_LOG = logs.get_logger("tune")


@dataclass
class SearchResult:
    rows: list[dict]
    """The history, one dict per candidate."""
    generations: int
    """Generations finished (this process and earlier ones)."""
    resumed_from: int
    """Generations reused from an earlier, killed tune."""
    stop: dict
    """pycma's stop conditions met (empty when the generation budget ended the search)."""
    mean: dict[str, float]
    """The final mean of the search distribution, in parameter units."""
    wall_by_generation: list[float]
    runs_computed: int


def _new_es(plan: TunePlan):
    import cma
    import numpy as np

    opt = plan.tune.optimizer
    rng = np.random.RandomState(opt.seed)
    options = {"popsize": opt.population, "seed": opt.seed, "bounds": [0.0, 1.0], "verbose": -9,
               "randn": rng.randn, "verb_log": 0, "verb_disp": 0}
    return cma.CMAEvolutionStrategy(plan.encode(plan.start), opt.sigma0, options)


def read_history(path: Path) -> list[dict]:
    import pyarrow.parquet as pq

    return pq.read_table(path).to_pylist() if path.is_file() else []


def _write_history(path: Path, plan: TunePlan, rows: list[dict]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    columns = list(rows[0]) if rows else ["generation", "candidate"]
    arrays = []
    for c in columns:
        values = [r.get(c) for r in rows]
        kind = pa.int64() if c in ("generation", "candidate", "runs", "passed", "cma_evaluations",
                                   "vehicles_seed") else pa.float64()
        arrays.append(pa.array(values, type=kind))
    table = pa.Table.from_arrays(arrays, names=columns).replace_schema_metadata(
        {b"hsavctl_tune": plan.tune.name.encode(), b"tune_yaml": plan.text.encode()})
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp, compression="zstd")


def _save_state(path: Path, es) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        Path(tmp).write_bytes(pickle.dumps(es, protocol=pickle.HIGHEST_PROTOCOL))


def _restore(tune_dir: Path):
    """``(es, generations done, history rows)`` of a killed tune, or None to start afresh."""
    state_dir = tune_dir / STATE
    rows = read_history(tune_dir / HISTORY)
    done = {r["generation"] for r in rows}
    found = sorted((int(m.group(1)), p) for p in (state_dir.glob("g*.pkl") if state_dir.is_dir() else [])
                   if (m := _STATE_FILE.match(p.name)))
    for g, p in reversed(found):
        if g not in done:
            continue
        try:
            es = pickle.loads(p.read_bytes())
        except Exception:  # a state cut short by the kill: the one before it will do
            continue
        return es, g + 1, [r for r in rows if r["generation"] <= g]
    return None


def _state_summary(es, plan: TunePlan) -> dict:
    """The optimiser's state a generation was drawn from: step size, axis ratio, mean."""
    d = es.sm.D if hasattr(es.sm, "D") else None
    axis_ratio = float(max(d) / min(d)) if d is not None and min(d) > 0 else math.nan
    out = {"cma_sigma": float(es.sigma), "cma_axis_ratio": axis_ratio}
    out.update({f"cma_mean.{k}": v for k, v in plan.decode(es.mean).items()})
    return out


def search(plan: TunePlan, *, tune_dir: Path, executor, resume: bool,
           on_generation: Callable[[int, list[dict], float], None] | None = None,
           on_progress=None) -> SearchResult:
    """Run the generations not yet finished in ``tune_dir``; return the whole history."""
    opt = plan.tune.optimizer
    restored = _restore(tune_dir) if resume else None
    es, start, rows = restored if restored else (_new_es(plan), 0, [])
    if restored:
        logs.event(_LOG, logging.INFO, "tune %s: resumed after generation %d", plan.tune.name, start - 1,
                   tune=plan.tune.name, resumed_from_generation=start)
    walls: list[float] = []
    computed = 0
    g = start
    while g < opt.generations and not (es.countiter > 0 and es.stop()):
        t0 = time.monotonic()
        state = _state_summary(es, plan)
        xs = es.ask()
        candidates = [plan.decode(x) for x in xs]
        evaluations, seed, manifest = run_generation(plan, g, candidates, tune_dir=tune_dir,
                                                     executor=executor, on_progress=on_progress)
        costs = [e.cost for e in evaluations]
        es.tell(xs, costs)
        new = []
        for c, (gains, e) in enumerate(zip(candidates, evaluations)):
            row = {"generation": g, "candidate": c, **gains, "cost": e.cost, "pass_rate": e.pass_rate,
                   "passed": e.passed, "runs": e.runs, "failure_upper": e.failure_upper,
                   **{f"mean_{k}": v for k, v in e.means.items()}, **state,
                   "cma_evaluations": int(es.countevals), "vehicles_seed": seed}
            new.append(row)
        rows += new
        _write_history(tune_dir / HISTORY, plan, rows)
        _save_state(tune_dir / STATE / f"g{g:04d}.pkl", es)
        computed += manifest["counts"]["computed"]
        walls.append(time.monotonic() - t0)
        best = min(costs)
        logs.event(_LOG, logging.INFO, "tune %s: generation %d of 0-%d: best cost %.6g, %.1f s", plan.tune.name, g,
                   opt.generations - 1, best, walls[-1], tune=plan.tune.name, generation=g, best_cost=best,
                   wall_s=walls[-1])
        if on_generation:
            on_generation(g, new, walls[-1])
        g += 1
    stop = {k: v for k, v in dict(es.stop()).items()} if es.countiter > 0 else {}
    return SearchResult(rows=rows, generations=g, resumed_from=start, stop=stop,
                        mean=plan.decode(es.mean), wall_by_generation=walls, runs_computed=computed)
