"""hsavctl's public API, re-exported as ``hsavctl.<name>``: load or build a scenario, trim,
simulate, write and open run folders, run and open sweeps. The CLI's commands are thin wrappers
over these functions: argument parsing, one call, printing.

Units: ft, ft/s, s, rad (angles given in degrees end in ``_deg``). Every error is an
:class:`~hsavctl.errors.HsavError`; invalid input is an :class:`~hsavctl.errors.InputError` whose
message names ``file:line: key:``, exactly as the CLI prints it.
"""

from __future__ import annotations

import math
import os
import re
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from hsavctl.errors import InputError

if TYPE_CHECKING:
    from hsavctl.config.schema import Scenario
    from hsavctl.results import OnError, Run
    from hsavctl.sweep.expand import SweepPlan
    from hsavctl.sweep.loop import Progress
    from hsavctl.sweep.results import SweepResults
    from hsavctl.vehicle.params import Vehicle
    from hsavctl.vehicle.trim import Trim

__all__ = ["load_scenario", "scenario_from_dict", "trim", "simulate", "write_run", "run_to_folder", "open_run",
           "run_sweep", "open_sweep", "vehicle_of"]

Overrides = Mapping[str, Any] | Sequence[str] | None

_PLAIN_NAME = re.compile(r"^[A-Za-z0-9][A-Za-z0-9._-]{0,119}$")
"""A run folder's name: a scenario name's rule (no path separator, no leading dot)."""


def _kind(value: Any) -> str:
    text = repr(value)
    return f"{type(value).__name__} {text if len(text) <= 40 else text[:37] + '...'}"


def _path_arg(name: str, value: Any) -> Path:
    """``value`` as a Path, or :class:`InputError` naming the argument."""
    if isinstance(value, (str, os.PathLike)) and str(value):
        return Path(value)
    raise InputError(f"{name}: expected a path (str or pathlib.Path), got {_kind(value)}")


def _scenario_arg(name: str, value: Any) -> Scenario:
    from hsavctl.config.schema import Scenario

    if isinstance(value, Scenario):
        return value
    hint = (f"; load the file first: hsavctl.load_scenario({str(value)!r})"
            if isinstance(value, (str, os.PathLike)) else " (hsavctl.load_scenario or hsavctl.scenario_from_dict)")
    raise InputError(f"{name}: expected a Scenario, got {_kind(value)}{hint}")


def _vehicle_arg(name: str, value: Any, *, names_too: bool = True):
    from hsavctl.vehicle.params import Vehicle

    if isinstance(value, Vehicle) or (names_too and isinstance(value, (str, os.PathLike))):
        return value
    raise InputError(f"{name}: expected a Vehicle{' or a vehicle name or path' if names_too else ''}, "
                     f"got {_kind(value)}")


def vehicle_of(scenario: Scenario) -> Vehicle:
    """The vehicle ``scenario`` flies: the one it was loaded with (:func:`load_scenario`,
    :func:`scenario_from_dict`, :func:`open_run`), also after ``scenario.model_copy(...)``; a copy
    whose ``vehicle`` names another is looked up from the folder the scenario was loaded from. A
    scenario never loaded (``Scenario.model_validate``) looks its vehicle up from the current folder.

    Raises:
        InputError: ``scenario <name>: vehicle: ...``, no such vehicle.
    """
    from hsavctl.config.loader import vehicle_of as of

    return of(_scenario_arg("scenario", scenario))


def _on_error_arg(value: Any) -> OnError:
    from hsavctl.results import ON_ERROR

    if value not in ON_ERROR:
        raise InputError(f"on_error: expected 'raise' or 'record', got {value!r}")
    return value


def _check_overrides(overrides: Overrides) -> None:
    if overrides is not None and not isinstance(overrides, Mapping) and (
            isinstance(overrides, (str, bytes)) or not isinstance(overrides, Sequence)
            or not all(isinstance(o, str) for o in overrides)):
        raise InputError(f"overrides: expected a mapping {{key: value}} or a list of 'key=value' strings, "
                         f"got {_kind(overrides)}")


def load_scenario(path: Path | str, overrides: Overrides = None) -> Scenario:
    """Load, override and validate a scenario file (and check that its vehicle loads).

    Args:
        path: the scenario YAML file.
        overrides: a mapping ``{"controller.altitude.k1": 5}`` or ``["controller.altitude.k1=5"]``
            (the CLI's ``--set``; VALUE is YAML), applied in order. List items are numbered from 0.

    Returns:
        The frozen, resolved :class:`~hsavctl.config.schema.Scenario` (CSV tables inlined).

    Raises:
        ScenarioError: ``<file>:<line>: <dotted.key>: <what is wrong>``, or ``<file>: --set <key>: ...``
            for an override, the same message as the CLI.
    """
    from hsavctl.config.loader import load

    path = _path_arg("path", path)
    _check_overrides(overrides)
    return load(path, overrides or ()).scenario


def scenario_from_dict(data: Mapping[str, Any], base_dir: Path | str = ".") -> Scenario:
    """Validate a scenario built in code (the same keys as a scenario file).

    Args:
        data: the scenario as a mapping; numpy numbers and arrays are accepted.
        base_dir: the folder relative paths in it (``vehicle``, ``table_csv``) are taken from.

    Raises:
        ScenarioError: ``<dict>: <dotted.key>: <what is wrong>``.
    """
    from hsavctl.config.loader import from_dict

    if not isinstance(data, Mapping):
        raise InputError(f"data: expected a mapping of a scenario's keys, got {_kind(data)}")
    return from_dict(data, _path_arg("base_dir", base_dir)).scenario


def trim(altitude_ft: float, velocity_ft_s: float, flight_path_angle_deg: float = 0.0,
         vehicle: str | Vehicle = "winged-cone") -> Trim:
    """The trim at a flight condition: Vdot = gammadot = qdot = 0 with q = 0.

    Args:
        altitude_ft: altitude h [ft].
        velocity_ft_s: velocity V [ft/s].
        flight_path_angle_deg: flight-path angle gamma [deg].
        vehicle: a vehicle name, a path to a vehicle YAML file, or a Vehicle.

    Returns:
        A :class:`~hsavctl.vehicle.trim.Trim`: ``alpha_rad``, ``throttle``, ``elevator_rad``,
        ``residuals`` and ``as_dict()`` (with the angles in degrees too).

    Raises:
        InputError: a number outside a scenario's ``initial`` ranges, or an unknown vehicle.
        TrimError: no trim exists there.
    """
    from hsavctl.config.condition import check_condition
    from hsavctl.config.vehicles import load_vehicle
    from hsavctl.errors import TrimError
    from hsavctl.vehicle.params import Vehicle, pack
    from hsavctl.vehicle.trim import trim as solve

    check_condition(altitude_ft, velocity_ft_s, flight_path_angle_deg)  # a scenario's initial ranges
    vehicle = _vehicle_arg("vehicle", vehicle)
    veh = vehicle if isinstance(vehicle, Vehicle) else load_vehicle(vehicle, Path.cwd())
    found = solve(pack(veh), float(altitude_ft), float(velocity_ft_s), math.radians(flight_path_angle_deg))
    if not all(math.isfinite(v) for v in (found.alpha_rad, found.throttle, found.elevator_rad)):
        raise TrimError(f"no finite trim at {altitude_ft} ft, {velocity_ft_s} ft/s, {flight_path_angle_deg} deg")
    return found


def simulate(scenario: Scenario, vehicle: Vehicle | None = None, *, on_error: OnError = "raise") -> Run:
    """Trim the vehicle, simulate the closed loop and compute the metrics. Writes no files.

    Args:
        scenario: a validated scenario (:func:`load_scenario`, :func:`scenario_from_dict`, or a
            ``model_copy`` of one).
        vehicle: the vehicle; default :func:`vehicle_of` the scenario.
        on_error: ``"raise"``: an exception raised while simulating (no trim, a bug) is raised;
            ``"record"``: it is the reason of a Run with status ``failed`` (as sweeps record it).

    Returns:
        A :class:`~hsavctl.results.Run`: ``status`` (ok / diverged / failed), ``reason``, ``metrics``,
        ``trim``, ``scenario``, ``columns`` and ``units``. A divergence is ``diverged`` and a budget
        that ran out (steps, wall time) ``failed``, in both modes. The first call in a process with
        an empty cache compiles the core (about 5-20 s, said on stderr).

    Raises:
        InputError: ``scenario`` is not a Scenario, ``vehicle`` not a Vehicle, or ``on_error``
            neither ``"raise"`` nor ``"record"``.
        TrimError: no trim exists at the scenario's initial condition (``on_error="raise"``).
    """
    from hsavctl.config.loader import LoadedScenario
    from hsavctl.runner import simulate as run_simulation

    scenario = _scenario_arg("scenario", scenario)
    if vehicle is not None:
        _vehicle_arg("vehicle", vehicle, names_too=False)
    on_error = _on_error_arg(on_error)
    return run_simulation(LoadedScenario.of(scenario, vehicle), on_error=on_error)


def write_run(run: Run, out_dir: Path | str, *, run_id: str | None = None, recording: bool | None = None) -> Path:
    """Write ``run`` as a run folder ``out_dir/<run_id or scenario name>/`` (what ``hsavctl run
    --out out_dir`` writes) and return the folder.

    Args:
        run: a simulated (or opened) run.
        out_dir: the folder that receives the run folder.
        run_id: the run folder's name (default: the scenario's name).
        recording: False for no recording.rrd; None as the scenario's ``outputs`` say.

    Raises:
        InputError: ``run`` is not a Run, ``out_dir`` not a path, or ``run_id`` not a plain name
            (letters, digits, ``._-``, not starting with a dot: never a path out of ``out_dir``).
        RunFolderError: something hsavctl did not write is at the run folder's place.
    """
    from hsavctl.results import Run
    from hsavctl.runner import write_run as write

    if not isinstance(run, Run):
        raise InputError(f"run: expected a Run (from hsavctl.simulate or hsavctl.open_run), got {_kind(run)}")
    out_dir = _path_arg("out_dir", out_dir)
    _check_run_id(run_id)
    if recording is not None and not isinstance(recording, bool):
        raise InputError(f"recording: expected True, False or None, got {_kind(recording)}")
    return write(run, out_dir, run_id=run_id, recording=recording)


def run_to_folder(scenario: Path | str | Scenario, out_dir: Path | str = "results", overrides: Overrides = None,
                  *, run_id: str | None = None, recording: bool | None = None, on_error: OnError = "raise") -> Run:
    """What ``hsavctl run SCENARIO --out OUT_DIR`` does: load, simulate and write the run folder
    ``out_dir/<run_id or scenario name>/``; returns the Run, its ``path`` that folder.

    Args:
        scenario: a scenario file, or a Scenario (then ``overrides`` must be None).
        out_dir: the folder that receives the run folder.
        overrides: as :func:`load_scenario`'s.
        run_id: the run folder's name (default: the scenario's name), a plain name.
        recording: False for no recording.rrd; None as the scenario's ``outputs`` say. The
            recording is written by a helper process started first, which imports rerun while this
            one loads and simulates.
        on_error: as :func:`simulate`'s; with ``"record"`` a failed run's folder is written.

    Raises:
        ScenarioError: an invalid scenario file. TrimError: no trim at its initial condition
            (``<file>: initial: ...``); nothing is written. RunFolderError: something hsavctl did
            not write is at the run folder's place; checked before the run.
    """
    import contextlib

    from hsavctl.config.loader import LoadedScenario, load
    from hsavctl.errors import TrimError
    from hsavctl.io.recording_worker import RecordingWriter
    from hsavctl.runner import execute

    out_dir = _path_arg("out_dir", out_dir)
    _check_run_id(run_id)
    on_error = _on_error_arg(on_error)
    if recording is not None and not isinstance(recording, bool):
        raise InputError(f"recording: expected True, False or None, got {_kind(recording)}")
    path = None
    given: Scenario | None = None
    if not isinstance(scenario, (str, os.PathLike)):
        scenario = given = _scenario_arg("scenario", scenario)
        if overrides is not None:
            raise InputError("overrides: only with a scenario file; a Scenario takes model_copy(update=...)")
    else:
        path = _path_arg("scenario", scenario)
        _check_overrides(overrides)
    # Started first: it imports rerun on the other core while this process loads and simulates.
    with contextlib.nullcontext() if recording is False else RecordingWriter() as writer:
        loaded = LoadedScenario.of(given) if given is not None else load(cast(Path, path), overrides or ())
        try:
            return execute(loaded, out_root=out_dir, run_id=run_id, recording=recording, recording_writer=writer,
                           on_error=on_error)
        except TrimError as exc:  # no trim at the initial condition: invalid input, nothing written
            raise TrimError(f"{path or loaded.scenario.name}: initial: {exc}") from None


def _check_run_id(run_id: Any) -> None:
    if run_id is not None and not (isinstance(run_id, str) and _PLAIN_NAME.match(run_id)):
        raise InputError(f"run_id: {run_id!r} is not a plain name (letters, digits and ._-, starting with a "
                         "letter or digit, at most 120): it names a folder inside out_dir")


def open_run(run_dir: Path | str) -> Run:
    """Read a complete run folder back into a :class:`~hsavctl.results.Run` (same columns, metrics,
    resolved scenario and vehicle as the Run that was written).

    Raises:
        RunFolderError: not a run folder, or an incomplete or damaged one.
    """
    from hsavctl.runner import open_run as read

    return read(_path_arg("run_dir", run_dir))


def run_sweep(sweep: Path | str | SweepPlan, out: Path | str, workers: int = 1, executor: str = "local",
              scheduler: str | None = None, resume: bool = False, *, recording: bool | None = None,
              on_progress: Callable[[Progress], None] | None = None) -> SweepResults:
    """Run a sweep file (grid, random, monte-carlo, sobol, latin-hypercube) into ``out/<sweep>/``.

    Args:
        sweep: the sweep YAML file (or a plan from :func:`hsavctl.sweep.expand.load_sweep`).
        out: the folder that receives ``<sweep name>/``.
        workers: worker processes (each runs one run at a time).
        executor: ``"local"`` (processes on this machine) or ``"dask"`` (dask.distributed).
        scheduler: with ``executor="dask"``, a scheduler address instead of a LocalCluster.
        resume: keep the complete runs of an earlier, interrupted sweep into the same folder.
        recording: False for no recording.rrd in any run; None as each scenario says.
        on_progress: called with the counts at the start and after every run.

    Returns:
        The finished sweep (see :func:`open_sweep`); its pass rate need not reach the sweep's
        ``require_pass_rate`` (compare ``results.pass_rate().rate`` with it).

    Raises:
        ScenarioError: an invalid sweep file; InputError: bad options or runs already there without
        ``resume``; SweepError, SweepInterrupted.
    """
    from hsavctl.sweep.dask_executor import DaskExecutor
    from hsavctl.sweep.executors import LocalExecutor
    from hsavctl.sweep.expand import SweepPlan, load_sweep
    from hsavctl.sweep.loop import run_sweep as run
    from hsavctl.sweep.results import SweepResults
    from hsavctl.workers import check_workers

    check_workers(workers)  # before any file is read
    if executor not in ("local", "dask"):
        raise InputError(f"executor {executor!r}: expected 'local' or 'dask'")
    if scheduler is not None and executor != "dask":
        raise InputError("a scheduler needs executor 'dask'")
    plan = sweep if isinstance(sweep, SweepPlan) else load_sweep(_path_arg("sweep", sweep))
    out = _path_arg("out", out)
    runner = LocalExecutor(workers) if executor == "local" else DaskExecutor(workers, scheduler)
    outcome = run(plan, out=Path(out), executor=runner, resume=resume, recording=recording, on_progress=on_progress)
    return SweepResults.open(outcome.sweep_dir)


def open_sweep(sweep_dir: Path | str) -> SweepResults:
    """Open a finished sweep folder: ``.summary`` (pyarrow Table), ``.pass_rate()`` with its Wilson
    interval, ``.runs()``, ``.worst(n)``.

    Raises:
        RunFolderError: not a finished sweep folder.
    """
    from hsavctl.sweep.results import SweepResults

    return SweepResults.open(_path_arg("sweep_dir", sweep_dir))
