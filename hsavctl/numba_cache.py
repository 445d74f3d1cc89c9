"""Where numba caches hsavctl's compiled code: a folder named after a hash of every source file
that numba compiles, and of the modules whose constants it compiles in.

numba caches each compiled function beside its own source file and invalidates it only when
that file changes, not when a function it calls (in another module) does. The compiled core
spans several modules, so the cache lives in a folder named after a hash of all of them: any
change to any compiled source starts a fresh cache. The files are found, not listed: every
module of the package that imports numba (or hsavctl/jit.py) is hashed, with the package's modules that those
import at their top level (transitively: the declaration tables behind the layout constants,
hsavctl/declarations.py), so a new compiled module is covered without an edit here. Imports nothing but the standard library (it runs before numba loads).
"""

from __future__ import annotations

import hashlib
import os
import re
from pathlib import Path
from types import FunctionType

PACKAGE = Path(__file__).parent

def cache_root() -> str:
    """hsavctl's cache folder: $HSAVCTL_CACHE_DIR, else $XDG_CACHE_HOME/hsavctl, else ~/.cache/hsavctl."""
    if os.environ.get("HSAVCTL_CACHE_DIR"):
        return os.environ["HSAVCTL_CACHE_DIR"]
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return os.path.join(base, "hsavctl")


def compiled_sources() -> list[Path]:
    """The package's modules that import numba, and the package's modules that they import at
    their top level, transitively (the layouts and declarations whose constants numba compiles
    in, the tableaux, the records), in a stable order."""
    texts = {}  # path relative to the package, as a string -> source
    for path in PACKAGE.rglob("*.py"):
        try:
            texts[path.relative_to(PACKAGE).as_posix()] = path.read_text(encoding="utf-8")
        except OSError:
            continue
    compiled = [rel for rel, text in texts.items() if any(s in text for s in _COMPILES)]
    found, todo = set(compiled), list(compiled)
    while todo:
        for dep in _imported(texts[todo.pop()], texts):
            if dep not in found:
                found.add(dep)
                todo.append(dep)
    return [PACKAGE / rel for rel in sorted(found)]


_COMPILES = ("import numba", "from numba", "from hsavctl.jit import")  # a module that compiles
_FROM = re.compile(r"^from hsavctl((?:\.\w+)*) import (\([^)]*\)|[^\n]*)", re.M)
_IMPORT = re.compile(r"^import hsavctl((?:\.\w+)+)", re.M)


def _imported(text: str, files) -> list[str]:
    """The package's modules (of ``files``) that the source ``text`` imports at its top level."""
    names = _IMPORT.findall(text)
    for module, items in _FROM.findall(text):
        names.append(module)
        items = re.sub(r"#[^\n]*", "", items).strip("()")
        names += [f"{module}.{item.split()[0]}" for item in items.split(",") if item.strip()]  # submodules
    out = []
    for name in names:
        base = name.strip(".").replace(".", "/")
        out += [rel for rel in (base + ".py", base + "/__init__.py") if base and rel in files]
    return out


def numba_cache_dir(version: str) -> str:
    """The cache folder for this version and these compiled sources."""
    h = hashlib.sha256(version.encode())
    for path in compiled_sources():
        h.update(path.relative_to(PACKAGE).as_posix().encode())
        h.update(path.read_bytes())
    return os.path.join(cache_root(), "numba", h.hexdigest()[:16])


def set_numba_cache_dir(version: str) -> None:
    """Point numba at :func:`numba_cache_dir` unless NUMBA_CACHE_DIR is set; before numba is imported."""
    if "NUMBA_CACHE_DIR" not in os.environ:
        os.environ["NUMBA_CACHE_DIR"] = numba_cache_dir(version)


def specialise(fn: FunctionType, suffix: str, **names) -> FunctionType:
    """A copy of the plain Python function ``fn`` whose global ``names`` are the values given, named
    ``<qualname>_<suffix>``, for numba to compile: numba freezes a global at compile time, so a
    callee bound this way is a direct call (or inlined), chosen in Python. Each copy compiles, and
    is cached, on its own (numba's cache index is named after the qualified name); its closure and
    defaults are ``fn``'s."""
    glb = dict(fn.__globals__)
    glb.update(names)
    new = FunctionType(fn.__code__, glb, fn.__name__, fn.__defaults__, fn.__closure__)
    new.__qualname__ = f"{fn.__qualname__}_{suffix}"
    new.__module__ = fn.__module__
    new.__doc__ = fn.__doc__
    new.__annotations__ = dict(getattr(fn, "__annotations__", {}))
    return new
