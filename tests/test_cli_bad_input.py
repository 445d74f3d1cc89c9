"""End-to-end: the real CLI on bad input exits 2 with one exact message and no traceback."""

from __future__ import annotations

import functools
import json

import pytest
from conftest import MINIMAL_SCENARIO, REPO, run_hsavctl

# (id, file text or None for "no such file", the message after "error: ")
BAD_INPUT = [
    ("unknown-key", MINIMAL_SCENARIO + "controller:\n  kind: dsc-nn\n  altitude:\n    kk1: 5\n",
     "bad.yaml:8: controller.altitude.kk1: unknown key; did you mean 'k1'?"),
    ("wrong-type", MINIMAL_SCENARIO + "simulation:\n  duration_s: abc\n",
     "bad.yaml:6: simulation.duration_s: expected a number, got 'abc'"),
    ("quoted-number", MINIMAL_SCENARIO + "controller:\n  altitude: {k1: '5'}\n",
     "bad.yaml:6: controller.altitude.k1: expected a number, got '5'"),
    ("out-of-range", MINIMAL_SCENARIO + "controller:\n  altitude:\n    k1: -3\n",
     "bad.yaml:7: controller.altitude.k1: must be greater than 0, got -3"),
    ("above-maximum", "name: demo\ninitial:\n  altitude_ft: 500000\n  velocity_ft_s: 15060\n",
     "bad.yaml:3: initial.altitude_ft: must be at most 400000, got 500000"),
    ("nan", MINIMAL_SCENARIO + "controller:\n  altitude:\n    k1: .nan\n",
     "bad.yaml:7: controller.altitude.k1: must be a finite number, got nan"),
    ("inf", MINIMAL_SCENARIO + "simulation: {duration_s: .inf}\n",
     "bad.yaml:5: simulation.duration_s: must be a finite number, got inf"),
    ("unknown-controller-kind", MINIMAL_SCENARIO + "controller:\n  kind: pid\n",
     "bad.yaml:6: controller.kind: unknown controller kind 'pid'; expected one of 'dsc-nn', 'dsc-nn-cf', 'dsc-nominal', 'linear', 'backstepping', 'open-loop', a law installed under the entry-point group hsavctl.laws, or a law in a file (<path>.py:<Class>)"),
    ("missing-key", "name: demo\ninitial:\n  velocity_ft_s: 15060\n",
     "bad.yaml:2: initial.altitude_ft: required key missing"),
    ("missing-section", "name: demo\n", "bad.yaml:1: initial: required key missing"),
    ("event-order", MINIMAL_SCENARIO + "commands:\n  velocity:\n    - {time_s: 9, step_ft_s: 1}\n"
                                       "    - {time_s: 1, step_ft_s: 1}\n",
     "bad.yaml:6: commands.velocity: velocity events must be in ascending time_s order, got [9.0, 1.0]"),
    ("several-errors", MINIMAL_SCENARIO + "simulation:\n  step_s: 0\n  output_rate_hz: -1\n",
     "bad.yaml:6: simulation.step_s: must be greater than 0, got 0\n"
     "error: bad.yaml:7: simulation.output_rate_hz: must be greater than 0, got -1"),
    ("yaml-syntax", MINIMAL_SCENARIO + "commands: {altitude: [\n",
     "bad.yaml:6: YAML syntax error: expected the node content, but found '<stream end>'"),
    ("yaml-tab", MINIMAL_SCENARIO + "\tsimulation: {}\n",
     "bad.yaml:5: YAML syntax error: found character '\\t' that cannot start any token "
     "(indent with spaces, not tabs)"),
    ("empty-file", "", "bad.yaml: the file is empty; a scenario needs at least 'name' and 'initial'"),
    ("comments-only", "# name: demo\n",
     "bad.yaml: the file is empty; a scenario needs at least 'name' and 'initial'"),
    ("no-such-file", None, "bad.yaml: no such file"),
    ("top-level-list", "- name: demo\n",
     "bad.yaml:1: the top level must be a mapping of 'key: value' lines, got a list"),
    ("top-level-scalar", "demo\n",
     "bad.yaml:1: the top level must be a mapping of 'key: value' lines, got a single value"),  # not shown: it may be any file's text
    ("python-object-tag", MINIMAL_SCENARIO + "description: !!python/object/apply:os.system ['touch pwned']\n",
     "bad.yaml:5: tag '!!python/object/apply:os.system' is not allowed (only plain YAML data)"),
    ("python-object-tag-2", MINIMAL_SCENARIO + "outputs: !!python/object:os.system {}\n",
     "bad.yaml:5: tag '!!python/object:os.system' is not allowed (only plain YAML data)"),
    ("duplicate-key", MINIMAL_SCENARIO + "initial: {altitude_ft: 1, velocity_ft_s: 1}\n",
     "bad.yaml:5: initial: duplicate key (first set on line 2); keep one"),
    ("unknown-vehicle", MINIMAL_SCENARIO + "vehicle: winged-cane\n",
     "bad.yaml:5: vehicle: unknown vehicle 'winged-cane'; available: 'winged-cone', "
     "or give a path to a .yaml file"),
    ("missing-vehicle-file", MINIMAL_SCENARIO + "vehicle: vehicles/mine.yaml\n",
     "bad.yaml:5: vehicle: vehicle file 'vehicles/mine.yaml' not found; tried {cwd}/vehicles/mine.yaml "
     "(a relative path is taken from the scenario's folder, then the current one)"),
]

# Bad --set overrides of a valid file: (id, --set arguments, message).
BAD_OVERRIDES = [
    ("set-syntax", ["controller.altitude.k1"],
     "--set controller.altitude.k1: expected KEY=VALUE (e.g. --set controller.altitude.k1=5)"),
    ("set-out-of-range", ["controller.altitude.k1=-1"],
     "bad.yaml: --set controller.altitude.k1: must be greater than 0, got -1"),
    ("set-past-end", ["commands.altitude.1.step_ft=5"],
     "--set commands.altitude.1.step_ft=5: index 1 is past the end of commands.altitude (0 items); use 0 to append"),
]


def _write(tmp_path, text):
    if text is not None:
        (tmp_path / "bad.yaml").write_text(text)


def _expected(message, tmp_path):
    return "error: " + message.replace("{cwd}", str(tmp_path)) + "\n"


@pytest.mark.parametrize("text, message", [c[1:] for c in BAD_INPUT], ids=[c[0] for c in BAD_INPUT])
def test_validate_rejects_bad_input(hsavctl, tmp_path, text, message):
    _write(tmp_path, text)
    result = hsavctl("validate", "bad.yaml")
    assert result.returncode == 2
    assert result.stderr == _expected(message, tmp_path)
    assert "Traceback" not in result.stderr and result.stdout == ""
    assert not (tmp_path / "pwned").exists()


def test_validate_reports_each_file(hsavctl, tmp_path):
    (tmp_path / "good.yaml").write_text(MINIMAL_SCENARIO)
    (tmp_path / "bad.yaml").write_text(MINIMAL_SCENARIO + "simulaton: {}\n")
    result = hsavctl("validate", "good.yaml", "bad.yaml", "good.yaml")
    assert result.returncode == 2
    assert result.stdout == "ok  good.yaml\nok  good.yaml\n"
    assert result.stderr == "error: bad.yaml:5: simulaton: unknown key; did you mean 'simulation'?\n"
    ok = hsavctl("validate", "good.yaml")
    assert (ok.returncode, ok.stdout, ok.stderr) == (0, "ok  good.yaml\n", "")


SCENARIO_FILES = sorted((REPO / "scenarios").glob("*.yaml"))


@pytest.mark.skipif(not SCENARIO_FILES, reason="no scenarios/*.yaml yet")
def test_shipped_scenarios_are_valid():
    result = run_hsavctl("validate", *(str(p.relative_to(REPO)) for p in SCENARIO_FILES), cwd=REPO)
    assert result.returncode == 0, result.stderr
    assert result.stdout.splitlines() == [f"ok  {p.relative_to(REPO)}" for p in SCENARIO_FILES]


def test_schema_prints_json_schema(hsavctl, tmp_path):
    result = hsavctl("schema")
    assert result.returncode == 0, result.stderr
    schema = json.loads(result.stdout)
    assert "properties" in schema and "initial" in schema["properties"]
    assert schema["additionalProperties"] is False
    out = hsavctl("schema", "--kind", "vehicle", "--out", "vehicle.schema.json")
    assert out.returncode == 0 and out.stdout == ""
    assert "mass_slug" in json.loads((tmp_path / "vehicle.schema.json").read_text())["properties"]
    bad = hsavctl("schema", "--kind", "sweeps")
    assert bad.returncode == 2
    assert bad.stderr == "error: --kind sweeps: unknown kind; expected one of 'scenario', 'vehicle', 'sweep'\n"


def test_commands_and_options_have_help():
    import typer.main

    from hsavctl.cli.main import app

    group = typer.main.get_command(app)
    for name in ("validate", "schema"):
        command = group.commands[name]
        assert command.help, name
        for param in command.params:
            assert getattr(param, "help", None), f"{name} {param.name}"


# ---------------------------------------------------------------- hsavctl run on bad input


# run shares the loader with validate; one case per layer of it keeps the suite fast.
RUN_CASES = [c for c in BAD_INPUT if c[0] in {
    "no-such-file", "empty-file", "yaml-syntax", "python-object-tag", "duplicate-key",
    "unknown-key", "out-of-range", "unknown-controller-kind", "missing-key", "unknown-vehicle"}]


@pytest.mark.parametrize("text, message", [c[1:] for c in RUN_CASES], ids=[c[0] for c in RUN_CASES])
def test_run_rejects_bad_input_and_writes_nothing(hsavctl, tmp_path, text, message):
    _write(tmp_path, text)
    result = hsavctl("run", "bad.yaml", "--out", "out")
    assert result.returncode == 2
    assert result.stderr == _expected(message, tmp_path)
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").rglob("*"))


def test_the_real_entry_point_exits_2_with_the_same_message(hsavctl_process, tmp_path):
    _, text, message = next(c for c in RUN_CASES if c[0] == "unknown-key")
    _write(tmp_path, text)
    result = hsavctl_process("run", "bad.yaml", "--out", "out")
    assert (result.returncode, result.stdout) == (2, "")
    assert result.stderr == _expected(message, tmp_path)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("sets, message", [c[1:] for c in BAD_OVERRIDES], ids=[c[0] for c in BAD_OVERRIDES])
def test_run_rejects_bad_overrides_and_writes_nothing(hsavctl, tmp_path, sets, message):
    _write(tmp_path, MINIMAL_SCENARIO)
    result = hsavctl("run", "bad.yaml", "--out", "out", *(a for s in sets for a in ("--set", s)))
    assert result.returncode == 2
    assert result.stderr == _expected(message, tmp_path)
    assert "Traceback" not in result.stderr
    assert not (tmp_path / "out").exists() or not any((tmp_path / "out").rglob("*"))


def test_kind_hook_routes_files_with_base_to_a_registered_validator(monkeypatch, tmp_path):
    from hsavctl.cli import validate

    (tmp_path / "sweep.yaml").write_text("base: fig1.yaml\n")
    seen = []
    monkeypatch.setitem(validate.KIND_VALIDATORS, "sweep", seen.append)  # replaces the real sweep validator
    assert validate.detect_kind({"base": "fig1.yaml"}) == "sweep"
    assert validate.detect_kind({"name": "demo"}) == "scenario"
    assert validate.validate_file(tmp_path / "sweep.yaml") == "sweep"
    assert seen == [tmp_path / "sweep.yaml"]
