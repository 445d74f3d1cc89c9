"""The public API (`import hsavctl`): the same scenarios, runs, folders and sweeps as the CLI."""

from __future__ import annotations

import json
import math
import subprocess
import sys
import textwrap

import numpy as np
import pyarrow.parquet as pq
import pytest

import hsavctl
from conftest import REPO, run_hsavctl

FIG1 = REPO / "scenarios/fig1-altitude-step.yaml"


def _same_bits(a: np.ndarray, b: np.ndarray) -> bool:
    a, b = np.ascontiguousarray(a), np.ascontiguousarray(b)
    return a.dtype == b.dtype and a.shape == b.shape and a.tobytes() == b.tobytes()


def test_open_run_of_write_run_gives_the_cli_columns_bit_for_bit(tmp_path):
    cli = run_hsavctl("run", str(FIG1), "--out", "cli", "--no-recording", cwd=tmp_path)
    assert cli.returncode == 0, cli.stderr
    cli_dir = tmp_path / "cli/fig1-altitude-step"
    run = hsavctl.simulate(hsavctl.load_scenario(FIG1))
    opened = hsavctl.open_run(hsavctl.write_run(run, tmp_path / "api", recording=False))
    table = pq.read_table(cli_dir / "timeseries.parquet")
    assert list(opened.columns) == table.column_names == list(run.columns)
    for name in table.column_names:
        assert _same_bits(opened.columns[name], table.column(name).to_numpy()), name
        assert _same_bits(run.columns[name], opened.columns[name]), name
    # the round trip: same metrics (NaN where summary.json has null), trim and resolved scenario
    assert opened.scenario == run.scenario
    assert opened.vehicle == run.vehicle
    assert opened.trim == run.trim
    assert opened.metrics.keys() == run.metrics.keys()
    for k, v in run.metrics.items():
        assert (math.isnan(v) and math.isnan(opened.metrics[k])) or v == opened.metrics[k], k
    assert opened.status is run.status is hsavctl.RunStatus.OK
    cli_summary = json.loads((cli_dir / "summary.json").read_text())
    assert {k: v for k, v in opened.metrics.items() if k != "wall_time_s"} == pytest.approx(
        {k: (math.nan if v is None else v) for k, v in cli_summary["metrics"].items() if k != "wall_time_s"},
        nan_ok=True, rel=0, abs=0)
    assert opened.units["altitude_ft"] == "ft" and opened.units["time_s"] == "s"


def test_to_pandas_equals_pandas_read_parquet_of_the_cli_file(tmp_path):
    pd = pytest.importorskip("pandas")
    cli = run_hsavctl("run", str(FIG1), "--out", "cli", "--no-recording", "--set", "simulation.duration_s=4",
                      cwd=tmp_path)
    assert cli.returncode == 0, cli.stderr
    run = hsavctl.simulate(hsavctl.load_scenario(FIG1, ["simulation.duration_s=4"]))
    pd.testing.assert_frame_equal(run.to_pandas(), pd.read_parquet(tmp_path / "cli/fig1-altitude-step/timeseries.parquet"),
                                  check_exact=True)
    pl = pytest.importorskip("polars")
    assert run.to_polars().equals(pl.read_parquet(tmp_path / "cli/fig1-altitude-step/timeseries.parquet"))


def test_a_missing_extra_is_named(monkeypatch, tmp_path):
    run = hsavctl.simulate(hsavctl.load_scenario(FIG1, {"simulation.duration_s": 1}))
    monkeypatch.setitem(sys.modules, "pandas", None)  # `import pandas` raises ImportError
    monkeypatch.setitem(sys.modules, "polars", None)
    with pytest.raises(hsavctl.MissingExtraError, match=r"pip install 'hsavctl\[pandas\]'"):
        run.to_pandas()
    with pytest.raises(hsavctl.MissingExtraError, match=r"pip install 'hsavctl\[polars\]'"):
        run.to_polars()
    assert issubclass(hsavctl.MissingExtraError, ImportError)


def test_overrides_as_mapping_or_list_give_the_same_scenario():
    a = hsavctl.load_scenario(FIG1, {"controller.altitude.k1": 5, "commands.altitude.0.step_ft": 500})
    b = hsavctl.load_scenario(FIG1, ["controller.altitude.k1=5", "commands.altitude[0].step_ft=500"])
    assert a == b
    assert a.controller.altitude.k1 == 5 and a.commands.altitude[0].step_ft == 500
    assert a != hsavctl.load_scenario(FIG1)


@pytest.mark.parametrize("overrides", [["controller.altitude.k1=-1"], {"controller.altitude.k1": -1}])
def test_load_scenario_raises_the_cli_message(tmp_path, overrides):
    cli = run_hsavctl("validate", str(FIG1), cwd=tmp_path)
    assert cli.returncode == 0
    cli = run_hsavctl("run", str(FIG1), "--set", "controller.altitude.k1=-1", cwd=tmp_path)
    assert cli.returncode == 2
    with pytest.raises(hsavctl.ScenarioError) as err:
        hsavctl.load_scenario(FIG1, overrides)
    assert cli.stderr == f"error: {err.value}\n"
    assert str(err.value).startswith(f"{FIG1}: --set controller.altitude.k1: ")
    assert isinstance(err.value, hsavctl.InputError) and isinstance(err.value, hsavctl.HsavError)


def test_a_line_numbered_message_from_a_file(tmp_path):
    (tmp_path / "bad.yaml").write_text("name: bad\ninitial:\n  altitude_ft: 110000\n  velocity_ft_s: -3\n")
    with pytest.raises(hsavctl.ScenarioError) as err:
        hsavctl.load_scenario(tmp_path / "bad.yaml")
    assert str(err.value) == f"{tmp_path / 'bad.yaml'}:4: initial.velocity_ft_s: must be greater than 0, got -3"


def test_scenario_from_dict_equals_the_file_and_names_dict_in_errors():
    import yaml

    data = yaml.safe_load(FIG1.read_text())
    assert hsavctl.scenario_from_dict(data, base_dir=FIG1.parent) == hsavctl.load_scenario(FIG1)
    data["initial"]["altitude_ft"] = np.float64(100000.0)  # numpy numbers from a notebook are fine
    assert hsavctl.scenario_from_dict(data).initial.altitude_ft == 100000.0
    data["controller"]["altitude"]["k1"] = "five"
    with pytest.raises(hsavctl.ScenarioError, match=r"^<dict>: controller\.altitude\.k1: expected a number, got 'five'$"):
        hsavctl.scenario_from_dict(data)


def test_trim_matches_the_cli_and_raises_trim_error_under_the_base_class(tmp_path):
    cli = run_hsavctl("trim", "--altitude-ft", "110000", "--velocity-ft-s", "15060", "--json", cwd=tmp_path)
    assert cli.returncode == 0, cli.stderr
    tr = hsavctl.trim(110000, 15060)
    assert tr.as_dict() == json.loads(cli.stdout)
    assert 0.0 < tr.alpha_rad < 0.05 and 0.0 < tr.throttle < 1.0
    with pytest.raises(hsavctl.TrimError) as err:
        hsavctl.trim(110000, 2000)
    assert isinstance(err.value, hsavctl.HsavError) and err.value.exit_code == 2
    with pytest.raises(hsavctl.InputError, match="altitude_ft: must be a finite number, got nan"):
        hsavctl.trim(math.nan, 15060)


def test_a_diverged_run_has_its_status_and_reason():
    scen = hsavctl.load_scenario(FIG1, {"uncertainty.c_m_alpha": 5.0, "simulation.duration_s": 5})
    run = hsavctl.simulate(scen)
    assert run.status is hsavctl.RunStatus.DIVERGED and run.status == "diverged"
    assert run.reason.startswith("the angle of attack left the envelope at t = ")
    assert [s.value for s in hsavctl.RunStatus] == ["ok", "diverged", "failed"]


def test_open_run_refuses_an_incomplete_folder(tmp_path):
    run = hsavctl.simulate(hsavctl.load_scenario(FIG1, {"simulation.duration_s": 1}))
    folder = hsavctl.write_run(run, tmp_path, recording=False)
    (folder / "timeseries.parquet").unlink()
    with pytest.raises(hsavctl.RunFolderError, match="is incomplete"):
        hsavctl.open_run(folder)
    with pytest.raises(hsavctl.RunFolderError, match="has no summary.json"):
        hsavctl.open_run(tmp_path)


def test_run_sweep_and_open_sweep(tmp_path):
    (tmp_path / "base.yaml").write_text(FIG1.read_text().replace("name: fig1-altitude-step", "name: base"))
    (tmp_path / "sweep.yaml").write_text(textwrap.dedent("""\
        name: tiny
        base: base.yaml
        method: grid
        overrides: ["simulation.duration_s=5", "outputs.recording=false"]
        parameters:
          uncertainty.c_m_alpha: {values: [0.0, 5.0]}  # 5: alpha leaves the envelope at ~3.4 s
        criteria:
          velocity_max_abs_error_ft_s: {max: 5}
        require_pass_rate: 0.5
        """))
    results = hsavctl.run_sweep(tmp_path / "sweep.yaml", tmp_path / "out", workers=1)
    assert results.path == tmp_path / "out/tiny"
    assert results.summary.num_rows == 2 and "pass" in results.summary.column_names
    rate = results.pass_rate()
    assert (rate.passed, rate.runs, rate.rate) == (1, 2, 0.5)
    assert rate.interval_95 == pytest.approx((0.0945, 0.9055), abs=1e-4)  # Wilson, k = 1 of n = 2
    worst = results.worst(1)
    assert worst[0]["status"] == "diverged" and worst[0]["uncertainty.c_m_alpha"] == 5.0
    runs = list(results.runs())
    assert [r.status.value for r in runs] == results.summary.column("status").to_pylist()
    assert runs[0].scenario.uncertainty.c_m_alpha == 0.0
    again = hsavctl.open_sweep(results.path)
    assert again.summary.equals(results.summary)
    summarize = run_hsavctl("summarize", str(results.path), cwd=tmp_path)
    assert f"pass rate 50.0% (1/2), Wilson 95% CI {rate.interval_95[0]:.1%} - {rate.interval_95[1]:.1%}" in summarize.stdout
    with pytest.raises(hsavctl.RunFolderError, match="is not a sweep folder"):
        hsavctl.open_sweep(tmp_path)


def test_import_hsavctl_is_light():
    code = ("import sys, hsavctl; hsavctl.__version__; "
            "print(','.join(m for m in ('numba', 'rerun', 'pyarrow', 'dask', 'distributed', 'pandas', 'scipy') "
            "if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == ""
    assert set(hsavctl.__all__) <= set(dir(hsavctl))
    with pytest.raises(AttributeError):
        hsavctl.no_such_name  # noqa: B018


def test_every_domain_error_is_an_hsav_error():
    from hsavctl.sweep.executors import SweepError, SweepInterrupted

    for cls in (hsavctl.InputError, hsavctl.ScenarioError, hsavctl.TrimError, hsavctl.RunFolderError,
                hsavctl.MissingExtraError, SweepError, SweepInterrupted):
        assert issubclass(cls, hsavctl.HsavError), cls


def test_vehicle_loading_does_not_import_the_scenario_loader():
    code = "import sys, hsavctl.config.vehicles; print('hsavctl.config.loader' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


def _scenario_with_its_own_vehicle(folder, mass_slug: float):
    """A scenario in ``folder`` whose vehicle is the file beside it, ``heavier.yaml``."""
    vehicle = (REPO / "configs/vehicles/winged-cone.yaml").read_text()
    (folder / "heavier.yaml").write_text(vehicle.replace("mass_slug: 9375.0", f"mass_slug: {mass_slug}"))
    (folder / "own.yaml").write_text(FIG1.read_text().replace("name: fig1-altitude-step", "name: own")
                                     .replace("vehicle: winged-cone", "vehicle: heavier.yaml"))
    return folder / "own.yaml"


def test_a_model_copy_of_a_loaded_scenario_flies_its_vehicle_from_any_folder(tmp_path, monkeypatch):
    """docs/api.md: the scenario carries the vehicle it was loaded with through model_copy; the
    current folder, even one with a file of the same name, plays no part."""
    (tmp_path / "here").mkdir()
    (tmp_path / "elsewhere").mkdir()
    loaded = hsavctl.load_scenario(_scenario_with_its_own_vehicle(tmp_path / "here", 9500.0),
                                   {"simulation.duration_s": 1})
    _scenario_with_its_own_vehicle(tmp_path / "elsewhere", 9999.0)  # a decoy in the current folder
    monkeypatch.chdir(tmp_path / "elsewhere")
    copy = loaded.model_copy(update={"name": "copied"})
    assert hsavctl.vehicle_of(copy).mass_slug == 9500.0
    run = hsavctl.simulate(copy)
    assert run.vehicle.mass_slug == 9500.0 and run.scenario.name == "copied"
    folder = hsavctl.write_run(run, tmp_path / "out", recording=False)
    assert hsavctl.vehicle_of(hsavctl.open_run(folder).scenario).mass_slug == 9500.0
    # another vehicle named in the copy is looked up from the folder the scenario was loaded from
    (tmp_path / "here/lighter.yaml").write_text((tmp_path / "here/heavier.yaml").read_text()
                                                 .replace("mass_slug: 9500.0", "mass_slug: 9000.0"))
    assert hsavctl.vehicle_of(loaded.model_copy(update={"vehicle": "lighter.yaml"})).mass_slug == 9000.0
    # a scenario validated without loading looks its vehicle up from the current folder
    plain = hsavctl.Scenario.model_validate(loaded.model_dump())
    assert plain == loaded and hsavctl.vehicle_of(plain).mass_slug == 9999.0


def test_simulate_raises_by_default_and_records_on_request(monkeypatch):
    """docs/api.md, on_error: an exception inside the simulation is raised, or recorded as a failed
    run; a divergence and a step budget that runs out are results in both modes."""
    import hsavctl.sim.driver

    no_trim = hsavctl.load_scenario(FIG1, {"initial.flight_path_angle_deg": -10})
    with pytest.raises(hsavctl.TrimError, match="no trim at altitude 110000 ft"):
        hsavctl.simulate(no_trim)
    recorded = hsavctl.simulate(no_trim, on_error="record")
    assert recorded.status is hsavctl.RunStatus.FAILED and recorded.reason.startswith("TrimError: no trim at altitude")
    assert recorded.columns == {} and any("trim_failed = no trim" in line for line in recorded.log)

    diverging = hsavctl.load_scenario(FIG1, {"uncertainty.c_m_alpha": 5.0, "simulation.duration_s": 5})
    budget = hsavctl.load_scenario(FIG1, {"simulation.max_steps": 10})
    for on_error in ("raise", "record"):
        assert hsavctl.simulate(diverging, on_error=on_error).status is hsavctl.RunStatus.DIVERGED
        out_of_steps = hsavctl.simulate(budget, on_error=on_error)
        assert out_of_steps.status is hsavctl.RunStatus.FAILED and "step budget" in out_of_steps.reason

    def broken(scenario, vehicle):
        raise ZeroDivisionError("a bug in the machinery")

    monkeypatch.setattr(hsavctl.sim.driver, "simulate_scenario", broken)
    scenario = hsavctl.load_scenario(FIG1, {"simulation.duration_s": 1})
    with pytest.raises(ZeroDivisionError, match="a bug in the machinery"):
        hsavctl.simulate(scenario)
    run = hsavctl.simulate(scenario, on_error="record")
    assert run.status is hsavctl.RunStatus.FAILED and run.reason == "ZeroDivisionError: a bug in the machinery"
    assert any("ZeroDivisionError: a bug in the machinery" in line for line in run.log)
    with pytest.raises(hsavctl.InputError, match=r"^on_error: expected 'raise' or 'record', got 'ignore'$"):
        hsavctl.simulate(scenario, on_error="ignore")


def test_run_to_folder_is_hsavctl_run(tmp_path):
    """hsavctl.run_to_folder writes the folder `hsavctl run` writes, bit for bit in its time series."""
    cli = run_hsavctl("run", str(FIG1), "--out", "cli", "--no-recording", "--set", "simulation.duration_s=2",
                      cwd=tmp_path)
    assert cli.returncode == 0, cli.stderr
    run = hsavctl.run_to_folder(FIG1, tmp_path / "api", ["simulation.duration_s=2"], recording=False)
    assert run.path == tmp_path / "api/fig1-altitude-step" and run.ok
    assert sorted(p.name for p in run.path.iterdir()) == sorted(p.name for p in (tmp_path / "cli/fig1-altitude-step").iterdir())
    assert (run.path / "scenario.yaml").read_text() == (tmp_path / "cli/fig1-altitude-step/scenario.yaml").read_text()
    assert pq.read_table(run.path / "timeseries.parquet").equals(
        pq.read_table(tmp_path / "cli/fig1-altitude-step/timeseries.parquet"))
    with pytest.raises(hsavctl.TrimError, match=rf"^{FIG1}: initial: no trim at altitude"):
        hsavctl.run_to_folder(FIG1, tmp_path / "none", {"initial.flight_path_angle_deg": -10}, recording=False)
    assert not (tmp_path / "none").exists()
    (tmp_path / "mine/fig1-altitude-step").mkdir(parents=True)
    (tmp_path / "mine/fig1-altitude-step/notes.txt").write_text("mine")
    with pytest.raises(hsavctl.RunFolderError, match="is a folder that is not an hsavctl run folder"):
        hsavctl.run_to_folder(hsavctl.load_scenario(FIG1), tmp_path / "mine", recording=False)
    assert (tmp_path / "mine/fig1-altitude-step/notes.txt").read_text() == "mine"
