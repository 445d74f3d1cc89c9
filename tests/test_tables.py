"""hsavctl's controller kinds, each a law of hsavctl/law.py found by its name; the core's status
codes and the law's ``Sizes`` record, each declared once in hsavctl/declarations.py: the codes keep
the values the compiled core returned before, and the scenario's controller models agree with the
kinds (docs/architecture.md)."""

from __future__ import annotations

import pickle
import typing

import pytest

from hsavctl import declarations as D
from hsavctl.control import contract, plugin, registry
from hsavctl.control import layout as L
from hsavctl.declare import Entry, Layout, Status, status_constants
from hsavctl.law import Law
from hsavctl.sim import driver, records

# The status codes as the compiled core returns them (results carry them: RunStats.status).
OLD_STATUS = {"OK": 0, "NONFINITE": 1, "ALPHA_OUT": 2, "ALTITUDE_OUT": 3, "VELOCITY_OUT": 4, "STEP_FLOOR": 5,
              "STEP_BUDGET": 6, "STOPPED": 7}
OLD_REASONS = {
    0: "", 1: "the state became non-finite", 2: "the angle of attack left the envelope",
    3: "the altitude left the envelope", 4: "the velocity left the envelope",
    5: "the step size fell below its floor of 1e-12 s (the tolerance cannot be met)",
    6: "the step budget simulation.max_steps ran out", 7: "the wall-time budget simulation.max_wall_time_s ran out"}
OLD_SIZES = ("prof_h", "prof_v", "noise_off", "noise_n", "ext")


def test_each_of_hsavctls_kinds_is_a_law_of_the_public_interface(winged_cone):
    """Every kind is found by its name as a law of hsavctl/law.py (no private road): its record is
    control/plugin.py's, its states are the block LAW at the end of y, its columns its own."""
    from conftest import make_scenario

    assert registry.BUILTIN_KINDS == ("dsc-nn", "dsc-nn-cf", "dsc-nominal", "linear", "backstepping", "open-loop")
    for kind in registry.BUILTIN_KINDS:
        found = registry.find_law(kind)
        assert issubclass(found.cls, Law) and found.cls.__module__.startswith("hsavctl.control."), kind
        assert found.cls.Parameters.model_fields["kind"].default == kind
        prob = driver.build_problem(make_scenario(controller={"kind": kind}, simulation={"duration_s": 1.0}),
                                    winged_cone)
        assert prob.found is found and plugin.binding_of(prob.law)[0] is found, kind
        sizes = prob.law.sizes
        assert (sizes.law_y, sizes.law_y + sizes.law_n) == (L.N_FIXED, prob.y0.size), kind
        assert sizes.law_n == sum(prob.states.sizes) and sizes.law_signals == len(found.cls.signals), kind
        assert prob.law_columns == prob.states.columns() + tuple(sg.name for sg in found.cls.signals), kind
    dsc = driver.build_problem(make_scenario(simulation={"duration_s": 1.0}), winged_cone)
    assert dsc.states.columns()[:4] == ("z2_rad", "z3_rad_s", "velocity_error_integral_s", "gf1_weight_norm")


def test_the_scenario_controller_models_are_the_table_kinds():
    """config/controllers.py keeps a pydantic model per kind with its literal: they must be the table's."""
    from hsavctl.config.controllers import Controller

    union, _discriminator, _laws = typing.get_args(Controller)
    tagged = {}
    for member in typing.get_args(union):
        args = typing.get_args(member)
        model, tag = args[0], args[-1]
        if tag.tag == "law":  # any other kind: a law of hsavctl/law.py (tests/test_own_law.py)
            continue
        assert model.model_fields["kind"].default == tag.tag, model
        assert typing.get_args(model.model_fields["kind"].annotation) == (tag.tag,), model
        tagged[tag.tag] = model
    assert sorted(registry.BUILTIN_KINDS) == sorted(tagged)
    for kind, model in tagged.items():  # each the Parameters of the law of its name
        assert registry.find_law(kind).cls.Parameters is model


def test_the_status_codes_keep_their_values_reasons_and_outcomes():
    assert {name: getattr(L, name) for name in OLD_STATUS} == OLD_STATUS
    assert driver.STATUS_REASON == {**OLD_REASONS, 8: "the controller law returned a non-finite command"}
    assert driver.FAILED_CODES == (L.STEP_FLOOR, L.STEP_BUDGET, L.STOPPED, L.LAW_NONFINITE)
    assert [c for c, o in driver.STATUS_OUTCOME.items() if o == "diverged"] == [1, 2, 3, 4]
    assert driver.STATUS_OUTCOME[L.OK] == "ok"


def test_a_bad_status_table_is_refused():
    with pytest.raises(ValueError, match="repeated status names or codes"):
        status_constants([Status("OK", 0, "", "ok"), Status("BAD", 0, "x", "failed")])
    with pytest.raises(ValueError, match="unknown outcome"):
        status_constants([Status("OK", 0, "", "ok"), Status("ODD", 1, "x", "crashed")])


def test_sizes_is_built_from_the_blocks_records():
    import numba

    assert records.Sizes._fields == (*OLD_SIZES, "law_y", "law_n", "law_signals")  # a law's own (hsavctl/law.py)
    sizes = records.Sizes(*range(1, 9))
    assert pickle.loads(pickle.dumps(sizes)) == sizes and pickle.loads(pickle.dumps(records.Sizes)) is records.Sizes
    ty = numba.typeof(sizes)
    assert (ty.count, ty.dtype, ty.instance_class) == (8, numba.int64, records.Sizes)


def test_record_values_follow_the_blocks():
    table = Layout([Entry("A", "1", "a"), Entry("B", "1", "b", size=None, record=(("b_off", "offset"),)),
                    Entry("N", "1", "n", size=None, record=(("n_off", "offset"), ("n_rows", "length/5"))),
                    Entry("X", "1", "x", size=None, record=(("x", "offset or 0"), ("x_len", "length")))])
    assert table.record_values({"B": 3, "N": 10, "X": 0}) == {"b_off": 1, "n_off": 4, "n_rows": 2, "x": 0,
                                                              "x_len": 0}
    assert table.record_values({"B": 3, "N": 0, "X": 4})["x"] == 4
    with pytest.raises(ValueError, match="unknown record value"):
        Layout([Entry("B", "1", "b", size=None, record=(("b", "middle"),))]).record_values({"B": 1})


def test_a_per_run_block_without_a_record_field_is_refused(monkeypatch):
    monkeypatch.setattr(D, "CTRL", (*D.CTRL, Entry("EXTRA", "", "a new per-run block", size=None)))
    with pytest.raises(ValueError, match=r"without a field of the law's record.*EXTRA"):
        contract._sizes_record()
