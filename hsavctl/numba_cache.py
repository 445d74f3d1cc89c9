"""Where numba caches hsavctl's compiled code: a folder named after a hash of every source file
that numba compiles, and of the modules whose constants it compiles in.

numba caches each compiled function beside its own source file and invalidates it only when
that file changes, not when a function it calls (in another module) does. The compiled core
spans several modules, so the cache lives in a folder named after a hash of all of them: any
change to any compiled source starts a fresh cache. The files are found, not listed: every
module of the package that imports numba (or hsavctl/jit.py) is hashed, with the package's modules
that those import at their top level (transitively: the declaration tables behind the layout
constants, hsavctl/declarations.py), so a new compiled module is covered without an edit here.
Imports nothing but the standard library (it runs before numba loads).
"""

from __future__ import annotations

import hashlib
import os
import re
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from types import FunctionType
from typing import Any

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


def _versions_key() -> str:
    """``numba-<v>-llvmlite-<v>``: the compiler whose code the cache holds (read from the installed
    distributions' metadata, without importing numba)."""
    from importlib import metadata

    parts = []
    for name in ("numba", "llvmlite"):
        try:
            parts.append(f"{name}-{metadata.version(name)}")
        except metadata.PackageNotFoundError:
            parts.append(f"{name}-none")
    return "-".join(parts)


def numba_cache_dir(version: str) -> str:
    """The cache folder for this version, this numba and llvmlite, and these compiled sources:
    ``<cache root>/numba/numba-<v>-llvmlite-<v>/<hash>``."""
    root = os.path.join(cache_root(), "numba", _versions_key())
    return os.path.join(root, _sources_digest(version, root))


def _sources_digest(version: str, root: str) -> str:
    """The hash of :func:`compiled_sources` (names and contents) and ``version``. Reading and
    scanning every module costs most of ``import hsavctl``; the hash is kept in ``root`` with the
    size and modification time (ns) of each of the package's modules, and computed again when any
    of them differs (a module edited, added or removed), as numba checks its own entries."""
    import json

    stats = {}
    for path in PACKAGE.rglob("*.py"):
        try:
            st = path.stat()
        except OSError:
            continue
        stats[path.relative_to(PACKAGE).as_posix()] = [st.st_size, st.st_mtime_ns]
    memo = os.path.join(root, f"sources-{hashlib.sha256(f'{PACKAGE}|{version}'.encode()).hexdigest()[:16]}.json")
    try:
        with open(memo, encoding="utf-8") as fh:
            known = json.load(fh)
        if known.get("stats") == stats and isinstance(known.get("digest"), str):
            return known["digest"]
    except (OSError, ValueError, AttributeError):
        pass
    h = hashlib.sha256(version.encode())
    for path in compiled_sources():
        h.update(path.relative_to(PACKAGE).as_posix().encode())
        h.update(path.read_bytes())
    digest = h.hexdigest()[:16]
    try:
        os.makedirs(root, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=root, prefix=".sources-")
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            json.dump({"stats": stats, "digest": digest}, fh)
        os.replace(tmp, memo)
    except OSError:  # an unusable cache root: set_numba_cache_dir says so
        pass
    return digest


MIN_FREE_BYTES = 16 * 2**20
"""Free space a cache folder needs: a first run writes about 1 MB of compiled code, each new
controller or integrator variant as much again."""


def unusable_reason(folder: str) -> str | None:
    """Why numba could not keep its cache in ``folder`` (None when it can): it cannot be created
    (a file on its path, no permission), nothing can be written in it, or its filesystem is full."""
    try:
        os.makedirs(folder, exist_ok=True)
        fd, probe = tempfile.mkstemp(dir=folder, prefix=".probe-")
        os.close(fd)
        os.unlink(probe)
        st = os.statvfs(folder)
    except OSError as exc:
        return exc.strerror or str(exc)
    if st.f_bavail * st.f_frsize < MIN_FREE_BYTES:
        return f"its filesystem has less than {MIN_FREE_BYTES // 2**20} MiB free"
    return None


def _temporary_cache() -> str:
    """A fresh private folder for this process (and its workers), removed when it exits."""
    import atexit
    import shutil

    folder = tempfile.mkdtemp(prefix="hsavctl-numba-")
    atexit.register(shutil.rmtree, folder, True)
    return folder


def _say(message: str) -> None:
    print(f"hsavctl: {message}", file=sys.stderr, flush=True)


def set_numba_cache_dir(version: str) -> None:
    """Point numba at a cache folder it can write, before numba is imported.

    The folder is NUMBA_CACHE_DIR when set, else :func:`numba_cache_dir` (whose damaged entries
    are removed first: :func:`remove_damaged`). When that folder is unusable (:func:`unusable_reason`),
    numba would cache beside the package's sources, in ``__pycache__``, where an entry is keyed on
    its own file only and can outlive an edit of another compiled module; instead this process
    compiles into a temporary folder removed at exit (no cache kept), and says so once on stderr.
    Worker processes inherit NUMBA_CACHE_DIR, so they use the same folder and say nothing."""
    folder = os.environ.get("NUMBA_CACHE_DIR") or numba_cache_dir(version)
    why = unusable_reason(folder)
    if why is None:
        if "NUMBA_CACHE_DIR" not in os.environ:
            removed = remove_damaged(folder)
            if removed:
                _say(f"warning: removed {len(removed)} damaged compile-cache file(s) from {folder} "
                     f"({', '.join(removed[:3])}{', ...' if len(removed) > 3 else ''}); they are compiled again")
            atexit_record(folder)
        os.environ["NUMBA_CACHE_DIR"] = folder
        return
    source = "NUMBA_CACHE_DIR" if "NUMBA_CACHE_DIR" in os.environ else (
        "HSAVCTL_CACHE_DIR" if os.environ.get("HSAVCTL_CACHE_DIR") else "the cache folder")
    try:
        os.environ["NUMBA_CACHE_DIR"] = _temporary_cache()
    except OSError as exc:
        _say(f"warning: {source} {folder} cannot hold the compile cache ({why}), nor can a temporary "
             f"folder ({exc.strerror or exc})")
        return
    _say(f"warning: {source} {folder} cannot hold the compile cache ({why}); compiling without a cache "
         "this time (set HSAVCTL_CACHE_DIR to a writable folder to keep it)")


# ---------------------------------------------------------------- damaged entries

DIGESTS = "hsavctl-entries.json"
"""In a cache folder: ``{relative path: [size, mtime_ns, sha256]}`` of the entries found whole."""
_ENTRY_SUFFIXES = (".nbi", ".nbc")


def _pickles(data: bytes, count: int) -> bool:
    """Whether ``data`` is exactly ``count`` whole pickles, read with :mod:`pickletools` (which parses
    the opcodes and executes nothing)."""
    import io
    import pickletools

    stream = io.BytesIO(data)
    try:
        for _ in range(count):
            ops = list(pickletools.genops(stream))
            if not ops or ops[-1][0].name != "STOP":
                return False
    except Exception:  # noqa: BLE001 - pickletools raises ValueError and others on a cut or scribbled stream
        return False
    return stream.tell() == len(data)


def _entries(folder: str) -> dict[str, Path]:
    root = Path(folder)
    return {p.relative_to(root).as_posix(): p for p in root.rglob("*")
            if p.suffix in _ENTRY_SUFFIXES and p.is_file() and not p.is_symlink()}


def _read_digests(folder: str) -> dict:
    import json

    try:
        data = json.loads((Path(folder) / DIGESTS).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return data if isinstance(data, dict) else {}


def remove_damaged(folder: str) -> list[str]:
    """Remove the compile-cache entries of ``folder`` that numba could not load; return their names.

    An entry (an index ``.nbi``: two pickles, or a data file ``.nbc``: one) is damaged when its
    digest differs from the one recorded when it was last found whole (:data:`DIGESTS`), or, not
    yet recorded, when it is not whole pickles (cut short, zeroed, scribbled). numba compiles a
    removed entry again and writes it anew (an index that names a missing data file is a miss)."""
    digests, removed = _read_digests(folder), []
    for rel, path in sorted(_entries(folder).items()):
        try:
            st = path.stat()
            known = digests.get(rel)
            if isinstance(known, list) and known[:2] == [st.st_size, st.st_mtime_ns]:
                continue  # unchanged since it was found whole
            data = path.read_bytes()
            if isinstance(known, list) and len(known) == 3 and st.st_size == known[0]:
                whole = hashlib.sha256(data).hexdigest() == known[2]
            else:
                whole = _pickles(data, 2 if path.suffix == ".nbi" else 1)
            if not whole:
                path.unlink()
                removed.append(rel)
        except OSError:
            continue
    return removed


def record_whole(folder: str) -> None:
    """Record the digest of every entry of ``folder`` that is whole pickles (:func:`remove_damaged`
    checks them against it); written atomically, and only when something changed."""
    import json

    digests = _read_digests(folder)
    new = {}
    for rel, path in _entries(folder).items():
        try:
            st = path.stat()
            known = digests.get(rel)
            if isinstance(known, list) and known[:2] == [st.st_size, st.st_mtime_ns]:
                new[rel] = known
                continue
            data = path.read_bytes()
        except OSError:
            continue
        if _pickles(data, 2 if path.suffix == ".nbi" else 1):
            new[rel] = [st.st_size, st.st_mtime_ns, hashlib.sha256(data).hexdigest()]
    if new == digests:
        return
    try:
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=f".{DIGESTS}.")
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            json.dump(new, fh)
        os.replace(tmp, os.path.join(folder, DIGESTS))
    except OSError:
        pass


def atexit_record(folder: str) -> None:
    """:func:`record_whole` when this process exits (after numba wrote what it compiled)."""
    import atexit

    atexit.register(record_whole, folder)


def specialise(fn: Callable[..., Any], suffix: str, **names: Any) -> FunctionType:
    """A copy of the plain Python function ``fn`` whose global ``names`` are the values given, named
    ``<qualname>_<suffix>``, for numba to compile: numba freezes a global at compile time, so a
    callee bound this way is a direct call (or inlined), chosen in Python. Each copy compiles, and
    is cached, on its own (numba's cache index is named after the qualified name); its closure and
    defaults are ``fn``'s."""
    if not isinstance(fn, FunctionType):
        raise TypeError(f"specialise needs a plain Python function, got {type(fn).__name__}")
    glb = dict(fn.__globals__)
    glb.update(names)
    new = FunctionType(fn.__code__, glb, fn.__name__, fn.__defaults__, fn.__closure__)
    new.__qualname__ = f"{fn.__qualname__}_{suffix}"
    new.__module__ = fn.__module__
    new.__doc__ = fn.__doc__
    new.__annotations__ = dict(getattr(fn, "__annotations__", {}))
    return new
