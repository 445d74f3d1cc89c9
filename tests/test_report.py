"""``hsavctl report`` and ``hsavctl compare``: figures of real short runs, a sweep's report.md, and
bad input exiting 2 with a message (end to end through the real CLI)."""

from __future__ import annotations

import json
import shutil
import subprocess
import sys

import pytest
from conftest import REPO, run_hsavctl

pytest.importorskip("matplotlib")

DURATION = "simulation.duration_s=5"
PNG_SIGNATURE = b"\x89PNG\r\n\x1a\n"


def _run(scenario: str, out) -> object:
    proc = subprocess.run([sys.executable, "-m", "hsavctl", "run", str(REPO / "scenarios" / scenario),
                           "--set", DURATION, "--no-recording", "--quiet", "--out", str(out)],
                          cwd=REPO, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr
    return out / scenario.removesuffix(".yaml")


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Two real 5 s runs: the Fig. 1 altitude step and the Fig. 2 velocity step."""
    root = tmp_path_factory.mktemp("runs")
    return _run("fig1-altitude-step.yaml", root / "a"), _run("fig2-velocity-step.yaml", root / "b")


def _assert_png(path, *, min_width=800, min_height=500):
    import matplotlib.image as mpimg

    assert path.is_file(), path
    assert path.read_bytes()[:8] == PNG_SIGNATURE
    height, width, channels = mpimg.imread(path).shape
    assert width >= min_width and height >= min_height and channels in (3, 4)


def _invoke(*args: str):
    """The CLI in this process (faster than a subprocess once matplotlib is imported)."""
    from typer.testing import CliRunner

    from hsavctl.cli.main import app

    return CliRunner().invoke(app, list(args))


def _assert_input_error(proc, message: str):
    assert proc.returncode == 2, (proc.stdout, proc.stderr)
    assert f"error: {message}" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_report_of_a_run_writes_its_figures_into_the_run_dir(runs, tmp_path):
    run_dir = runs[0]
    proc = run_hsavctl("report", str(run_dir), cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    written = [run_dir / "figure-response.png", run_dir / "figure-internals.png", run_dir / "figure-networks.png",
               run_dir / "figure-law.png"]  # the DSC law's columns the others do not draw: z2, z3, ...
    assert proc.stdout.split() == [str(p) for p in written]
    for png in written:
        _assert_png(png, min_width=1200, min_height=1000)


def test_report_out_and_the_fig2_layout(runs, tmp_path):
    from hsavctl.report.figures import load_run, stepped_output, write_run_figures

    assert stepped_output(load_run(runs[0])) == "altitude"  # paper Fig. 1
    assert stepped_output(load_run(runs[1])) == "velocity"  # paper Fig. 2: step at t = 0
    written = write_run_figures(runs[1], tmp_path / "figs")
    assert [p.name for p in written] == ["figure-response.png", "figure-internals.png", "figure-networks.png",
                                         "figure-law.png"]
    for png in written:
        _assert_png(png)
    assert not (runs[1] / "figure-response.png").exists()


def test_compare_writes_png_and_markdown_with_both_labels(runs, tmp_path):
    proc = _invoke("compare", str(runs[0]), str(runs[1]), "--labels", "altitude step,velocity step",
                   "--out", str(tmp_path / "both.png"))
    assert proc.exit_code == 0, proc.output
    _assert_png(tmp_path / "both.png", min_width=1200, min_height=1000)
    md = (tmp_path / "both.md").read_text()
    assert "altitude step" in md and "velocity step" in md
    assert "![Overlaid responses](both.png)" in md
    assert "| altitude_final_error_ft |" in md
    # the printed table: rows metrics, one column per run
    header = proc.stdout.splitlines()[0]
    assert header.split()[0] == "metric" and "altitude step" in header and "velocity step" in header
    assert any(line.startswith("altitude_final_error_ft") for line in proc.stdout.splitlines())


def test_compare_default_out_and_labels(runs, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = _invoke("compare", str(runs[0]), str(runs[1]))
    assert result.exit_code == 0, result.output
    _assert_png(tmp_path / "compare.png")
    md = (tmp_path / "compare.md").read_text()
    assert "fig1-altitude-step" in md and "fig2-velocity-step" in md
    assert result.stdout.splitlines()[-2:] == ["compare.png", "compare.md"]


def _fake_sweep(root, run_dir, *, manifest: bool):
    """A sweep folder with two runs (copies of one real run), one passing and one failing."""
    import pyarrow as pa
    import pyarrow.parquet as pq

    sweep = root / "fake-sweep"
    for run_id in ("r1", "r2"):
        shutil.copytree(run_dir, sweep / "runs" / run_id)
    table = pa.table({
        "run_id": ["r1", "r2"], "status": ["ok", "diverged"], "reason": ["", "the angle of attack left the envelope"],
        "uncertainty.mass": [0.02, -0.08],
        "altitude_final_error_ft": [120.0, 1500.0], "elevator_max_abs_deg": [1.5, 20.0],
        "altitude_settling_time_s": [None, None],
        "pass_altitude_final_error_ft": [True, False], "pass": [True, False],
    })
    pq.write_table(table, sweep / "summary.parquet")
    if manifest:  # only some of the keys a real manifest has
        (sweep / "manifest.json").write_text(json.dumps({
            "name": "fake-sweep", "criteria": {"altitude_final_error_ft": {"max": 1000}}}))
    return sweep


def test_report_of_a_sweep_writes_envelope_histograms_and_markdown(runs, tmp_path):
    sweep = _fake_sweep(tmp_path, runs[0], manifest=True)
    proc = _invoke("report", str(sweep))
    assert proc.exit_code == 0, proc.output
    assert proc.stdout.split() == [str(sweep / n) for n in ("envelope.png", "histograms.png", "report.md")]
    _assert_png(sweep / "envelope.png")
    _assert_png(sweep / "histograms.png", min_width=400, min_height=300)
    md = (sweep / "report.md").read_text()
    # Wilson 95 % interval of 1/2: 9.5 % - 90.5 %
    assert "**Pass rate: 1/2 = 50.0 % (Wilson 95 % CI 9.5 % - 90.5 %)**" in md
    assert "![" in md and "(envelope.png)" in md and "(histograms.png)" in md
    assert "| ok | 1 |" in md and "| diverged | 1 |" in md
    assert "`altitude_final_error_ft <= 1000`: 1/2 runs" in md
    worst = md[md.index("## Worst runs"):]
    assert worst.index("[r2](runs/r2)") < worst.index("[r1](runs/r1)")  # the diverged run first
    assert "-0.08" in worst  # with its parameters


def test_sweep_report_without_manifest(runs, tmp_path):
    from hsavctl.report.sweep_report import load_sweep, write_sweep_report

    sweep = _fake_sweep(tmp_path, runs[0], manifest=False)
    data = load_sweep(sweep)
    assert data.parameters == ["uncertainty.mass"]
    assert data.criteria == {"altitude_final_error_ft": {"min": None, "max": None}}
    assert "altitude_final_error_ft" in data.metrics and "pass" not in data.metrics
    written = write_sweep_report(sweep, tmp_path / "out")
    md = written[-1].read_text()
    assert "Pass rate: 1/2" in md and "(bounds not recorded)" in md
    assert "[r1](../fake-sweep/runs/r1)" in md  # links relative to the report


def test_bad_input_exits_2_without_a_traceback(tmp_path):
    _assert_input_error(run_hsavctl("report", "nowhere", cwd=tmp_path),
                        "nowhere does not exist; pass a run directory (OUT/<name>/ of `hsavctl run`) "
                        "or a sweep folder (DIR/<sweep>/ of `hsavctl sweep`).")


@pytest.mark.parametrize("args, message", [
    (("report", "empty"), "empty is neither a run directory (no timeseries.parquet) nor a sweep folder "
                          "(no summary.parquet)."),
    (("report", "empty/file.txt"), "empty/file.txt is not a directory; pass a run directory written by `hsavctl run`."),
    (("compare", "empty", "empty"), "empty is not a run directory: it has no timeseries.parquet. "
                                    "Pass a folder written by `hsavctl run` (OUT/<name>/)."),
    (("compare", "nowhere", "empty"), "nowhere does not exist; pass a run directory written by `hsavctl run`."),
    (("compare", "empty"), "compare needs at least two run directories; for one run use `hsavctl report RUN_DIR`."),
])
def test_bad_input_exits_2_with_a_message(tmp_path, monkeypatch, args, message):
    (tmp_path / "empty").mkdir()
    (tmp_path / "empty" / "file.txt").write_text("not a run\n")
    monkeypatch.chdir(tmp_path)
    result = _invoke(*args)
    assert result.exit_code == 2, result.output
    assert result.stderr.strip() == f"error: {message}"


def test_report_names_the_sweeps_inside_a_parent_folder(runs, tmp_path, monkeypatch):
    _fake_sweep(tmp_path / "results", runs[0], manifest=True)
    monkeypatch.chdir(tmp_path)
    result = _invoke("report", "results")
    assert result.exit_code == 2
    assert "It holds sweep folder(s) fake-sweep: pass one of them." in result.stderr


def test_compare_bad_labels_and_out(runs, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    result = _invoke("compare", str(runs[0]), str(runs[1]), "--labels", "only-one")
    assert result.exit_code == 2
    assert result.stderr.startswith("error: --labels: got 1 label(s) ('only-one') for 2 runs")
    result = _invoke("compare", str(runs[0]), str(runs[1]), "--out", "x.jpg")
    assert result.exit_code == 2
    assert result.stderr.startswith("error: --out x.jpg: give a .png file")
    assert not list(tmp_path.iterdir())


def test_without_matplotlib_exits_2_with_the_install_hint(runs, monkeypatch, tmp_path):
    monkeypatch.setitem(sys.modules, "matplotlib", None)  # what an install without the extra sees
    result = _invoke("report", str(runs[0]), "--out", str(tmp_path))
    assert result.exit_code == 2
    assert result.stderr.strip() == "error: install the report extra: pip install -e '.[report]'"
    assert not list(tmp_path.iterdir())
