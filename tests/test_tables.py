"""The controller kinds, the core's status codes and the law's ``Sizes`` record, each declared once in
hsavctl/declarations.py: the codes keep the values the compiled core returned before, the driver's
and the laws' mappings follow from the tables, and the scenario's controller models agree with
them (docs/architecture.md)."""

from __future__ import annotations

import pickle
import typing

import pytest

from hsavctl import declarations as D
from hsavctl.control import contract, laws
from hsavctl.control import layout as L
from hsavctl.declare import Entry, Kind, Layout, Status, kind_constants, status_constants
from hsavctl.sim import driver, records

# The status codes as the compiled core returns them (results carry them: RunStats.status).
OLD_STATUS = {"OK": 0, "NONFINITE": 1, "ALPHA_OUT": 2, "ALTITUDE_OUT": 3, "VELOCITY_OUT": 4, "STEP_FLOOR": 5,
              "STEP_BUDGET": 6, "STOPPED": 7}
OLD_REASONS = {
    0: "", 1: "the state became non-finite", 2: "the angle of attack left the envelope",
    3: "the altitude left the envelope", 4: "the velocity left the envelope",
    5: "the step size fell below its floor of 1e-12 s (the tolerance cannot be met)",
    6: "the step budget simulation.max_steps ran out", 7: "the wall-time budget simulation.max_wall_time_s ran out"}
OLD_SIZES = ("prof_h", "prof_v", "noise_off", "noise_n", "n_gf1", "n_g1", "n_gf3", "n_g3", "ext")


def test_each_kind_has_one_code_its_constant_and_a_law_module():
    names = [kind.name for kind in D.KINDS]
    assert len(set(names)) == len(names)
    assert driver.KINDS == {name: code for code, name in enumerate(names)}  # codes 0, 1, ... in table order
    assert {name: getattr(L, "KIND_" + name.upper().replace("-", "_")) for name in names} == driver.KINDS
    assert sorted(laws.LAWS) == list(range(len(names)))
    for code, module in laws.LAWS.items():
        assert module.startswith("hsavctl.control.") and laws.law_module(code).__name__ == module


def test_every_kind_has_a_law_whose_record_the_driver_builds(winged_cone):
    from conftest import make_scenario

    for code, kind in enumerate(D.KINDS):
        module = laws.law_module(code)
        assert callable(module.controls) and "sizes" in module.Data._fields, kind.name
        prob = driver.build_problem(make_scenario(controller={"kind": kind.name}, simulation={"duration_s": 1.0}),
                                    winged_cone)
        assert prob.kind == code and type(prob.law) is module.Data, kind.name
        assert prob.law.sizes.n_gf1 == (prob.networks.centres["gf1"].shape[0] if prob.networks else 0)
        if "kind" in module.Data._fields:
            assert prob.law.kind == code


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
    assert set(tagged) == {k.name for k in D.KINDS}
    from hsavctl.control.registry import BUILTIN_KINDS

    assert sorted(BUILTIN_KINDS) == sorted(tagged)  # the kinds that are not laws of hsavctl/law.py


def test_the_status_codes_keep_their_values_reasons_and_outcomes():
    assert {name: getattr(L, name) for name in OLD_STATUS} == OLD_STATUS
    assert driver.STATUS_REASON == {**OLD_REASONS, 8: "the controller law returned a non-finite command"}
    assert driver.FAILED_CODES == (L.STEP_FLOOR, L.STEP_BUDGET, L.STOPPED, L.LAW_NONFINITE)
    assert [c for c, o in driver.STATUS_OUTCOME.items() if o == "diverged"] == [1, 2, 3, 4]
    assert driver.STATUS_OUTCOME[L.OK] == "ok"


def test_a_bad_kind_or_status_table_is_refused():
    with pytest.raises(ValueError, match="repeated controller kinds"):
        kind_constants([Kind("a", "m", ""), Kind("a", "n", "")])
    with pytest.raises(ValueError, match="repeated status names or codes"):
        status_constants([Status("OK", 0, "", "ok"), Status("BAD", 0, "x", "failed")])
    with pytest.raises(ValueError, match="unknown outcome"):
        status_constants([Status("OK", 0, "", "ok"), Status("ODD", 1, "x", "crashed")])


def test_sizes_is_built_from_the_blocks_records_with_the_old_fields():
    import numba

    assert records.Sizes._fields == (*OLD_SIZES, "law_y", "law_n", "law_signals")  # a law's own (hsavctl/law.py)
    sizes = records.Sizes(*range(1, 13))
    assert pickle.loads(pickle.dumps(sizes)) == sizes and pickle.loads(pickle.dumps(records.Sizes)) is records.Sizes
    ty = numba.typeof(sizes)
    assert (ty.count, ty.dtype, ty.instance_class) == (12, numba.int64, records.Sizes)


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
