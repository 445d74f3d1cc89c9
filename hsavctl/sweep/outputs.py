"""Which runs of a sweep keep their time series, and at what rate: the sweep file's ``outputs`` block.

* ``timeseries: all``: every run writes timeseries.parquet (and recording.rrd when its scenario
  records one).
* ``timeseries: failed``: only runs that do not pass (status not ``ok``, or a criterion violated,
  judged by :func:`hsavctl.sweep.folder.row_passes`'s rule) write them; a passing run's folder holds
  its summary, scenario, vehicle and log. The default of the sampled methods.
* ``timeseries: none``: no run writes them.
* ``decimate: N``: a kept time series holds every N-th sample and the last one.

A run's metrics are computed on the whole time series before anything is dropped, so
summary.parquet and every run's summary.json are the same whatever the policy. An
:class:`OutputPolicy` is plain data: it travels to any worker inside its task.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from hsavctl.io.run_folder import DECIMATE_KEY, decimate_columns  # what a run folder writes

__all__ = ["TIMESERIES_CHOICES", "DECIMATE_KEY", "OutputPolicy", "policy_of", "decimate_columns"]

TIMESERIES_CHOICES = ("all", "failed", "none")



def _passes(value: Any, low: float | None, high: float | None) -> bool:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        return False
    return (high is None or value <= high) and (low is None or value >= low)


@dataclass(frozen=True)
class OutputPolicy:
    """What a sweep's runs write beyond their summary."""

    timeseries: str = "all"
    """``all``, ``failed`` or ``none``."""
    decimate: int = 1
    """Keep every ``decimate``-th sample of a kept time series (and the last one) [-]."""
    criteria: dict[str, tuple[float | None, float | None]] = field(default_factory=dict)
    """Metric -> (min, max) bounds: what ``failed`` judges a run by."""

    def passes(self, status: str, metrics: Mapping[str, Any]) -> bool:
        """Whether a run with this status and these metrics passes the sweep's criteria."""
        return status == "ok" and all(_passes(metrics.get(m), lo, hi) for m, (lo, hi) in self.criteria.items())

    def keeps(self, status: str, metrics: Mapping[str, Any]) -> bool:
        """Whether a run with this status and these metrics keeps its time series."""
        if self.timeseries == "all":
            return True
        if self.timeseries == "none":
            return False
        return not self.passes(status, metrics)

    def conforms(self, summary: Mapping[str, Any], *, scenario_writes: bool = True) -> bool:
        """Whether a verified run folder (its summary.json) holds what this policy asks of it: when
        :meth:`keeps` says the run keeps its time series, one decimated by :attr:`decimate`. A run
        it would not keep conforms whatever else it holds (a kept run is never made again only to
        drop a file). A failed run without columns writes none whatever the policy, and so does a
        run whose scenario writes no time series (``scenario_writes`` False: its
        ``outputs.timeseries`` is false)."""
        from hsavctl.io.run_folder import TIMESERIES

        if not self.keeps(str(summary.get("status")), summary.get("metrics") or {}):
            return True
        if TIMESERIES in (summary.get("files") or []):
            return int(summary.get(DECIMATE_KEY) or 1) == self.decimate
        return not scenario_writes or summary.get("status") == "failed"


def policy_of(sweep) -> OutputPolicy:
    """The :class:`OutputPolicy` of a validated :class:`~hsavctl.sweep.schema.Sweep`."""
    return OutputPolicy(timeseries=sweep.timeseries_policy, decimate=sweep.outputs.decimate,
                        criteria={m: (c.min, c.max) for m, c in sweep.criteria.items()})
