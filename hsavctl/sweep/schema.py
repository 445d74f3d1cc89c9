"""The sweep file schema: a base scenario, how its parameters vary, and what counts as a pass.

Like the scenario schema, every model is frozen and forbids unknown keys, and every field has a
description. Checks that need the base scenario or the metric names (parameter paths, criteria)
live in :mod:`hsavctl.sweep.checks`, which knows the file's lines.
"""

from __future__ import annotations

from typing import Any, Literal

from pydantic import Field, model_validator

from hsavctl.config.schema import Strict

__all__ = ["METHODS", "SAMPLED_METHODS", "Normal", "Parameter", "Criterion", "Better", "SweepOutputs",
           "StopWhen", "Sweep"]

Method = Literal["grid", "random", "latin-hypercube", "sobol", "monte-carlo"]
METHODS: tuple[str, ...] = ("grid", "random", "latin-hypercube", "sobol", "monte-carlo")
SAMPLED_METHODS: tuple[str, ...] = ("random", "latin-hypercube", "sobol", "monte-carlo")
"""Methods that draw ``samples`` points; ``grid`` only crosses the ``values`` axes."""


class Normal(Strict):
    mean: float = Field(description="Mean of the normal distribution [unit of the parameter]")
    std: float = Field(gt=0, description="Standard deviation [unit of the parameter]")


class Parameter(Strict):
    """One swept scenario key: exactly one of ``values`` (a grid axis), ``uniform`` or ``normal``."""

    values: list[Any] | None = Field(
        default=None, min_length=1,
        description="A grid axis: every value is run (crossed with the other axes and the samples)")
    uniform: list[float] | None = Field(
        default=None, min_length=2, max_length=2,
        description="[low, high]: drawn uniformly between the bounds [unit of the parameter]")
    normal: Normal | None = Field(default=None, description="Drawn from a normal distribution")

    @model_validator(mode="after")
    def _one_kind(self):
        given = [k for k in ("values", "uniform", "normal") if getattr(self, k) is not None]
        if len(given) != 1:
            raise ValueError("give exactly one of 'values: [...]', 'uniform: [low, high]' or "
                             f"'normal: {{mean: M, std: S}}', got {len(given)}")
        if self.uniform is not None and not self.uniform[0] < self.uniform[1]:
            raise ValueError(f"uniform: low ({self.uniform[0]}) must be below high ({self.uniform[1]})")
        return self

    @property
    def kind(self) -> str:
        """``"values"``, ``"uniform"`` or ``"normal"``."""
        return "values" if self.values is not None else "uniform" if self.uniform is not None else "normal"

    @property
    def grid_values(self) -> list[Any]:
        """The grid axis ``values`` of a ``values`` parameter."""
        if self.values is None:
            raise ValueError(f"a {self.kind} parameter has no 'values'")
        return self.values

    @property
    def uniform_bounds(self) -> tuple[float, float]:
        """``(low, high)`` of a ``uniform`` parameter."""
        if self.uniform is None:
            raise ValueError(f"a {self.kind} parameter has no 'uniform' bounds")
        return self.uniform[0], self.uniform[1]

    @property
    def normal_dist(self) -> Normal:
        """The distribution of a ``normal`` parameter."""
        if self.normal is None:
            raise ValueError(f"a {self.kind} parameter has no 'normal' distribution")
        return self.normal


class Criterion(Strict):
    """Bounds one metric of a run must satisfy; a metric that is null (never settled, run failed) fails."""

    max: float | None = Field(default=None, description="Largest passing value [unit of the metric]")
    min: float | None = Field(default=None, description="Smallest passing value [unit of the metric]")

    @model_validator(mode="after")
    def _some_bound(self):
        if self.max is None and self.min is None:
            raise ValueError("give 'max: X', 'min: X' or both")
        if self.max is not None and self.min is not None and self.min > self.max:
            raise ValueError(f"min ({self.min}) must not be above max ({self.max})")
        return self

    def passes(self, value: float | None) -> bool:
        """Whether ``value`` is within the bounds; None and NaN fail."""
        if value is None or value != value:
            return False
        return (self.max is None or value <= self.max) and (self.min is None or value >= self.min)


ARM_NAME = r"^[A-Za-z0-9][A-Za-z0-9._-]*$"


class Better(Strict):
    """A paired gate: arm ``better`` passes more often than arm ``than`` on the same vehicles."""

    better: str = Field(min_length=1, description="The arm that must be better")
    than: str = Field(min_length=1, description="The arm it is compared with")
    level: float = Field(default=0.05, gt=0, lt=1, description="Significance level of the one-sided exact "
                                                               "McNemar test of 'no better' [-]")

    @model_validator(mode="after")
    def _two_arms(self):
        if self.better == self.than:
            raise ValueError(f"'better' and 'than' name the same arm {self.better!r}; name two arms")
        return self


class SweepOutputs(Strict):
    """Which runs keep their time series (:mod:`hsavctl.sweep.outputs`); summary.parquet always has every run."""

    timeseries: Literal["all", "failed", "none"] | None = Field(
        default=None,
        description="Which runs write timeseries.parquet (and recording.rrd when the scenario records): all; "
                    "failed (status not ok or a criterion violated); none. Default: failed for the sampled "
                    "methods, all for grid")
    decimate: int = Field(default=1, ge=1, le=1_000_000,
                          description="Keep every N-th sample of a kept time series, and the last one [-]")


class StopWhen(Strict):
    """Stop a sweep early once its pass rate is known (:mod:`hsavctl.sweep.sequential`)."""

    decided: bool = Field(default=False, description="Stop once the pass rate's confidence sequence lies wholly "
                                                     "above or below require_pass_rate")
    interval_width: float | None = Field(default=None, gt=0, lt=1,
                                         description="Stop once the pass rate's confidence sequence is narrower "
                                                     "than this [-]")
    confidence: float = Field(default=0.95, gt=0, lt=1,
                              description="Confidence of the sequence, valid at every look at once [-]")
    min_runs: int = Field(default=1, ge=1, description="Never stop before this many runs (of each arm) [-]")

    @model_validator(mode="after")
    def _some_rule(self):
        if not self.decided and self.interval_width is None:
            raise ValueError("give 'decided: true', 'interval_width: W' or both")
        return self


class Sweep(Strict):
    """Many runs of one base scenario with some of its keys varied."""

    name: str = Field(min_length=1, max_length=120, pattern=r"^[A-Za-z0-9][A-Za-z0-9._-]*$",
                      description="Sweep name; also its output folder's name")
    description: str = Field(default="", description="What the sweep studies")
    base: str = Field(min_length=1, description="The base scenario file, relative to this file")
    method: Method = Field(description="grid: cross the values axes; random / monte-carlo: independent "
                                       "draws; sobol, latin-hypercube: quasi-random draws (scipy.stats.qmc)")
    samples: int | None = Field(default=None, ge=1, le=1_000_000,
                                description="Draws of the sampled methods (crossed with the grid axes)")
    seed: int = Field(default=0, ge=0, description="Seed of every draw (numpy SeedSequence)")
    parameters: dict[str, Parameter] = Field(
        default_factory=dict, description="Dotted scenario key (as for --set) -> how it varies")
    overrides: list[str] = Field(
        default_factory=list, description="KEY=VALUE overrides (as for --set) applied to every run first")
    arms: dict[str, list[str]] | None = Field(
        default=None, min_length=1,
        description="Arm name -> KEY=VALUE overrides applied after 'overrides': every arm flies every point "
                    "(the same vehicles, crossed with the grid axes)")
    pairs: list[list[str]] | None = Field(
        default=None, min_length=1,
        description="[A, B] pairs of arms compared on common vehicles (default: every pair, in file order)")
    vehicles: str | None = Field(
        default=None, min_length=1,
        description="A frozen vehicle set (.parquet or .csv from 'hsavctl vehicles draw', relative to this "
                    "file): each row is a sample, its columns the parameters it sets")
    criteria: dict[str, Criterion] = Field(
        default_factory=dict, description="Metric name (a key of summary.json 'metrics') -> its bounds")
    require_pass_rate: float | dict[str, float] = Field(
        default=1.0, description="Fraction of runs that must pass for exit code 0 [-]: one number (for "
                                 "every arm), or arm -> its rate")
    require: Better | None = Field(default=None, description="A paired gate: {better: A, than: B, level: 0.05}")
    outputs: SweepOutputs = Field(default_factory=SweepOutputs,
                                  description="What the runs write beyond their summaries: {timeseries: all | failed "
                                              "| none, decimate: N}")
    stop_when: StopWhen | None = Field(default=None,
                                       description="Stop early once the pass rate is known: {decided: true} and/or "
                                                   "{interval_width: W}")

    @model_validator(mode="after")
    def _rates(self):
        rates = self.require_pass_rate if isinstance(self.require_pass_rate, dict) else {"": self.require_pass_rate}
        for arm, rate in rates.items():
            if not 0.0 <= rate <= 1.0:
                raise ValueError(f"require_pass_rate{'.' + arm if arm else ''}: must be between 0 and 1, got {rate}")
        return self

    @property
    def timeseries_policy(self) -> str:
        """``outputs.timeseries``, its default filled in: ``failed`` for the sampled methods, ``all`` for grid."""
        if self.outputs.timeseries is not None:
            return self.outputs.timeseries
        return "failed" if self.method in SAMPLED_METHODS else "all"

    @property
    def arm_names(self) -> list[str]:
        """The arms in file order; ``[]`` without arms."""
        return list(self.arms or {})

    def required_rate(self, arm: str | None) -> float | None:
        """The pass rate arm ``arm`` (None: the whole sweep) must reach; None when the mapping does
        not name it."""
        if isinstance(self.require_pass_rate, dict):
            return self.require_pass_rate.get(arm) if arm is not None else None
        return float(self.require_pass_rate)

    def compared_pairs(self) -> list[tuple[str, str]]:
        """The pairs of arms compared: ``pairs``, else every pair in file order."""
        if self.pairs is not None:
            return [(a, b) for a, b in self.pairs]
        names = self.arm_names
        return [(a, b) for i, a in enumerate(names) for b in names[i + 1:]]
