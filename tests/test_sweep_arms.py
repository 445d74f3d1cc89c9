"""Comparisons: arms on common vehicles, the paired statistics against published worked examples,
per-arm gates and exit codes, frozen vehicle sets, ``controller.kind`` starting from that kind's
defaults, and ``summarize`` on a grid axis of whole blocks (docs/sweeps.md, "Arms")."""

from __future__ import annotations

import json
import math
import os
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest
from conftest import REPO, run_hsavctl

from hsavctl.config.loader import apply_overrides, load_scenario
from hsavctl.errors import ScenarioError
from hsavctl.sweep.arms import Gate, arm_results, exit_code, gates
from hsavctl.sweep.expand import load_sweep
from hsavctl.sweep.paired import (
    compare_rows,
    mcnemar_exact_p,
    mcnemar_one_sided_p,
    median_difference,
    median_rank_interval,
    newcombe_paired_interval,
)
from hsavctl.sweep.stats import wilson_interval
from hsavctl.sweep.vehicle_set import load_vehicle_set

BASE = REPO / "scenarios" / "fig1-altitude-step.yaml"

ARMS = """\
name: {name}
base: {base}
{sampling}
overrides: [simulation.duration_s=5, outputs.recording=false]
arms:
  paper: []
  unstable: [uncertainty.c_m_alpha=5.0]
parameters:
{parameters}
criteria:
  elevator_max_abs_after_1s_deg: {{max: 15}}
{extra}"""

MC = "  uncertainty.mass: {uniform: [-0.05, 0.05]}\n  uncertainty.c_l: {uniform: [-0.05, 0.05]}"


def arms_text(*, name="arms", sampling="method: monte-carlo\nsamples: 3\nseed: 7", parameters=MC, extra=""):
    return ARMS.format(name=name, base=BASE, sampling=sampling, parameters=parameters, extra=extra)


def write(tmp_path: Path, text: str, name: str = "sweep.yaml") -> Path:
    path = tmp_path / name
    path.write_text(text)
    return path


def sweep_cli(tmp_path: Path, *args: str) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "hsavctl", "sweep", *args, "--workers", "2"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=240, env=dict(os.environ))


# ---------------------------------------------------------------- published worked examples

# Newcombe, Stat. Med. 17 (1998) 2635-2650, Table III, method 10: (e, f, g, h) -> 95 % limits of
# theta = (f - g) / n.
NEWCOMBE_PAIRED = [
    ((36, 12, 2, 0), (0.0569, 0.3404)),
    ((20, 12, 2, 16), (0.0562, 0.3292)),
    ((36, 14, 0, 0), (0.1528, 0.4167)),
    ((18, 14, 0, 18), (0.1441, 0.3963)),
    ((2, 97, 1, 0), (0.8721, 0.9854)),
    ((0, 30, 0, 0), (0.8395, 1.0)),
    ((54, 0, 0, 0), (-0.0664, 0.0664)),
    ((27, 0, 0, 27), (-0.0351, 0.0351)),
]


@pytest.mark.parametrize(("table", "limits"), NEWCOMBE_PAIRED)
def test_newcombe_method_10_matches_the_published_table(table, limits):
    assert newcombe_paired_interval(*table) == pytest.approx(limits, abs=6e-5)


# Fagerland, Lydersen & Laake, "Statistical Analysis of Contingency Tables" (2017), ch. 8: the
# Bentur et al. (2009) and Cavo et al. (2012) tables (n11, n12, n21, n22); Newcombe's square-and-add
# interval of pi_1+ - pi_+1 and the McNemar exact conditional p-value.
FAGERLAND = [((1, 1, 7, 12), -0.2857, (-0.5069, -0.0256), 0.0703),
             ((59, 6, 16, 80), -0.0621, (-0.1186, -0.0046), 0.052479)]


@pytest.mark.parametrize(("table", "difference", "limits", "p_value"), FAGERLAND)
def test_paired_interval_and_mcnemar_match_the_textbook(table, difference, limits, p_value):
    both, only_a, only_b, neither = table
    assert (only_a - only_b) / sum(table) == pytest.approx(difference, abs=6e-5)
    assert newcombe_paired_interval(*table) == pytest.approx(limits, abs=6e-5)
    assert mcnemar_exact_p(only_a, only_b) == pytest.approx(p_value, abs=6e-5 if p_value > 0.06 else 6e-7)


def test_mcnemar_exact_and_one_sided_by_hand():
    assert mcnemar_exact_p(0, 0) == 1.0 and mcnemar_one_sided_p(0, 0) == 1.0
    assert mcnemar_exact_p(26, 0) == pytest.approx(2 / 2 ** 26)  # 26 pairs, all one way
    assert mcnemar_one_sided_p(26, 0) == pytest.approx(1 / 2 ** 26)
    assert mcnemar_one_sided_p(0, 26) == 1.0
    assert mcnemar_one_sided_p(193, 0) == 2.0 ** -193  # far in the tail, not rounded to 0
    assert mcnemar_one_sided_p(3, 1) == pytest.approx(5 / 16)  # P(X >= 3), X ~ B(4, 1/2)
    assert mcnemar_exact_p(3, 1) == pytest.approx(10 / 16)


def test_median_interval_ranks_are_those_of_the_sign_test_table():
    # the order statistics bounding a median at 95 % (Campbell & Gardner, Statistics with Confidence):
    # n = 10 -> 2nd and 9th, n = 20 -> 6th and 15th, n = 6 -> 1st and 6th; n = 5 has none
    assert median_rank_interval(10) == (2, 9)
    assert median_rank_interval(20) == (6, 15)
    assert median_rank_interval(6) == (1, 6)
    assert median_rank_interval(5) is None
    d = median_difference([float(x) for x in range(10, 0, -1)] + [math.nan, None])
    assert (d.pairs, d.median, d.interval_95) == (10, 5.5, (2.0, 9.0))


# ---------------------------------------------------------------- per-arm results and gates


def _rows(outcomes):
    """Rows of two arms a, b from (pass_a, pass_b) per point."""
    rows = []
    for p, (pa, pb) in enumerate(outcomes):
        for arm, ok in (("a", pa), ("b", pb)):
            rows.append({"arm": arm, "point": p, "status": "ok" if ok else "diverged", "pass": ok,
                         "pass_x": ok, "x": 1.0 if ok else None})
    return rows


def test_compare_counts_the_table_on_common_points_and_gates_give_their_exit_codes():
    outcomes = [(True, True)] * 24 + [(True, False)] * 26 + [(False, False)] * 0
    rows = _rows(outcomes)
    rows.append({"arm": "a", "point": 99, "status": "ok", "pass": True})  # no partner: not paired
    passed = lambda r: bool(r["pass"])  # noqa: E731
    c = compare_rows(rows, "a", "b", passed=passed)
    assert (c.both, c.only_a, c.only_b, c.neither, c.n) == (24, 26, 0, 0, 50)
    assert c.difference == pytest.approx(26 / 50) and c.p_value == pytest.approx(2 / 2 ** 26)
    assert c.difference_interval == pytest.approx(newcombe_paired_interval(24, 26, 0, 0))

    results = arm_results(rows, ["x"], ["a", "b"], passed=passed)
    assert [(r.arm, r.runs, r.passed.successes) for r in results] == [("a", 51, 51), ("b", 50, 24)]
    b = results[1]
    assert (b.diverged.successes, b.violated["x"].successes, b.any_violated.successes) == (26, 26, 26)
    assert b.violated["x"].interval_95 == wilson_interval(26, 50)

    better = {"better": "a", "than": "b", "level": 0.05}
    spec = lambda rate, req: {"require_pass_rate": rate, "require": req}  # noqa: E731
    assert exit_code(gates(spec(0.4, better), results, rows, passed=passed)) == 0
    assert exit_code(gates(spec(0.9, better), results, rows, passed=passed)) == 1  # b: 48 % < 90 %
    assert exit_code(gates(spec({"a": 0.9}, better), results, rows, passed=passed)) == 0  # only a is gated
    worse = {"better": "b", "than": "a", "level": 0.05}
    assert exit_code(gates(spec(None, worse), results, rows, passed=passed)) == 3
    assert exit_code(gates(spec(0.9, worse), results, rows, passed=passed)) == 4
    assert exit_code([Gate("pass_rate", None, 0.5, 0.5, True)]) == 0


# ---------------------------------------------------------------- controller.kind and messages


def test_setting_the_kind_starts_from_that_kinds_defaults_and_keys_beside_it_apply():
    data = {"controller": {"kind": "dsc-nn", "altitude": {"k1": 40.0}}}
    assert apply_overrides(data, ["controller.kind=linear"]) == {"controller": {"kind": "linear"}}
    # the keys beside it apply on top, wherever they are written in the list
    out = apply_overrides(data, ["controller.altitude.k2=2", "controller.kind=backstepping"])
    assert out == {"controller": {"kind": "backstepping", "altitude": {"k2": 2}}}
    scen = load_scenario(BASE, ["controller.kind=linear"])  # the README lists linear as a kind
    assert scen.controller.kind == "linear" and scen.controller.weights.altitude_ft == 50.0


def test_set_kind_linear_on_the_fig1_scenario_flies_the_lqr_baseline(hsavctl, tmp_path):
    r = hsavctl("run", str(BASE), "--set", "controller.kind=linear", "--set", "simulation.duration_s=2",
                "--no-recording", "--out", "out")
    assert r.returncode == 0, r.stderr
    saved = (tmp_path / "out/fig1-altitude-step/scenario.yaml").read_text()
    assert "kind: linear" in saved and "weights:" in saved and "k1:" not in saved


def test_every_error_of_a_file_is_listed(tmp_path):
    text = BASE.read_text().replace("k_h: 0.15}", "k_h: 0.15, kk: 1}").replace("output_rate_hz: 100",
                                                                              "output_rate_hz: -1")
    write(tmp_path, text, "s.yaml")
    with pytest.raises(ScenarioError) as info:
        load_scenario(os.path.relpath(tmp_path / "s.yaml"))
    lines = str(info.value).splitlines()
    assert len(lines) == 2 and lines == info.value.problems
    where = os.path.relpath(tmp_path / "s.yaml")
    assert lines[0].startswith(f"{where}:13: controller.altitude.kk: unknown key")
    assert lines[1].startswith(f"{where}:15: simulation.output_rate_hz: must be greater than 0")
    result = run_hsavctl("validate", "s.yaml", cwd=tmp_path)
    assert result.returncode == 2
    assert result.stderr.splitlines() == [f"error: {line.replace(where, 's.yaml')}" for line in lines]


# ---------------------------------------------------------------- expansion


def test_every_arm_flies_the_same_vehicles_crossed_with_the_grid(tmp_path):
    params = "  controller.altitude.k1: {values: [5, 20]}\n" + MC
    plan = load_sweep(write(tmp_path, arms_text(parameters=params)))
    assert plan.requested == 12 and plan.arm_names == ["paper", "unstable"]
    paper = [r for r in plan.runs if r.arm == "paper"]
    unstable = [r for r in plan.runs if r.arm == "unstable"]
    assert [r.index for r in paper] == list(range(6)) and [r.index for r in unstable] == list(range(6, 12))
    assert [r.point for r in paper] == [r.point for r in unstable] == list(range(6))
    assert [r.values for r in paper] == [r.values for r in unstable]  # common random numbers
    assert {r.scenario.uncertainty.c_m_alpha for r in unstable} == {5.0}
    assert {r.scenario.uncertainty.c_m_alpha for r in paper} == {0.0}
    assert [r.scenario.controller.altitude.k1 for r in unstable] == [5.0] * 3 + [20.0] * 3


BAD_ARMS = [
    ("unknown-arm-in-pairs", dict(extra="pairs: [[paper, tuned]]\n"),
     "sweep.yaml:15: pairs.0: no arm 'tuned'; the arms are paper, unstable"),
    ("arm-sets-a-swept-key", dict(parameters="  uncertainty.c_m_alpha: {uniform: [0, 0.1]}"),
     "sweep.yaml:9: arms.unstable.0: sets 'uncertainty.c_m_alpha', which parameter 'uncertainty.c_m_alpha' "
     "also reaches (the parameters apply after the arm): keep one"),
    ("rate-of-an-unknown-arm", dict(extra="require_pass_rate: {paper: 0.9, tuned: 0.5}\n"),
     "sweep.yaml:15: require_pass_rate.tuned: no arm 'tuned'; the arms are paper, unstable"),
    ("paired-gate-of-one-arm", dict(extra="require: {better: paper, than: paper}\n"),
     "sweep.yaml:15: require: 'better' and 'than' name the same arm 'paper'; name two arms"),
]


@pytest.mark.parametrize(("kw", "message"), [b[1:] for b in BAD_ARMS], ids=[b[0] for b in BAD_ARMS])
def test_bad_arms_exit_2_with_the_line(tmp_path, kw, message):
    write(tmp_path, arms_text(**kw))
    result = run_hsavctl("sweep", "sweep.yaml", "--dry-run", cwd=tmp_path)
    assert result.returncode == 2
    assert result.stderr == f"error: {message}\n"


def test_an_arm_error_names_its_line(tmp_path):
    write(tmp_path, arms_text().replace("[uncertainty.c_m_alpha=5.0]", "[controller.altitude.k9=1]"))
    with pytest.raises(ScenarioError) as info:
        load_sweep(tmp_path / "sweep.yaml")
    assert str(info.value).startswith(f"{tmp_path / 'sweep.yaml'}:9: controller.altitude.k9: unknown key")
    assert str(info.value).endswith("(in arm unstable)")


# ---------------------------------------------------------------- summarize on whole-block axes


def test_summarize_groups_a_grid_axis_of_mappings(tmp_path):
    from hsavctl.sweep import folder as SF
    from hsavctl.sweep.summary import load_report

    blocks = [{"kind": "dsc-nn"}, {"kind": "backstepping", "altitude": {"k1": 5}}]
    rows = [{"run_id": f"r{i}", "index": i, "sample": None, "seed": 0, "status": "ok", "reason": "",
             "controller": blocks[i % 2], "pass": i % 2 == 0} for i in range(4)]
    sweep_dir = tmp_path / "blocks"
    sweep_dir.mkdir()
    yaml_text = "parameters:\n  controller: {values: [{kind: dsc-nn}, {kind: backstepping, altitude: {k1: 5}}]}\n"
    SF.write_summary_table(sweep_dir / SF.SUMMARY_TABLE, ["run_id", "index", "sample", "seed", "status", "reason",
                                                          "controller", "pass"], rows, metric_names=[],
                           metadata={"sweep_yaml": yaml_text})
    SF.write_manifest(sweep_dir / SF.MANIFEST, {"name": "blocks", "sweep_yaml": yaml_text, "parameters": ["controller"],
                                                "metrics": [], "criteria": {}})
    report = load_report(sweep_dir)
    assert [(g.group["controller"]["kind"], g.n, g.passed.successes) for g in report.groups] == [
        ("dsc-nn", 2, 2), ("backstepping", 2, 0)]
    result = run_hsavctl("summarize", str(sweep_dir), cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "controller={'kind': 'backstepping', 'altitude': {'k1': 5}}" in result.stdout


# ---------------------------------------------------------------- end to end


def test_arms_sweep_end_to_end_per_arm_headline_summary_api_and_gates(tmp_path):
    import hsavctl

    write(tmp_path, arms_text(extra="require_pass_rate: 0.5\n"))
    result = sweep_cli(tmp_path, "sweep.yaml")
    assert result.returncode == 1, result.stderr  # unstable diverges on every vehicle
    lines = result.stdout.splitlines()
    assert lines[0].startswith("FAILED: arms: 6 runs in 2 arms on common vehicles (3 ok, 3 diverged, 0 failed; "
                               "0 reused)")
    assert lines[1].startswith("  paper: 3 runs (3 ok, 0 diverged, 0 failed), pass rate 100.0% (95% CI 43.9%-100.0%) "
                               ">= required 50.0%")
    assert lines[2].startswith("  unstable: 3 runs (0 ok, 3 diverged, 0 failed), pass rate 0.0%")
    sweep_dir = tmp_path / "results" / "arms"
    rows = pq.read_table(sweep_dir / "summary.parquet").to_pylist()
    assert [r["arm"] for r in rows] == ["paper"] * 3 + ["unstable"] * 3
    assert [r["point"] for r in rows] == [0, 1, 2] * 2
    assert [r["uncertainty.mass"] for r in rows[:3]] == [r["uncertainty.mass"] for r in rows[3:]]

    results = hsavctl.open_sweep(sweep_dir)
    c = results.compare("paper", "unstable")
    assert (c.both, c.only_a, c.only_b, c.neither) == (0, 3, 0, 0)
    assert c.p_value == pytest.approx(0.25) and c.difference == 1.0
    assert c.difference_interval == pytest.approx(newcombe_paired_interval(0, 3, 0, 0))
    assert results.pass_rate("unstable").passed == 0 and results.arms == ["paper", "unstable"]
    manifest = json.loads((sweep_dir / "manifest.json").read_text())
    assert manifest["exit_code"] == 1 and manifest["pairs"][0]["only_a"] == 3
    assert manifest["per_arm"]["unstable"]["diverged"]["count"] == 3

    report = run_hsavctl("summarize", "results/arms", cwd=tmp_path)
    assert report.returncode == 0, report.stderr
    assert "per arm (probability, Wilson 95% CI)" in report.stdout
    assert "paired on common vehicles" in report.stdout and "+100.0%" in report.stdout

    # a paired gate alone: 3 of 3 discordant pairs one way, p = 1/8 (runs reused, not recomputed)
    write(tmp_path, arms_text(extra="require: {better: paper, than: unstable, level: 0.2}\n"))
    met = sweep_cli(tmp_path, "sweep.yaml", "--resume")
    assert met.returncode == 0, met.stdout + met.stderr
    assert "gate met: paper better than unstable: one-sided exact McNemar p = 0.125 < 0.2" in met.stdout
    write(tmp_path, arms_text(extra="require: {better: paper, than: unstable}\n"))
    assert sweep_cli(tmp_path, "sweep.yaml", "--resume").returncode == 3


def test_a_sweep_on_its_frozen_vehicle_set_makes_the_same_runs(tmp_path):
    drawn = write(tmp_path, arms_text(name="drawn"))
    for out in ("set.parquet", "set.csv"):
        r = run_hsavctl("vehicles", "draw", "sweep.yaml", "--out", out, cwd=tmp_path)
        assert r.returncode == 0, r.stderr
    csv_lines = (tmp_path / "set.csv").read_text().splitlines()
    assert csv_lines[0] == "vehicle,uncertainty.mass,uncertainty.c_l,mass_factor,c_l_factor"
    assert len(csv_lines) == 4
    assert load_vehicle_set(tmp_path / "set.csv") == load_vehicle_set(tmp_path / "set.parquet")
    frozen = {}
    for fmt in ("parquet", "csv"):
        frozen[fmt] = write(tmp_path, arms_text(name=f"frozen-{fmt}", sampling=f"method: grid\nvehicles: set.{fmt}\nseed: 7",
                                                parameters="").replace("parameters:\n\n", ""), f"frozen-{fmt}.yaml")
    a, b, c = load_sweep(drawn), load_sweep(frozen["parquet"]), load_sweep(frozen["csv"])
    assert [r.run_id for r in a.runs] == [r.run_id for r in b.runs] == [r.run_id for r in c.runs]
    assert [r.values for r in a.runs] == [r.values for r in b.runs]
    # and flown: the same rows, metric by metric
    for path in (drawn, frozen["csv"]):
        assert sweep_cli(tmp_path, path.name).returncode == 1
    one = pq.read_table(tmp_path / "results/drawn/summary.parquet").to_pylist()
    two = pq.read_table(tmp_path / "results/frozen-csv/summary.parquet").to_pylist()
    keep = lambda r: {k: v for k, v in r.items() if k != "wall_time_s"}  # noqa: E731
    assert [keep(r) for r in one] == [keep(r) for r in two]


def test_a_damaged_vehicle_set_exits_2(tmp_path):
    (tmp_path / "set.csv").write_text("vehicle,uncertainty.mass,mass_factor\n0,0.01,1.5\n")
    write(tmp_path, arms_text(sampling="method: grid\nvehicles: set.csv", parameters="").replace("parameters:\n\n", ""))
    result = run_hsavctl("sweep", "sweep.yaml", "--dry-run", cwd=tmp_path)
    assert result.returncode == 2
    assert result.stderr == ("error: sweep.yaml:4: vehicles: set.csv: vehicle row 0: mass_factor = 1.5 is not "
                             "1 + uncertainty.mass (0.01); edit uncertainty.mass, the factor is derived from it\n")


def test_a_tune_on_a_vehicle_set_flies_its_vehicles_in_every_generation(tmp_path):
    from hsavctl.sweep.vehicle_set import write_vehicle_set
    from hsavctl.tuning.finish import _sweep_file
    from hsavctl.tuning.generation import _sweep_plan
    from hsavctl.tuning.plan import load_tune

    rows = [{"uncertainty.mass": 0.01 * i, "uncertainty.c_l": -0.02 * i} for i in range(3)]
    write_vehicle_set(tmp_path / "set.csv", rows, metadata={})
    text = (REPO / "scenarios/tune/ci-smoke.yaml").read_text().replace("base: ../fig1-altitude-step.yaml",
                                                                       f"base: {BASE}")
    drawn = text[text.index("vehicles:"):text.index("objective:")]
    write(tmp_path, text.replace(drawn, "vehicles: {set: set.csv}\n"), "tune.yaml")
    write(tmp_path, text.replace(drawn, "vehicles: set.csv\n"), "short.yaml")  # as a sweep spells it
    assert load_tune(tmp_path / "short.yaml").vehicle_set == load_tune(tmp_path / "tune.yaml").vehicle_set
    plan = load_tune(tmp_path / "tune.yaml")
    assert plan.tune.vehicles.per_generation == 3 and list(plan.vehicle_set) == rows
    for generation in (0, 1):
        sweep_plan, ids, _ = _sweep_plan(plan, generation, [plan.start])
        assert [r.values["uncertainty.mass"] for r in sweep_plan.runs] == [0.0, 0.01, 0.02]
        assert [r.scenario.uncertainty.c_l for r in sweep_plan.runs] == [0.0, -0.02, -0.04]
    validation = _sweep_file(plan, name="base", base=str(BASE), overrides=[])
    assert f"vehicles: {(tmp_path / 'set.csv').resolve()}" in validation and "method: grid" in validation
    write(tmp_path, text.replace(drawn, "vehicles: {set: set.csv, per_generation: 4}\n"), "both.yaml")
    with pytest.raises(ScenarioError, match="give either 'set: FILE' or 'per_generation' and 'parameters'"):
        load_tune(tmp_path / "both.yaml")
