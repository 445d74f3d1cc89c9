"""Write a file atomically: write a temporary sibling, fsync it, then ``os.replace`` it into place.

A reader never sees a half-written file: either the old file (or none) or the complete new one.
The temporary file lives in the same folder as the target so that the rename stays on one
filesystem (``os.replace`` is atomic only there).
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator
from pathlib import Path


def temp_path_for(path: Path) -> Path:
    """The temporary sibling used while ``path`` is written: ``<name>.tmp-<pid>``."""
    path = Path(path)
    return path.with_name(f"{path.name}.tmp-{os.getpid()}")


def _fsync_file(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def _fsync_dir(folder: Path) -> None:
    # Makes the rename itself durable; not every platform/filesystem allows opening a folder.
    try:
        fd = os.open(folder, os.O_RDONLY)
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


def _remove_quietly(path: Path) -> None:
    with contextlib.suppress(FileNotFoundError):
        os.unlink(path)


@contextlib.contextmanager
def atomic_path(path: Path) -> Iterator[Path]:
    """Context manager yielding a temporary path to write ``path`` through.

    Write the complete file to the yielded path inside the ``with`` block. On normal exit the
    temporary file is fsynced and renamed onto ``path`` (replacing any existing file). If the block
    raises, the temporary file is removed, ``path`` is left untouched, and the exception propagates.

    Args:
        path: the final file.

    Yields:
        The temporary path (same folder, named ``<name>.tmp-<pid>``).
    """
    path = Path(path)
    tmp = temp_path_for(path)
    _remove_quietly(tmp)  # a stale leftover of a crashed process that had our pid
    try:
        yield tmp
        if not tmp.exists():
            raise FileNotFoundError(f"the writer did not create {tmp}")
        _fsync_file(tmp)
        os.replace(tmp, path)
    except BaseException:
        _remove_quietly(tmp)
        raise
    _fsync_dir(path.parent)


def write_bytes_atomic(path: Path, data: bytes) -> None:
    """Write ``data`` to ``path`` atomically."""
    with atomic_path(path) as tmp, open(tmp, "wb") as fh:
        fh.write(data)


def write_text_atomic(path: Path, text: str, *, encoding: str = "utf-8") -> None:
    """Write ``text`` to ``path`` atomically."""
    write_bytes_atomic(path, text.encode(encoding))
