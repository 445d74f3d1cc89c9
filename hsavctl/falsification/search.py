"""The search and its baseline: CMA-ES with IPOP or BIPOP restarts (pycma) minimising the margin
over the box, and uniform random sampling of the box with the same budget (docs/falsification.md).

Both ask a :class:`History` to evaluate their batches. The history is ``history.parquet``, one row
per run, rewritten atomically after every batch; it is the only state kept. Resume replays it:
the search is started again from its seed, every batch the history holds is checked against what
the search asks (the same normalised coordinates, to the bit) and answered with the recorded
margins, without running; the first batch the history does not hold is run. Nothing is unpickled:
the optimiser's state is rebuilt from data.

The restarts, with ``lambda0`` = ``optimizer.population`` and ``sigma0`` (docs/falsification.md):

* run 0 starts at the box's centre with ``lambda0`` and ``sigma0``;
* every later run starts at a point drawn uniformly in the box. IPOP: run ``r`` has population
  ``lambda0 * 2**r`` and ``sigma0``. BIPOP (Hansen 2009), as pycma's ``fmin(..., bipop=True)``
  chooses: run 0 counts as a small-population run; a later run is *small* when the small runs
  have used fewer runs than the large ones, else *large*. The ``k``-th large run has population
  ``lambda0 * 2**k`` and ``sigma0``; a small run, after ``k`` large ones, population
  ``floor(lambda0 * (2**k) ** (u1**2))``, step ``sigma0 * 0.01**u2`` (``u1, u2`` uniform in
  [0, 1)) and at most ``0.5 * (runs of the large runs) / population`` generations.

Run ``r``'s start and draws come from ``default_rng(SeedSequence(seed, spawn_key=(0, r)))`` and its
CMA-ES from ``seed_r`` = 31 bits of ``SeedSequence(seed, spawn_key=(1, r))`` (pycma's ``seed``
and its own ``numpy.random.RandomState(seed_r)`` for the normal draws). A CMA-ES run ends when
pycma's stop conditions are met; the search ends at the budget (a generation cut short by it runs
its first candidates only), or after the batch of the first failure with ``stop_at_first``.

Baseline sample ``s`` is ``default_rng(SeedSequence(baseline seed, spawn_key=(s,))).uniform(0, 1,
d)`` in normalised coordinates (log keys are drawn log-uniformly), run in batches of ``lambda0``
with ``stop_at_first``, else of :data:`BASELINE_BATCH`.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from hsavctl.errors import InputError
from hsavctl.falsification.batch import run_batch
from hsavctl.falsification.plan import FalsifyPlan
from hsavctl.io.atomic import atomic_path

__all__ = ["HISTORY", "SEARCH", "BASELINE", "History", "read_history", "cma_search", "baseline"]

HISTORY = "history.parquet"
SEARCH = "search"
BASELINE = "baseline"

_INT = ("run", "batch", "restart", "generation", "candidate", "popsize")
_STR = ("method", "regime", "status", "violated", "run_id")


def read_history(path: Path) -> list[dict]:
    import pyarrow.parquet as pq

    return pq.read_table(path).to_pylist() if path.is_file() else []


def _write_history(path: Path, plan: FalsifyPlan, rows: list[dict]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    columns = list(rows[0]) if rows else ["method", "run"]
    arrays = []
    for c in columns:
        kind = pa.int64() if c in _INT else pa.string() if c in _STR else pa.float64()
        arrays.append(pa.array([r.get(c) for r in rows], type=kind))
    table = pa.Table.from_arrays(arrays, names=columns).replace_schema_metadata(
        {b"hsavctl_falsify": plan.falsify.name.encode(), b"falsify_yaml": plan.text.encode()})
    with atomic_path(path) as tmp:
        pq.write_table(table, tmp, compression="zstd")


@dataclass
class History:
    """The runs evaluated so far, the runs of a killed attempt to replay, and the batch runner."""

    plan: FalsifyPlan
    falsify_dir: Path
    executor: object
    on_progress: Callable | None = None
    on_batch: Callable[[str, list[dict], float], None] | None = None
    recorded: dict[tuple[str, int], list[dict]] = field(default_factory=dict)
    rows: list[dict] = field(default_factory=list)
    computed: int = 0
    replayed: int = 0

    @classmethod
    def resume(cls, plan: FalsifyPlan, falsify_dir: Path, executor, **kw) -> History:
        h = cls(plan, falsify_dir, executor, **kw)
        for r in read_history(falsify_dir / HISTORY):
            h.recorded.setdefault((r["method"], r["batch"]), []).append(r)
        return h

    def runs(self, method: str) -> int:
        return sum(1 for r in self.rows if r["method"] == method)

    def evaluate(self, method: str, batch: int, us: Sequence[Sequence[float]], meta: Sequence[dict]) -> list[float]:
        """The margins of the vehicles at normalised coordinates ``us`` (recorded, or run now)."""
        names = self.plan.names
        us = [[float(x) for x in u] for u in us]
        recorded = self.recorded.pop((method, batch), None)
        if recorded is not None:
            if [[r[f"u.{n}"] for n in names] for r in recorded] != us:
                raise InputError(f"{self.falsify_dir / HISTORY}: batch {batch} of the {method} differs from "
                                 "what the falsify file asks now; remove the folder to start again")
            self.rows += recorded
            self.replayed += len(recorded)
            return [r["margin"] for r in recorded]
        t0 = time.monotonic()
        vehicles = [self.plan.decode(u) for u in us]
        label = f"{method}-{batch:04d}"
        graded, computed = run_batch(self.plan, label, vehicles, falsify_dir=self.falsify_dir,
                                     executor=self.executor, on_progress=self.on_progress)
        first = self.runs(method)
        new = []
        for k, (u, values, m, (run_id, summary, g)) in enumerate(zip(us, vehicles, meta, graded, strict=True)):
            metrics = summary.get("metrics") or {}
            row = {"method": method, "run": first + k + 1, "batch": batch, **m,
                   **{f"u.{n}": x for n, x in zip(names, u, strict=True)}, **values,
                   "status": summary.get("status", "failed"), "stop_time_s": summary.get("stop_time_s"),
                   "margin": g.margin, "violated": g.violated,
                   **{f"slack.{c}": s for c, s in g.slacks.items()},
                   **{c: metrics.get(c) for c in self.plan.falsify.criteria}, "run_id": run_id}
            new.append(row)
        self.rows += new
        self.computed += computed
        _write_history(self.falsify_dir / HISTORY, self.plan, self.rows)
        if self.on_batch:
            self.on_batch(label, new, time.monotonic() - t0)
        return [r["margin"] for r in new]

    def leftover(self) -> None:
        """Refuse a history holding batches the search did not ask for (another file or version)."""
        if self.recorded:
            method, batch = sorted(self.recorded)[0]
            raise InputError(f"{self.falsify_dir / HISTORY}: holds batch {batch} of the {method}, which the "
                             "falsify file no longer asks for; remove the folder to start again")


def _seed31(seed: int, key: tuple[int, ...]) -> int:
    import numpy as np

    state = np.random.SeedSequence(seed, spawn_key=key).generate_state(1, dtype=np.uint32)
    return int(state[0] >> np.uint32(1)) or 1


def new_es(x0, sigma: float, popsize: int | None, seed: int):
    """A bounded CMA-ES in the normalised box, drawing from its own RandomState(seed); ``popsize``
    None: pycma's default."""
    import cma
    import numpy as np

    options = {**({"popsize": popsize} if popsize else {}), "seed": seed, "bounds": [0.0, 1.0], "verbose": -9,
               "verb_log": 0, "verb_disp": 0, "randn": np.random.RandomState(seed).randn}
    return cma.CMAEvolutionStrategy(list(x0), sigma, options)


def restart_settings(plan: FalsifyPlan, restart: int, large_runs: int, large_budget: int,
                     small_budget: int) -> dict:
    """The start, population, step, regime and generation limit of CMA-ES run ``restart`` after
    ``large_runs`` large runs (see the module docstring)."""
    import numpy as np

    opt = plan.falsify.optimizer
    d, lam0 = len(plan.names), plan.population
    if restart == 0:
        return {"x0": [0.5] * d, "popsize": lam0, "sigma": opt.sigma0, "regime": "first", "generations": None}
    rng = np.random.default_rng(np.random.SeedSequence(opt.seed, spawn_key=(0, restart)))
    x0 = rng.uniform(0.0, 1.0, d).tolist()
    u1, u2 = float(rng.uniform()), float(rng.uniform())
    if opt.restarts == "ipop":
        return {"x0": x0, "popsize": lam0 * 2 ** restart, "sigma": opt.sigma0, "regime": "large", "generations": None}
    if small_budget >= max(1, large_budget):
        return {"x0": x0, "popsize": lam0 * 2 ** (large_runs + 1), "sigma": opt.sigma0, "regime": "large",
                "generations": None}
    popsize = max(int(lam0 * (2 ** large_runs) ** (u1 ** 2)), 2)
    return {"x0": x0, "popsize": popsize, "sigma": opt.sigma0 * 0.01 ** u2, "regime": "small",
            "generations": max(1, int(0.5 * large_budget / popsize))}


@dataclass
class Stopped:
    restarts: list[dict] = field(default_factory=list)
    """Per CMA-ES run: its regime, population, sigma0, generations, runs and why it ended."""


def cma_search(plan: FalsifyPlan, history: History) -> Stopped:
    """Minimise the margin over the box with restarted CMA-ES until the budget (or the first failure)."""
    opt = plan.falsify.optimizer
    budget, used, batch, restart = opt.budget, 0, 0, 0
    large_runs, large_budget, small_budget = 0, 0, 0
    found = False
    out = Stopped()
    while used < budget and not (opt.stop_at_first and found):
        s = restart_settings(plan, restart, large_runs, large_budget, small_budget)
        large_runs += s["regime"] == "large"
        es = new_es(s["x0"], s["sigma"], s["popsize"], _seed31(opt.seed, (1, restart)))
        generation, runs, why = 0, 0, "budget"
        while True:
            if used >= budget:
                break
            if es.countiter > 0 and es.stop():
                why = ", ".join(f"{k}" for k in dict(es.stop()))
                break
            if s["generations"] is not None and generation >= s["generations"]:
                why = "generations of a small run"
                break
            xs = es.ask()
            n = min(len(xs), budget - used)
            meta = [{"restart": restart, "regime": s["regime"], "generation": generation, "candidate": c,
                     "popsize": s["popsize"], "cma_sigma": float(es.sigma)} for c in range(n)]
            margins = history.evaluate(SEARCH, batch, xs[:n], meta)
            used, runs, batch, generation = used + n, runs + n, batch + 1, generation + 1
            if s["regime"] == "large":
                large_budget += n
            else:
                small_budget += n
            found = found or any(m < 0 for m in margins)
            if opt.stop_at_first and found:
                why = "first failure"
                break
            if n < len(xs):
                break
            es.tell(xs, margins)
        out.restarts.append({"restart": restart, "regime": s["regime"], "popsize": s["popsize"],
                             "sigma0": s["sigma"], "generations": generation, "runs": runs, "stop": why})
        restart += 1
    return out


def baseline_point(seed: int, sample: int, dimension: int) -> list[float]:
    """Baseline sample ``sample``'s normalised coordinates (see the module docstring)."""
    import numpy as np

    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(sample,)))
    return rng.uniform(0.0, 1.0, dimension).tolist()


BASELINE_BATCH = 100
"""Runs per baseline batch without ``stop_at_first`` (with it: ``population``, to stop as early as
the search); a batch starts its workers afresh, so fewer batches cost less."""


def baseline(plan: FalsifyPlan, history: History) -> None:
    """Uniform samples of the box, ``optimizer.budget`` of them, in batches (see BASELINE_BATCH)."""
    opt = plan.falsify.optimizer
    d = len(plan.names)
    size = plan.population if opt.stop_at_first else BASELINE_BATCH
    seed = plan.baseline_seed
    for batch, start in enumerate(range(0, opt.budget, size)):
        samples = range(start, min(start + size, opt.budget))
        us = [baseline_point(seed, s, d) for s in samples]
        meta = [{"candidate": s} for s in samples]
        margins = history.evaluate(BASELINE, batch, us, meta)
        if opt.stop_at_first and any(m < 0 for m in margins):
            return
