"""A run's data in a sweep's expansion (hsavctl/sweep/expand.py ``_with_values``) is the base with
the parameters' ``KEY=VALUE`` overrides applied, whether or not the direct path for numbers is taken."""

from __future__ import annotations

import pytest

from hsavctl.config.loader import apply_overrides
from hsavctl.sweep.checks import _setting
from hsavctl.sweep.expand import _with_values

BASE = {"name": "x", "controller": {"kind": "dsc-nn", "altitude": {"k1": 5.0}},
        "commands": {"altitude": [{"time_s": 0, "step_ft": 100}]}}


@pytest.mark.parametrize("values", [
    {"uncertainty.mass": 0.0354, "uncertainty.c_l": -0.0871},        # missing levels: created
    {"controller.altitude.k1": 12, "controller.altitude.k2": 1e-05},  # an int, a float without a dot
    {"commands.altitude.0.step_ft": 250.0},                          # a list index: the override path
    {"controller.kind": "dsc-nominal", "controller.altitude.k1": 3.0},
    {"outputs.recording": False},                                    # not a number
])
def test_values_give_what_their_overrides_give(values):
    before = repr(BASE)
    assert _with_values(BASE, values) == apply_overrides(BASE, [_setting(k, v) for k, v in values.items()])
    assert repr(BASE) == before  # the base is not modified


def test_a_number_under_a_scalar_is_refused_as_the_override_refuses_it():
    with pytest.raises(Exception) as direct:
        _with_values(BASE, {"name.sub": 1.0})
    with pytest.raises(Exception) as override:
        apply_overrides(BASE, [_setting("name.sub", 1.0)])
    assert str(direct.value) == str(override.value)
