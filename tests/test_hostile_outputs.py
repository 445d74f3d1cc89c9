"""hsavctl attacked where it writes and reads back: tune, sweep, run and envelope folders that
hsavctl did not write (told by their content, not their names), and a tune resumed from a folder
whose base scenario, history or optimiser state was changed behind its back.

The rule: a folder hsavctl did not write is left untouched with exit 2 and one line naming it; a
resumed tune continues only the tune it started (same tune file, base scenario, vehicle and
tables); nothing read back from an output folder is executed (docs/tuning.md: the optimiser's
state is replayed from history.parquet, a data file).
"""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pyarrow as pa
import pyarrow.parquet as pq
import pytest
from hostile_support import cli

from hsavctl.errors import RunFolderError
from test_hostile import ENVELOPE, REPO, WINGED_CONE, assert_input_error, snapshot, write_scenario, write_sweep

FIG1 = REPO / "scenarios" / "fig1-altitude-step.yaml"

TUNE = """\
name: tiny
base: base.yaml
overrides: [simulation.duration_s=0.3, outputs.recording=false]
parameters:
  controller.altitude.k1: {low: 2, high: 50, log: true}
vehicles:
  per_generation: 1
  seed: 5
  parameters:
    uncertainty.mass: {uniform: [-0.05, 0.05]}
objective:
  metrics:
    altitude_tracking_rms_ft: 1.0
optimizer: {population: 2, generations: 1, sigma0: 0.2, seed: 3}
validation: {vehicles: 0}
"""


def write_tune(folder: Path) -> Path:
    shutil.copy(WINGED_CONE, folder / "veh.yaml")
    (folder / "base.yaml").write_text(FIG1.read_text().replace("vehicle: winged-cone", "vehicle: veh.yaml"))
    (folder / "tune.yaml").write_text(TUNE)
    return folder / "tune.yaml"


def user_parquet(path: Path) -> None:
    """A Parquet file of the user's own (no hsavctl metadata)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(pa.table({"generation": [0], "candidate": [0], "cost": [1.0], "mine": [1.0]}), path)


@pytest.fixture(scope="module")
def finished_tune(tmp_path_factory) -> Path:
    """The work folder of a finished one-generation tune (read-only: tests copy it)."""
    work = tmp_path_factory.mktemp("tune")
    write_tune(work)
    res = cli("tune", "tune.yaml", "--out", "out", "--workers", "1", cwd=work, timeout=120)
    assert res.returncode in (0, 1), res.stderr
    assert (work / "out" / "tiny" / "tune.json").is_file()
    return work


def refused_untouched(work: Path, args: tuple[str, ...], *names: str) -> None:
    """``hsavctl ARGS`` in ``work`` exits 2 with one line naming ``names``, and ``work/out`` is as it was."""
    before = snapshot(work / "out")
    assert_input_error(cli(*args, cwd=work), *names)
    assert snapshot(work / "out") == before


def copy_tune(finished_tune: Path, tmp_path: Path) -> Path:
    work = tmp_path / "w"
    shutil.copytree(finished_tune, work)
    return work


# ---------------------------------------------------------------- folders hsavctl did not write


def test_tune_refuses_a_folder_of_a_tunes_file_names_it_did_not_write(tmp_path):
    write_tune(tmp_path)
    mine = tmp_path / "out" / "tiny"
    (mine / "report").mkdir(parents=True)
    (mine / "best.yaml").write_text("my: best\n")
    (mine / "tune.json").write_text('{"mine": true}\n')
    (mine / "report" / "cost.png").write_bytes(b"\x89PNG mine")
    (mine / "notes.txt").write_text("notes\n")
    user_parquet(mine / "history.parquet")
    user_parquet(mine / "generations" / "g0000" / "summary.parquet")
    (mine / "generations" / "g0000" / "manifest.json").write_text('{"name": "mine"}\n')
    refused_untouched(tmp_path, ("tune", "tune.yaml", "--out", "out", "--workers", "1"),
                      str(Path("out") / "tiny"), "not an hsavctl tune folder")


def test_sweep_refuses_a_folder_of_a_sweeps_file_names_it_did_not_write(tmp_path):
    write_sweep(tmp_path, "mini")
    mine = tmp_path / "out" / "mini"
    user_parquet(mine / "summary.parquet")
    (mine / "manifest.json").write_text('{"name": "mine"}\n')
    refused_untouched(tmp_path, ("sweep", "mini.yaml", "--out", "out", "--workers", "1"),
                      str(Path("out") / "mini"), "not an hsavctl sweep folder")


def test_a_folder_left_by_a_kill_while_its_marker_was_written_is_claimed_again(tmp_path):
    """SIGKILL inside the marker's atomic write leaves only its temporary sibling: still hsavctl's."""
    from hsavctl.io.ownership import MARKER, claim, marker_kind

    folder = tmp_path / "sweep"
    folder.mkdir()
    (folder / f"{MARKER}.tmp-12345").write_text('{"written_by": "hsav')
    claim(folder, "sweep", "demo")
    assert marker_kind(folder) == "sweep" and sorted(p.name for p in folder.iterdir()) == [MARKER]
    # a user's file beside it is still refused, untouched
    other = tmp_path / "mine"
    other.mkdir()
    (other / f"{MARKER}.tmp-1").write_text("x")
    (other / "notes.txt").write_text("mine")
    with pytest.raises(RunFolderError):
        claim(other, "sweep", "demo")
    assert sorted(p.name for p in other.iterdir()) == [f"{MARKER}.tmp-1", "notes.txt"]


def test_run_refuses_a_folder_of_a_runs_file_names_it_did_not_write(tmp_path):
    write_scenario(tmp_path, "fig1-altitude-step")
    mine = tmp_path / "out" / "fig1-altitude-step"
    mine.mkdir(parents=True)
    (mine / "summary.json").write_text('{"my": "own summary"}\n')
    user_parquet(mine / "timeseries.parquet")
    refused_untouched(tmp_path, ("run", "fig1-altitude-step.yaml", "--out", "out"),
                      "fig1-altitude-step", "not an hsavctl run folder")


def test_envelope_refuses_a_users_envelope_parquet(tmp_path):
    (tmp_path / "env.yaml").write_text(ENVELOPE.format(name="precious"))
    user_parquet(tmp_path / "out" / "precious" / "envelope.parquet")
    refused_untouched(tmp_path, ("envelope", "env.yaml", "--out", "out"), "precious", "not an hsavctl envelope folder")


# ---------------------------------------------------------------- resuming a tune


def test_resume_refuses_an_edited_base_scenario(tmp_path, finished_tune):
    work = copy_tune(finished_tune, tmp_path)
    base = work / "base.yaml"
    base.write_text(base.read_text().replace("step_ft: 2000", "step_ft: 500"))
    refused_untouched(work, ("tune", "tune.yaml", "--out", "out", "--workers", "1", "--resume"),
                      "base.yaml", "the base scenario differs", "resolved-base.yaml")


def test_resume_refuses_an_edited_vehicle(tmp_path, finished_tune):
    work = copy_tune(finished_tune, tmp_path)
    veh = work / "veh.yaml"
    veh.write_text(veh.read_text().replace("mass_slug: 9375.0", "mass_slug: 9000.0"))
    res = cli("tune", "tune.yaml", "--out", "out", "--workers", "1", "--resume", cwd=work)
    assert_input_error(res, "the base scenario's vehicle differs", "resolved-vehicle.yaml")


def test_resume_executes_nothing_planted_in_the_folder(tmp_path, finished_tune):
    work = copy_tune(finished_tune, tmp_path)
    planted = work / "planted-ran"
    code = (f"import os\nclass P:\n    def __reduce__(self):\n        return (os.system, ('touch {planted}',))\n")
    namespace: dict = {}
    exec(code, namespace)  # noqa: S102 -- the attacker's pickle, built here
    import pickle

    state = work / "out" / "tiny" / "state"
    state.mkdir(exist_ok=True)
    for name in ("g0000.pkl", "g0001.pkl", "g0002.pkl"):
        (state / name).write_bytes(pickle.dumps(namespace["P"]()))
    history = pq.read_table(work / "out" / "tiny" / "history.parquet")
    res = cli("tune", "tune.yaml", "--out", "out", "--workers", "1", "--resume", cwd=work)
    assert res.returncode in (0, 1) and "Traceback" not in res.stderr, res.stderr
    assert not planted.exists()
    assert pq.read_table(work / "out" / "tiny" / "history.parquet").equals(history)


@pytest.mark.parametrize("damage", ["truncated", "text", "a sweep's summary"])
def test_resume_with_a_damaged_history_names_it_and_removes_nothing(tmp_path, finished_tune, damage):
    work = copy_tune(finished_tune, tmp_path)
    tune_dir = work / "out" / "tiny"
    history = tune_dir / "history.parquet"
    if damage == "truncated":
        history.write_bytes(history.read_bytes()[:200])
    elif damage == "text":
        history.write_text("generation,candidate,cost\n0,0,1\n")
    else:
        shutil.copy(tune_dir / "generations" / "g0000" / "summary.parquet", history)
    refused_untouched(work, ("tune", "tune.yaml", "--out", "out", "--workers", "1", "--resume"),
                      str(Path("out") / "tiny" / "history.parquet"))
    assert json.loads((tune_dir / "tune.json").read_text())["name"] == "tiny"


def test_two_tunes_into_one_folder_say_tune(tmp_path, finished_tune):
    import fcntl

    work = copy_tune(finished_tune, tmp_path)
    with open(work / "out" / "tiny" / ".lock", "a+") as fh:
        fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        res = cli("tune", "tune.yaml", "--out", "out", "--workers", "1", "--resume", cwd=work)
    err = assert_input_error(res, "in use by another hsavctl tune")
    assert "sweep" not in err
