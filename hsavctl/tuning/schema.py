"""The tune file schema: a base scenario, the gains to tune, the vehicles they are judged on, the
cost, the optimiser and the validation (docs/tuning.md).

As the scenario and sweep schemas: every model is frozen, forbids unknown keys and describes every
field. Checks that need the base scenario or the metric names live in :mod:`hsavctl.tuning.plan`,
which knows the file's lines.
"""

from __future__ import annotations

from pydantic import Field, model_validator

from hsavctl.config.schema import Strict
from hsavctl.sweep.schema import Criterion, Parameter

__all__ = ["Gain", "Vehicles", "Term", "Objective", "Optimizer", "Validation", "Tune"]


class Gain(Strict):
    """One tuned scenario key, searched between ``low`` and ``high`` (linearly or in log)."""

    low: float = Field(description="Smallest value searched [unit of the parameter]")
    high: float = Field(description="Largest value searched [unit of the parameter]")
    log: bool = Field(default=False, description="Search log(value) uniformly (for gains spanning decades)")

    @model_validator(mode="after")
    def _ordered(self):
        if not self.low < self.high:
            raise ValueError(f"low ({self.low}) must be below high ({self.high})")
        if self.log and self.low <= 0:
            raise ValueError(f"log: true needs low > 0, got {self.low}")
        return self


class Vehicles(Strict):
    """The uncertain vehicles each candidate is flown on: drawn afresh each generation
    (``per_generation`` and ``parameters``), or a frozen set (``set``) flown by every generation."""

    per_generation: int | None = Field(default=None, ge=1, le=100_000, description="Vehicles drawn for each "
                                       "generation; every candidate of a generation flies the same ones")
    seed: int = Field(default=0, ge=0, description="Seed of the vehicle stream: generation g draws "
                      "with the seed SeedSequence(seed, spawn_key=(g,))")
    parameters: dict[str, Parameter] = Field(
        default_factory=dict, description="Dotted scenario key (uncertainty.*) -> its distribution, as in sweeps "
        "('uniform: [low, high]' or 'normal: {mean, std}')")
    set: str | None = Field(default=None, min_length=1, description="A frozen vehicle set (.parquet or .csv from "
                            "'hsavctl vehicles draw', relative to the tune file): every generation and the "
                            "validation fly exactly its vehicles")

    @model_validator(mode="after")
    def _drawn_or_set(self):
        if self.set is not None:
            if self.parameters or self.per_generation is not None:
                raise ValueError("give either 'set: FILE' or 'per_generation' and 'parameters', not both")
        elif self.per_generation is None or not self.parameters:
            raise ValueError("give 'per_generation: N' and 'parameters' (the distributions drawn), or "
                             "'set: FILE' (a frozen vehicle set)")
        return self


class Term(Strict):
    weight: float = Field(description="Weight of the metric's mean over the vehicles [1/unit of the metric]")
    cap: float | None = Field(default=None, description="A run's value is clipped to this, and a run "
                              "without the value (diverged) counts as it; none: such runs are left out "
                              "of the mean [unit of the metric]")


class Objective(Strict):
    """cost = sum of weight * mean(metric) over the terms + failure_penalty * (upper Wilson bound
    of the failure probability). A failure is a run that is not ok or misses a criterion."""

    metrics: dict[str, Term | float] = Field(
        default_factory=dict, description="Metric name (a key of summary.json 'metrics') -> its weight, "
        "or {weight, cap}")
    criteria: dict[str, Criterion] = Field(
        default_factory=dict, description="Metric name -> bounds a run must meet to pass, as in sweeps")
    failure_penalty: float = Field(default=100.0, ge=0, description="Weight of the upper Wilson bound "
                                   "of the failure probability [cost units]")
    confidence: float = Field(default=0.95, gt=0, lt=1, description="Two-sided level of that Wilson interval [-]")

    def terms(self) -> dict[str, Term]:
        return {k: v if isinstance(v, Term) else Term(weight=float(v)) for k, v in self.metrics.items()}


class Optimizer(Strict):
    method: str = Field(default="cma-es", pattern="^cma-es$", description="cma-es (the pycma package)")
    population: int = Field(ge=2, le=10_000, description="Candidates per generation (CMA-ES lambda)")
    generations: int = Field(ge=1, le=100_000, description="Generations to run")
    sigma0: float = Field(default=0.2, gt=0, le=1, description="Initial step size in the normalised "
                          "coordinates, where every parameter spans [0, 1] [-]")
    seed: int = Field(default=1, ge=1, lt=2**31, description="Seed of the optimiser's draws")


class Validation(Strict):
    vehicles: int = Field(default=200, ge=0, le=1_000_000, description="Fresh vehicles the best and the "
                          "base gains are each run on (0 runs no validation)")
    seed: int = Field(default=1, ge=0, description="Seed of the validation vehicles (a monte-carlo sweep's seed)")
    require_pass_rate: float = Field(default=0.9, ge=0, le=1, description="Pass rate the best gains must "
                                     "reach on the validation vehicles for exit code 0 [-]")


class Tune(Strict):
    """Gains of one base scenario tuned by CMA-ES over populations of uncertain vehicles."""

    name: str = Field(min_length=1, max_length=120, pattern=r"^[A-Za-z0-9][A-Za-z0-9._-]*$",
                      description="Tune name; also its output folder's name")
    description: str = Field(default="", description="What the tune is for")
    base: str = Field(min_length=1, description="The base scenario file, relative to this file")
    overrides: list[str] = Field(
        default_factory=list, description="KEY=VALUE overrides (as for --set) applied to every run first")
    parameters: dict[str, Gain] = Field(min_length=1, description="Dotted scenario key -> its search range; "
                                        "the base scenario's value is the starting point")
    vehicles: Vehicles = Field(description="The uncertain vehicles")
    objective: Objective = Field(description="The cost of a candidate")
    optimizer: Optimizer = Field(description="The search")
    validation: Validation = Field(default_factory=Validation, description="The check on fresh vehicles")
