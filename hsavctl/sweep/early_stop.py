"""A sweep's early stop (``stop_when``) in the sweep loop: the prefix of points in point order, the
look after every run, and manifest.json's ``stopped`` (the rule itself is
:mod:`hsavctl.sweep.sequential`)."""

from __future__ import annotations


def _prefix_counter(plan):
    """A :class:`~hsavctl.sweep.sequential.PrefixCounter` over the plan's points, in point order."""
    from hsavctl.sweep.sequential import PrefixCounter

    units: dict[int, list] = {}
    for run in plan.runs:
        units.setdefault(run.pair_key, []).append((run.arm, run.run_id))
    return PrefixCounter(sorted(units.items()))


def _point_order(plan) -> dict[str, tuple[int, int]] | None:
    """run_id -> (point, arm position) with arms (so that the points finish in order), else None."""
    if not plan.sweep.arms:
        return None
    names = plan.sweep.arm_names
    order: dict[str, tuple[int, int]] = {}
    for run in plan.runs:
        order.setdefault(run.run_id, (run.pair_key, names.index(run.arm)))
    return order


def _look(rule, counter) -> dict | None:
    """Move the prefix on point by point; the stop (why, sequences) at the first point the rule
    is met, else None."""
    while counter.advance():
        why, seqs = rule.check(counter.counts)
        if why is not None:
            return {"why": why, "per_arm": seqs}
    return None


def _stopped(rule, counter, stop: dict | None) -> dict:
    """manifest.json's ``stopped``: whether the sweep stopped early, why, and the sequences."""
    from hsavctl.sweep.sequential import METHOD

    total = counter.total
    seqs = stop["per_arm"] if stop is not None else rule.check(counter.counts)[1]
    return {"early": stop is not None and len(counter.points) < total, "why": stop["why"] if stop else None,
            "points_judged": len(counter.points), "points": total, "method": METHOD,
            "confidence": rule.confidence,
            "per_arm": {("" if a is None else a): v for a, v in seqs.items()}}
