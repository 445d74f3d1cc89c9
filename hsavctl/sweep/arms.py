"""Per-arm results of a sweep and its gates, from summary rows (what the headline, manifest.json,
``hsavctl summarize``, the report and the API share).

* :func:`arm_results`: per arm (one entry ``None`` for a sweep without arms), the pass rate with its
  Wilson interval and the per-requirement failure probabilities of Stengel's protocol: P(diverged),
  P(each criterion violated) and P(any violated), each with its Wilson 95 % interval. A criterion
  is violated when ``pass_<metric>`` is false (a null metric violates it; a diverged run is judged on
  the metrics of its flight until it stopped).
* :func:`gates`: the sweep's gates and whether each is met: ``require_pass_rate`` per arm (one
  number for every arm, or arm -> rate), and the paired ``require: {better: A, than: B}``, met when
  the exact one-sided McNemar test rejects "A no better than B" at ``level``.

Exit codes (:func:`exit_code`): 0 every gate met; 1 a pass-rate gate failed; 3 the paired gate
failed; 4 both failed.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from hsavctl.sweep.stats import Proportion

__all__ = ["ArmResult", "Gate", "EXIT_RATE", "EXIT_PAIRED", "EXIT_BOTH", "arm_results", "comparisons",
           "gates", "exit_code", "gate_text", "gate_spec", "gate_spec_of"]

EXIT_RATE, EXIT_PAIRED, EXIT_BOTH = 1, 3, 4


@dataclass(frozen=True)
class ArmResult:
    """One arm's runs: counts by status, its pass rate and its failure probabilities."""

    arm: str | None
    runs: int
    by_status: dict[str, int]
    passed: Proportion
    diverged: Proportion
    violated: dict[str, Proportion]
    """Criterion -> P(violated)."""
    any_violated: Proportion
    """P(status not ok or any criterion violated) = 1 - pass rate."""

    def to_dict(self) -> dict[str, Any]:
        def p(x: Proportion) -> dict[str, Any]:
            return {"count": x.successes, "runs": x.n, "probability": x.value if x.n else None,
                    "wilson_95": list(x.interval_95)}

        return {"runs": self.runs, "counts": self.by_status, "pass_rate": p(self.passed), "diverged": p(self.diverged),
                "violated": {k: p(v) for k, v in self.violated.items()}, "any_violated": p(self.any_violated)}


@dataclass(frozen=True)
class Gate:
    """One gate of the sweep and its outcome."""

    kind: str
    """``pass_rate`` or ``paired``."""
    arm: str | None
    """The arm a pass-rate gate judges (None: the whole sweep without arms); the better arm of a paired one."""
    required: float
    """The rate required, or the significance level of the paired test."""
    value: float
    """The arm's pass rate, or the one-sided p-value."""
    met: bool
    than: str | None = None
    detail: dict[str, Any] = field(default_factory=dict)

    def to_dict(self) -> dict[str, Any]:
        out = {"kind": self.kind, "arm": self.arm, "required": self.required, "value": self.value, "met": self.met}
        if self.than is not None:
            out["than"] = self.than
        return out


def _prop(k: int, n: int) -> Proportion:
    return Proportion.of(k, n)


def arm_results(rows: Sequence[Mapping[str, Any]], criteria: Sequence[str], arms: Sequence[str], *,
                passed) -> list[ArmResult]:
    """One :class:`ArmResult` per arm in ``arms`` order (``[None]``-keyed when ``arms`` is empty)."""
    out = []
    every: list[str | None] = [*arms] or [None]
    for arm in every:
        members = [r for r in rows if arm is None or r.get("arm") == arm]
        n = len(members)
        by_status: dict[str, int] = dict.fromkeys(("ok", "diverged", "failed"), 0)
        for r in members:
            by_status[r["status"]] = by_status.get(r["status"], 0) + 1
        k_pass = sum(1 for r in members if passed(r))
        out.append(ArmResult(
            arm=arm, runs=n, by_status=by_status, passed=_prop(k_pass, n),
            diverged=_prop(by_status.get("diverged", 0), n),
            violated={c: _prop(sum(1 for r in members if r.get(f"pass_{c}") is False), n) for c in criteria},
            any_violated=_prop(n - k_pass, n)))
    return out


def comparisons(rows: Sequence[Mapping[str, Any]], pairs: Sequence[tuple[str, str]], *, passed,
                metrics: Sequence[str] = ()) -> list:
    """A :class:`~hsavctl.sweep.paired.Comparison` per pair."""
    from hsavctl.sweep.paired import compare_rows

    return [compare_rows(rows, a, b, passed=passed, metrics=metrics) for a, b in pairs]


def gates(sweep_spec: Mapping[str, Any], results: Sequence[ArmResult], rows: Sequence[Mapping[str, Any]], *,
          passed) -> list[Gate]:
    """The gates of a sweep and whether each is met.

    Args:
        sweep_spec: ``require_pass_rate`` (a number or arm -> rate; None: no pass-rate gate) and
            ``require`` (``{better, than, level}`` or None), as :func:`gate_spec` gives them.
        results: :func:`arm_results`.
        rows: summary rows (for the paired gate).
    """
    from hsavctl.sweep.paired import compare_rows

    out: list[Gate] = []
    rate = sweep_spec.get("require_pass_rate")
    if rate is not None:
        for r in results:
            need = rate.get(r.arm) if isinstance(rate, Mapping) else rate
            if need is None:
                continue
            value = r.passed.value if r.runs else 1.0
            out.append(Gate("pass_rate", r.arm, float(need), value, value >= float(need)))
    req = sweep_spec.get("require")
    if req:
        c = compare_rows(rows, req["better"], req["than"], passed=passed)
        level = float(req.get("level", 0.05))
        out.append(Gate("paired", req["better"], level, c.p_value_a_better, c.a_better(level), than=req["than"],
                        detail=c.to_dict()))
    return out


def exit_code(gate_list: Sequence[Gate]) -> int:
    """0 every gate met; 1 a pass-rate gate failed; 3 the paired gate failed; 4 both."""
    rate = any(not g.met for g in gate_list if g.kind == "pass_rate")
    paired = any(not g.met for g in gate_list if g.kind == "paired")
    return EXIT_BOTH if rate and paired else EXIT_RATE if rate else EXIT_PAIRED if paired else 0


def gate_text(g: Gate) -> str:
    """One line: what the gate asks and what it found."""
    if g.kind == "paired":
        return (f"{g.arm} better than {g.than}: one-sided exact McNemar p = {g.value:.3g} "
                f"{'<' if g.met else '>='} {g.required:g}")
    who = f"{g.arm}: " if g.arm is not None else ""
    return f"{who}pass rate {g.value:.1%} {'>=' if g.met else '<'} required {g.required:.1%}"


def gate_spec_of(spec: Mapping[str, Any]) -> dict[str, Any]:
    """:func:`gate_spec` of a sweep file read back as plain data (manifest.json's ``sweep_yaml``)."""
    require = spec.get("require") if isinstance(spec.get("require"), Mapping) else None
    rate = spec.get("require_pass_rate", None if require else 1.0)
    if require is not None:
        require = {"better": require.get("better"), "than": require.get("than"), "level": require.get("level", 0.05)}
    return {"require_pass_rate": rate, "require": require}


def gate_spec(sweep) -> dict[str, Any]:
    """The gates a validated :class:`~hsavctl.sweep.schema.Sweep` asks for, as plain data: a
    ``require`` without an explicit ``require_pass_rate`` is the only gate."""
    rate = sweep.require_pass_rate
    if sweep.require is not None and "require_pass_rate" not in sweep.model_fields_set:
        rate = None
    return {"require_pass_rate": rate, "require": sweep.require.model_dump() if sweep.require is not None else None}
