"""A run directory read for drawing: its time series, summary.json and scenario.yaml, through
:mod:`hsavctl.io.run_folder_read` (which names a damaged or incomplete folder before it is read)."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hsavctl.errors import InputError
from hsavctl.io import run_folder as RF, run_folder_read as RR

__all__ = ["RunData", "load_run", "is_run_dir", "REQUIRED_COLUMNS"]

REQUIRED_COLUMNS = ("time_s", "altitude_ft", "velocity_ft_s")


@dataclass(frozen=True)
class RunData:
    """One run directory's time series and summary."""

    path: Path
    columns: dict[str, np.ndarray]
    """Column name (with unit) -> samples, as in timeseries.parquet."""
    summary: dict = field(default_factory=dict)
    """summary.json ({} when absent or unreadable)."""
    scenario: dict = field(default_factory=dict)
    """scenario.yaml ({} when absent or unreadable)."""

    @property
    def scenario_name(self) -> str:
        return str(self.summary.get("scenario_name") or self.path.name)

    @property
    def description(self) -> str:
        return str(self.scenario.get("description") or "")

    @property
    def status(self) -> str:
        return str(self.summary.get("status") or "unknown")

    @property
    def reason(self) -> str:
        return str(self.summary.get("reason") or "")

    @property
    def metrics(self) -> dict[str, Any]:
        m = self.summary.get("metrics")
        return m if isinstance(m, dict) else {}

    def metric_unit(self, name: str) -> str | None:
        """A metric's unit: summary.json's ``metric_units`` (the registry's when the run was written),
        else the registry's; None when neither knows it."""
        from hsavctl.sim.metrics import metric_unit

        units = self.summary.get("metric_units")
        unit = units.get(name) if isinstance(units, dict) else None
        return unit if isinstance(unit, str) else metric_unit(name)

    def has(self, *names: str) -> bool:
        return all(n in self.columns for n in names)


def is_run_dir(path: Path) -> bool:
    """Whether ``path`` is a run directory with a time series to draw."""
    return (Path(path) / RF.TIMESERIES).is_file()


def load_run(run_dir: Path, *, columns: Sequence[str] | None = None) -> RunData:
    """Read ``run_dir``'s time series (all columns, or only ``columns`` when given), summary and
    scenario through :mod:`hsavctl.io.run_folder_read`.

    Raises:
        RunFolderError: the folder does not exist, is not a run directory, or its time series cannot be read.
    """
    import yaml

    run_dir = Path(run_dir)
    if (run_dir / RF.SUMMARY).is_file():  # a damaged output is named before it is read
        RR.check_intact(run_dir, RR.read_summary(run_dir))
    table, _, _ = RR.read_columns(run_dir, columns)
    summary = RR.read_summary(run_dir)  # a folder without summary.json is not a finished run
    from hsavctl.io.parquet import column_to_numpy

    cols = {name: np.asarray(column_to_numpy(table.column(name)), dtype=float) for name in table.column_names}
    missing = [c for c in REQUIRED_COLUMNS if c not in cols]
    if missing:
        raise InputError(f"{run_dir / RF.TIMESERIES}: no column(s) {missing}; is it a time series written by "
                         "`hsavctl run`?")
    try:
        scenario = yaml.safe_load(RR.read_text(run_dir, RF.SCENARIO) or "")
    except yaml.YAMLError:  # a missing or damaged scenario.yaml loses only the subtitle
        scenario = {}
    return RunData(path=run_dir, columns=cols, summary=summary,
                   scenario=scenario if isinstance(scenario, dict) else {})
