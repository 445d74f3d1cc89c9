"""Rerun recordings (``.rrd``) of a run: whole series sent column-wise on an exact nanosecond
``sim_time`` timeline, styling logged once as static, the resolved scenario as a document, and a
blueprint laying the views out like the paper's figures (Butt, Yan & Kendrick 2010, Fig. 1 ...).

Written for rerun-sdk 0.41. Each call uses its own ``rr.RecordingStream`` (never the global one),
saves to a temporary sibling and renames it into place when the stream has been finalized.
"""

from __future__ import annotations

import math
import re
import uuid
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from hsavctl.errors import HsavError
from hsavctl.io.atomic import atomic_path

APPLICATION_ID = "hsavctl"
TIMELINE = "sim_time"
RERUN_VERSION = "0.41"
SCENARIO_ENTITY = "/scenario"

_DEG = 180.0 / math.pi

# Colours (RGB): the actual signal, its reference/demand, a command.
_ACTUAL = (31, 119, 180)
_REFERENCE = (255, 127, 14)
_COMMAND = (127, 127, 127)
_PALETTE = ((31, 119, 180), (214, 39, 40), (44, 160, 44), (148, 103, 189))


@dataclass(frozen=True)
class Series:
    """One scalar series in the recording.

    ``value = column * scale`` in ``unit``; ``label`` is the legend name (the unit is appended).
    """

    entity: str
    column: str
    scale: float
    unit: str
    label: str
    color: tuple[int, int, int]

    @property
    def display_name(self) -> str:
        return f"{self.label} [{self.unit}]"


SERIES: tuple[Series, ...] = (
    # Fig. 1 of the paper: tracking
    Series("/altitude/actual", "altitude_ft", 1.0, "ft", "altitude h", _ACTUAL),
    Series("/altitude/reference", "altitude_ref_ft", 1.0, "ft", "reference h_d", _REFERENCE),
    Series("/altitude/command", "altitude_cmd_ft", 1.0, "ft", "command h_c", _COMMAND),
    Series("/velocity/actual", "velocity_ft_s", 1.0, "ft/s", "velocity V", _ACTUAL),
    Series("/velocity/reference", "velocity_ref_ft_s", 1.0, "ft/s", "reference V_d", _REFERENCE),
    Series("/velocity/command", "velocity_cmd_ft_s", 1.0, "ft/s", "command V_c", _COMMAND),
    Series("/flight_path_angle/actual", "flight_path_angle_rad", _DEG, "deg", "flight-path angle gamma", _ACTUAL),
    Series("/flight_path_angle/reference", "flight_path_angle_ref_rad", _DEG, "deg", "demand gamma_d", _REFERENCE),
    Series("/elevator", "elevator_rad", _DEG, "deg", "elevator delta_e", _ACTUAL),
    Series("/elevator/command", "elevator_cmd_rad", _DEG, "deg", "command (before saturation)", _COMMAND),
    Series("/throttle/actual", "throttle", 1.0, "-", "throttle beta", _ACTUAL),
    Series("/throttle/command", "throttle_cmd", 1.0, "-", "command beta_c", _COMMAND),
    # states
    Series("/angle_of_attack", "angle_of_attack_rad", _DEG, "deg", "angle of attack alpha", _ACTUAL),
    Series("/pitch_angle", "pitch_angle_rad", _DEG, "deg", "pitch angle theta", _ACTUAL),
    Series("/pitch_rate", "pitch_rate_rad_s", _DEG, "deg/s", "pitch rate q", _ACTUAL),
    Series("/mach", "mach", 1.0, "-", "Mach number", _ACTUAL),
    # controller internals: DSC surfaces (paper eqs. 14-26) and the RBF weight norms
    Series("/surfaces/s1", "s1_rad", _DEG, "deg", "S1", _PALETTE[0]),
    Series("/surfaces/s2", "s2_rad", _DEG, "deg", "S2", _PALETTE[1]),
    Series("/surfaces/s3", "s3_rad_s", _DEG, "deg/s", "S3", _PALETTE[2]),
    Series("/networks/gf1", "gf1_weight_norm", 1.0, "-", "||W_gf1||", _PALETTE[0]),
    Series("/networks/g1", "g1_weight_norm", 1.0, "-", "||W_g1||", _PALETTE[1]),
    Series("/networks/gf3", "gf3_weight_norm", 1.0, "-", "||W_gf3||", _PALETTE[2]),
    Series("/networks/g3", "g3_weight_norm", 1.0, "-", "||W_g3||", _PALETTE[3]),
)



def _declared_series() -> tuple[Series, ...]:
    """The columns that hsavctl/declarations.py marks ``rerun`` (beyond the paper's panels above),
    each at ``/signals/<column>`` in its own unit."""
    from hsavctl.declarations import SIGNALS

    styled = {s.column for s in SERIES}
    return tuple(Series(f"/signals/{sg.column}", sg.column, 1.0, sg.unit or "-", sg.description, _ACTUAL)
                 for sg in SIGNALS if sg.rerun and sg.column and sg.column not in styled)


DECLARED_SERIES = _declared_series()
SERIES = SERIES + DECLARED_SERIES

# Every entity path a full recording holds (series first, then the scenario document).
RECORDING_ENTITIES: tuple[str, ...] = (*(s.entity for s in SERIES), SCENARIO_ENTITY)


def recording_entities() -> list[str]:
    """The entity paths of a recording written from a full set of columns."""
    return list(RECORDING_ENTITIES)


def time_ns(time_s: np.ndarray) -> np.ndarray:
    """Exact integer nanoseconds of the simulated time: ``round(time_s * 1e9)`` as int64."""
    return np.round(np.asarray(time_s, dtype=np.float64) * 1e9).astype(np.int64)


def _blueprint(present: set[str], law: list[Series] | None = None):
    """Views laid out like the paper's figures; a view only for entities actually present.

    Tab 1 is Fig. 1 (flight-path angle, altitude, elevator, throttle, velocity); tab 2 the DSC
    surfaces and RBF weight norms; tab 3 the other states; tab 4 the signals that
    hsavctl/declarations.py adds to the recording; tab 5 the law's own states and signals
    (:func:`law_series`). The scenario document sits alongside.
    """
    import rerun.blueprint as rrb

    def view(name: str, *entities: str):
        wanted = [e for e in entities if e in present]
        # "+ /path" (no "/**"): exactly that entity, so /elevator does not pull in /elevator/command twice
        return rrb.TimeSeriesView(name=name, contents=[f"+ {e}" for e in wanted]) if wanted else None

    def grid(name: str, *views):
        shown = [v for v in views if v is not None]
        return rrb.Grid(*shown, name=name, grid_columns=2) if shown else None

    tabs = [t for t in (
        grid("Fig. 1: tracking",
             view("Flight-path angle [deg]", "/flight_path_angle/actual", "/flight_path_angle/reference"),
             view("Altitude [ft]", "/altitude/actual", "/altitude/reference", "/altitude/command"),
             view("Elevator [deg]", "/elevator", "/elevator/command"),
             view("Throttle [-]", "/throttle/actual", "/throttle/command"),
             view("Velocity [ft/s]", "/velocity/actual", "/velocity/reference", "/velocity/command")),
        grid("Surfaces & networks",
             view("Surfaces S1, S2 [deg]", "/surfaces/s1", "/surfaces/s2"),
             view("Surface S3 [deg/s]", "/surfaces/s3"),
             view("RBF weight norms [-]", "/networks/gf1", "/networks/g1", "/networks/gf3", "/networks/g3")),
        grid("States",
             view("Angle of attack [deg]", "/angle_of_attack"),
             view("Pitch angle [deg]", "/pitch_angle"),
             view("Pitch rate [deg/s]", "/pitch_rate"),
             view("Mach [-]", "/mach")),
        grid("Signals", *(view(s.display_name, s.entity) for s in DECLARED_SERIES)),
        grid("Law", *(view(s.display_name, s.entity) for s in law or [])),
    ) if t is not None]
    scenario = rrb.TextDocumentView(name="Scenario", origin=SCENARIO_ENTITY)
    root = rrb.Horizontal(rrb.Tabs(*tabs, active_tab=0), scenario, column_shares=[3, 1]) if tabs else scenario
    _stable_ids(root, "root")
    return rrb.Blueprint(root, rrb.SelectionPanel(state="collapsed"))


_BLUEPRINT_NAMESPACE = uuid.UUID("9d3c4f0e-6a51-4c36-9a8e-2f1f3b7c5d10")


def _stable_ids(node, key: str) -> None:
    """Give views and containers ids derived from their place in the layout, not random uuid4s.

    The ids become entity paths (``/view/<id>``, ``/container/<id>``) and rerun interns entity paths
    for the life of the process: random ids made every recording keep ~10 KiB for good. Stable ids
    also make the blueprint the same in every file, so the viewer keeps one layout for hsavctl.
    """
    import rerun.blueprint as rrb

    node.id = uuid.uuid5(_BLUEPRINT_NAMESPACE, f"{key}:{node.name or ''}")
    if isinstance(node, rrb.Container):
        for i, child in enumerate(node.contents):
            _stable_ids(child, f"{key}/{i}")


def _scenario_markdown(scenario_yaml: str, title: str) -> str:
    """The scenario as markdown: a heading and the YAML in a code fence longer than any backtick run."""
    runs = re.findall(r"`+", scenario_yaml)
    fence = "`" * max(3, 1 + max((len(r) for r in runs), default=0))
    head = f"# {title}\n\n" if title else "# Scenario\n\n"
    return f"{head}Resolved scenario (YAML):\n\n{fence}yaml\n{scenario_yaml.rstrip()}\n{fence}\n"


def _log_everything(rec, columns: dict[str, np.ndarray], *, scenario_yaml: str, title: str,
                    units: Mapping[str, str]) -> None:
    import rerun as rr

    times = rr.TimeColumn(TIMELINE, duration=time_ns(columns["time_s"]).astype("timedelta64[ns]"))
    own = law_series(columns, units)
    present = [s for s in SERIES if s.column in columns] + own
    for s in present:
        rec.log(s.entity, rr.SeriesLines(names=s.display_name, colors=[s.color], widths=1.5), static=True)
        values = np.asarray(columns[s.column], dtype=np.float64)
        if s.scale != 1.0:
            values = values * s.scale
        rec.send_columns(s.entity, indexes=[times], columns=rr.Scalars.columns(scalars=values))
    rec.log(SCENARIO_ENTITY, rr.TextDocument(_scenario_markdown(scenario_yaml, title),
                                            media_type=rr.MediaType.MARKDOWN), static=True)
    _send_blueprint(rec, _blueprint({s.entity for s in present}, own), make_active=True,
                    make_default=True)


def law_series(columns, units: Mapping[str, str]) -> list[Series]:
    """The law's own columns (hsavctl/law.py: those hsavctl's tables do not declare and the panels
    above do not draw), each at ``/law/<column>`` in the unit its law declares (``units``: column ->
    unit, as the time series records it; "-" for none or a dimensionless one)."""
    from hsavctl.declarations import SIGNALS
    from hsavctl.sim.metrics import unit_text

    known = {sg.column for sg in SIGNALS if sg.column} | {s.column for s in SERIES}
    return [Series(f"/law/{name}", name, 1.0, unit_text(units.get(name)), name, _PALETTE[i % len(_PALETTE)])
            for i, name in enumerate(c for c in columns if c not in known)]


def _send_blueprint(rec, blueprint, *, make_active: bool, make_default: bool) -> None:
    """``rec.send_blueprint(...)`` without its leak.

    In rerun-sdk 0.41 ``RecordingStream.send_blueprint`` builds the blueprint in a temporary
    blueprint stream with a memory sink (``rerun.blueprint.api.create_in_memory_blueprint``) and
    never disconnects it; the sink and the stream keep each other alive, so every call leaks that
    stream's two threads (``ChunkBatcher``, ``RecordingStream``) and its buffers for the rest of the
    process. Same steps here, but the temporary stream is disconnected once its bytes were sent.
    """
    import rerun_bindings as bindings
    from rerun import RecordingStream

    bp_stream = RecordingStream._from_native(bindings.new_blueprint(
        application_id=APPLICATION_ID, make_default=False, make_thread_default=False, default_enabled=True))
    try:
        bp_stream.set_time("blueprint", sequence=0)
        blueprint.to_blueprint()._log_to_stream(bp_stream)
        storage = bp_stream.memory_recording().storage
        bindings.send_blueprint(storage, make_active, make_default, recording=rec.to_native())
        del storage
    finally:
        bp_stream.disconnect()
        del bp_stream


def write_recording(path: Path, columns: dict[str, np.ndarray], *, run_id: str, scenario_yaml: str,
                    title: str = "", units: Mapping[str, str] | None = None) -> None:
    """Write a Rerun recording of a run's time series, atomically.

    Args:
        path: the ``.rrd`` file to write (replaced if present).
        columns: the named time-series columns (``hsavctl.sim.columns.COLUMNS``); ``time_s`` [s] is
            required, any other missing column just drops its entity. NaN values are logged as is.
        run_id: the recording id (the run's id).
        scenario_yaml: the resolved scenario, shown as a markdown document at ``/scenario``.
        title: the recording name shown by the viewer (and the document's heading).
        units: column -> unit (the time series' units): the unit in the names of a law's own
            series (:func:`law_series`); hsavctl's own series carry theirs.

    Each call makes, finalizes and releases its own stream, so it is safe to call many times in
    one process and inside worker processes (never create a stream in a parent and fork).

    Raises:
        ValueError: when ``time_s`` is missing.
        HsavError: when Rerun logging is switched off in the environment (``RERUN=off``).
    """
    import rerun as rr

    if "time_s" not in columns:
        raise ValueError("a recording needs the 'time_s' column")
    path = Path(path)
    with atomic_path(path) as tmp:
        rec = rr.RecordingStream(APPLICATION_ID, recording_id=run_id, send_properties=True)
        try:
            if not rr.is_enabled(rec):
                raise HsavError("Rerun logging is disabled (RERUN=off in the environment), so no "
                                f"recording can be written to {path}; unset RERUN or set RERUN=on.")
            rec.save(tmp)
            if title:
                rec.send_recording_name(title)
            _log_everything(rec, columns, scenario_yaml=scenario_yaml, title=title, units=units or {})
            rec.flush()  # blocking: everything encoded and written to the temporary file
        finally:
            rec.disconnect()  # finalizes the file (footer) and closes it, before the rename
            del rec
            _release_finished_streams()


def _release_finished_streams() -> None:
    """Join the threads and free the buffers of recording streams no longer referenced.

    rerun-sdk 0.41 keeps a dropped ``RecordingStream``'s batcher and sink threads (two per stream)
    and its buffers alive: ``RecordingStream.__del__`` only disconnects orphaned streams. The sweep
    that actually releases them is ``flush_and_cleanup_orphaned_recordings`` (what ``rr.init`` runs
    before re-initializing); our streams are already flushed and disconnected, so it is cheap.
    """
    import rerun_bindings as bindings

    bindings.flush_and_cleanup_orphaned_recordings()


def preload() -> None:
    """Import rerun ahead of use (~0.3 s). The runner calls it on a thread while the GIL-free
    simulation core runs, so that the import costs no wall time."""
    import pyarrow as pa
    import rerun
    import rerun.blueprint  # noqa: F401
    import rerun_bindings  # noqa: F401

    # rerun hands numpy columns to pyarrow.array, which imports pandas (~1 s) when it is installed:
    # pay that here too, not when the recording is written.
    pa.array(np.zeros(1))
