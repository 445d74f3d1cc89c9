"""Running an envelope: the grid in chunks on local worker processes or on Dask, and the output
folder (``envelope.parquet``, the resolved ``envelope.yaml``, ``vehicle.yaml``), written under a
temporary name and renamed when complete."""

from __future__ import annotations

import os
import shutil
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hsavctl.analysis.grid import COLUMNS, Envelope, analyse_points, grid
from hsavctl.errors import InputError

__all__ = ["TABLE", "RESOLVED", "EnvelopeResult", "envelope", "evaluate", "write_envelope", "point_count",
           "estimate_s", "check_size"]

TABLE = "envelope.parquet"
RESOLVED = "envelope.yaml"
VEHICLE = "vehicle.yaml"
EXECUTORS = ("local", "dask")
FILES = frozenset({TABLE, RESOLVED, VEHICLE})
"""What an envelope folder holds: the only folder :func:`write_envelope` replaces."""


def wrote_envelope(folder: Path) -> bool:
    """Whether hsavctl wrote the envelope folder: its envelope.parquet records ``hsavctl_version``
    and ``envelope_yaml`` in its metadata."""
    from hsavctl.io.ownership import parquet_metadata

    meta = parquet_metadata(Path(folder) / TABLE)
    return b"hsavctl_version" in meta and b"envelope_yaml" in meta


SECONDS_PER_POINT = 0.015
"""The trim and linear model of one grid point on one core (AMD EPYC, measured over 100 points)."""
ROW_BYTES = 4_000
"""What the envelope process holds per grid point: its row (a dict of 27 values, ~2.9 kB measured
with ``tracemalloc``), its point and its share of the columns, with a margin."""


def _chunks(points: list, n: int) -> list[list]:
    size = max(1, -(-len(points) // n))
    return [points[i:i + size] for i in range(0, len(points), size)]


def point_count(env: Envelope) -> int:
    """The grid's points, counted without building the grid."""
    return env.altitude_ft.size() * env.velocity_ft_s.size() * env.flight_path_angle_deg.size()


def estimate_s(points: int, workers: int) -> float:
    """The envelope's wall time on ``workers`` processes (:data:`SECONDS_PER_POINT`)."""
    return points * SECONDS_PER_POINT / max(1, workers)


def check_size(env: Envelope, source) -> None:
    """Refuse (InputError, nothing computed) a grid whose rows cannot fit in memory (half the
    physical memory, the policy of a run: :func:`hsavctl.config.feasibility.memory_budget_bytes`)."""
    from hsavctl.config.feasibility import gib, memory_budget_bytes

    n = point_count(env)
    need, budget = n * ROW_BYTES, memory_budget_bytes()
    if need > budget:
        sizes = " x ".join(str(len(a.values) if a.values is not None else a.count)
                           for a in (env.altitude_ft, env.velocity_ft_s, env.flight_path_angle_deg))
        raise InputError(f"{source}: the grid's {n:,} points ({sizes}) need about {gib(need)} of memory, more "
                         f"than the {gib(budget)} it may use (half the physical memory); use fewer values on its axes")


def _worker_init(parent_pid: int) -> None:
    """In a local worker: Ctrl-C is the envelope process's to handle, and the worker ends when that
    process dies (even by SIGKILL), also when it died while the worker was starting."""
    import signal

    from hsavctl.sweep.executors import _die_with_parent

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _die_with_parent()
    if os.getppid() != parent_pid:
        os._exit(1)


def _analyse_chunk(args: tuple) -> list[dict]:
    return analyse_points(*args)


def evaluate(env: Envelope, vehicle, *, workers: int = 1, executor: str = "local") -> list[dict]:
    """The rows of every grid point, in grid order. ``workers`` processes (1: this process), at most
    one per core and per point (:func:`hsavctl.workers.worker_count`).

    On local workers, an exception in this process (Ctrl-C's KeyboardInterrupt, SIGTERM's) ends
    them at once, whatever they were computing; a worker ends by itself when this process dies."""
    from hsavctl.workers import worker_count

    if executor not in EXECUTORS:
        raise InputError(f"--executor {executor}: must be one of {', '.join(EXECUTORS)}")
    points = grid(env)
    workers = worker_count(workers, len(points))
    veh, unc = vehicle.model_dump(mode="json"), env.uncertainty.model_dump(mode="json")
    lim = env.limits.model_dump(mode="json")
    # A few chunks per worker: enough to balance, few enough that start-up dominates nothing.
    chunks = _chunks(points, 4 * workers)
    if executor == "dask":
        return _on_dask(veh, unc, lim, chunks, workers)
    if workers == 1:
        return analyse_points(veh, unc, lim, points)
    import multiprocessing as mp

    from hsavctl.sweep.tasks import PIN_THREADS

    saved = {k: os.environ.get(k) for k in PIN_THREADS}
    os.environ.update(PIN_THREADS)  # inherited by the spawned workers before they import numpy
    try:
        pool = mp.get_context("spawn").Pool(workers, initializer=_worker_init, initargs=(os.getpid(),))
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v
    try:
        parts = list(pool.imap(_analyse_chunk, [(veh, unc, lim, c) for c in chunks]))
        pool.close()
    except BaseException:
        pool.terminate()  # SIGTERM to every worker: nothing waits for a chunk to finish
        raise
    finally:
        pool.join()
    return [row for part in parts for row in part]


def _args(veh: dict, unc: dict, lim: dict, chunks: list) -> tuple[list, ...]:
    n = len(chunks)
    return [veh] * n, [unc] * n, [lim] * n, chunks


def _on_dask(veh: dict, unc: dict, lim: dict, chunks: list, workers: int) -> list[dict]:
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise InputError("--executor dask needs dask.distributed; install it with "
                         "pip install 'hsavctl[dask]'") from None
    import logging

    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True, dashboard_address=":0",
                      silence_logs=logging.ERROR) as cluster, Client(cluster) as client:
        futures = client.map(analyse_points, *_args(veh, unc, lim, chunks), pure=False)
        parts = client.gather(futures)
    return [row for part in parts for row in part]


def _columns(rows: list[dict]) -> dict[str, np.ndarray]:
    cols = {}
    for name in COLUMNS:
        values = [r[name] for r in rows]
        if name in ("trimmed", "altitude_elevator_rhp_zero", "flight_path_angle_elevator_rhp_zero"):
            cols[name] = np.array(values, dtype=bool)
        elif name == "reason":
            cols[name] = np.array(values, dtype=object)
        elif name.endswith("_rank"):
            cols[name] = np.array(values, dtype=np.int64)
        else:
            cols[name] = np.array(values, dtype=np.float64)
    return cols


def write_envelope(folder: Path, env: Envelope, vehicle, rows: list[dict], *, wall_s: float) -> Path:
    """Write ``folder`` (replacing an older envelope folder only once the new one is complete;
    anything else there raises :class:`~hsavctl.errors.RunFolderError` and is left untouched)."""
    import pyarrow.parquet as pq

    from hsavctl.config.loader import resolved_yaml
    from hsavctl.io.parquet import build_table
    from hsavctl.io.run_folder import partial_dir, replace_dir  # the run folder's replace-when-complete
    from hsavctl.provenance import provenance

    work = partial_dir(folder, FILES, "envelope", wrote_envelope)
    try:
        env_yaml = resolved_yaml(env)
        (work / RESOLVED).write_text(env_yaml, encoding="utf-8")
        (work / VEHICLE).write_text(resolved_yaml(vehicle), encoding="utf-8")
        meta = {**provenance(), "envelope_yaml": env_yaml, "points": str(len(rows)),
                "trimmed": str(sum(r["trimmed"] for r in rows)), "wall_time_s": f"{wall_s:.3f}"}
        table = build_table(_columns(rows), units={k: v[0] for k, v in COLUMNS.items()},
                            descriptions={k: v[1] for k, v in COLUMNS.items()}, metadata=meta)
        pq.write_table(table, work / TABLE)
        replace_dir(work, folder, files=FILES, kind="envelope", wrote=wrote_envelope)
    except BaseException:
        shutil.rmtree(work, ignore_errors=True)
        raise
    return folder


@dataclass(frozen=True)
class EnvelopeResult:
    """The envelope's table as named columns (see :data:`hsavctl.analysis.grid.COLUMNS`)."""

    envelope: Envelope
    columns: dict[str, np.ndarray]
    wall_time_s: float
    folder: Path | None = None  # where it was written, if it was

    @property
    def trimmed(self) -> int:
        return int(self.columns["trimmed"].sum())


def envelope(source, *, vehicle=None, workers: int = 1, executor: str = "local",
             out: Path | str | None = None) -> EnvelopeResult:
    """Trim and linearise over an envelope's grid.

    Args:
        source: an envelope file (path) or a validated :class:`~hsavctl.analysis.grid.Envelope`.
        vehicle: the ``Vehicle`` for an ``Envelope`` given as a model (default: load its ``vehicle``).
        workers, executor: as for ``hsavctl envelope``.
        out: if given, also write ``out/<name>/`` (envelope.parquet, envelope.yaml, vehicle.yaml).

    Raises:
        InputError: a bad envelope file (``file:line: key: ...``) or bad options.
    """
    from hsavctl.analysis.grid import load_envelope

    if isinstance(source, Envelope):
        env = source
        if vehicle is None:
            from hsavctl.config.vehicles import load_vehicle

            vehicle = load_vehicle(env.vehicle, Path.cwd())
    else:
        env, vehicle = load_envelope(source)
    check_size(env, f"envelope {env.name}" if isinstance(source, Envelope) else source)
    if out is not None:  # before the grid is computed: what is there and not ours stays
        from hsavctl.io.run_folder import check_replaceable

        check_replaceable(Path(out) / env.name, FILES, "envelope", wrote_envelope)
    t0 = time.perf_counter()
    rows = evaluate(env, vehicle, workers=workers, executor=executor)
    wall = time.perf_counter() - t0
    folder = write_envelope(Path(out) / env.name, env, vehicle, rows, wall_s=wall) if out is not None else None
    return EnvelopeResult(env, _columns(rows), wall, folder)
