"""What a sweep, a tune and a falsification process share: one process per output folder (an
advisory lock), a UTC timestamp and the package versions their manifests record."""

from __future__ import annotations

import contextlib
import datetime as _dt
import sys
from pathlib import Path

from hsavctl.errors import InputError, OutputError


@contextlib.contextmanager
def _folder_lock(sweep_dir: Path, kind: str = "sweep"):
    """One sweep (or ``kind``) process per output folder (an advisory lock, released even on SIGKILL)."""
    try:
        import fcntl
    except ImportError:  # not POSIX
        yield
        return
    path = sweep_dir / ".lock"
    with contextlib.ExitStack() as stack:  # closes the lock file however the block ends
        try:
            fh = stack.enter_context(open(path, "a+"))
        except OSError as exc:
            raise OutputError(f"{sweep_dir}: cannot write the {kind} folder there: {exc.strerror or exc}") from None
        try:
            fcntl.flock(fh, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:  # a busy folder is the caller's input, not a failed run: exit 2
            raise InputError(f"{sweep_dir} is in use by another hsavctl {kind}; wait for it to end "
                             "or choose another --out") from None
        yield


def _versions(kind: str) -> dict[str, str]:
    from importlib import metadata

    from hsavctl import __version__

    out = {"hsavctl": __version__, "python": sys.version.split()[0]}
    names = ["numpy", "scipy", "numba", "pydantic", "pyarrow", "rerun-sdk"]
    if kind == "dask":
        names += ["dask", "distributed"]
    for name in names:
        with contextlib.suppress(metadata.PackageNotFoundError):
            out[name] = metadata.version(name)
    return out


def _utc() -> str:
    return _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
