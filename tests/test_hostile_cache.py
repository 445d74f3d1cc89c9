"""The compile cache attacked: HSAVCTL_CACHE_DIR at a file, at a folder nothing can be written in,
on a full filesystem; damaged cache entries; two numba versions sharing one cache root.

The rule (hsavctl/numba_cache.py): numba never caches inside the package (an entry there is
keyed on its own source file only, so it can outlive an edit of another compiled module); an
unusable cache folder gives one warning and a run compiled without a cache; a damaged entry is
removed with a warning and compiled again, and the run is ok.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from test_hostile import IS_ROOT, REPO, tmpfs, write_scenario

from hsavctl import numba_cache

PACKAGE = REPO / "hsavctl"


def cache_files_in_package() -> set[Path]:
    return {p for p in PACKAGE.rglob("*") if p.suffix in (".nbi", ".nbc")}


def fresh_env(**extra: str) -> dict[str, str]:
    """This process's environment without the NUMBA_CACHE_DIR that importing hsavctl set here."""
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env.update(extra)
    return env


def choose(monkeypatch, capsys, cache_dir: str) -> tuple[str, str]:
    """``(NUMBA_CACHE_DIR, stderr)`` that :func:`set_numba_cache_dir` chooses for ``cache_dir``."""
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    monkeypatch.setenv("HSAVCTL_CACHE_DIR", cache_dir)
    capsys.readouterr()
    numba_cache.set_numba_cache_dir("0")
    return os.environ["NUMBA_CACHE_DIR"], capsys.readouterr().err


@pytest.mark.parametrize("target", ["a file", "under a file", "a folder nothing can be created in"])
def test_an_unusable_cache_dir_compiles_into_a_temporary_folder_and_says_so_once(tmp_path, monkeypatch, capsys,
                                                                                  target):
    (tmp_path / "file").write_text("not a folder")
    path = {"a file": tmp_path / "file", "under a file": tmp_path / "file" / "cache",
            "a folder nothing can be created in": Path("/proc/hsavctl-cache")}[target]
    chosen, err = choose(monkeypatch, capsys, str(path))
    assert not Path(chosen).is_relative_to(PACKAGE) and not Path(chosen).is_relative_to(path)
    assert numba_cache.unusable_reason(chosen) is None  # numba can write there
    lines = err.strip().splitlines()
    assert len(lines) == 1 and str(path) in lines[0] and "compiling without a cache" in lines[0], err
    # a worker process inherits NUMBA_CACHE_DIR: the same folder, and no second warning
    numba_cache.set_numba_cache_dir("0")
    assert os.environ["NUMBA_CACHE_DIR"] == chosen and capsys.readouterr().err == ""


@pytest.mark.skipif(not IS_ROOT, reason="mounting a small tmpfs needs root")
def test_a_full_cache_filesystem_compiles_into_a_temporary_folder(tmp_path, monkeypatch, capsys):
    with tmpfs(tmp_path / "small", "2m") as small:
        with open(small / "filler", "wb") as fh:
            fh.write(b"\0" * (2 * 2**20 - 64 * 1024))
        chosen, err = choose(monkeypatch, capsys, str(small / "cache"))
        assert not Path(chosen).is_relative_to(small)
        assert "free" in err and str(small / "cache") in err


def test_a_usable_cache_dir_is_used_silently(tmp_path, monkeypatch, capsys):
    chosen, err = choose(monkeypatch, capsys, str(tmp_path / "cache"))
    assert chosen == numba_cache.numba_cache_dir("0") and err == ""
    assert Path(chosen).is_relative_to(tmp_path / "cache")


def test_the_cache_folder_is_keyed_on_numba_and_llvmlite(tmp_path, monkeypatch):
    import llvmlite
    import numba

    monkeypatch.setenv("HSAVCTL_CACHE_DIR", str(tmp_path))
    folder = Path(numba_cache.numba_cache_dir("0"))
    assert folder.parent == tmp_path / "numba" / f"numba-{numba.__version__}-llvmlite-{llvmlite.__version__}"


def test_a_run_with_the_cache_at_a_file_writes_nothing_into_the_package(tmp_path):
    """The real entry point: one warning line, the run ok, no .nbi/.nbc in the source tree."""
    (tmp_path / "cachefile").write_text("x")
    code = ("import hsavctl, os\nfrom hsavctl.vehicle.model import plant_derivatives\n"
            "print(os.environ['NUMBA_CACHE_DIR'])")
    before = cache_files_in_package()
    res = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True, text=True, timeout=60,
                         env=fresh_env(HSAVCTL_CACHE_DIR=str(tmp_path / "cachefile")))
    assert res.returncode == 0, res.stderr
    assert res.stderr.count("cannot hold the compile cache") == 1, res.stderr
    assert not Path(res.stdout.strip()).exists()  # the temporary folder is gone at exit
    assert cache_files_in_package() == before


# ---------------------------------------------------------------- damaged entries


@pytest.fixture(scope="module")
def warm_cache(tmp_path_factory) -> Path:
    """This code's cache folder after one short run (the run compiles it if it is cold)."""
    work = tmp_path_factory.mktemp("warm")
    write_scenario(work, "demo")
    res = subprocess.run([sys.executable, "-m", "hsavctl", "run", "demo.yaml", "--out", "out"], cwd=work,
                         capture_output=True, text=True, timeout=120, env=fresh_env())
    assert res.returncode == 0, res.stderr
    import hsavctl

    return Path(numba_cache.numba_cache_dir(hsavctl.__version__))


def damaged_copy(warm_cache: Path, root: Path) -> tuple[Path, list[Path]]:
    """A copy of ``warm_cache`` under the cache root ``root``, with entries cut short, zeroed and
    scribbled; returns the copy and the damaged files."""
    copy = root / warm_cache.relative_to(warm_cache.parents[2])
    shutil.copytree(warm_cache, copy)
    cut = next(copy.glob("vehicle_*/model.plant_derivatives-*.nbc"))
    cut.write_bytes(cut.read_bytes()[:100])
    zeroed = next(copy.glob("sim_*/rhs.command_filter-*.nbi"))
    zeroed.write_bytes(b"\0" * zeroed.stat().st_size)
    scribbled = next(copy.glob("vehicle_*/model.strict_feedback_terms-*.nbc"))
    data = bytearray(scribbled.read_bytes())
    data[len(data) // 2:len(data) // 2 + 16] = b"\xff" * 16  # same size, inside the compiled code
    scribbled.write_bytes(bytes(data))
    return copy, [cut, zeroed, scribbled]


def test_damaged_entries_are_removed_and_the_rest_kept(tmp_path, warm_cache):
    copy, damaged = damaged_copy(warm_cache, tmp_path)
    whole = {p for p in copy.rglob("*.nb?")} - set(damaged)
    removed = numba_cache.remove_damaged(str(copy))
    assert sorted(removed) == sorted(p.relative_to(copy).as_posix() for p in damaged)
    assert {p for p in copy.rglob("*.nb?")} == whole


def test_a_run_with_a_damaged_cache_is_ok_and_warns(tmp_path, warm_cache):
    copy, damaged = damaged_copy(warm_cache, tmp_path / "root")
    write_scenario(tmp_path, "demo")
    for attempt in range(2):
        res = subprocess.run([sys.executable, "-m", "hsavctl", "run", "demo.yaml", "--out", "out"], cwd=tmp_path,
                             capture_output=True, text=True, timeout=120,
                             env=fresh_env(HSAVCTL_CACHE_DIR=str(tmp_path / "root")))
        assert res.returncode == 0 and "Traceback" not in res.stderr, res.stderr
        assert ("damaged compile-cache" in res.stderr) == (attempt == 0), res.stderr
    assert any(p.is_file() for p in damaged)  # what the run calls is compiled again and cached anew
    assert numba_cache.remove_damaged(str(copy)) == []
