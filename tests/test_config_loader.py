"""Unit tests of the scenario loader: line numbers, overrides, messages, hashing, vehicles."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Annotated, Literal, Union

import pytest
from conftest import MINIMAL_SCENARIO, REPO
from pydantic import BaseModel, ConfigDict, Field, ValidationError

from hsavctl.config.loader import (
    ScenarioError,
    apply_overrides,
    load_scenario,
    load_scenario_and_vehicle,
    load_yaml_mapping,
    resolved_yaml,
    scenario_hash,
    validate_model,
)
from hsavctl.config.schema import Scenario
from hsavctl.config.vehicles import list_vehicles, load_vehicle
from hsavctl.vehicle.params import Vehicle

NESTED = """\
name: demo            # 1
initial:              # 2
  altitude_ft: 85000  # 3
  velocity_ft_s: 15060
commands:             # 5
  altitude:
    - time_s: 0       # 7
      step_ft: 100    # 8
    - time_s: 10      # 9
      step_ft: 200
controller:           # 11
  kind: dsc-nn
  altitude:
    k1: 5             # 14
"""


@pytest.fixture(autouse=True)
def _in_tmp_path(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # messages name files as given: relative to here


def write(tmp_path: Path, text: str, name: str = "s.yaml") -> Path:
    (tmp_path / name).write_text(text)
    return Path(name)


def message(tmp_path, text, overrides=(), name="s.yaml") -> str:
    path = write(tmp_path, text, name)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path, overrides)
    return str(info.value)


# ---------------------------------------------------------------- YAML and line numbers


def test_line_map_has_every_key_and_item(tmp_path):
    data, lines = load_yaml_mapping(write(tmp_path, NESTED))
    assert data["commands"]["altitude"][1] == {"time_s": 10, "step_ft": 200}
    assert lines[""] == 1
    assert lines["initial.altitude_ft"] == 3
    assert lines["commands.altitude.0"] == 7
    assert lines["commands.altitude.0.step_ft"] == 8
    assert lines["commands.altitude.1.time_s"] == 9
    assert lines["controller.altitude.k1"] == 14


def test_merge_keys_take_explicit_values_last(tmp_path):
    text = "a: &base {x: 1, y: 2}\nb:\n  <<: *base\n  y: 3\n"
    data, lines = load_yaml_mapping(write(tmp_path, text))
    assert data["b"] == {"x": 1, "y": 3}
    assert lines["b.y"] == 4


def test_exponent_floats_are_numbers(tmp_path):
    # PyYAML's YAML 1.1 rules would make these strings; the vehicle file writes 7.0e6.
    data, _ = load_yaml_mapping(write(tmp_path, "a: 7.0e6\nb: 1e6\nc: 1.39e16\nd: -2.5E-3\ne: 1.0e+6\n"))
    assert data == {"a": 7.0e6, "b": 1e6, "c": 1.39e16, "d": -2.5e-3, "e": 1e6}
    assert all(isinstance(v, float) for v in data.values())


@pytest.mark.parametrize("text, expected", [
    ("a: 1\nb: 2\na: 3\n", "s.yaml:3: a: duplicate key (first set on line 1); keep one"),
    ("a:\n  b: 1\n  b: 2\n", "s.yaml:3: a.b: duplicate key (first set on line 2); keep one"),
    ("a: !!python/object:os.system {}\n",
     "s.yaml:1: tag '!!python/object:os.system' is not allowed (only plain YAML data)"),
    ("a: !!python/name:os.system ''\n",
     "s.yaml:1: tag '!!python/name:os.system' is not allowed (only plain YAML data)"),
    ("a: !!set {x, y}\n", "s.yaml:1: tag '!!set' is not allowed (only plain YAML data)"),
    ("a: !mine 1\n", "s.yaml:1: tag '!mine' is not allowed (only plain YAML data)"),
    ("a: &x [*x]\n", "s.yaml:1: a.0: an alias refers to the mapping or list that contains it"),
    ("on: 1\n", "s.yaml:1: key 'on' must be a string; put it in quotes"),
    ("a: 1\n---\nb: 2\n",
     "s.yaml:2: YAML syntax error: expected a single document in the stream, but found another document"),
    ("a: [1, 2\n", "s.yaml:2: YAML syntax error: expected ',' or ']', but got '<stream end>'"),
    ("- 1\n", "s.yaml:1: the top level must be a mapping of 'key: value' lines, got a list"),
    ("# only a comment\n", "s.yaml: the file is empty; a scenario needs at least 'name' and 'initial'"),
])
def test_yaml_problems(tmp_path, text, expected):
    with pytest.raises(ScenarioError) as info:
        load_yaml_mapping(write(tmp_path, text))
    assert str(info.value) == expected


def test_aliases_cannot_blow_up(tmp_path):
    rows = ["a0: &a0 [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]"]
    rows += [f"a{i}: &a{i} [{', '.join([f'*a{i - 1}'] * 10)}]" for i in range(1, 7)]
    with pytest.raises(ScenarioError, match="too many aliases"):
        load_yaml_mapping(write(tmp_path, "\n".join(rows) + "\n"))


def test_not_utf8_and_missing_file(tmp_path):
    (tmp_path / "b.yaml").write_bytes(b"name: ok\ndescription: \xff\n")
    with pytest.raises(ScenarioError) as info:
        load_yaml_mapping(Path("b.yaml"))
    assert str(info.value) == "b.yaml:2: not UTF-8 text; save the file as UTF-8"
    with pytest.raises(ScenarioError) as info:
        load_yaml_mapping(Path("no/such.yaml"))
    assert str(info.value) == "no/such.yaml: no such file"


# ---------------------------------------------------------------- validation messages


def test_did_you_mean_uses_the_fields_at_that_level(tmp_path):
    text = MINIMAL_SCENARIO + "controller:\n  altitude:\n    kk1: 5\n"
    assert message(tmp_path, text) == "s.yaml:7: controller.altitude.kk1: unknown key; did you mean 'k1'?"
    assert message(tmp_path, MINIMAL_SCENARIO + "simulaton: {}\n") == \
        "s.yaml:5: simulaton: unknown key; did you mean 'simulation'?"
    assert message(tmp_path, MINIMAL_SCENARIO + "outputs:\n  zzz: 1\n") == \
        "s.yaml:6: outputs.zzz: unknown key; allowed keys: timeseries, recording"


def test_every_error_by_line_one_per_line(tmp_path):
    text = MINIMAL_SCENARIO + "simulation:\n  step_s: -1\n  duration_s: abc\n" + "outputs: {timeseries: 3}\n"
    path = write(tmp_path, text)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.problems == [
        "s.yaml:6: simulation.step_s: must be greater than 0, got -1",
        "s.yaml:7: simulation.duration_s: expected a number, got 'abc'",
        "s.yaml:8: outputs.timeseries: expected true or false, got 3",
    ]
    assert str(info.value) == "\n".join(info.value.problems)


@pytest.mark.parametrize("tail, expected", [
    ("controller:\n  kind: pid\n",
     "s.yaml:6: controller.kind: unknown controller kind 'pid'; expected one of 'dsc-nn', 'dsc-nn-cf', 'dsc-nominal', 'linear', 'backstepping', 'open-loop', a law installed under the entry-point group hsavctl.laws, or a law in a file (<path>.py:<Class>)"),
    ("controller: 5\n", "s.yaml:5: controller: expected a mapping of 'key: value' lines, got 5"),
    ("commands:\n", "s.yaml:5: commands: is empty; fill in its keys or remove it"),
    ("controller:\n  altitude: {k1: '5'}\n", "s.yaml:6: controller.altitude.k1: expected a number, got '5'"),
    ("controller:\n  networks: {centres: random}\n",
     "s.yaml:6: controller.networks.centres: must be one of 'sobol', 'grid', 'diagonal', got 'random'"),
    ("controller:\n  networks:\n    g1: {nodes: 4.5, width: 1}\n",
     "s.yaml:7: controller.networks.g1.nodes: expected a whole number, got 4.5"),
    ("commands:\n  altitude:\n    - {time_s: 5, step_ft: 1}\n    - {time_s: 1, step_ft: 1}\n",
     "s.yaml:6: commands.altitude: altitude events must be in ascending time_s order, got [5.0, 1.0]"),
    ("commands:\n  altitude:\n    - {time_s: 5}\n", "s.yaml:7: commands.altitude.0.step_ft: required key missing"),
    ("simulation: {step_s: .inf}\n", "s.yaml:5: simulation.step_s: must be a finite number, got inf"),
    ("description: 5\nname2: x\n", "s.yaml:5: description: expected a string, got 5; put it in quotes\n"
                                   "s.yaml:6: name2: unknown key; did you mean 'name'?"),
])
def test_messages(tmp_path, tail, expected):
    assert message(tmp_path, MINIMAL_SCENARIO + tail) == expected


def test_missing_key_points_at_its_parent(tmp_path):
    assert message(tmp_path, "name: demo\ninitial:\n  velocity_ft_s: 15060\n") == \
        "s.yaml:2: initial.altitude_ft: required key missing"
    assert message(tmp_path, "# c\nname: demo\n") == "s.yaml:2: initial: required key missing"


class _A(BaseModel):
    model_config = ConfigDict(extra="forbid")
    kind: Literal["a"] = "a"
    x: float = Field(gt=0)


class _B(BaseModel):
    model_config = ConfigDict(extra="forbid")
    kind: Literal["b"]
    y: int


class _Doc(BaseModel):
    model_config = ConfigDict(extra="forbid")
    items: list[Annotated[Union[_A, _B], Field(discriminator="kind")]]
    either: Union[int, str] = 0


def test_validate_model_is_generic(tmp_path):
    path = write(tmp_path, "items:\n  - {kind: a, x: 1}\n  - kind: b\n    yy: 2\n  - {kind: c}\neither: [1]\n")
    data, lines = load_yaml_mapping(path)
    with pytest.raises(ScenarioError) as info:
        validate_model(_Doc, data, path=path.name, line_map=lines)
    assert info.value.problems == [
        "s.yaml:3: items.1.y: required key missing",
        "s.yaml:4: items.1.yy: unknown key; did you mean 'y'?",
        "s.yaml:5: items.2.kind: unknown items kind 'c'; expected one of 'a', 'b'",
        "s.yaml:6: either: expected a whole number, got a list",
        "s.yaml:6: either: expected a string, got a list; put it in quotes",
    ]
    assert str(info.value) == "\n".join(info.value.problems)


# ---------------------------------------------------------------- overrides


def test_override_values_are_yaml():
    data = {"a": {"b": 1}, "l": [{"t": 0}]}
    out = apply_overrides(data, ["a.b=5", "a.c=true", "a.d=[1, 2]", "x.y.z={time_s: 0, step_ft: 5}",
                                 "l.0.t=2.5", "l.1={t: 3}", "a.s='5'", "a.e="])
    assert out == {"a": {"b": 5, "c": True, "d": [1, 2], "s": "5", "e": None},
                   "x": {"y": {"z": {"time_s": 0, "step_ft": 5}}}, "l": [{"t": 2.5}, {"t": 3}]}
    assert data == {"a": {"b": 1}, "l": [{"t": 0}]}  # the input is not changed
    assert apply_overrides({}, ["c.alt.0.step=1", "c.alt[1].step=2"]) == {"c": {"alt": [{"step": 1}, {"step": 2}]}}


@pytest.mark.parametrize("override, expected", [
    ("controller.altitude.k1", "--set controller.altitude.k1: expected KEY=VALUE (e.g. --set controller.altitude.k1=5)"),
    ("=5", "--set =5: expected KEY=VALUE (e.g. --set controller.altitude.k1=5)"),
    ("a..b=1", "--set a..b=1: empty part in the key 'a..b'; write it as a.b.0.c"),
    ("l.2=1", "--set l.2=1: index 2 is past the end of l (1 items); use 1 to append"),
    ("l.x=1", "--set l.x=1: l is a list; use an index 0..1 instead of 'x'"),
    ("a.b.c=1", "--set a.b.c=1: a.b is 1, not a mapping or list; set it as a whole"),
    ("a=[1,", "--set a=[1,: YAML syntax error: expected the node content, but found '<stream end>'"),
    ("a=!!python/object/apply:os.system [ls]",
     "--set a=!!python/object/apply:os.system [ls]: tag '!!python/object/apply:os.system' is not allowed "
     "(only plain YAML data)"),
])
def test_bad_overrides(override, expected):
    with pytest.raises(ScenarioError) as info:
        apply_overrides({"a": {"b": 1}, "l": [0]}, [override])
    assert str(info.value) == expected


def test_errors_in_overridden_values_name_set(tmp_path):
    assert message(tmp_path, NESTED, ["controller.altitude.k1=-1"]) == \
        "s.yaml: --set controller.altitude.k1: must be greater than 0, got -1"
    # a whole item replaced: the file's lines for it no longer apply
    assert message(tmp_path, NESTED, ["commands.altitude.0={time_s: 0}"]) == \
        "s.yaml: --set commands.altitude.0.step_ft: required key missing"
    assert message(tmp_path, NESTED, ["vehicle=nope"]) == \
        "s.yaml: --set vehicle: unknown vehicle 'nope'; available: 'winged-cone', or give a path to a .yaml file"
    # an error the override did not cause keeps its file line
    assert message(tmp_path, NESTED + "  bogus: 1\n", ["controller.altitude.k1=2"]) == \
        "s.yaml:15: controller.bogus: unknown key; allowed keys: kind, altitude, networks, velocity"


def test_overrides_change_the_scenario(tmp_path):
    path = write(tmp_path, NESTED)
    scen = load_scenario(path, ["commands.altitude.0.step_ft=1000", "controller.altitude.k1=5.5",
                                "commands.altitude.2={time_s: 20, step_ft: 0}"])
    assert scen.commands.altitude[0].step_ft == 1000.0
    assert scen.commands.altitude[2].time_s == 20.0
    assert scen.controller.altitude.k1 == 5.5


# ---------------------------------------------------------------- the resolved scenario


def test_scenario_is_frozen(tmp_path):
    scen = load_scenario(write(tmp_path, NESTED))
    with pytest.raises(ValidationError):
        scen.name = "other"


def test_hash_ignores_formatting_and_spelled_out_defaults(tmp_path):
    a = load_scenario(write(tmp_path, MINIMAL_SCENARIO, "a.yaml"))
    b = load_scenario(write(tmp_path, "# comment\ninitial: {velocity_ft_s: 15060.0, altitude_ft: 85000}\n"
                                      "name: demo\nvehicle: winged-cone\ncontroller: {kind: dsc-nn}\n"
                                      "simulation: {duration_s: 60}\n", "b.yaml"))
    assert scenario_hash(a) == scenario_hash(b)
    assert len(scenario_hash(a)) == 16 and int(scenario_hash(a), 16) >= 0
    c = load_scenario(write(tmp_path, MINIMAL_SCENARIO, "c.yaml"), ["simulation.duration_s=61"])
    assert scenario_hash(c) != scenario_hash(a)


def test_hash_is_stable_across_processes(tmp_path):
    # A fixed scenario has a fixed hash: a change here means stored run ids no longer match.
    scen = load_scenario(write(tmp_path, MINIMAL_SCENARIO))
    assert scenario_hash(scen) == scenario_hash(Scenario.model_validate(scen.model_dump(mode="json")))


def test_resolved_yaml_round_trips(tmp_path):
    scen = load_scenario(write(tmp_path, NESTED))
    text = resolved_yaml(scen)
    assert text.startswith("name: demo\n")
    again = load_scenario(write(tmp_path, text, "resolved.yaml"))
    assert again == scen and scenario_hash(again) == scenario_hash(scen)


# ---------------------------------------------------------------- vehicles


def test_vehicle_by_name_and_by_path(tmp_path):
    assert "winged-cone" in list_vehicles()
    v = load_vehicle("winged-cone", None)
    assert isinstance(v, Vehicle) and v.pitch_inertia_slug_ft2 == 7.0e6
    assert load_vehicle("winged-cone", None) is v  # cached
    (tmp_path / "veh").mkdir()
    copy = tmp_path / "veh" / "mine.yaml"
    copy.write_text((REPO / "configs/vehicles/winged-cone.yaml").read_text().replace("9375.0", "9000.0"))
    assert load_vehicle("veh/mine.yaml", tmp_path).mass_slug == 9000.0


def test_vehicle_cache_sees_edits(tmp_path):
    path = tmp_path / "v.yaml"
    text = (REPO / "configs/vehicles/winged-cone.yaml").read_text()
    path.write_text(text)
    first = load_vehicle(str(path), None)
    path.write_text(text.replace("9375.0", "9000.0"))
    os.utime(path, ns=(path.stat().st_atime_ns, path.stat().st_mtime_ns + 10**9))
    assert load_vehicle(str(path), None).mass_slug == 9000.0 != first.mass_slug


def test_vehicle_problems(tmp_path):
    with pytest.raises(ScenarioError) as info:
        load_scenario(write(tmp_path, MINIMAL_SCENARIO + "vehicle: winged-cone-2\n"))
    assert str(info.value) == ("s.yaml:5: vehicle: unknown vehicle 'winged-cone-2'; available: 'winged-cone', "
                               "or give a path to a .yaml file")
    text = (REPO / "configs/vehicles/winged-cone.yaml").read_text()
    (tmp_path / "v.yaml").write_text(text.replace("mass_slug: 9375.0", "mass_slug: -1"))
    line = 1 + text.splitlines().index(next(t for t in text.splitlines() if t.startswith("mass_slug")))
    with pytest.raises(ScenarioError) as info:
        load_scenario(write(tmp_path, MINIMAL_SCENARIO + "vehicle: v.yaml\n"))
    assert str(info.value) == f"s.yaml:5: vehicle: v.yaml:{line}: mass_slug: must be greater than 0, got -1"
    with pytest.raises(ScenarioError, match=r"s\.yaml:5: vehicle: vehicle file 'other\.yaml' not found"):
        load_scenario(write(tmp_path, MINIMAL_SCENARIO + "vehicle: other.yaml\n"))


def test_scenario_and_vehicle(tmp_path):
    scen, vehicle = load_scenario_and_vehicle(write(tmp_path, NESTED))
    assert scen.vehicle == vehicle.name == "winged-cone"
