"""``falsify()``: a falsify file in, the falsify folder out (docs/falsification.md).

Layout of ``DIR/<name>/``::

    falsify.yaml          the falsify file's text (a resumed search must be given the same file)
    batches/<label>/      one sweep folder per batch (search-NNNN, baseline-NNNN; summary.json only)
    history.parquet       one row per run, the search's and the baseline's, labelled by ``method``
    worst.yaml            the worst vehicle found, as a scenario ``hsavctl run`` accepts
    worst/                that scenario run again here, with its time series (the report's panels)
    report/               PNG figures (the ``report`` extra: matplotlib)
    falsify.json          the summary (written last)
"""

from __future__ import annotations

import json
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hsavctl.errors import InputError
from hsavctl.falsification.plan import FalsifyPlan, load_falsify

__all__ = ["FalsifyOutcome", "falsify", "SUMMARY", "WORST", "method_summary"]

SUMMARY = "falsify.json"
FALSIFY_FILE = "falsify.yaml"
WORST = "worst.yaml"
WORST_RUN = "worst"
_OURS = {".lock"}  # what the folder lock leaves in a folder before anything else is written


@dataclass(frozen=True)
class FalsifyOutcome:
    falsify_dir: Path
    summary: dict
    """What falsify.json holds."""

    @property
    def exit_code(self) -> int:
        """1 when a failing vehicle was found (by the search or the baseline), else 0."""
        return 1 if self.summary["falsified"] else 0


def _check_folder(plan: FalsifyPlan, falsify_dir: Path, resume: bool) -> None:
    """Refuse a folder hsavctl falsify did not write, a finished one without ``resume``, another file's."""
    saved = falsify_dir / FALSIFY_FILE
    if falsify_dir.is_symlink() or (falsify_dir.exists() and not falsify_dir.is_dir()):
        raise InputError(f"{falsify_dir} is not a folder hsavctl falsify wrote; it is left untouched: move it "
                         "away or choose another --out")
    if not falsify_dir.is_dir():
        return
    if not saved.is_file():
        if any(p.name not in _OURS for p in falsify_dir.iterdir()):
            raise InputError(f"{falsify_dir} holds files hsavctl falsify did not write; it is left untouched: "
                             "move it away, rename the search or choose another --out")
        return
    if not resume:
        raise InputError(f"{falsify_dir} already holds a falsification; pass --resume to continue it, or "
                         "remove the folder (or choose another --out) to start again")
    if saved.read_text(encoding="utf-8") != plan.text:
        raise InputError(f"{plan.path}: differs from the file {falsify_dir} was searched with ({saved}); "
                         "a resumed search needs the same falsify file")


def method_summary(plan: FalsifyPlan, rows: list[dict]) -> dict:
    """The smallest margin of one method's runs, its vehicle and criterion, and its first failure."""
    if not rows:
        return {"runs": 0}
    best = min(rows, key=lambda r: (r["margin"], r["run"]))
    first = next((r["run"] for r in rows if r["margin"] < 0), None)
    return {"runs": len(rows), "smallest_margin": best["margin"], "run": best["run"],
            "vehicle": {n: best[n] for n in plan.names}, "violated": best["violated"], "status": best["status"],
            "slacks": {c: best[f"slack.{c}"] for c in plan.falsify.criteria},
            "first_failure_run": first, "failures": sum(1 for r in rows if r["margin"] < 0)}


def write_worst(plan: FalsifyPlan, row: dict, falsify_dir: Path):
    """``worst.yaml``: the base scenario (with the file's overrides) flying the worst vehicle, resolved.
    Returns ``(path, scenario)``."""
    from hsavctl.config.loader import resolved_yaml
    from hsavctl.io.atomic import write_text_atomic

    values = {n: row[n] for n in plan.names}
    scenario = plan.scenario(values, extra=())
    scenario = scenario.model_copy(update={"name": f"{scenario.name}-worst"[:120],
                                           "description": f"{scenario.name} on the worst vehicle found by "
                                           f"hsavctl falsify {plan.falsify.name}"})
    local = plan.base_path.parent / scenario.vehicle
    if local.is_file():  # a vehicle file beside the base scenario: keep it reachable from here
        scenario = scenario.model_copy(update={"vehicle": str(local.resolve())})
    header = (f"# The worst vehicle found by hsavctl falsify {plan.path} ({plan.falsify.name}): {row['method']} "
              f"run {row['run']}, margin {row['margin']!r}\n# ({row['violated'] or 'no criterion missed'}). "
              "Searched keys:\n" + "".join(f"#   {n}: {v!r}\n" for n, v in values.items()))
    path = falsify_dir / WORST
    write_text_atomic(path, header + resolved_yaml(scenario))
    return path, scenario


def _rerun_worst(plan: FalsifyPlan, scenario, falsify_dir: Path) -> tuple[Path, dict]:
    """Run worst.yaml's scenario again into ``worst/`` with its time series; ``(folder, summary)``."""
    from hsavctl.config.loader import load
    from hsavctl.io.run_folder_read import read_summary
    from hsavctl.runner import execute

    run = execute(load(falsify_dir / WORST), out_root=falsify_dir, run_id=WORST_RUN, recording=False,
                  timeseries=True, on_error="record")
    assert run.path is not None  # execute writes the run's folder
    return run.path, read_summary(run.path)


def falsify(path: Path | str, *, out: Path | str = "results", executor="local", workers: int | None = None,
            scheduler: str | None = None, resume: bool = False,
            on_batch: Callable[[str, list[dict], float], None] | None = None, on_progress=None) -> FalsifyOutcome:
    """Search a falsify file's box for the vehicles its design fails on, and sample it at random.

    Args:
        path: the falsify file (docs/falsification.md).
        out: the folder receiving ``<name>/``.
        executor: ``"local"`` (processes here) or ``"dask"``, or a sweep executor object
            (:func:`hsavctl.tuning.run.make_executor`).
        workers: worker processes of a ``"local"`` or ``"dask"`` executor (default: one per core).
        scheduler: address of a running dask scheduler (``"dask"`` only).
        resume: continue a killed search (the same result as an uninterrupted one); without it the
            folder must not hold a falsification yet.
        on_batch: called after each batch run with its label, its history rows, its wall time.
        on_progress: the sweep progress callback of every batch.

    Returns:
        The outcome; ``falsify.json`` is written last.

    Raises:
        ScenarioError: a bad falsify file (``<file>:<line>: <key>: <what is wrong>``).
        InputError: the folder holds a falsification and not ``resume``, another file's, or files
            hsavctl did not write.
    """
    from hsavctl.falsification import search as S
    from hsavctl.falsification.margin import grade
    from hsavctl.io.atomic import write_text_atomic
    from hsavctl.io.run_folder import _json_safe
    from hsavctl.sweep.bookkeeping import _folder_lock, _utc, _versions
    from hsavctl.tuning.run import make_executor

    plan = load_falsify(path)
    falsify_dir = Path(out) / plan.falsify.name
    _check_folder(plan, falsify_dir, resume)
    if executor is None or isinstance(executor, str):
        executor = make_executor(executor or "local", workers, scheduler)
    started_utc, t0 = _utc(), time.monotonic()
    falsify_dir.mkdir(parents=True, exist_ok=True)
    with _folder_lock(falsify_dir):
        _check_folder(plan, falsify_dir, resume)
        (falsify_dir / SUMMARY).unlink(missing_ok=True)
        write_text_atomic(falsify_dir / FALSIFY_FILE, plan.text)
        history = S.History.resume(plan, falsify_dir, executor, on_progress=on_progress, on_batch=on_batch)
        resumed = len(history.recorded)
        stopped = S.cma_search(plan, history)
        t_search = time.monotonic() - t0
        if plan.falsify.baseline.enabled:
            S.baseline(plan, history)
        history.leftover()
        rows = history.rows
        by = {m: [r for r in rows if r["method"] == m] for m in (S.SEARCH, S.BASELINE)}
        worst = min(rows, key=lambda r: (r["margin"], r["method"] != S.SEARCH, r["run"]))
        _, scenario = write_worst(plan, worst, falsify_dir)
        worst_dir, rerun = _rerun_worst(plan, scenario, falsify_dir)
        again = grade(rerun, plan.falsify.criteria, plan.scales, scenario.simulation.duration_s).margin
        opt = plan.falsify.optimizer
        summary: dict[str, Any] = {
            "name": plan.falsify.name, "falsify_file": str(plan.path), "falsify_yaml": plan.text,
            "base": str(plan.base_path),
            "search_box": {n: r.model_dump() for n, r in plan.falsify.search.items()},
            "criteria": {k: c.model_dump(exclude_none=True) for k, c in plan.falsify.criteria.items()},
            "margin_scales": plan.scales,
            "optimizer": {**opt.model_dump(), "population": plan.population},
            "baseline_seed": plan.baseline_seed if plan.falsify.baseline.enabled else None,
            "falsified": any(r["margin"] < 0 for r in rows),
            "search": {**method_summary(plan, by[S.SEARCH]), "restarts": stopped.restarts},
            "baseline": method_summary(plan, by[S.BASELINE]) if plan.falsify.baseline.enabled else None,
            "worst": {"method": worst["method"], "run": worst["run"], "margin": worst["margin"],
                      "violated": worst["violated"], "vehicle": {n: worst[n] for n in plan.names},
                      "scenario": WORST, "run_dir": WORST_RUN, "rerun_margin": again,
                      "rerun_reproduces_margin": again == worst["margin"]},
            "counts": {"runs": len(rows), "runs_computed_this_process": history.computed,
                       "runs_replayed": history.replayed, "batches_resumed": resumed},
            "executor": {"kind": executor.kind, "workers": executor.workers,
                         "scheduler": getattr(executor, "scheduler", None)},
            "versions": _versions(executor.kind),
            "timings": {"started_utc": started_utc, "finished_utc": _utc(), "search_wall_s": t_search,
                        "wall_s": time.monotonic() - t0},
        }
        summary["report"] = _report(falsify_dir, plan, rows, worst_dir)
        write_text_atomic(falsify_dir / SUMMARY, json.dumps(_json_safe(summary), indent=2, allow_nan=False) + "\n")
    return FalsifyOutcome(falsify_dir=falsify_dir, summary=summary)


def _report(falsify_dir: Path, plan: FalsifyPlan, rows: list[dict], worst_dir: Path) -> list[str] | str:
    from hsavctl.tuning.run import write_figures

    def write() -> list[Path]:
        from hsavctl.falsification.report import write_report

        return write_report(falsify_dir / "report", plan, rows, worst_dir)

    return write_figures(falsify_dir, write)
