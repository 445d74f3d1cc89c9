"""The sweep's memory estimate (hsavctl/sweep/memory.py) against what a sweep really holds."""

from __future__ import annotations

import gc
import tracemalloc

from hsavctl.sweep.tasks import RunTask
from hsavctl.sweep.expand import load_sweep
from hsavctl.sweep.memory import estimate_sweep_bytes, expansion_size

BASE = """\
name: base
initial:
  altitude_ft: 85000
  velocity_ft_s: 15060
simulation: {duration_s: 0.5}
outputs: {recording: false}
"""


def test_the_estimate_covers_the_plan_and_the_tasks(tmp_path):
    (tmp_path / "base.yaml").write_text(BASE)
    (tmp_path / "mc.yaml").write_text("name: mc\nbase: base.yaml\nmethod: monte-carlo\nsamples: 100\nseed: 3\n"
                                      "parameters:\n  uncertainty.mass: {uniform: [-0.01, 0.01]}\n"
                                      "  controller.altitude.k1: {values: [5, 10]}\n")
    load_sweep(tmp_path / "mc.yaml")  # imports and caches outside the measurement
    gc.collect()
    tracemalloc.start()
    try:
        before = tracemalloc.get_traced_memory()[0]
        plan = load_sweep(tmp_path / "mc.yaml")
        tasks = [RunTask(r.index, r.run_id, r.scenario.model_dump(mode="json"), {}, "/runs", None) for r in plan.runs]
        gc.collect()
        held = tracemalloc.get_traced_memory()[0] - before
    finally:
        tracemalloc.stop()
    assert len(tasks) == expansion_size(plan.sweep) == 200
    estimate = estimate_sweep_bytes(plan.sweep, plan.runs[0].scenario)
    # the estimate also counts the summaries and summary rows still to come (~10 kB a run), and a margin
    assert held < estimate < held + 200 * 30_000, (held, estimate)
    assert estimate_sweep_bytes(plan.sweep, plan.runs[0].scenario, whole=False) < estimate / 10
