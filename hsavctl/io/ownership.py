"""Which output folders hsavctl wrote, told by their content, never by file names alone.

A folder that hsavctl builds up over time (a sweep's, a tune's) holds a marker, ``.hsavctl.json``:
``{"written_by": "hsavctl", "kind": "sweep"|"tune", "name": ...}``, written when hsavctl creates
the folder (or first finds it empty). A command that would write into a folder first
:func:`claim` s it: a missing or empty folder becomes its own, a folder with its own marker is
its own, and any other folder (a user's files, another kind of output) raises
:class:`~hsavctl.errors.RunFolderError` and is left untouched, without even a lock file added.
A folder written by an hsavctl without the marker is recognised by what it wrote (``legacy``).
"""

from __future__ import annotations

import json
from collections.abc import Callable
from pathlib import Path

from hsavctl.errors import OutputError, RunFolderError

__all__ = ["MARKER", "claim", "marker_kind", "parquet_metadata"]

MARKER = ".hsavctl.json"
_IGNORED = frozenset({".lock", MARKER})  # what hsavctl itself leaves in a folder before any output
_MARKER_TEMP = MARKER + ".tmp-"  # the marker half-written by a process killed while writing it (io/atomic.py)


def _before_output(name: str) -> bool:
    """Whether an entry named ``name`` is what hsavctl leaves in a folder before any output: the lock,
    the marker, or the marker's temporary sibling left by a process killed while writing it."""
    return name in _IGNORED or name.startswith(_MARKER_TEMP)


def marker_kind(folder: Path) -> str | None:
    """The ``kind`` recorded by the marker of ``folder`` (None without a readable marker)."""
    path = Path(folder) / MARKER
    try:
        if path.is_symlink() or not path.is_file() or path.stat().st_size > 4096:
            return None
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(data, dict) or data.get("written_by") != "hsavctl" or not isinstance(data.get("kind"), str):
        return None
    return data["kind"]


def parquet_metadata(path: Path) -> dict[bytes, bytes]:
    """The schema metadata of a Parquet file ({} if it is not one, or cannot be read)."""
    path = Path(path)
    if path.is_symlink() or not path.is_file():
        return {}
    try:
        import pyarrow.parquet as pq

        return dict(pq.read_schema(path).metadata or {})
    except Exception:  # noqa: BLE001 - pyarrow raises ArrowInvalid, OSError...: not an hsavctl table
        return {}


def _write_marker(folder: Path, kind: str, name: str) -> None:
    from hsavctl import __version__
    from hsavctl.io.atomic import write_text_atomic

    text = json.dumps({"written_by": "hsavctl", "kind": kind, "name": name, "hsavctl_version": __version__}) + "\n"
    write_text_atomic(folder / MARKER, text)


def claim(folder: Path, kind: str, name: str, *, legacy: Callable[[Path], bool] | None = None,
          hint: str = "choose another --out") -> None:
    """Make ``folder`` a ``kind`` folder of hsavctl's, or raise without touching it.

    Args:
        folder: the output folder (created when missing).
        kind: ``"sweep"`` or ``"tune"``.
        name: the sweep's or tune's name, recorded in the marker.
        legacy: recognises a ``kind`` folder written without the marker (its own files' content).
        hint: what the message suggests.

    Raises:
        RunFolderError: ``folder`` is a file, a link, or a folder hsavctl did not write as a ``kind``.
        OutputError: it cannot be created.
    """
    folder = Path(folder)
    if folder.is_symlink() or (folder.exists() and not folder.is_dir()):
        raise RunFolderError(f"{folder} is a file that is not an hsavctl {kind} folder; it is left untouched: "
                             f"move it away or {hint}")
    if folder.is_dir():
        found = marker_kind(folder)
        if found == kind:
            return
        try:
            empty = all(_before_output(entry.name) for entry in folder.iterdir())
        except OSError as exc:
            raise OutputError(f"{folder}: cannot read the {kind} folder: {exc.strerror or exc}") from None
        if found is not None or not (empty or (legacy is not None and legacy(folder))):
            what = f"an hsavctl {found} folder" if found else "a folder hsavctl did not write"
            raise RunFolderError(f"{folder} is {what}, not an hsavctl {kind} folder; it is left untouched: "
                                 f"move it away or {hint}")
    try:
        folder.mkdir(parents=True, exist_ok=True)
        for stale in folder.glob(_MARKER_TEMP + "*"):  # ours, from a process killed while writing the marker
            stale.unlink(missing_ok=True)
        _write_marker(folder, kind, name)
    except OSError as exc:
        raise OutputError(f"{folder.parent}: cannot write the {kind} folder there: {exc.strerror or exc}") from None
