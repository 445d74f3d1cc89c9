"""The run folder: its file names, and writing and replacing it. ``hsavctl run``, the sweep
workers and the envelope grid write through it; reading a run folder and checking that it is
complete is :mod:`hsavctl.io.run_folder_read`.

Layout of ``OUT/<run_id>/`` (``run_id`` is the scenario's name for ``hsavctl run``, the scenario
hash in a sweep)::

    timeseries.parquet   the columns, a unit on every field (unless outputs.timeseries is false)
    recording.rrd        a Rerun recording (unless outputs.recording is false or --no-recording)
    scenario.yaml        the resolved scenario (every default filled in, CSV tables inlined)
    vehicle.yaml         the vehicle the run used
    run.log              one fact per line: ``<UTC time> <LEVEL> <key> = <value>``
    summary.json         status, reason, metrics, trim, integrator statistics; written last

The folder is built under a hidden temporary name beside its final place and renamed when every
file is written: a killed run never leaves a folder that looks complete, and a re-run replaces the
old folder only once the new one is whole.
"""

from __future__ import annotations

import contextlib
import errno
import fcntl
import hashlib
import json
import logging
import math
import os
import shutil
import uuid
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any

from hsavctl.errors import OutputError, RunFolderError
from hsavctl.logs import collect, fact, get_logger, run_log_line, utc_now

_LOG = get_logger("run")

__all__ = ["TIMESERIES", "RECORDING", "SUMMARY", "SCENARIO", "VEHICLE", "LOG", "utc_now", "log_line",
           "DECIMATE_KEY", "decimate_columns", "write_run_folder", "partial_dir", "replace_dir", "check_replaceable",
           "is_replaceable_run_dir", "wrote_run", "file_check", "clean_stale"]

TIMESERIES = "timeseries.parquet"
RECORDING = "recording.rrd"
SUMMARY = "summary.json"
SCENARIO = "scenario.yaml"
VEHICLE = "vehicle.yaml"
LOG = "run.log"

DECIMATE_KEY = "timeseries_decimate"
"""summary.json key (and timeseries.parquet schema metadata key) of the decimation factor of the
run's time series; absent when every sample is kept."""

_STALE_MARKERS = (".partial-", ".old-")  # hidden leftovers of a killed run or of a killed replace


def log_line(level: str, key: str, value: Any, *, when: str | None = None) -> str:
    """One fact of run.log: ``<UTC time> <LEVEL> <key> = <value>`` (:func:`hsavctl.logs.run_log_line`)."""
    return run_log_line(when or utc_now(), level, key, value)


def _json_safe(value: Any) -> Any:
    if hasattr(value, "item") and not isinstance(value, (str, bytes, dict, list, tuple)):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, dict):
        return {k: _json_safe(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_safe(v) for v in value]
    return value


def write_run_folder(final: Path, *, summary: dict, scenario_yaml: str, vehicle_yaml: str,
                     log: Sequence[str], writers: Sequence[tuple[str, Callable[[Path], None]]] = ()) -> dict:
    """Write a complete run folder at ``final`` (replacing an older one only once the new is whole).

    Args:
        final: the run folder to create.
        summary: what summary.json holds (``files`` is filled in here); NaN and inf become null.
        scenario_yaml, vehicle_yaml: the texts of scenario.yaml and vehicle.yaml.
        log: run.log lines so far (:func:`log_line`); one ``wrote <file>`` line follows per writer.
        writers: ``(file name, write(path))`` pairs called in order with the file's path inside the
            temporary folder (which holds scenario.yaml and vehicle.yaml already), e.g. the time
            series, then the recording (which may read the time series beside it).

    Returns:
        The summary as written.
    """
    final = Path(final)
    work = partial_dir(final)
    try:
        (work / SCENARIO).write_text(scenario_yaml, encoding="utf-8")
        (work / VEHICLE).write_text(vehicle_yaml, encoding="utf-8")
        with collect() as wrote:
            for name, write in writers:
                write(work / name)
                fact(_LOG, logging.INFO, "wrote", name)
        (work / LOG).write_text("\n".join([*log, *wrote.lines]) + "\n", encoding="utf-8")
        names = sorted(p.name for p in work.iterdir())
        summary = {**summary, "files": [*names, SUMMARY], "file_checks": {n: file_check(work / n) for n in names}}
        summary = _json_safe(summary)
        (work / SUMMARY).write_text(json.dumps(summary, indent=2) + "\n", encoding="utf-8")
        replace_dir(work, final)
    except BaseException as exc:
        shutil.rmtree(work, ignore_errors=True)
        if isinstance(exc, OSError) and exc.errno in _WRITE_ERRNOS:
            raise OutputError(f"{final.parent}: cannot write the run folder there: {exc.strerror or exc}") from None
        raise
    return summary


def partial_dir(final: Path, files: frozenset[str] | None = None, kind: str = "run",
                wrote: Callable[[Path], bool] | None = None) -> Path:
    """The hidden temporary folder, beside ``final``, that a ``kind`` folder (holding only ``files``)
    is written in before :func:`replace_dir` moves it into place; first, :func:`check_replaceable`.

    Raises:
        RunFolderError: something hsavctl did not write is at ``final``.
        OutputError: the folder cannot be created there.
    """
    check_replaceable(final, _RUN_FILES if files is None else files, kind, wrote or wrote_run)
    try:
        final.parent.mkdir(parents=True, exist_ok=True)
        work = final.parent / f".{final.name}.partial-{os.getpid()}-{uuid.uuid4().hex[:8]}"
        work.mkdir()
    except OSError as exc:
        raise OutputError(f"{final.parent}: cannot write the {kind} folder there: {exc.strerror or exc}") from None
    return work


_WRITE_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES, errno.EPERM, errno.ENOTDIR,
                           errno.EEXIST, errno.EFBIG})
_RUN_FILES = frozenset({TIMESERIES, RECORDING, SUMMARY, SCENARIO, VEHICLE, LOG, ".columns.npz"})


def file_check(path: Path) -> dict:
    """``{"size_bytes": n, "sha256": hex}`` of a file, as summary.json records each output."""
    digest = hashlib.sha256()
    with open(path, "rb") as fh:
        for block in iter(lambda: fh.read(1 << 20), b""):
            digest.update(block)
    return {"size_bytes": path.stat().st_size, "sha256": digest.hexdigest()}


def wrote_run(path: Path) -> bool:
    """Whether hsavctl wrote the run folder ``path``: its summary.json is a JSON object recording
    ``hsavctl_version`` and the ``files`` the folder holds (a finished, failed or damaged run), or
    it is a run of a sweep folder that hsavctl marked as its own (``runs/<id>`` beside the
    marker of :mod:`hsavctl.io.ownership`), whatever damage its files took."""
    from hsavctl.io.ownership import marker_kind

    path = Path(path)
    summary = _summary_object(path / SUMMARY)
    if (summary is not None and isinstance(summary.get("hsavctl_version"), str)
            and isinstance(summary.get("files"), list)):
        return True
    return path.parent.name == "runs" and marker_kind(path.parent.parent) == "sweep"


def _summary_object(path: Path) -> dict | None:
    try:
        if path.is_symlink() or not path.is_file() or path.stat().st_size > 16 * 2**20:
            return None
        value = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return value if isinstance(value, dict) else None


def is_replaceable_run_dir(path: Path, files: frozenset[str] = _RUN_FILES,
                           wrote: Callable[[Path], bool] = wrote_run) -> bool:
    """Whether ``path`` may be replaced by a new run: a real folder (not a link), empty, or holding
    only regular files named as a run folder's files are, and written by hsavctl as its content
    says (``wrote``: :func:`wrote_run`). ``files`` and ``wrote``: another kind of output folder's
    (an envelope's), for its own check."""
    path = Path(path)
    if path.is_symlink() or not path.is_dir():
        return False
    try:
        entries = list(path.iterdir())
        if not all(entry.name in files and entry.is_file() and not entry.is_symlink() for entry in entries):
            return False
    except OSError:
        return False
    return not entries or wrote(path)


def check_replaceable(final: Path, files: frozenset[str] = _RUN_FILES, kind: str = "run",
                      wrote: Callable[[Path], bool] = wrote_run) -> None:
    """Nothing at ``final``, or a ``kind`` folder (holding only ``files``, written by hsavctl as
    ``wrote`` tells) that :func:`replace_dir` may replace.

    Raises:
        RunFolderError: something else is there (a file, a sweep, any folder hsavctl did not write).
    """
    final = Path(final)
    if not final.parent.is_dir():
        return
    with _locked(final.parent):  # not while another writer swaps a run folder in (replace_dir)
        _check_replaceable(final, files, kind, wrote)


def _check_replaceable(final: Path, files: frozenset[str] = _RUN_FILES, kind: str = "run",
                       wrote: Callable[[Path], bool] = wrote_run) -> None:
    if (final.exists() or final.is_symlink()) and not is_replaceable_run_dir(final, files, wrote):
        what = "a folder" if final.is_dir() and not final.is_symlink() else "a file"
        named = "scenario" if kind == "run" else kind
        raise RunFolderError(f"{final} is {what} that is not an hsavctl {kind} folder; it is left untouched: "
                             f"move it away, rename the {named} or choose another --out")


@contextlib.contextmanager
def _locked(folder: Path):
    """An exclusive lock on ``folder`` itself (no lock file is left behind), for renames in it."""
    fd = os.open(folder, os.O_RDONLY)
    try:
        fcntl.flock(fd, fcntl.LOCK_EX)
        yield
    finally:
        os.close(fd)


def replace_dir(src: Path, dst: Path, *, files: frozenset[str] = _RUN_FILES, kind: str = "run",
                wrote: Callable[[Path], bool] = wrote_run) -> None:
    """Move the finished ``src`` to ``dst``, replacing an older ``kind`` folder there.

    The check and the renames hold a lock on the parent folder, so that two processes replacing the
    same folder at once both succeed (the later one wins, whole). Anything at ``dst`` but a real
    folder holding only ``files`` that hsavctl wrote (:func:`is_replaceable_run_dir`) raises :class:`RunFolderError`
    and is left as it is.
    """
    with _locked(dst.parent):
        if dst.exists() or dst.is_symlink():
            _check_replaceable(dst, files, kind, wrote)
            trash = dst.parent / f".{dst.name}.old-{os.getpid()}-{uuid.uuid4().hex[:8]}"
            os.replace(dst, trash)
            os.replace(src, dst)
        else:
            trash = None
            os.replace(src, dst)
    if trash is not None:
        shutil.rmtree(trash, ignore_errors=True)


def is_stale(entry: Path) -> bool:
    """Whether ``entry`` is a hidden leftover of a killed run (``.<id>.partial-*``, ``.<id>.old-*``)."""
    name = Path(entry).name
    return name.startswith(".") and any(m in name for m in _STALE_MARKERS)


def clean_stale(folder: Path) -> int:
    """Remove hidden leftovers of killed runs (``.<id>.partial-*``, ``.<id>.old-*``); return how many."""
    removed = 0
    if not Path(folder).is_dir():
        return 0
    for entry in Path(folder).iterdir():
        if is_stale(entry):
            shutil.rmtree(entry, ignore_errors=True) if entry.is_dir() else entry.unlink(missing_ok=True)
            removed += 1
    return removed


def decimate_columns(columns: Mapping[str, Any], every: int) -> dict[str, Any]:
    """Every ``every``-th sample of each column (1-D arrays of one length), starting with the
    first, plus the last sample."""
    import numpy as np
    if every <= 1 or not columns:
        return dict(columns)
    n = len(next(iter(columns.values())))
    idx = np.arange(0, n, every)
    if n and idx[-1] != n - 1:
        idx = np.append(idx, n - 1)
    return {k: np.asarray(v)[idx] for k, v in columns.items()}
