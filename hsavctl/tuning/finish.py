"""After the search: ``best.yaml``, the two validation sweeps and their side-by-side pass rates.

The validation runs the best candidate (``best.yaml``) and the base gains on the same
``validation.vehicles`` fresh vehicles: two monte-carlo sweeps with the validation seed, written as
sweep files ``validation/best.sweep.yaml`` and ``validation/base.sweep.yaml`` beside their sweep
folders, so that ``hsavctl sweep`` reproduces either of them alone.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

from hsavctl.tuning.plan import TunePlan

__all__ = ["BEST", "VALIDATION", "best_row", "write_best", "validate"]

BEST = "best.yaml"
VALIDATION = "validation"


def best_row(rows: list[dict]) -> dict:
    """The candidate of lowest cost (the first of equal costs)."""
    finite = [r for r in rows if isinstance(r.get("cost"), float) and math.isfinite(r["cost"])]
    return min(finite or rows, key=lambda r: (r["cost"], r["generation"], r["candidate"]))


def write_best(plan: TunePlan, row: dict, tune_dir: Path) -> Path:
    """``best.yaml``: the base scenario (with the tune's overrides) and the best gains, resolved."""
    from hsavctl.config.loader import resolved_yaml
    from hsavctl.io.atomic import write_text_atomic

    gains = {n: row[n] for n in plan.names}
    scenario = plan.scenario(gains)
    scenario = scenario.model_copy(update={"name": f"{scenario.name}-tuned"[:120],
                                           "description": f"{scenario.description} (gains tuned by {plan.tune.name})"})
    local = plan.base_path.parent / scenario.vehicle
    if local.is_file():  # a vehicle file beside the base scenario: keep it reachable from here
        scenario = scenario.model_copy(update={"vehicle": str(local.resolve())})
    header = (f"# Tuned by hsavctl tune {plan.path} ({plan.tune.name}): generation {row['generation']}, "
              f"candidate {row['candidate']}, cost {row['cost']:.6g},\n# pass rate {row['pass_rate']:.3f} "
              f"on that generation's {row['runs']} vehicles. Gains:\n"
              + "".join(f"#   {n}: {v!r}\n" for n, v in gains.items()))
    path = tune_dir / BEST
    write_text_atomic(path, header + resolved_yaml(scenario))
    return path


def _sweep_file(plan: TunePlan, *, name: str, base: str, overrides: list[str]) -> str:
    """A validation sweep: ``validation.vehicles`` fresh draws, or with a vehicle set, the set again."""
    import yaml

    v = plan.tune.validation
    if plan.tune.vehicles.set is not None:
        vehicles = str((plan.path.parent / plan.tune.vehicles.set).resolve())
        sampling: dict[str, Any] = {"method": "grid", "vehicles": vehicles}
        what = f"the {len(plan.vehicle_set or ())} vehicles of the set {plan.tune.vehicles.set}"
    else:
        sampling = {"method": "monte-carlo", "samples": v.vehicles, "seed": v.seed}
        what = f"{v.vehicles} fresh vehicles"
    doc = {
        "name": name,
        "description": f"validation of tune {plan.tune.name}: {name} gains on {what}",
        "base": base, **sampling,
        "overrides": overrides,
        "parameters": {k: p.model_dump(exclude_none=True) for k, p in plan.tune.vehicles.parameters.items()},
        "criteria": {k: c.model_dump(exclude_none=True) for k, c in plan.tune.objective.criteria.items()},
        "require_pass_rate": v.require_pass_rate,
    }
    return yaml.safe_dump(doc, sort_keys=False)


def validate(plan: TunePlan, tune_dir: Path, *, executor, resume: bool, on_progress=None) -> dict:
    """Run both validation sweeps; return ``{"best": {...}, "base": {...}}`` pass rates and intervals."""
    from hsavctl.io.atomic import write_text_atomic
    from hsavctl.sweep.expand import load_sweep
    from hsavctl.sweep.loop import run_sweep

    folder = tune_dir / VALIDATION
    folder.mkdir(parents=True, exist_ok=True)
    base_abs = plan.base_path.resolve()
    try:
        base_ref = os.path.relpath(base_abs, folder.resolve())
    except ValueError:  # another drive (Windows)
        base_ref = str(base_abs)
    files = {"best": _sweep_file(plan, name="best", base=f"../{BEST}", overrides=[]),
             "base": _sweep_file(plan, name="base", base=base_ref, overrides=list(plan.tune.overrides))}
    out = {}
    for name, text in files.items():
        path = folder / f"{name}.sweep.yaml"
        write_text_atomic(path, text)
        sweep_plan = load_sweep(path)
        outcome = run_sweep(sweep_plan, out=folder, executor=executor, resume=resume, recording=False,
                            on_progress=on_progress)
        out[name] = {"sweep_dir": str(outcome.sweep_dir), "runs": outcome.runs, "passed": outcome.passed,
                     "pass_rate": outcome.pass_rate, "pass_rate_wilson_95": list(outcome.interval_95),
                     "diverged": outcome.by_status.get("diverged", 0),
                     "failed": outcome.by_status.get("failed", 0), "wall_s": outcome.wall_s,
                     "computed": outcome.computed}
    return out
