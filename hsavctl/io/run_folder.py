"""The run folder: the one module that knows its file names, writes it, reads it and checks that
it is complete. ``hsavctl run``, the sweep workers, ``inspect``, ``report``, ``compare``,
``summarize``, ``--resume`` and :func:`hsavctl.open_run` all go through it.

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
old folder only once the new one is whole. Reading needs neither numba nor rerun.
"""

from __future__ import annotations

import contextlib
import datetime as _dt
import errno
import fcntl
import hashlib
import json
import logging
import math
import os
import shutil
import uuid
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from hsavctl.errors import OutputError, RunFolderError
from hsavctl.logs import collect, fact, get_logger, run_log_line

_LOG = get_logger("run")

__all__ = ["TIMESERIES", "RECORDING", "SUMMARY", "SCENARIO", "VEHICLE", "LOG", "utc_now", "log_line",
           "write_run_folder", "partial_dir", "replace_dir", "check_replaceable", "is_replaceable_run_dir", "wrote_run", "file_check",
           "damaged_files", "check_intact", "is_run_dir", "read_summary", "list_files", "verify_run_dir",
           "read_text", "read_columns", "clean_stale"]

TIMESERIES = "timeseries.parquet"
RECORDING = "recording.rrd"
SUMMARY = "summary.json"
SCENARIO = "scenario.yaml"
VEHICLE = "vehicle.yaml"
LOG = "run.log"

_STALE_MARKERS = (".partial-", ".old-")  # hidden leftovers of a killed run or of a killed replace


def utc_now() -> str:
    """The current UTC time as ISO 8601 to the millisecond (``2026-01-31T12:00:00.123+00:00``)."""
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="milliseconds")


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
        writers: ``(file name, write(folder))`` pairs called in order inside the temporary folder,
            e.g. the time series, then the recording (which may read the time series).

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
                write(work)
                fact(_LOG, logging.INFO, "wrote", name)
        (work / LOG).write_text("\n".join([*log, *wrote.lines]) + "\n", encoding="utf-8")
        names = sorted(p.name for p in work.iterdir())
        summary = {**summary, "files": names + [SUMMARY], "file_checks": {n: file_check(work / n) for n in names}}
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
    if summary is not None and isinstance(summary.get("hsavctl_version"), str) and isinstance(summary.get("files"), list):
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
        raise RunFolderError(f"{final} is {what} that is not an hsavctl {kind} folder; it is left untouched: "
                             f"move it away, rename the {'scenario' if kind == 'run' else kind} or choose another --out")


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


# ---------------------------------------------------------------- reading


def is_run_dir(path: Path) -> bool:
    """Whether ``path`` looks like a run folder (it holds summary.json or timeseries.parquet)."""
    path = Path(path)
    return (path / SUMMARY).is_file() or (path / TIMESERIES).is_file()


def read_summary(run_dir: Path) -> dict:
    """summary.json of a run folder.

    Raises:
        RunFolderError: no such folder, no summary.json (the run is incomplete), or not a JSON object.
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise RunFolderError(f"{run_dir} is not a run folder; pass the folder `hsavctl run` wrote.")
    path = run_dir / SUMMARY
    if not path.is_file():
        other = other_output(run_dir)
        if other is not None:
            raise RunFolderError(f"{run_dir} is {other}, not a run folder; pass a run folder (OUT/<name>/ of "
                                 "`hsavctl run`, or a sweep's runs/<id>/).")
        raise RunFolderError(f"{run_dir} has no {SUMMARY}: the run is incomplete (still running, or it "
                             "was interrupted). Run the scenario again with `hsavctl run`.")
    try:
        summary = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise RunFolderError(f"{path} cannot be read ({exc}); run the scenario again.") from exc
    if not isinstance(summary, dict):
        raise RunFolderError(f"{path} is not a JSON object; run the scenario again.")
    return summary


def other_output(folder: Path) -> str | None:
    """What other hsavctl output ``folder`` is, told by its content, with the command that reads it
    (``"an hsavctl envelope folder (`hsavctl report` draws it)"``), or None."""
    from hsavctl.io.ownership import marker_kind, parquet_metadata

    folder = Path(folder)
    kind = marker_kind(folder)
    if kind is None and b"hsavctl_version" in parquet_metadata(folder / "envelope.parquet"):
        kind = "envelope"
    if kind is None and b"hsavctl_tune" in parquet_metadata(folder / "history.parquet"):
        kind = "tune"
    if kind is None and b"hsavctl_sweep" in parquet_metadata(folder / "summary.parquet"):
        kind = "sweep"
    readers = {"envelope": "`hsavctl report` draws its heat maps",
               "sweep": "`hsavctl summarize` and `hsavctl report` read it",
               "tune": "its tune.json is the summary; `hsavctl report` reads its validation/ sweeps"}
    return f"an hsavctl {kind} folder ({readers[kind]})" if kind in readers else None


def list_files(run_dir: Path) -> list[tuple[str, int]]:
    """The folder's files as ``(relative name, size in bytes)``, sorted by name."""
    run_dir = Path(run_dir)
    return sorted((p.relative_to(run_dir).as_posix(), p.stat().st_size) for p in run_dir.rglob("*") if p.is_file())


def damaged_files(run_dir: Path, summary: dict) -> list[str]:
    """The files ``summary`` lists that are missing, or whose size or SHA-256 differs from what it
    recorded (``file_checks``); a listed timeseries.parquet must open as Parquet."""
    run_dir = Path(run_dir)
    files = summary.get("files")
    if not isinstance(files, list) or not all(isinstance(f, str) for f in files):
        return [SUMMARY]
    checks = summary.get("file_checks")
    checks = checks if isinstance(checks, dict) else {}
    bad = []
    for name in files:
        path = run_dir / name
        if Path(name).name != name or not path.is_file():
            bad.append(name)
        elif isinstance(checks.get(name), dict) and checks[name] != file_check(path):
            bad.append(name)
    if TIMESERIES in files and TIMESERIES not in bad:
        import pyarrow.parquet as pq

        try:
            pq.ParquetFile(run_dir / TIMESERIES).close()
        except Exception:  # pyarrow raises ArrowInvalid, OSError...: any of them means damaged
            bad.append(TIMESERIES)
    return bad


def verify_run_dir(run_dir: Path, run_id: str | None = None) -> dict | None:
    """The run's summary if ``run_dir`` is complete, else None.

    Complete means: summary.json parses, its scenario_hash equals ``run_id`` (when given), and no
    file it lists is damaged (:func:`damaged_files`).
    """
    try:
        summary = json.loads((Path(run_dir) / SUMMARY).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(summary, dict) or (run_id is not None and summary.get("scenario_hash") != run_id):
        return None
    return None if damaged_files(run_dir, summary) else summary


def check_intact(run_dir: Path, summary: dict) -> None:
    """Raise :class:`RunFolderError` naming the damaged files of a run folder, if any."""
    bad = damaged_files(run_dir, summary)
    if bad:
        raise RunFolderError(f"{Path(run_dir)} is incomplete or damaged: {', '.join(bad)} (missing, or not the file "
                             f"{SUMMARY} records); run the scenario again")


def read_text(run_dir: Path, name: str) -> str | None:
    """The text of one of the folder's files (scenario.yaml, vehicle.yaml, run.log); None if absent."""
    try:
        return (Path(run_dir) / name).read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError):
        return None


def read_columns(run_dir: Path, columns: Sequence[str] | None = None):
    """``(pyarrow Table, units, descriptions)`` of the run's time series (all columns, or the given
    ones that exist).

    Raises:
        RunFolderError: the folder does not exist, has no timeseries.parquet, or it cannot be read.
    """
    import pyarrow.parquet as pq

    run_dir = Path(run_dir)
    if not run_dir.exists():
        raise RunFolderError(f"{run_dir} does not exist; pass a run directory written by `hsavctl run`.")
    if not run_dir.is_dir():
        raise RunFolderError(f"{run_dir} is not a directory; pass a run directory written by `hsavctl run`.")
    path = run_dir / TIMESERIES
    if not path.is_file():
        hint = (" Its summary.json says the run did not write a time series."
                if (run_dir / SUMMARY).is_file() else "")
        raise RunFolderError(f"{run_dir} is not a run directory: it has no {TIMESERIES}.{hint} "
                             "Pass a folder written by `hsavctl run` (OUT/<name>/).")
    try:
        pf = pq.ParquetFile(path)
        names = pf.schema_arrow.names
        table = pf.read(columns=names if columns is None else [c for c in columns if c in names])
    except Exception as exc:  # pyarrow raises ArrowInvalid, OSError...: the file is not usable
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise RunFolderError(f"{path}: cannot read the time series ({first}); run the scenario again.") from None
    units = {f.name: (f.metadata or {}).get(b"unit", b"").decode() for f in table.schema}
    descriptions = {f.name: (f.metadata or {}).get(b"description", b"").decode() for f in table.schema}
    return table, units, descriptions
