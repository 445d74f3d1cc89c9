"""Writing a run's recording: a helper process that imports rerun-sdk while the run is simulated
(:class:`RecordingWriter`), or, without one, this process after a thread imported rerun
(:func:`start_preload`); :func:`write_run_recording` is the run folder's writer of recording.rrd.

``hsavctl run`` starts it first thing, so that importing rerun-sdk (about 0.5 s of Python) happens
on the second core while the main process loads, trims and simulates. The main process then sends
one JSON request on stdin, naming the time series to read (the run's Parquet file, or an .npz of
the columns) and the recording to write; the worker answers ``done`` or ``error: <message>``.
"""

from __future__ import annotations

import contextlib
import importlib
import json
import subprocess
import sys
import threading
from pathlib import Path
from typing import TYPE_CHECKING

from hsavctl.io.run_folder import SCENARIO, TIMESERIES

if TYPE_CHECKING:
    import numpy as np


def _read_columns(path: Path) -> dict[str, np.ndarray]:
    import numpy as np

    if path.suffix == ".npz":
        with np.load(path) as z:
            return {k: z[k] for k in z.files}
    from hsavctl.io.parquet import read_timeseries

    return read_timeseries(path)[0]


def main() -> int:
    from hsavctl.io.recording import preload, write_recording

    preload()
    import pyarrow.parquet  # noqa: F401  (read_timeseries, ready before it is needed)

    print("ready", flush=True)
    line = sys.stdin.readline()
    if not line.strip():
        return 0  # the parent needs no recording after all
    try:
        req = json.loads(line)
        write_recording(Path(req["out"]), _read_columns(Path(req["columns"])), run_id=req["run_id"],
                        scenario_yaml=Path(req["scenario_yaml"]).read_text(encoding="utf-8"),
                        title=req.get("title", ""), units=req.get("units"))
    except Exception as exc:  # noqa: BLE001 - reported to the parent, which writes the recording itself
        print(f"error: {type(exc).__name__}: {exc}", flush=True)
        return 1
    print("done", flush=True)
    return 0


class RecordingWriter:
    """The parent's handle on a worker process; falls back to nothing (returns False) on failure."""

    def __init__(self) -> None:
        try:
            self._proc: subprocess.Popen[str] | None = subprocess.Popen(
                [sys.executable, "-m", "hsavctl.io.recording_worker"], stdin=subprocess.PIPE,
                stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        except OSError:
            self._proc = None

    def write(self, *, columns_path: Path, out: Path, run_id: str, scenario_yaml_path: Path, title: str,
              units: dict[str, str]) -> bool:
        """Ask the worker to write ``out``; True when it did."""
        proc, self._proc = self._proc, None
        if proc is None:
            return False
        stdin, stdout = proc.stdin, proc.stdout
        assert stdin is not None and stdout is not None  # both are pipes (__init__)
        try:
            if stdout.readline().strip() != "ready":
                return False
            stdin.write(json.dumps({"columns": str(columns_path), "out": str(out), "run_id": run_id,
                                    "scenario_yaml": str(scenario_yaml_path), "title": title,
                                    "units": units}) + "\n")
            stdin.flush()
            # "done" comes after the recording was renamed into place: the worker's interpreter
            # teardown (~0.15 s of rerun's threads) is of no use, so it is not waited for.
            return stdout.readline().strip() == "done"
        except (OSError, ValueError):
            return False
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()

    def close(self) -> None:
        """No recording is needed (an input error, ``outputs.recording: false``): the worker, which
        writes nothing until asked, is stopped at once rather than waited for while it still imports
        rerun (a second or more on a busy machine)."""
        proc, self._proc = self._proc, None
        if proc is not None:
            with contextlib.suppress(OSError):
                proc.kill()
            proc.wait()
            for stream in (proc.stdin, proc.stdout):
                if stream is not None:
                    with contextlib.suppress(OSError):
                        stream.close()

    def __enter__(self) -> RecordingWriter:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def _preload_recording() -> None:
    # Any problem (rerun missing or broken) is the real import's to report, later.
    with contextlib.suppress(Exception):
        importlib.import_module("hsavctl.io.recording").preload()


_PRELOAD: threading.Thread | None = None


def start_preload() -> threading.Thread:
    """Start importing rerun (~0.3 s) on a thread, once per process: it overlaps with the work
    that releases the GIL (loading compiled code, the simulation core)."""
    global _PRELOAD
    if _PRELOAD is None:
        _PRELOAD = threading.Thread(target=_preload_recording, daemon=True)
        _PRELOAD.start()
    return _PRELOAD


def write_run_recording(path: Path, *, columns: dict[str, np.ndarray], units: dict[str, str], run_id: str,
                        scenario_yaml: str, title: str, beside_timeseries: bool,
                        writer: RecordingWriter | None) -> None:
    """Write ``path``, the recording.rrd of a run folder being built (its scenario.yaml beside it):
    by ``writer``'s helper process, which reads the columns from the timeseries.parquet beside it
    (``beside_timeseries``) or from an .npz written for it; without a writer, or if the helper
    fails, in this process."""
    if writer is not None:
        cols_path = path.with_name(TIMESERIES) if beside_timeseries else path.with_name(".columns.npz")
        if not beside_timeseries:
            import numpy as np

            np.savez(cols_path, allow_pickle=False, **columns)
        done = writer.write(columns_path=cols_path, out=path, run_id=run_id,
                            scenario_yaml_path=path.with_name(SCENARIO), title=title, units=units)
        if not beside_timeseries:
            cols_path.unlink(missing_ok=True)
        if done:
            return
    if _PRELOAD is not None:
        _PRELOAD.join()
    from hsavctl.io.recording import write_recording

    write_recording(path, columns, run_id=run_id, scenario_yaml=scenario_yaml, title=title, units=units)


if __name__ == "__main__":
    sys.exit(main())
