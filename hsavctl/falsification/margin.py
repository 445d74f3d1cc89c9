"""The robustness margin of one run: a number that is negative exactly when the run fails
(docs/falsification.md, *The margin*).

For a run that finished (status ``ok``), each criterion on metric ``m`` with value ``v`` has the
normalised slack

    s_m = min((max - v) / scale_m, (v - min) / scale_m)    (the bounds it has)

with ``scale_m`` the margin's scale of ``m`` or, by default, ``|bound|``; a missing value (a metric
that never settled) has ``s_m = -inf``. The run's slack is ``s = min_m s_m`` and its margin

    margin = s / (1 + |s|)          in [-1, 1] (-1 for s = -inf),

a strictly increasing map, so that the margin keeps the slack's sign and order and stays above -1.
A run that did not finish is graded by how early it stopped:

    margin = -1 - (1 - t_stop / T)  in [-2, -1],

``t_stop`` the time it diverged (or failed) and ``T`` the scenario's duration: a run that diverged at
once is worse than one that diverged at the end, which is worse than any run that finished. A run
passes the sweep's rule (status ok, every criterion met) exactly when its margin is >= 0.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from hsavctl.sweep.schema import Criterion

__all__ = ["Grade", "default_scale", "grade"]

DIVERGED = "diverged"
FAILED = "failed"


@dataclass(frozen=True)
class Grade:
    margin: float
    """The run's margin (see the module docstring) [-]."""
    violated: str
    """The criterion of the smallest slack when the run fails, ``diverged`` or ``failed`` when it did
    not finish, "" when it passes."""
    slacks: dict[str, float]
    """Criterion metric -> its normalised slack (NaN when the run did not finish) [-]."""


def default_scale(criterion: Criterion) -> float | None:
    """``|bound|`` of the criterion (the larger of both when it has two); None when that is 0."""
    scale = max(abs(b) for b in (criterion.max, criterion.min) if b is not None)
    return scale if scale > 0 else None


def _number(value: Any) -> float | None:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        return None
    value = float(value)
    return value if math.isfinite(value) else None


def _slack(criterion: Criterion, value: float | None, scale: float) -> float:
    if value is None:
        return -math.inf
    parts = []
    if criterion.max is not None:
        parts.append((criterion.max - value) / scale)
    if criterion.min is not None:
        parts.append((value - criterion.min) / scale)
    return min(parts)


def grade(summary: Mapping[str, Any], criteria: Mapping[str, Criterion], scales: Mapping[str, float],
          duration_s: float) -> Grade:
    """The margin of one run from its summary (what summary.json holds: ``status``, ``metrics``,
    ``stop_time_s``); ``scales`` has every criterion's scale."""
    status = summary.get("status")
    if status != "ok":
        stop = _number(summary.get("stop_time_s"))
        early = 1.0 if stop is None else min(max(1.0 - stop / duration_s, 0.0), 1.0)
        return Grade(margin=-1.0 - early, violated=DIVERGED if status == DIVERGED else FAILED,
                     slacks=dict.fromkeys(criteria, math.nan))
    metrics = summary.get("metrics") or {}
    slacks = {}
    for m, c in criteria.items():
        value = _number(metrics.get(m))
        slack = _slack(c, value, scales[m])
        if not c.passes(value) and slack >= 0:  # a miss so small that the division underflowed
            slack = -math.ulp(0.0)
        slacks[m] = slack
    worst = min(slacks, key=lambda m: slacks[m])
    s = slacks[worst]
    margin = -1.0 if s == -math.inf else s / (1.0 + abs(s))
    return Grade(margin=margin, violated=worst if margin < 0 else "", slacks=slacks)
