"""Finding a controller law by the scenario's ``controller.kind``: hsavctl's own laws
(:data:`BUILTIN_LAWS`, each a law of hsavctl/law.py like any other), a law class in a file
(``./laws/pid_gamma.py:PidGamma``, relative to the scenario's folder), or an entry point of the
group ``hsavctl.laws`` of an installed package (``pid-gamma``). A law is checked when it is found
(hsavctl/law.py says what it declares); every problem is a :class:`LawError` naming the file and
line."""

from __future__ import annotations

import hashlib
import importlib.util
import inspect
import keyword
import sys
import traceback
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path

from hsavctl.declarations import SIGNALS
from hsavctl.errors import LawError
from hsavctl.law import Law, LawParameters, Signal, State

# hsavctl's own laws: kind -> "module:Class", loaded and checked as an entry point is (in messages' order).
BUILTIN_LAWS = {
    "dsc-nn": "hsavctl.control.dsc_nn:DscNn",
    "dsc-nn-cf": "hsavctl.control.dsc_nn_cf:DscNnCf",
    "dsc-nominal": "hsavctl.control.dsc_nominal:DscNominal",
    "linear": "hsavctl.control.linear_law:Linear",
    "backstepping": "hsavctl.control.backstepping:Backstepping",
    "open-loop": "hsavctl.control.open_loop:OpenLoop",
}
BUILTIN_KINDS = tuple(BUILTIN_LAWS)
ENTRY_POINT_GROUP = "hsavctl.laws"
_COLUMNS = frozenset(sg.column for sg in SIGNALS if sg.column)
CONTROL_ARGS = ("t", "x", "ref", "trim", "k", "z", "dz", "out", "model")


@dataclass(frozen=True)
class FoundLaw:
    """A law found by its kind: the class, the kind as results record it (a file's absolute path
    and class name, or the entry point's name), its source file and the digest of that source
    (what the compile cache of its code is keyed on)."""

    cls: type[Law]
    kind: str
    source: Path | None
    digest: str

    @property
    def builtin(self) -> bool:
        """Whether it is one of hsavctl's own laws (:data:`BUILTIN_LAWS`)."""
        return self.kind in BUILTIN_LAWS


def is_file_kind(kind: str) -> bool:
    """Whether ``kind`` names a law in a file (``<path>.py:<Class>``)."""
    path, sep, _ = kind.rpartition(":")
    return bool(sep) and path.endswith(".py")


_FOUND: dict[str, tuple[tuple[int, int], FoundLaw]] = {}  # absolute kind -> (file's size and mtime, law)


def find_law(kind: str, base_dir: Path | str | None = None) -> FoundLaw:
    """The law that ``kind`` names: one of hsavctl's (:data:`BUILTIN_LAWS`), a file's or an entry
    point's. A file's path is taken relative to ``base_dir`` (the current directory when None); a
    file is loaded again when it changed since it was last loaded."""
    if kind in BUILTIN_LAWS:
        return _loaded_law(kind, BUILTIN_LAWS[kind])
    if is_file_kind(kind):
        return _file_law(kind, Path(base_dir) if base_dir is not None else Path.cwd())
    return _entry_point_law(kind)


def _file_law(kind: str, base_dir: Path) -> FoundLaw:
    text, _, cls_name = kind.rpartition(":")
    path = (base_dir / text).resolve() if not Path(text).is_absolute() else Path(text)
    canonical = f"{path}:{cls_name}"
    try:
        st = path.stat()
        source = path.read_bytes()
    except OSError as exc:
        raise LawError(f"{path}: controller law file not found ({exc.strerror or exc})") from None
    stamp = (st.st_size, st.st_mtime_ns)
    known = _FOUND.get(canonical)
    if known is not None and known[0] == stamp:
        return known[1]
    digest = hashlib.sha256(source).hexdigest()[:16]
    module = _load_module(path, digest, source)
    cls = getattr(module, cls_name, None)
    if cls is None:
        found = sorted(n for n, v in vars(module).items()
                       if isinstance(v, type) and issubclass(v, Law) and v is not Law)
        raise LawError(f"{path}: no class {cls_name} in the file"
                       + (f" (its laws: {', '.join(found)})" if found else ""))
    law = FoundLaw(check_law(cls, canonical), canonical, path, digest)
    _FOUND[canonical] = (stamp, law)
    return law


def _load_module(path: Path, digest: str, source: bytes):
    """The file ``path`` as a module of its own, named after the file and its digest (an edited file
    is a new module, and the compile cache keeps both apart), executed from ``source``, the bytes
    the digest is of: not from a ``__pycache__`` entry, which Python takes as current while the
    file's size and modification second are unchanged, and which is not written."""
    name = f"hsavctl_law_{_identifier(path.stem)}_{digest}"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, path)
    if spec is None or spec.loader is None:
        raise LawError(f"{path}: not a Python file that can be imported")
    module = importlib.util.module_from_spec(spec)
    sys.modules[name] = module
    try:
        exec(compile(source, str(path), "exec", dont_inherit=True), module.__dict__)
    except SyntaxError as exc:
        del sys.modules[name]
        raise LawError(f"{exc.filename}:{exc.lineno}: {exc.msg}") from None
    except Exception as exc:  # noqa: BLE001 - the law's own code failed on import: say where, in its file
        del sys.modules[name]
        raise LawError(f"{where_in(exc, path)}: importing the law failed: {type(exc).__name__}: {exc}") from None
    return module


def where_in(exc: BaseException, path: Path) -> str:
    """``file:line`` of the deepest frame of ``exc``'s traceback in ``path`` (else the deepest frame)."""
    frames = traceback.extract_tb(exc.__traceback__)
    mine = [f for f in frames if Path(f.filename) == path] or frames
    return f"{mine[-1].filename}:{mine[-1].lineno}" if mine else str(path)


def _identifier(text: str) -> str:
    return "".join(ch if ch.isalnum() else "_" for ch in text)


def installed_laws() -> list[metadata.EntryPoint]:
    """The entry points of the group ``hsavctl.laws`` of the installed packages."""
    return list(metadata.entry_points(group=ENTRY_POINT_GROUP))


def _entry_point_law(kind: str) -> FoundLaw:
    if kind in _LOADED:  # the installed packages' metadata is read once per law and process
        return _LOADED[kind]
    points = [ep for ep in installed_laws() if ep.name == kind]
    if not points:
        known = sorted({ep.name for ep in installed_laws()} - set(BUILTIN_KINDS))  # hsavctl's own come first
        raise LawError(f"unknown controller kind {kind!r}; expected one of "
                       + ", ".join(repr(k) for k in (*BUILTIN_KINDS, *known))
                       + f", a law installed under the entry-point group {ENTRY_POINT_GROUP}, "
                         "or a law in a file (<path>.py:<Class>)")
    return _loaded_law(kind, points[0].value)


_LOADED: dict[str, FoundLaw] = {}


def _loaded_law(kind: str, value: str) -> FoundLaw:
    """The law of an entry point's value ``module:Class`` (an installed package's, or hsavctl's own)."""
    if kind in _LOADED:
        return _LOADED[kind]
    try:
        cls = metadata.EntryPoint(kind, value, ENTRY_POINT_GROUP).load()
    except Exception as exc:  # noqa: BLE001 - an installed package's import may raise anything
        raise LawError(f"entry point {kind} = {value}: loading it failed: {type(exc).__name__}: {exc}") from None
    source = Path(inspect.getsourcefile(cls) or "")
    digest = hashlib.sha256(source.read_bytes()).hexdigest()[:16] if source.is_file() else "0" * 16
    _LOADED[kind] = FoundLaw(check_law(cls, kind), kind, source if source.is_file() else None, digest)
    return _LOADED[kind]


def _line(obj) -> str:
    """``file:line`` of a class or function."""
    try:
        return f"{inspect.getsourcefile(obj)}:{inspect.getsourcelines(obj)[1]}"
    except (OSError, TypeError):
        return getattr(obj, "__qualname__", repr(obj))


def control_function(cls: type[Law]):
    """The plain Python function of a law's ``control`` (a staticmethod, possibly a numba
    dispatcher already: its Python function), found along the class's bases."""
    fn = inspect.getattr_static(cls, "control")
    fn = fn.__func__ if isinstance(fn, staticmethod) else fn
    return getattr(fn, "py_func", fn)


def check_law(cls, kind: str) -> type[Law]:
    """``cls`` when it is a usable law (hsavctl/law.py), else a LawError naming what is wrong."""
    if not (isinstance(cls, type) and issubclass(cls, Law)):
        raise LawError(f"{kind}: {getattr(cls, '__qualname__', cls)!s} is not a subclass of hsavctl.law.Law")
    at = _line(cls)
    params = cls.Parameters
    if not (isinstance(params, type) and issubclass(params, LawParameters)):
        raise LawError(f"{at}: {cls.__name__}.Parameters must be a subclass of hsavctl.law.LawParameters")
    for what, items, kind_of in (("states", cls.states, State), ("signals", cls.signals, Signal)):
        if not isinstance(items, tuple) or not all(isinstance(i, kind_of) for i in items):
            raise LawError(f"{at}: {cls.__name__}.{what} must be a tuple of hsavctl.law.{kind_of.__name__}")
    names = [i.name for i in cls.states] + [i.name for i in cls.signals]
    bad = [n for n in names if not n.isidentifier() or keyword.iskeyword(n) or n != n.lower()]
    if bad:
        raise LawError(f"{at}: {cls.__name__}: state and signal names are lower-case identifiers with their unit, "
                       f"like gamma_error_rad; not {', '.join(map(repr, bad))}")
    taken = sorted({n for n in names if n in _COLUMNS or names.count(n) > 1})
    if taken:
        raise LawError(f"{at}: {cls.__name__}: the names {', '.join(taken)} are used twice or are hsavctl's own "
                       "columns; give each state and signal a name of its own")
    for s in cls.states:
        if not s.typical > 0:
            raise LawError(f"{at}: {cls.__name__}: state {s.name}: typical must be > 0, got {s.typical}")
    fn = control_function(cls)
    if fn is Law.control:
        raise LawError(f"{at}: {cls.__name__} declares no control(t, x, ref, trim, k, z, dz, out, model)")
    try:
        args = tuple(inspect.signature(fn).parameters)
    except (TypeError, ValueError):
        args = ()
    if len(args) != len(CONTROL_ARGS) or not inspect.isfunction(fn):
        raise LawError(f"{_line(fn)}: {cls.__name__}.control must be a @staticmethod taking "
                       f"({', '.join(CONTROL_ARGS)}); it takes ({', '.join(args)})")
    return cls
