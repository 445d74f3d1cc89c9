"""The search: CMA-ES (pycma) ask/tell over the normalised gains, one batch per generation, with
the history persisted after every generation so that a killed tune resumes exactly.

Persistence (``DIR/<tune>/``): ``history.parquet``, one row per candidate of every finished
generation (its gains and cost), rewritten atomically after each generation. It is data only:
nothing is unpickled or executed on resume.

The strategy is deterministic: its normal draws come from its own
``numpy.random.RandomState(seed)`` (the ``randn`` option), so a fresh strategy asked and told the
recorded costs of each finished generation, in order, is the strategy of the uninterrupted
process (:func:`_replay`; each replayed generation's candidates must equal the recorded gains).
Rows of a generation not complete in the history are dropped; a generation killed half way reruns
only its missing runs (its sweep folder is resumed).
"""

from __future__ import annotations

import logging
import math
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from hsavctl import logs
from hsavctl.errors import RunFolderError
from hsavctl.io.atomic import atomic_path
from hsavctl.tuning.generation import run_generation
from hsavctl.tuning.plan import TunePlan

__all__ = ["HISTORY", "SearchResult", "search", "read_history"]

HISTORY = "history.parquet"
_REQUIRED = ("generation", "candidate", "cost")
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
    """The rows of a tune's history.parquet ([] when there is none).

    Raises:
        RunFolderError: it cannot be read as Parquet, or it is not a tune's history (no
            ``hsavctl_tune`` metadata, or no ``generation``, ``candidate`` or ``cost`` column).
    """
    import pyarrow.parquet as pq

    path = Path(path)
    if not path.exists() and not path.is_symlink():
        return []
    again = ("remove it to start the search again (the finished runs of generations/ are reused), "
             "or remove the tune folder")
    try:
        if path.is_symlink() or not path.is_file():
            raise OSError("not a regular file")
        table = pq.read_table(path)
    except Exception as exc:  # noqa: BLE001 - pyarrow raises ArrowInvalid, OSError...: the file is not usable
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise RunFolderError(f"{path}: damaged, cannot be read as a tune's history ({first}); {again}") from None
    missing = [c for c in _REQUIRED if c not in table.column_names]
    if b"hsavctl_tune" not in (table.schema.metadata or {}) or missing:
        what = f"no {missing[0]!r} column" if missing else "no hsavctl_tune metadata"
        raise RunFolderError(f"{path}: not the history of an hsavctl tune ({what}); {again}")
    return table.to_pylist()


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


def _replay(plan: TunePlan, rows: list[dict], path: Path):
    """``(es, generations done, history rows)``: a fresh strategy asked and told the recorded costs
    of every complete generation of ``rows`` in order (the rows of an incomplete one dropped).

    Raises:
        RunFolderError: a replayed generation's candidates differ from the recorded gains (the
            history is not this tune's).
    """
    es = _new_es(plan)
    by_generation: dict[int, list[dict]] = {}
    for r in rows:
        by_generation.setdefault(r["generation"], []).append(r)
    kept, g = [], 0
    population = plan.tune.optimizer.population
    while g in by_generation and len(by_generation[g]) == population and not (es.countiter > 0 and es.stop()):
        done = sorted(by_generation[g], key=lambda r: r["candidate"])
        xs = es.ask()
        if [r["candidate"] for r in done] != list(range(population)) or any(
                plan.decode(x) != {n: r.get(n) for n in plan.names} for x, r in zip(xs, done, strict=True)):
            raise RunFolderError(f"{path}: generation {g} is not what this tune file draws; "
                                 "remove the tune folder to start again")
        es.tell(xs, [float(r["cost"]) for r in done])
        kept += done
        g += 1
    return es, g, kept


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
    if resume:
        es, start, rows = _replay(plan, read_history(tune_dir / HISTORY), tune_dir / HISTORY)
    else:
        es, start, rows = _new_es(plan), 0, []
    if resume:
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
        for c, (gains, e) in enumerate(zip(candidates, evaluations, strict=True)):
            row = {"generation": g, "candidate": c, **gains, "cost": e.cost, "pass_rate": e.pass_rate,
                   "passed": e.passed, "runs": e.runs, "failure_upper": e.failure_upper,
                   **{f"mean_{k}": v for k, v in e.means.items()}, **state,
                   "cma_evaluations": int(es.countevals), "vehicles_seed": seed}
            new.append(row)
        rows += new
        _write_history(tune_dir / HISTORY, plan, rows)
        computed += manifest["counts"]["computed"]
        walls.append(time.monotonic() - t0)
        best = min(costs)
        logs.event(_LOG, logging.INFO, "tune %s: generation %d of 0-%d: best cost %.6g, %.1f s", plan.tune.name, g,
                   opt.generations - 1, best, walls[-1], tune=plan.tune.name, generation=g, best_cost=best,
                   wall_s=walls[-1])
        if on_generation:
            on_generation(g, new, walls[-1])
        g += 1
    stop = dict(es.stop()) if es.countiter > 0 else {}
    return SearchResult(rows=rows, generations=g, resumed_from=start, stop=stop,
                        mean=plan.decode(es.mean), wall_by_generation=walls, runs_computed=computed)
