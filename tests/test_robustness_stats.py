"""Robustness statistics per grid group: probabilities with Wilson intervals."""

import pytest

from hsavctl.sweep.stats import wilson_interval
from hsavctl.sweep.summary import grid_axes, robustness_by_group


def test_groups_by_grid_axis_with_probabilities_and_intervals():
    rows = ([{"controller.kind": "dsc-nn", "status": "ok", "pass": True, "pass_a": True}] * 7
            + [{"controller.kind": "dsc-nn", "status": "diverged", "pass": False, "pass_a": False}] * 3
            + [{"controller.kind": "dsc-nominal", "status": "ok", "pass": False, "pass_a": False}] * 4)
    groups = {g.group["controller.kind"]: g for g in robustness_by_group(rows, {"a": {"max": 1}}, ["controller.kind"])}
    nn, nom = groups["dsc-nn"], groups["dsc-nominal"]
    assert (nn.n, nn.passed.successes, nn.diverged.successes) == (10, 7, 3)
    assert nn.passed.value == pytest.approx(0.7)
    assert nn.passed.interval_95 == wilson_interval(7, 10)
    # Wilson 95 % for 7/10 (Newcombe 1998): 0.3968 - 0.8922.
    assert nn.passed.interval_95 == pytest.approx((0.3968, 0.8922), abs=1e-4)
    assert nom.diverged.successes == 0 and nom.diverged.interval_95[0] == 0.0
    assert nom.criteria["a"].successes == 0


def test_grid_axes_are_the_values_parameters():
    manifest = {"sweep_yaml": "parameters:\n  controller.kind: {values: [dsc-nn, dsc-nominal]}\n"
                              "  uncertainty.mass: {uniform: [-0.1, 0.1]}\n"}
    assert grid_axes(manifest) == ["controller.kind"]
    assert grid_axes({}) == []
