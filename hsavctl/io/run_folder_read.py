"""Reading a run folder (:mod:`hsavctl.io.run_folder` names its files and writes it) and checking
that it is complete: ``inspect``, ``report``, ``compare``, ``summarize``, ``--resume`` and
:func:`hsavctl.open_run` go through it. Reading needs neither numba nor rerun.
"""

from __future__ import annotations

import json
from collections.abc import Sequence
from pathlib import Path

from hsavctl.errors import RunFolderError
from hsavctl.io.run_folder import SUMMARY, TIMESERIES, file_check

__all__ = ["is_run_dir", "read_summary", "other_output", "list_files", "damaged_files", "verify_run_dir",
           "check_intact", "read_text", "read_columns"]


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
        missing = Path(name).name != name or not path.is_file()
        if missing or (isinstance(checks.get(name), dict) and checks[name] != file_check(path)):
            bad.append(name)
    if TIMESERIES in files and TIMESERIES not in bad:
        import pyarrow.parquet as pq

        try:
            pq.ParquetFile(run_dir / TIMESERIES).close()
        except Exception:  # noqa: BLE001 - pyarrow raises ArrowInvalid, OSError...: any of them means damaged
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
    except Exception as exc:  # noqa: BLE001 - pyarrow raises ArrowInvalid, OSError...: the file is not usable
        first = str(exc).strip().splitlines()[0] if str(exc).strip() else type(exc).__name__
        raise RunFolderError(f"{path}: cannot read the time series ({first}); run the scenario again.") from None
    units = {f.name: (f.metadata or {}).get(b"unit", b"").decode() for f in table.schema}
    descriptions = {f.name: (f.metadata or {}).get(b"description", b"").decode() for f in table.schema}
    return table, units, descriptions
