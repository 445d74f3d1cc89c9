"""``tune()``: a tune file in, the tune folder out (docs/tuning.md).

Layout of ``DIR/<tune>/``::

    .hsavctl.json         the marker: hsavctl wrote this tune folder (:mod:`hsavctl.io.ownership`)
    tune.yaml             the tune file's text (a resumed tune must be given the same file)
    resolved-base.yaml    the base scenario as resolved (defaults, overrides, tables), and
    resolved-vehicle.yaml its vehicle: a resumed tune must resolve them alike
    generations/gNNNN/    one sweep folder per generation (summary.json of every run, no time series)
    history.parquet       one row per candidate (the CMA-ES state is replayed from it on resume)
    best.yaml             the best candidate as a complete scenario
    validation/           best.sweep.yaml, base.sweep.yaml and their sweep folders best/, base/
    report/               PNG figures (the ``report`` extra: matplotlib)
    tune.json             the summary (written last)
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from hsavctl.errors import InputError
from hsavctl.tuning.plan import TunePlan, load_tune

__all__ = ["TuneOutcome", "tune", "make_executor", "write_figures", "SUMMARY"]

SUMMARY = "tune.json"
TUNE_FILE = "tune.yaml"
RESOLVED = {"resolved-base.yaml": "the base scenario", "resolved-vehicle.yaml": "the base scenario's vehicle"}


@dataclass(frozen=True)
class TuneOutcome:
    tune_dir: Path
    summary: dict
    """What tune.json holds."""

    @property
    def exit_code(self) -> int:
        """0 when the best gains reach ``validation.require_pass_rate`` (or no validation ran), else 1."""
        best = (self.summary.get("validation") or {}).get("best")
        return 0 if best is None or best["pass_rate"] >= self.summary["require_pass_rate"] else 1


def make_executor(kind: str = "local", workers: int | None = None, scheduler: str | None = None):
    """A sweep executor: ``local`` processes or ``dask`` (a LocalCluster, or ``scheduler``). Both
    keep their workers alive across the tune's generations and its validation; stop them with
    :func:`hsavctl.sweep.executors.close_executor` when done."""
    from hsavctl.sweep.dask_executor import DaskExecutor
    from hsavctl.sweep.executors import LocalExecutor
    from hsavctl.workers import worker_count

    workers = worker_count(workers)  # None: one per core; 0 and below refused
    if kind == "local":
        if scheduler is not None:
            raise InputError("--scheduler needs --executor dask")
        return LocalExecutor(workers, keep_alive=True)
    if kind == "dask":
        return DaskExecutor(workers, scheduler, keep_alive=True)
    raise InputError(f"--executor {kind}: choose local or dask")


def wrote_tune(tune_dir: Path) -> bool:
    """Whether hsavctl wrote ``tune_dir`` (a folder without the marker of :mod:`hsavctl.io.ownership`):
    its history.parquet records ``hsavctl_tune`` in its metadata."""
    from hsavctl.io.ownership import parquet_metadata
    from hsavctl.tuning.search import HISTORY

    return b"hsavctl_tune" in parquet_metadata(Path(tune_dir) / HISTORY)


def _resolved(plan: TunePlan) -> dict[str, str]:
    from hsavctl.config.loader import resolved_yaml

    texts = (resolved_yaml(plan.scenario(plan.start)), resolved_yaml(plan.vehicle))
    return dict(zip(RESOLVED, texts, strict=True))


def _prepare(plan: TunePlan, tune_dir: Path, resume: bool) -> None:
    """Check that ``tune_dir`` may hold this tune (a resumed one: the same tune file, base scenario,
    vehicle and tables, and a history that loads), then record the tune file and what it resolves
    to. Nothing is removed before every check passed."""
    from hsavctl.io.atomic import write_text_atomic
    from hsavctl.tuning.search import HISTORY, read_history

    saved = tune_dir / TUNE_FILE
    resolved = _resolved(plan)
    if saved.is_file():
        if not resume:
            raise InputError(f"{tune_dir} already holds a tune; pass --resume to continue it, or remove "
                             "the folder (or choose another --out) to start again")
        if saved.read_text(encoding="utf-8") != plan.text:
            raise InputError(f"{plan.path}: differs from the file {tune_dir} was tuned with ({saved}); "
                             "a resumed tune needs the same tune file")
        for name, what in RESOLVED.items():
            try:
                before = (tune_dir / name).read_text(encoding="utf-8")
            except FileNotFoundError:
                continue  # a tune killed before it recorded them
            except (OSError, UnicodeDecodeError) as exc:
                raise InputError(f"{tune_dir / name}: cannot be read ({exc}); remove the tune folder to "
                                 "start again") from None
            if before != resolved[name]:
                raise InputError(f"{plan.base_path}: {what} differs from the one {tune_dir} was tuned with "
                                 f"({tune_dir / name}); a resumed tune needs the same base scenario, vehicle "
                                 "and tables: restore them, or remove the folder to start again")
        read_history(tune_dir / HISTORY)  # damaged: exit 2 naming it, before anything is removed
    (tune_dir / SUMMARY).unlink(missing_ok=True)
    write_text_atomic(saved, plan.text)
    for name, text in resolved.items():
        write_text_atomic(tune_dir / name, text)


def tune(path: Path | str, *, out: Path | str = "results", executor="local", workers: int | None = None,
         scheduler: str | None = None, resume: bool = False,
         on_generation: Callable[[int, list[dict], float], None] | None = None, on_progress=None) -> TuneOutcome:
    """Tune the gains of a tune file and validate the best ones.

    Args:
        path: the tune file (docs/tuning.md).
        out: the folder receiving ``<tune name>/``.
        executor: ``"local"`` (processes here) or ``"dask"``, or a sweep executor object
            (:func:`make_executor`).
        workers: worker processes of a ``"local"`` or ``"dask"`` executor (default: one per core).
        scheduler: address of a running dask scheduler (``"dask"`` only).
        resume: continue a killed tune from its last finished generation (same result as an
            uninterrupted one); without it the tune's folder must not hold a tune yet.
        on_generation: called after each generation with its number, its history rows, its wall time.
        on_progress: the sweep progress callback of every batch.

    Returns:
        The outcome; ``tune.json`` is written last.

    Raises:
        ScenarioError: a bad tune file (``<file>:<line>: <key>: <what is wrong>``).
        InputError: the folder holds a tune and not ``resume``, or another tune file, base
            scenario or vehicle.
        RunFolderError: the folder is not a tune folder hsavctl wrote, or its history is damaged.
    """
    from hsavctl.io.ownership import claim
    from hsavctl.provenance import provenance
    from hsavctl.sweep.bookkeeping import _folder_lock, _utc, _versions
    from hsavctl.sweep.executors import close_executor
    from hsavctl.tuning import finish, search

    if executor is None or isinstance(executor, str):  # made here, so stopped here
        own = make_executor(executor or "local", workers, scheduler)
        try:
            return tune(path, out=out, executor=own, resume=resume, on_generation=on_generation,
                        on_progress=on_progress)
        finally:
            close_executor(own)
    plan = load_tune(path)
    tune_dir = Path(out) / plan.tune.name
    started_utc, t0 = _utc(), time.monotonic()
    claim(tune_dir, "tune", plan.tune.name, legacy=wrote_tune, hint="rename the tune or choose another --out")
    with _folder_lock(tune_dir, "tune"):
        _prepare(plan, tune_dir, resume)
        result = search.search(plan, tune_dir=tune_dir, executor=executor, resume=resume,
                               on_generation=on_generation, on_progress=on_progress)
        best = finish.best_row(result.rows)
        finish.write_best(plan, best, tune_dir)
        t_search = time.monotonic() - t0
        validation = (finish.validate(plan, tune_dir, executor=executor, resume=True, on_progress=on_progress)
                      if plan.tune.validation.vehicles else {})
        summary = {
            "name": plan.tune.name, "tune_file": str(plan.path), "tune_yaml": plan.text,
            "base": str(plan.base_path), "parameters": plan.names,
            "optimizer": plan.tune.optimizer.model_dump(), "vehicles_per_generation":
                plan.tune.vehicles.per_generation, "vehicles_seed": plan.tune.vehicles.seed,
            "generations": result.generations, "resumed_from_generation": result.resumed_from,
            "cma_stop": {k: (v if isinstance(v, (int, float, str)) else str(v)) for k, v in result.stop.items()},
            "start": plan.start,
            "best": {"generation": best["generation"], "candidate": best["candidate"], "cost": best["cost"],
                     "pass_rate": best["pass_rate"], "gains": {n: best[n] for n in plan.names}},
            "final_mean": result.mean,
            "require_pass_rate": plan.tune.validation.require_pass_rate,
            "validation": validation,
            "counts": {"candidates": len(result.rows),
                       "runs": sum(int(r["runs"]) for r in result.rows),
                       "runs_computed_this_process": result.runs_computed,
                       "validation_runs": sum(v["runs"] for v in validation.values())},
            "executor": {"kind": executor.kind, "workers": executor.workers,
                         "scheduler": getattr(executor, "scheduler", None)},
            **provenance(),
            "versions": _versions(executor.kind),
            "timings": {"started_utc": started_utc, "finished_utc": _utc(), "search_wall_s": t_search,
                        "wall_s": time.monotonic() - t0,
                        "generation_wall_s_this_process": result.wall_by_generation},
        }
        summary["report"] = _report(tune_dir, plan, result.rows, validation)
        from hsavctl.io.atomic import write_text_atomic
        from hsavctl.io.run_folder import _json_safe

        write_text_atomic(tune_dir / SUMMARY, json.dumps(_json_safe(summary), indent=2, allow_nan=False) + "\n")
    return TuneOutcome(tune_dir=tune_dir, summary=summary)


def write_figures(folder: Path, write: Callable[[], list[Path]]) -> list[str] | str:
    """The figures ``write()`` draws, as paths relative to ``folder``, or why none were drawn."""
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        return "skipped: the figures need matplotlib (pip install 'hsavctl[report]')"
    return [str(p.relative_to(folder)) for p in write()]


def _report(tune_dir: Path, plan: TunePlan, rows: list[dict], validation: dict) -> list[str] | str:
    def write() -> list[Path]:
        from hsavctl.tuning.report import write_report

        return write_report(tune_dir / "report", plan, rows, validation)

    return write_figures(tune_dir, write)
