"""No import circle in hsavctl/, and each executor module imports on its own, first, in a fresh
interpreter (hsavctl/sweep/dask_executor.py imports hsavctl/sweep/executors.py, not back).

The walk reads every module's imports with ``ast``: those at the top level and those inside
functions alike (a function-level import is a circle too, only a later one), and literal
``importlib.import_module("hsavctl....")`` calls. Imports under ``if TYPE_CHECKING:`` never run
and are left out, as is the package's lazy re-export of its public names (``hsavctl/__init__.py``
``_EXPORTS``, read by its ``__getattr__``)."""

from __future__ import annotations

import ast
import subprocess
import sys

import pytest

from conftest import REPO

PACKAGE = REPO / "hsavctl"


def _module_name(path) -> str:
    parts = path.relative_to(REPO).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imported(tree: ast.Module, module: str, is_package: bool, modules: set[str]) -> set[str]:
    """The hsavctl modules ``module`` imports (``from a import b``: a.b when it is a module, else a)."""
    found: set[str] = set()

    def add(name: str) -> None:
        while name and name not in modules:  # hsavctl.x.name_in_x -> hsavctl.x
            name = name.rpartition(".")[0]
        if name and name != module:
            found.add(name)

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _is_type_checking(node.test):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            for alias in node.names:
                add(alias.name)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                package = module if is_package else module.rpartition(".")[0]
                for _ in range(node.level - 1):
                    package = package.rpartition(".")[0]
                base = f"{package}.{base}" if base else package
            for alias in node.names:
                add(f"{base}.{alias.name}")
        elif (isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
              and node.func.attr == "import_module" and node.args
              and isinstance(node.args[0], ast.Constant) and isinstance(node.args[0].value, str)):
            add(node.args[0].value)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(tree)
    return found


def import_graph() -> dict[str, set[str]]:
    paths = {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}
    modules = set(paths)
    return {name: _imported(ast.parse(path.read_text(), str(path)), name, path.name == "__init__.py", modules)
            for name, path in paths.items()}


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """One circle (``[a, b, ..., a]``) through each strongly connected component of ``graph``."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    components: list[set[str]] = []

    def connect(v: str) -> None:  # Tarjan's algorithm
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                connect(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = set()
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.add(w)
                if w == v:
                    break
            if len(component) > 1:
                components.append(component)

    sys.setrecursionlimit(max(sys.getrecursionlimit(), 10_000))
    for v in sorted(graph):
        if v not in index:
            connect(v)
    found = []
    for component in components:  # the shortest way from its first module back to it
        start = min(component)
        came_from: dict[str, str] = {}
        queue = [start]
        while start not in came_from:
            v = queue.pop(0)
            for w in sorted(graph[v] & component):
                if w not in came_from:
                    came_from[w] = v
                    queue.append(w)
        path = [start]
        while path[-1] != start or len(path) == 1:
            path.append(came_from[path[-1]])
        found.append(path[::-1])
    return found


def test_the_walk_finds_a_circle_and_reads_each_kind_of_import():
    graph = {"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}
    assert circles(graph) == [["a", "b", "c", "a"]]
    modules = {"hsavctl", "hsavctl.x", "hsavctl.x.y", "hsavctl.z"}
    tree = ast.parse("from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    import hsavctl.z\n"
                     "def f():\n    from . import y\n    import importlib; importlib.import_module('hsavctl.z')\n"
                     "from hsavctl import __version__\n")
    assert _imported(tree, "hsavctl.x", True, modules) == {"hsavctl.x.y", "hsavctl.z", "hsavctl"}


def test_no_import_circle_in_hsavctl():
    found = circles(import_graph())
    assert not found, "import circles:\n" + "\n".join(" -> ".join(c) for c in found)


@pytest.mark.parametrize("module", ["hsavctl.sweep.dask_executor", "hsavctl.sweep.executors"])
def test_the_module_imports_first_on_its_own(module):
    proc = subprocess.run([sys.executable, "-c", f"import {module}"], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stderr[-2000:]
