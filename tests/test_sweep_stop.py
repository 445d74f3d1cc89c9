"""``stop_when`` (docs/sweeps.md, "Stop when the answer is known"): the beta-binomial mixture
confidence sequence keeps its coverage under a look after every run, a Wilson interval looked at
after every run does not; and a sweep stops at the first run where the sequence decides."""

from __future__ import annotations

import json
import math

import numpy as np
import pyarrow.parquet as pq
import pytest
from conftest import run_hsavctl
from test_sweep import sweep_cli, sweep_text, write

from hsavctl.sweep.expand import load_sweep
from hsavctl.sweep.sequential import confidence_sequence, log_mixture_ratio
from hsavctl.sweep.stats import wilson_interval

LEVEL = math.log(20.0)  # 95 %: p is outside the sequence when log M_n(p) >= log(1 / 0.05)


def _wilson_arrays(s, n, z=1.959963984540054):
    p = s / n
    denom = 1 + z * z / n
    centre = (p + z * z / (2 * n)) / denom
    half = z / denom * np.sqrt(p * (1 - p) / n + z * z / (4 * n * n))
    return centre - half, centre + half


@pytest.mark.parametrize("p", [0.5, 0.9, 0.97])
def test_sequence_keeps_its_coverage_over_every_look_and_wilson_does_not(p):
    """2000 simulated sweeps of 500 runs, looked at after every run: the sequence's chance of
    excluding the true rate at any look stays below 5 %; Wilson's is far above it, though at one
    fixed look it is about 5 %."""
    rng = np.random.default_rng(12345)
    reps, runs = 2000, 500
    passes = rng.random((reps, runs)) < p
    s = np.cumsum(passes, axis=1)
    n = np.arange(1, runs + 1)[None, :]
    seq_miss = (log_mixture_ratio(p, s, n) >= LEVEL).any(axis=1).mean()
    lo, hi = _wilson_arrays(s, n)
    wilson_any = ((p < lo) | (p > hi)).any(axis=1).mean()
    wilson_last = ((p < lo[:, -1]) | (p > hi[:, -1])).mean()
    se = math.sqrt(0.05 * 0.95 / reps)
    assert seq_miss <= 0.05 + 3 * se
    assert wilson_any > 0.2  # repeated looks: far from the nominal 5 %
    assert abs(wilson_last - 0.05) < 0.04  # one look: about nominal


@pytest.mark.parametrize(("s", "n"), [(0, 1), (1, 1), (0, 10), (10, 10), (7, 10), (180, 200), (200, 200), (3, 3)])
def test_sequence_ends_are_where_the_mixture_ratio_reaches_one_over_alpha(s, n):
    lo, hi = confidence_sequence(s, n)
    assert 0.0 <= lo <= s / n <= hi <= 1.0
    for end, inner in ((lo, min(lo + 1e-6, s / n)), (hi, max(hi - 1e-6, s / n))):
        if 0.0 < end < 1.0:
            assert float(log_mixture_ratio(end, s, n)) == pytest.approx(LEVEL, abs=1e-6)
            assert float(log_mixture_ratio(inner, s, n)) < LEVEL
    wl, wh = wilson_interval(s, n)
    assert lo <= wl + 1e-12 and hi >= wh - 1e-12  # wider than one look's Wilson interval
    # every pass so far: M_n(p) = 1 / ((n + 1) p^n), so the lower end is (20 (n + 1))^(-1 / n)
    if s == n:
        assert lo == pytest.approx((20.0 * (n + 1)) ** (-1.0 / n), rel=1e-9)


def test_sequence_narrows_with_runs_and_is_the_whole_range_before_any():
    assert confidence_sequence(0, 0) == (0.0, 1.0)
    widths = [np.subtract(*confidence_sequence(int(0.9 * n), n)[::-1]) for n in (10, 100, 1000)]
    assert widths[0] > widths[1] > widths[2]


STOP_DECIDED = "criteria:\n  elevator_max_abs_after_1s_deg: {max: 15}\nrequire_pass_rate: 0.2\nstop_when: {decided: true}\n"


def test_a_sweep_stops_at_the_first_run_that_decides_and_resume_finishes_it(tmp_path):
    """Every run passes; with 0.2 required the sequence's lower end after n passes is
    (20 (n + 1))^(-1/n): 0.129 at n = 2 and 0.232 at n = 3, so the sweep stops after 3 runs."""
    assert (20 * 3) ** (-1 / 2) < 0.2 <= (20 * 4) ** (-1 / 3)
    write(tmp_path, sweep_text(samples=12, extra=STOP_DECIDED))
    res = sweep_cli(tmp_path, "sweep.yaml")
    assert res.returncode == 0, res.stderr
    lo = confidence_sequence(3, 3)[0]
    assert f"stopped early after 3 of 12 runs: pass rate at least {lo:.1%} >= required 20.0%" in res.stdout
    sweep_dir = tmp_path / "results" / "tiny"
    plan = load_sweep(tmp_path / "sweep.yaml")
    rows = pq.read_table(sweep_dir / "summary.parquet").to_pylist()
    assert [r["run_id"] for r in rows] == [r.run_id for r in plan.runs[:3]] and all(r["pass"] for r in rows)
    stopped = json.loads((sweep_dir / "manifest.json").read_text())["stopped"]
    assert stopped["early"] and (stopped["points_judged"], stopped["points"]) == (3, 12)
    assert stopped["per_arm"][""] == {"passed": 3, "runs": 3, "sequence": list(confidence_sequence(3, 3))}
    assert "beta-binomial mixture" in stopped["method"]
    summary = run_hsavctl("summarize", "results/tiny", cwd=tmp_path)
    assert f"stopped early after 3 of 12 runs: pass rate at least {lo:.1%} >= required 20.0%" in summary.stdout

    write(tmp_path, sweep_text(samples=12, extra=STOP_DECIDED.replace("stop_when: {decided: true}\n", "")))
    res = sweep_cli(tmp_path, "sweep.yaml", "--resume")
    assert res.returncode == 0, res.stderr
    assert len(pq.read_table(sweep_dir / "summary.parquet")) == 12
    manifest = json.loads((sweep_dir / "manifest.json").read_text())
    assert manifest["counts"]["reused"] >= 3 and "stopped" not in manifest


@pytest.mark.parametrize(("kw", "extra", "message"), [
    (dict(method="sobol"), "stop_when: {decided: true}\n",
     "stop_when: needs independent draws (method random or monte-carlo); sobol's points depend on each other"),
    (dict(parameters="  uncertainty.mass: {uniform: [-0.05, 0.05]}\n  controller.altitude.k1: {values: [5, 10]}"),
     "stop_when: {decided: true}\n", "stop_when: needs runs of one distribution; the grid axis 'controller.altitude.k1'"),
    (dict(), "stop_when: {interval_width: 1.5}\n", "stop_when.interval_width: must be less than 1, got 1.5"),
])
def test_a_stop_rule_that_cannot_hold_exits_2(tmp_path, kw, extra, message):
    text = sweep_text(extra=extra, **kw)
    write(tmp_path, text)
    res = sweep_cli(tmp_path, "sweep.yaml")
    assert res.returncode == 2
    key = message.split(":")[0].split(".")[0]
    line = next(i for i, t in enumerate(text.splitlines(), 1) if t.startswith(key))
    assert res.stderr.startswith(f"error: sweep.yaml:{line}: {message}"), res.stderr
    assert not (tmp_path / "results").exists()


def test_with_arms_the_sweep_stops_once_every_arm_is_decided(tmp_path):
    """paper passes every run, unstable fails every run; after n points the sequence is
    [(20 (n + 1))^(-1/n), 1] and [0, 1 - (20 (n + 1))^(-1/n)]: 0.2 is decided for paper at n = 3
    and 0.8 for unstable at n = 3 (0.871 at n = 2, 0.768 at n = 3)."""
    from test_sweep_arms import arms_text

    write(tmp_path, arms_text(sampling="method: monte-carlo\nsamples: 8\nseed: 7",
                              extra="require_pass_rate: {paper: 0.2, unstable: 0.8}\nstop_when: {decided: true}\n"))
    res = sweep_cli(tmp_path, "sweep.yaml")
    assert res.returncode == 1, res.stderr  # unstable's gate fails, decided
    assert "stopped early after 3 of 8 points: paper: pass rate at least 23.2% >= required 20.0%; " \
           "unstable: pass rate at most 76.8% < required 80.0%" in res.stdout
    rows = pq.read_table(tmp_path / "results/arms/summary.parquet").to_pylist()
    assert sorted((r["arm"], r["point"]) for r in rows) == [(a, p) for a in ("paper", "unstable") for p in range(3)]
    assert [r["pass"] for r in rows if r["arm"] == "paper"] == [True] * 3
    assert [r["status"] for r in rows if r["arm"] == "unstable"] == ["diverged"] * 3


def test_stop_rule_decides_on_either_side_or_on_width_once_every_arm_is_done():
    from hsavctl.sweep.sequential import StopRule

    rule = StopRule(decided=True, interval_width=None, confidence=0.95, min_runs=1, required={"a": 0.2, "b": 0.8})
    assert rule.check({"a": (3, 3), "b": (0, 2)})[0] is None  # b: upper end 0.871 >= 0.8, undecided
    why, seqs = rule.check({"a": (3, 3), "b": (0, 3)})
    assert why == "a: pass rate at least 23.2% >= required 20.0%; b: pass rate at most 76.8% < required 80.0%"
    assert seqs["b"] == {"passed": 0, "runs": 3, "sequence": list(confidence_sequence(0, 3))}
    assert StopRule(True, None, 0.95, 4, {None: 0.2}).check({None: (3, 3)})[0] is None  # min_runs
    width = StopRule(False, 0.1, 0.95, 1, {None: 0.9})  # only the width counts
    assert width.check({None: (50, 100)})[0] is None
    lo, hi = confidence_sequence(1000, 2000)
    assert hi - lo < 0.1
    assert width.check({None: (1000, 2000)})[0] == f"interval {lo:.1%} - {hi:.1%} narrower than 10.0%"
