"""The falsify file schema: a base scenario, the box of vehicles searched, the criteria a run must
meet, how a run's margin is graded, the search and its random baseline (docs/falsification.md).

As the scenario, sweep and tune schemas: every model is frozen, forbids unknown keys and describes
every field. Checks that need the base scenario or the metric names live in
:mod:`hsavctl.falsification.plan`, which knows the file's lines.
"""

from __future__ import annotations

from typing import Literal

from pydantic import Field

from hsavctl.config.schema import Strict
from hsavctl.sweep.schema import Criterion
from hsavctl.tuning.schema import Gain

__all__ = ["Range", "Margin", "Optimizer", "Baseline", "Falsify"]


class Range(Gain):
    """One searched scenario key, between ``low`` and ``high`` (linearly or in log)."""


class Margin(Strict):
    """How far a run is from failing (docs/falsification.md, *The margin*)."""

    scales: dict[str, float] = Field(
        default_factory=dict, description="Criterion metric -> the scale its slack is divided by "
        "(default: the absolute value of the criterion's bound) [unit of the metric]")


class Optimizer(Strict):
    method: Literal["cma-es"] = Field(default="cma-es", description="cma-es (the pycma package)")
    restarts: Literal["ipop", "bipop"] = Field(
        default="bipop", description="Restart strategy once a CMA-ES run stops: ipop doubles the "
        "population each restart; bipop alternates doubled populations with small ones of smaller steps")
    budget: int = Field(ge=1, le=1_000_000, description="Runs the search may use, all restarts together")
    population: int | None = Field(default=None, ge=2, le=10_000, description="Candidates per generation "
                                   "of the first CMA-ES run (default: pycma's 4 + floor(3 ln d))")
    sigma0: float = Field(default=0.3, gt=0, le=1, description="Initial step size in the normalised "
                          "coordinates, where every searched key spans [0, 1] [-]")
    seed: int = Field(default=1, ge=1, lt=2**31, description="Seed of the search's draws")
    stop_at_first: bool = Field(default=False, description="Stop after the batch holding the first "
                                "failing run (the baseline too)")


class Baseline(Strict):
    enabled: bool = Field(default=True, description="Also sample the box uniformly with the search's budget")
    seed: int | None = Field(default=None, ge=0, description="Seed of the uniform draws: sample s draws "
                             "from SeedSequence(seed, spawn_key=(s,)) (default: optimizer.seed)")


class Falsify(Strict):
    """A search of the vehicle box for the vehicles one design fails on."""

    name: str = Field(min_length=1, max_length=120, pattern=r"^[A-Za-z0-9][A-Za-z0-9._-]*$",
                      description="Falsification name; also its output folder's name")
    description: str = Field(default="", description="What the search is for")
    base: str = Field(min_length=1, description="The base scenario file (the design), relative to this file")
    overrides: list[str] = Field(
        default_factory=list, description="KEY=VALUE overrides (as for --set) applied to every run first")
    search: dict[str, Range] = Field(min_length=1, description="Dotted scenario key -> its range: the box searched")
    criteria: dict[str, Criterion] = Field(
        min_length=1, description="Metric name -> bounds a run must meet to pass, as in sweeps")
    margin: Margin = Field(default_factory=Margin, description="How a run's margin is graded")
    optimizer: Optimizer = Field(description="The search")
    baseline: Baseline = Field(default_factory=Baseline, description="Uniform random sampling of the box")
