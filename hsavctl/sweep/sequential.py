"""Stopping a sweep once its pass rate is known: an always-valid confidence sequence for a pass rate.

The sequence is Robbins' beta-binomial mixture (Robbins 1970, "Statistical methods related to the
law of the iterated logarithm", Ann. Math. Statist. 41:1397; Howard, Ramdas, McAuliffe & Sekhon
2021, "Time-uniform, nonparametric, nonasymptotic confidence sequences", Ann. Statist. 49:1055,
section 3 and eq. (5) for the Bernoulli case). After ``n`` runs of which ``s`` passed, for a
candidate pass rate ``p``,

    M_n(p) = B(a + s, b + n - s) / B(a, b) / (p^s (1 - p)^(n - s)),

the Beta(a, b) mixture of the likelihood ratios ``(q / p)^s ((1 - q) / (1 - p))^(n - s)``. At the
true rate ``M_n`` is a non-negative martingale with ``M_0 = 1``, so by Ville's inequality
``P(M_n(p) >= 1 / alpha for some n) <= alpha``: the set ``{p : M_n(p) < 1 / alpha}``, an interval
because ``log M_n`` is convex in ``p``, covers the true rate at every ``n`` at once with
probability at least ``1 - alpha``. It may therefore be looked at after every run, and the sweep
stopped whenever it says so, without losing its confidence. A Wilson interval looked at after every
run has no such guarantee: its chance of excluding the true rate at some look grows with the
number of looks (tests/test_sweep_stop.py measures both). Here ``a = b = 1`` (a uniform mixture).

The sequence assumes independent runs of one distribution taken in an order that does not depend
on their outcomes: the sweep feeds it the runs of ``random`` or ``monte-carlo`` draws in their
index order (the longest finished prefix, not the order they happen to finish in: a diverging run
ends sooner).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np

__all__ = ["MIXTURE_A", "MIXTURE_B", "METHOD", "log_mixture_ratio", "confidence_sequence", "INDEPENDENT_METHODS",
           "stop_problem", "StopRule", "PrefixCounter"]

MIXTURE_A = MIXTURE_B = 1.0
METHOD = "beta-binomial mixture confidence sequence (Robbins 1970; Howard et al. 2021), Beta(1, 1) mixture"


def _betaln(x, y):
    from scipy.special import betaln

    return betaln(x, y)


def log_mixture_ratio(p, s, n, a: float = MIXTURE_A, b: float = MIXTURE_B):
    """``log M_n(p)`` for ``s`` passes in ``n`` runs (numpy arrays broadcast); +inf where ``p`` is 0
    or 1 and a run contradicts it."""
    p, s, n = np.asarray(p, float), np.asarray(s, float), np.asarray(n, float)
    with np.errstate(divide="ignore", invalid="ignore"):
        log_lik = np.where(s > 0, s * np.log(p), 0.0) + np.where(n - s > 0, (n - s) * np.log1p(-p), 0.0)
    return _betaln(a + s, b + n - s) - _betaln(a, b) - log_lik


def confidence_sequence(s: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """The ``(low, high)`` of the beta-binomial mixture confidence sequence after ``s`` passes in
    ``n`` runs: every ``p`` with ``M_n(p) < 1 / (1 - confidence)``; ``(0, 1)`` when ``n`` is 0."""
    from scipy.optimize import brentq

    if n < 0 or s < 0 or s > n:
        raise ValueError(f"need 0 <= s <= n, got s={s}, n={n}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"confidence must be in (0, 1), got {confidence}")
    if n == 0:
        return 0.0, 1.0
    level = -math.log1p(-confidence)  # log(1 / alpha)
    f = lambda p: float(log_mixture_ratio(p, s, n)) - level  # noqa: E731
    centre = s / n  # log M_n is smallest here, at -log of the mixture's ratio to the best fit (< level)
    tiny = np.nextafter(0.0, 1.0)  # the ends themselves may be +inf
    low = 0.0 if f(0.0) < 0 else brentq(f, tiny, centre, xtol=1e-12)
    high = 1.0 if f(1.0) < 0 else brentq(f, centre, 1.0 - np.finfo(float).epsneg, xtol=1e-12)
    return float(low), float(high)


INDEPENDENT_METHODS = ("random", "monte-carlo")


def stop_problem(sweep) -> tuple[str, str] | None:
    """``(key, message)`` when a sweep's ``stop_when`` cannot be honoured, else None."""
    rule = sweep.stop_when
    if rule is None:
        return None
    if sweep.method not in INDEPENDENT_METHODS:
        return "stop_when", (f"needs independent draws (method {' or '.join(INDEPENDENT_METHODS)}); {sweep.method}'s "
                             "points depend on each other, so the pass rate's confidence sequence does not hold")
    axes = [name for name, p in sweep.parameters.items() if p.kind == "values"]
    if axes:
        return "stop_when", (f"needs runs of one distribution; the grid axis {axes[0]!r} mixes several: "
                             "sweep each value on its own")
    if rule.decided:
        from hsavctl.sweep.arms import gate_spec

        rate = gate_spec(sweep)["require_pass_rate"]
        if rate is None or (isinstance(rate, Mapping) and not rate):
            return "stop_when.decided", "needs require_pass_rate: the rate the pass rate is decided against"
    return None


@dataclass(frozen=True)
class StopRule:
    """``stop_when`` of a sweep file, with the pass rate each arm requires."""

    decided: bool
    interval_width: float | None
    confidence: float
    min_runs: int
    required: Mapping[str | None, float | None]
    """Arm (None without arms) -> its require_pass_rate (None: no gate for that arm)."""

    @classmethod
    def of(cls, sweep) -> StopRule | None:
        """The rule of a validated :class:`~hsavctl.sweep.schema.Sweep`; None without ``stop_when``."""
        rule = sweep.stop_when
        if rule is None:
            return None
        from hsavctl.sweep.arms import gate_spec

        rate = gate_spec(sweep)["require_pass_rate"]
        arms = sweep.arm_names or [None]
        required = {a: (rate.get(a) if isinstance(rate, Mapping) else rate) for a in arms}
        return cls(rule.decided, rule.interval_width, rule.confidence, rule.min_runs, required)

    def arm_state(self, arm: str | None, s: int, n: int) -> tuple[bool, str, tuple[float, float]]:
        """``(done, why, sequence)`` of one arm after ``s`` passes in ``n`` runs."""
        lo, hi = confidence_sequence(s, n, self.confidence)
        who = f"{arm}: " if arm is not None else ""
        if n < self.min_runs:
            return False, "", (lo, hi)
        need = self.required.get(arm)
        if self.decided and need is not None:
            if lo >= need:
                return True, f"{who}pass rate at least {lo:.1%} >= required {need:.1%}", (lo, hi)
            if hi < need:
                return True, f"{who}pass rate at most {hi:.1%} < required {need:.1%}", (lo, hi)
        if self.interval_width is not None and hi - lo < self.interval_width:
            return True, f"{who}interval {lo:.1%} - {hi:.1%} narrower than {self.interval_width:.1%}", (lo, hi)
        if self.decided and need is None and self.interval_width is None:
            return True, f"{who}no required pass rate to decide", (lo, hi)
        return False, "", (lo, hi)

    def check(self, counts: Mapping[str | None, tuple[int, int]]) -> tuple[str | None, dict]:
        """``(why, sequences)``: why the sweep may stop now (every arm done), else None; and each
        arm's ``{"passed", "runs", "sequence"}``."""
        reasons, seqs, done = [], {}, True
        for arm in self.required:
            s, n = counts.get(arm, (0, 0))
            ok, why, seq = self.arm_state(arm, s, n)
            seqs[arm] = {"passed": s, "runs": n, "sequence": list(seq)}
            done &= ok
            reasons.append(why)
        return ("; ".join(reasons) if done else None), seqs


class PrefixCounter:
    """Passes and runs per arm over the longest prefix of finished points, in point order.

    ``units``: point -> the run ids (one per arm) flown at that point, in point order. Feed each
    finished run with :meth:`finish`; :meth:`advance` moves the prefix one point at a time."""

    def __init__(self, units: Sequence[tuple[int, Sequence[tuple[str | None, str]]]]):
        self._units = list(units)
        self._next = 0
        self._passed: dict[str, bool] = {}
        self.counts: dict[str | None, tuple[int, int]] = {}
        self.points: list[int] = []
        """The points in the prefix, in order."""

    @property
    def total(self) -> int:
        """The number of points."""
        return len(self._units)

    def finish(self, run_id: str, passed: bool) -> None:
        self._passed[run_id] = passed

    def advance(self) -> bool:
        """Add the next point to the prefix if all its runs are finished; whether it was added."""
        if self._next >= len(self._units):
            return False
        point, members = self._units[self._next]
        if any(rid not in self._passed for _, rid in members):
            return False
        for arm, rid in members:
            s, n = self.counts.get(arm, (0, 0))
            self.counts[arm] = (s + int(self._passed[rid]), n + 1)
        self.points.append(point)
        self._next += 1
        return True
