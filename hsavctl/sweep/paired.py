"""Paired statistics of two arms flown on the same vehicles (common random numbers).

For arms A and B, every point (vehicle and grid point) gives a pair of outcomes; the 2 x 2 table
counts ``both`` (both pass), ``only_a``, ``only_b`` and ``neither``. With ``n`` pairs:

* difference of the pass rates ``(only_a - only_b) / n``, and its interval by Newcombe's method 10
  (R. G. Newcombe, "Improved confidence intervals for the difference between binomial proportions
  based on paired data", Statistics in Medicine 17 (1998) 2635-2650): the Wilson score intervals of
  the two pass rates combined with the correlation of the pairs, ``phi`` (its numerator reduced by
  ``n / 2`` when positive, and 0 when a margin is empty);
* McNemar's exact test: conditional on the ``only_a + only_b`` discordant pairs, ``only_a`` is
  Binomial(``only_a + only_b``, 1/2) when the arms pass alike. The two-sided p-value is
  ``min(1, 2 P(X <= min(only_a, only_b)))``; the one-sided p-value of "A no better than B" is
  ``P(X >= only_a)`` (what a ``require: {better: A, than: B}`` gate tests);
* for each metric, the median of the paired differences ``A - B`` (pairs where both are finite)
  with the distribution-free interval of order statistics ``[d_(k), d_(m+1-k)]``, ``k`` the largest
  rank with ``P(Binomial(m, 1/2) < k) <= alpha / 2`` (the interval of the sign test; Campbell &
  Gardner in Altman et al., "Statistics with Confidence", 2nd ed. 2000).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from hsavctl.sweep.stats import wilson_interval

__all__ = ["PairedTable", "MedianDifference", "Comparison", "newcombe_paired_interval", "mcnemar_exact_p",
           "mcnemar_one_sided_p", "median_rank_interval", "median_difference", "compare_rows"]


def _binom_cdf(k: int, n: int) -> float:
    """P(X <= k) for X ~ Binomial(n, 1/2), exactly (integer arithmetic, then one division)."""
    if k < 0:
        return 0.0
    if k >= n:
        return 1.0
    return sum(math.comb(n, i) for i in range(k + 1)) / 2 ** n  # int / int: correctly rounded


def mcnemar_exact_p(only_a: int, only_b: int) -> float:
    """Two-sided exact (conditional) McNemar p-value; 1 without discordant pairs."""
    m = only_a + only_b
    if m == 0:
        return 1.0
    return min(1.0, 2.0 * _binom_cdf(min(only_a, only_b), m))


def mcnemar_one_sided_p(only_a: int, only_b: int) -> float:
    """Exact p-value of "A passes no more often than B": ``P(X >= only_a)``, X ~ Binomial(only_a +
    only_b, 1/2); 1 without discordant pairs."""
    m = only_a + only_b
    if m == 0:
        return 1.0
    return _binom_cdf(only_b, m)  # P(X >= only_a) = P(m - X <= only_b), summed directly: no 1 - (1 - tiny)


def newcombe_paired_interval(both: int, only_a: int, only_b: int, neither: int,
                             confidence: float = 0.95) -> tuple[float, float]:
    """Newcombe's (1998) method 10 interval for ``p_A - p_B`` of a paired 2 x 2 table.

    Args:
        both, only_a, only_b, neither: the table (Newcombe's e, f, g, h).
        confidence: two-sided level [-].

    Returns:
        ``(low, high)`` within [-1, 1]; ``(nan, nan)`` without pairs.
    """
    e, f, g, h = both, only_a, only_b, neither
    n = e + f + g + h
    if n == 0:
        return math.nan, math.nan
    p1, p2 = (e + f) / n, (e + g) / n
    l1, u1 = wilson_interval(e + f, n, confidence)
    l2, u2 = wilson_interval(e + g, n, confidence)
    margins = (e + f) * (g + h) * (e + g) * (f + h)
    num: float = e * h - f * g
    if num > 0:
        num = max(num - n / 2.0, 0.0)
    phi = num / math.sqrt(margins) if margins else 0.0
    theta = (f - g) / n
    dl = math.sqrt(max(0.0, (p1 - l1) ** 2 - 2 * phi * (p1 - l1) * (u2 - p2) + (u2 - p2) ** 2))
    du = math.sqrt(max(0.0, (u1 - p1) ** 2 - 2 * phi * (u1 - p1) * (p2 - l2) + (p2 - l2) ** 2))
    return max(-1.0, theta - dl), min(1.0, theta + du)


def median_rank_interval(m: int, confidence: float = 0.95) -> tuple[int, int] | None:
    """The 1-based ranks ``(k, m + 1 - k)`` of the order statistics bounding the median of ``m``
    values at ``confidence`` (or more); None when ``m`` is too small for any."""
    alpha = 1.0 - confidence
    k = 0
    while k + 1 <= m and _binom_cdf(k, m) <= alpha / 2.0:  # P(X < k + 1) = P(X <= k)
        k += 1
    return (k, m + 1 - k) if k >= 1 else None


@dataclass(frozen=True)
class MedianDifference:
    """The median of the paired differences of one metric, ``A - B``, and its interval."""

    pairs: int
    """Pairs where both values are finite."""
    median: float
    interval_95: tuple[float, float]
    """Order-statistic interval (nan, nan) when there are too few pairs."""


def median_difference(diffs: Sequence[float], confidence: float = 0.95) -> MedianDifference:
    """:class:`MedianDifference` of the finite values of ``diffs``."""
    import numpy as np

    d = np.sort(np.array([x for x in diffs if x is not None and math.isfinite(x)], dtype=float))
    if not d.size:
        return MedianDifference(0, math.nan, (math.nan, math.nan))
    ranks = median_rank_interval(int(d.size), confidence)
    interval = (float(d[ranks[0] - 1]), float(d[ranks[1] - 1])) if ranks else (math.nan, math.nan)
    return MedianDifference(int(d.size), float(np.median(d)), interval)


@dataclass(frozen=True)
class PairedTable:
    """The 2 x 2 table of two arms on common vehicles."""

    both: int
    only_a: int
    only_b: int
    neither: int

    @property
    def n(self) -> int:
        return self.both + self.only_a + self.only_b + self.neither


@dataclass(frozen=True)
class Comparison:
    """Arm ``a`` against arm ``b`` on their common points (what ``SweepResults.compare`` returns)."""

    a: str
    b: str
    both: int
    only_a: int
    only_b: int
    neither: int
    pass_rate_a: float
    pass_rate_b: float
    difference: float
    """pass_rate_a - pass_rate_b = (only_a - only_b) / n [-]."""
    difference_interval: tuple[float, float]
    """Newcombe (1998) method 10, 95 %."""
    p_value: float
    """McNemar's exact two-sided p-value."""
    p_value_a_better: float
    """Exact one-sided p-value of "a passes no more often than b"."""
    metrics: dict[str, MedianDifference] = field(default_factory=dict)
    """Metric -> median paired difference a - b with its 95 % interval."""

    @property
    def n(self) -> int:
        return self.both + self.only_a + self.only_b + self.neither

    @property
    def table(self) -> PairedTable:
        return PairedTable(self.both, self.only_a, self.only_b, self.neither)

    def a_better(self, level: float = 0.05) -> bool:
        """Whether the one-sided exact test rejects "a no better than b" at ``level``."""
        return self.p_value_a_better < level

    def to_dict(self) -> dict[str, Any]:
        """Plain data (manifest.json, reports): the counts, rates, interval, p-values and metrics."""
        return {"a": self.a, "b": self.b, "both": self.both, "only_a": self.only_a, "only_b": self.only_b,
                "neither": self.neither, "pairs": self.n, "pass_rate_a": _json(self.pass_rate_a),
                "pass_rate_b": _json(self.pass_rate_b), "difference": _json(self.difference),
                "difference_interval_95": [_json(x) for x in self.difference_interval], "p_value": self.p_value,
                "p_value_a_better": self.p_value_a_better,
                "metrics": {k: {"pairs": v.pairs, "median_difference": _json(v.median),
                                "interval_95": [_json(x) for x in v.interval_95]} for k, v in self.metrics.items()}}


def _json(x: float) -> float | None:
    return x if math.isfinite(x) else None


def compare_rows(rows: Sequence[Mapping[str, Any]], a: str, b: str, *, passed, metrics: Sequence[str] = ()
                 ) -> Comparison:
    """Compare arms ``a`` and ``b`` of summary rows (with ``arm`` and ``point``), pairing on ``point``.

    Args:
        rows: summary.parquet rows.
        passed: row -> whether it passes.
        metrics: the metrics whose paired differences are summarised.
    """
    by_arm: dict[str, dict[Any, Mapping]] = {a: {}, b: {}}
    for r in rows:
        if r.get("arm") in by_arm:
            by_arm[r["arm"]][r.get("point")] = r
    common = [p for p in by_arm[a] if p in by_arm[b]]
    both = only_a = only_b = neither = 0
    for p in common:
        pa, pb = passed(by_arm[a][p]), passed(by_arm[b][p])
        both += pa and pb
        only_a += pa and not pb
        only_b += pb and not pa
        neither += not pa and not pb
    n = len(common)
    rate_a = (both + only_a) / n if n else math.nan
    rate_b = (both + only_b) / n if n else math.nan
    diffs = {}
    for m in metrics:
        values = []
        for p in common:
            va, vb = by_arm[a][p].get(m), by_arm[b][p].get(m)
            if isinstance(va, (int, float)) and isinstance(vb, (int, float)):
                values.append(float(va) - float(vb))
        diffs[m] = median_difference(values)
    return Comparison(a=a, b=b, both=both, only_a=only_a, only_b=only_b, neither=neither, pass_rate_a=rate_a,
                      pass_rate_b=rate_b, difference=(only_a - only_b) / n if n else math.nan,
                      difference_interval=newcombe_paired_interval(both, only_a, only_b, neither),
                      p_value=mcnemar_exact_p(only_a, only_b), p_value_a_better=mcnemar_one_sided_p(only_a, only_b),
                      metrics=diffs)
