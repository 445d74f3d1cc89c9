"""The numba cache folder's name covers every compiled module, found without a hand-kept list."""

from __future__ import annotations

import ast
from pathlib import Path

from hsavctl import numba_cache


def _uses_njit(path: Path) -> bool:
    """numba's decorators, or hsavctl's one compile policy (hsavctl/jit.py)."""
    tree = ast.parse(path.read_text())
    return any(isinstance(n, ast.Name) and n.id in ("njit", "jit", "intrinsic", "overload") for n in ast.walk(tree)) \
        or any(isinstance(n, ast.ImportFrom) and n.module == "hsavctl.jit" for n in ast.walk(tree))


def test_every_module_with_compiled_code_is_hashed():
    compiled = {p for p in numba_cache.PACKAGE.rglob("*.py") if _uses_njit(p)}
    assert {numba_cache.PACKAGE / "sim" / "rhs.py", numba_cache.PACKAGE / "sim" / "integrators.py",
            numba_cache.PACKAGE / "control" / "dsc_nn.py"} <= compiled
    assert compiled <= set(numba_cache.compiled_sources())
    # control/laws.py compiles nothing, but which law the right-hand side binds comes from it
    # (sim/rhs.py imports it): it is hashed too.
    assert numba_cache.PACKAGE / "control" / "laws.py" in set(numba_cache.compiled_sources())


def test_a_change_to_any_compiled_module_changes_the_folder(tmp_path, monkeypatch):
    (tmp_path / "a.py").write_text("from numba import njit\n")
    (tmp_path / "b.py").write_text("x = 1\n")
    monkeypatch.setattr(numba_cache, "PACKAGE", tmp_path)
    monkeypatch.setenv("HSAVCTL_CACHE_DIR", str(tmp_path / "cache"))
    first = numba_cache.numba_cache_dir("0")
    (tmp_path / "b.py").write_text("x = 2\n")  # not compiled: same folder
    assert numba_cache.numba_cache_dir("0") == first
    (tmp_path / "c.py").write_text("import numba\n")  # a new compiled module: new folder
    second = numba_cache.numba_cache_dir("0")
    assert second != first
    (tmp_path / "a.py").write_text("from numba import njit  # edited\n")
    assert numba_cache.numba_cache_dir("0") not in (first, second)
    assert numba_cache.numba_cache_dir("1") != numba_cache.numba_cache_dir("0")
    assert first.startswith(str(tmp_path / "cache" / "numba"))


def test_the_sources_hash_is_kept_and_computed_again_when_a_module_changes(tmp_path, monkeypatch):
    """The hash of the compiled sources is read back while every module's size and mtime are those
    it was computed from, and computed afresh after an edit."""
    from hsavctl import numba_cache as NC

    pkg = tmp_path / "pkg"
    pkg.mkdir()
    (pkg / "core.py").write_text("from numba import njit\nfrom hsavctl.table import T\n")
    (pkg / "table.py").write_text("T = 1\n")
    monkeypatch.setattr(NC, "PACKAGE", pkg)
    monkeypatch.setenv("HSAVCTL_CACHE_DIR", str(tmp_path / "cache"))
    first = NC.numba_cache_dir("0.1")
    calls = []
    real = NC.compiled_sources
    monkeypatch.setattr(NC, "compiled_sources", lambda: calls.append(1) or real())
    assert NC.numba_cache_dir("0.1") == first and calls == []  # read back: nothing re-read
    (pkg / "table.py").write_text("T = 22\n")  # a constant numba compiles in
    second = NC.numba_cache_dir("0.1")
    assert second != first and calls == [1]
    (pkg / "table.py").write_text("T = 1\n")
    assert NC.numba_cache_dir("0.1") == first and calls == [1, 1]  # the same sources: the same folder
