"""A run's outcome as a value: :class:`Run` (what :func:`hsavctl.simulate` returns and
:func:`hsavctl.open_run` reads back) and its :class:`RunStatus`.

Importing this module is cheap: numpy only. pyarrow is imported by :meth:`Run.to_arrow`, pandas and
polars by the conversions that need them.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Literal

import numpy as np

from hsavctl.errors import MissingExtraError

if TYPE_CHECKING:
    import pyarrow

    from hsavctl.config.schema import Scenario
    from hsavctl.vehicle.params import Vehicle

__all__ = ["RunStatus", "Run", "OnError", "ON_ERROR"]

OnError = Literal["raise", "record"]
"""What an exception raised while simulating does (``hsavctl.simulate(..., on_error=...)``): it is
raised, or it is recorded as the reason of a Run with status ``failed``."""
ON_ERROR: tuple[OnError, ...] = ("raise", "record")


class RunStatus(enum.StrEnum):
    """How a run ended. The values are the strings summary.json and summary.parquet hold."""

    OK = "ok"
    DIVERGED = "diverged"
    FAILED = "failed"

    @property
    def message(self) -> str:
        """What the status means, in one sentence."""
        return {"ok": "The run reached its end time inside the envelope.",
                "diverged": "The state left the envelope or became non-finite; the run stopped there "
                            "(see reason).",
                "failed": "The run did not finish: a budget ran out (steps, wall time), the step size fell "
                          "below its floor, or, recorded with on_error='record', the simulation raised an error; "
                          "see reason (and run.log)."}[self.value]

    def __str__(self) -> str:
        return self.value


@dataclass
class Run:
    """One simulated run: status, metrics, trim, the resolved scenario and the time series.

    ``columns`` maps a name with its unit (``altitude_ft``, ``elevator_rad``, ``time_s``...) to a
    1-D float array; ``units`` gives each column's unit (``"ft"``, ``"rad"``, ``"s"``).
    """

    scenario: Scenario
    """The resolved scenario (every default filled in, CSV tables inlined)."""
    vehicle: Vehicle
    status: RunStatus
    reason: str
    """Why the run diverged or failed; ``""`` when ok."""
    metrics: dict[str, float]
    """The metrics of summary.json (``altitude_settling_time_s``, ``elevator_max_abs_deg``...);
    NaN where undefined (summary.json writes null)."""
    trim: dict[str, Any]
    """The trim at the initial condition: ``alpha_rad``, ``throttle``, ``elevator_rad``... (empty when
    the simulation failed before trimming)."""
    columns: dict[str, np.ndarray]
    units: dict[str, str]
    descriptions: dict[str, str] = field(default_factory=dict)
    details: dict[str, Any] = field(default_factory=dict)
    """The rest of summary.json: ``stop_time_s`` [s], ``integrator`` statistics,
    ``network_fit_relative_rms``, ``hsavctl_version``, ``scenario_hash``, ``created_utc``..."""
    log: list[str] = field(default_factory=list)
    """run.log lines so far, one fact each."""
    path: Path | None = None
    """The run folder, once written (:func:`hsavctl.write_run`) or when opened (:func:`hsavctl.open_run`)."""

    @property
    def ok(self) -> bool:
        return self.status is RunStatus.OK

    @property
    def summary(self) -> dict[str, Any]:
        """What summary.json holds (without ``files``, which the folder adds)."""
        out = {**self.details, "status": self.status.value, "reason": self.reason}
        if self.trim:
            out["trim"] = self.trim
        if self.metrics:
            from hsavctl.sim.metrics import metric_units

            out["metrics"] = dict(self.metrics)
            units = metric_units()
            out["metric_units"] = {k: units.get(k) for k in self.metrics}  # null: not in the registry
        return out

    def to_arrow(self) -> pyarrow.Table:
        """The time series as a pyarrow Table, with each field's unit and description in its
        metadata (``b"unit"``, ``b"description"``) -- the table timeseries.parquet holds."""
        from hsavctl.io.parquet import build_table

        meta: dict[str, str] = {k: str(self.details[k])
                                for k in ("hsavctl_version", "scenario_hash", "created_utc", "run_id")
                                if k in self.details}
        return build_table(self.columns, units=self.units, descriptions=self.descriptions,
                           metadata={**meta, "status": self.status.value, "reason": self.reason})

    def to_pandas(self):
        """The time series as a pandas DataFrame (needs pandas: ``pip install 'hsavctl[pandas]'``)."""
        try:
            import pandas  # noqa: F401
        except ImportError:
            raise MissingExtraError("Run.to_pandas needs pandas; install it with "
                                    "pip install 'hsavctl[pandas]'") from None
        return self.to_arrow().to_pandas()

    def to_polars(self):
        """The time series as a polars DataFrame (needs polars: ``pip install 'hsavctl[polars]'``)."""
        try:
            import polars
        except ImportError:
            raise MissingExtraError("Run.to_polars needs polars; install it with "
                                    "pip install 'hsavctl[polars]'") from None
        return polars.from_arrow(self.to_arrow())

    def __repr__(self) -> str:
        rows = len(next(iter(self.columns.values()))) if self.columns else 0
        where = f", path={str(self.path)!r}" if self.path else ""
        return (f"Run({self.scenario.name!r}, status={self.status.value!r}, reason={self.reason!r}, "
                f"{rows} rows x {len(self.columns)} columns{where})")


def metrics_from_json(raw: Any) -> dict[str, float]:
    """summary.json's metrics with null read back as NaN."""
    if not isinstance(raw, dict):
        return {}
    return {k: (math.nan if v is None else float(v)) for k, v in raw.items()}
