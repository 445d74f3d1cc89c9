"""``hsavctl sweep --junit FILE --summary-md FILE`` (docs/sweeps.md, "In CI"): the JUnit file read
back with junitparser, and the Markdown summary, against the sweep's own summary.parquet."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from test_sweep_arms import arms_text, write

from hsavctl.sweep.tasks import CRASH_HOOK
from hsavctl.sweep.expand import load_sweep
from hsavctl.sweep.stats import wilson_interval

junitparser = pytest.importorskip("junitparser")

CRIT = "elevator_max_abs_after_1s_deg"


def _sweep(tmp_path: Path, *args: str, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "hsavctl", "sweep", *args, "--workers", "2"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=240, env={**os.environ, **(env or {})})


def _results(case) -> list:
    return [r for r in case.result if isinstance(r, (junitparser.Failure, junitparser.Error))]


def test_junit_and_markdown_of_a_sweep_with_arms_a_crash_and_divergences(tmp_path):
    text = arms_text(sampling="method: monte-carlo\nsamples: 2\nseed: 7",
                     extra="require_pass_rate: {paper: 0.5, unstable: 0.5}\n")
    write(tmp_path, text)
    plan = load_sweep(tmp_path / "sweep.yaml")
    crashed = next(r for r in plan.runs if r.arm == "paper" and r.sample == 1)
    res = _sweep(tmp_path, "sweep.yaml", "--junit", "out.xml", "--summary-md", "summary.md",
                 env={CRASH_HOOK: str(crashed.index)})
    assert res.returncode == 1, res.stderr  # the unstable arm's pass-rate gate fails
    rows = pq.read_table(tmp_path / "results/arms/summary.parquet").to_pylist()
    by_id = {r["run_id"]: r for r in rows}

    xml = junitparser.JUnitXml.fromfile(str(tmp_path / "out.xml"))
    suites = {s.name: s for s in xml}
    assert list(suites) == ["arms.paper", "arms.unstable", "arms.gates"]
    paper, unstable, gates = suites["arms.paper"], suites["arms.unstable"], suites["arms.gates"]
    assert (paper.tests, paper.errors, paper.failures) == (2, 1, 0)
    assert (unstable.tests, unstable.errors, unstable.failures) == (2, 0, 2)
    for suite in (paper, unstable):
        for case in suite:
            run_id = case.name.split()[2]
            row = by_id[run_id]
            assert case.name.startswith(f"run {row['index']} {run_id} (uncertainty.mass=")
            got = [(r._tag, r.type, r.message) for r in _results(case)]
            want = []
            if row["status"] == "failed":
                want.append(("error", "failed", f"failed: {row['reason']}"))
            elif not row["pass"]:
                if row["status"] == "diverged":
                    want.append(("failure", "diverged", f"diverged: {row['reason']}"))
                if row[f"pass_{CRIT}"] is False:
                    value = "null" if row[CRIT] is None else f"{row[CRIT]:.6g} deg"
                    want.append(("failure", "criterion", f"{CRIT} = {value}, above its max 15 deg"
                                 if row[CRIT] is not None else f"{CRIT} = null (undefined for this run), bounds max 15 deg"))
            assert got == want
    crash_case = next(c for c in paper if crashed.run_id in c.name)
    assert _results(crash_case)[0].message == "failed: the worker process died while running it (exit code 9)"
    assert all(by_id[c.name.split()[2]]["status"] == "diverged" for c in unstable)
    gate_cases = {c.name: _results(c) for c in gates}
    assert list(gate_cases) == ["pass rate of paper >= 0.5", "pass rate of unstable >= 0.5"]
    assert gate_cases["pass rate of paper >= 0.5"] == []
    assert gate_cases["pass rate of unstable >= 0.5"][0].message == "unstable: pass rate 0.0% < required 50.0%"

    md = (tmp_path / "summary.md").read_text()
    assert md.startswith("## Sweep `arms`: FAILED\n")
    lo, hi = wilson_interval(1, 2)
    assert f"| paper | 2 | 1 | 50.0% | {lo:.1%} - {hi:.1%} | 50.0% | met |" in md
    lo, hi = wilson_interval(0, 2)
    assert f"| unstable | 2 | 0 | 0.0% | {lo:.1%} - {hi:.1%} | 50.0% | **NOT met** |" in md
    assert "### Worst runs (3 of 3 failing)" in md
    for r in rows:
        assert (f"`{r['run_id']}`" in md) == (not r["pass"])


def test_a_passing_sweep_gives_a_clean_junit_file_and_says_so(tmp_path):
    write(tmp_path, arms_text(sampling="method: monte-carlo\nsamples: 1\nseed: 7").replace(
        "  unstable: [uncertainty.c_m_alpha=5.0]\n", "  draggier: [uncertainty.c_d=0.01]\n"))
    res = _sweep(tmp_path, "sweep.yaml", "--junit", "out.xml", "--summary-md", "summary.md")
    assert res.returncode == 0, res.stderr
    xml = junitparser.JUnitXml.fromfile(str(tmp_path / "out.xml"))
    cases = [c for s in xml for c in s]
    assert len(cases) == 2 + 2 and all(c.is_passed for c in cases)  # 2 runs, 2 gates
    assert "Every run passed." in (tmp_path / "summary.md").read_text()


@pytest.mark.parametrize("option", ["--junit", "--summary-md"])
def test_an_unwritable_ci_file_is_refused_before_anything_runs(tmp_path, option):
    write(tmp_path, arms_text())
    (tmp_path / "folder").mkdir()
    for target, message in (("folder", "is a folder, not a file"), ("missing/x", "the folder missing does not exist")):
        res = _sweep(tmp_path, "sweep.yaml", option, target)
        assert res.returncode == 2
        assert res.stderr == f"error: {option} {target}: {message}\n"
        assert not (tmp_path / "results").exists()


def test_the_nightly_workflow_example_uses_both_files():
    import yaml
    from conftest import REPO

    flow = yaml.safe_load((REPO / ".github/workflows/nightly-sweep.yml").read_text())
    steps = flow["jobs"]["sweep"]["steps"]
    (sweep,) = [s for s in steps if "hsavctl sweep \"$SWEEP\" --out" in s.get("run", "")]
    assert "--junit results/nightly/junit.xml" in sweep["run"] and '--summary-md "$GITHUB_STEP_SUMMARY"' in sweep["run"]
    (report,) = [s for s in steps if s.get("with", {}).get("report_paths") == "results/nightly/junit.xml"]
    assert report["if"] == "always()"
