"""From a falsify file to a validated :class:`FalsifyPlan`: the base scenario (the design), the box
in normalised coordinates, the criteria's scales, and the scenario of one vehicle of the box.

:func:`load_falsify` is the boundary: every error is a
:class:`~hsavctl.config.loader.ScenarioError` ``<falsify file>:<line>: <key>: <what is wrong>``, as
for sweep and tune files. The base scenario's own errors name the base file.

Normalised coordinates (what CMA-ES searches and the baseline draws): a key with ``low``, ``high``
maps its value ``v`` to ``u = (v - low) / (high - low)``, or with ``log: true`` to
``u = (ln v - ln low) / (ln high - ln low)`` (:func:`hsavctl.tuning.plan.to_unit`); the box is
``[0, 1]^d``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from hsavctl.config.loader import apply_overrides, load_yaml_mapping, validate_model
from hsavctl.config.schema import Scenario
from hsavctl.falsification.margin import default_scale
from hsavctl.falsification.schema import Falsify
from hsavctl.sim.metrics import unknown_metric
from hsavctl.sweep.checks import _fail, _setting, load_base
from hsavctl.tuning.plan import RUN_OUTPUTS, from_unit, numeric_key, to_unit

__all__ = ["FalsifyPlan", "load_falsify", "default_population"]

FALSIFY_EMPTY_HINT = ("a falsify file needs at least 'name', 'base', 'search', 'criteria' and 'optimizer'")


def default_population(dimension: int) -> int:
    """pycma's default population for ``dimension`` keys: ``4 + floor(3 ln d)``."""
    return 4 + int(3 * math.log(dimension))


@dataclass(frozen=True)
class FalsifyPlan:
    falsify: Falsify
    path: Path
    text: str
    """The falsify file's text (kept in the falsify folder, compared on --resume)."""
    base_path: Path
    base_data: dict
    """The base scenario's data with the file's overrides applied."""
    vehicle: Any
    """The validated Vehicle of the base scenario."""
    scales: dict[str, float]
    """Criterion metric -> the scale of its slack (the margin's, else ``|bound|``)."""

    @property
    def names(self) -> list[str]:
        return list(self.falsify.search)

    @property
    def population(self) -> int:
        """Candidates per generation of the first CMA-ES run (and per baseline batch)."""
        return self.falsify.optimizer.population or default_population(len(self.names))

    @property
    def baseline_seed(self) -> int:
        b = self.falsify.baseline
        return self.falsify.optimizer.seed if b.seed is None else b.seed

    def encode(self, values: Mapping[str, float]) -> list[float]:
        return [to_unit(values[n], r.low, r.high, r.log) for n, r in self.falsify.search.items()]

    def decode(self, u: Sequence[float]) -> dict[str, float]:
        return {n: from_unit(x, r.low, r.high, r.log) for (n, r), x in zip(self.falsify.search.items(), u, strict=True)}

    def scenario(self, values: Mapping[str, Any], *, extra: Sequence[str] = RUN_OUTPUTS) -> Scenario:
        """The base scenario flying the vehicle ``values``, with ``extra`` KEY=VALUE settings
        (by default: no recording, no time series, as every run of the search)."""
        settings = [_setting(k, v) for k, v in values.items()] + list(extra)
        return Scenario.model_validate(apply_overrides(self.base_data, settings))


def load_falsify(path: Path | str) -> FalsifyPlan:
    """Read and validate a falsify file and its base scenario.

    Checks, in order: the file against :class:`~hsavctl.falsification.schema.Falsify`; the base
    scenario; the overrides; every searched key at both bounds (a number in the scenario); the
    criteria's metric names; the margin's scales (of criteria only; one is needed where a bound is 0).

    Raises:
        ScenarioError: ``<falsify file>:<line>: <key>: <what is wrong>``.
    """
    path = Path(path)
    display = str(path)
    data, lines = load_yaml_mapping(path, empty_hint=FALSIFY_EMPTY_HINT)
    falsify = validate_model(Falsify, data, path=display, line_map=lines)
    base_path, base_data, base_scenario, vehicle = load_base(path, falsify.base, falsify.overrides,
                                                             display=display, lines=lines)
    base = base_scenario.model_dump(mode="json")
    for name, r in falsify.search.items():
        numeric_key(base_data, base, f"search.{name}", name, [r.low, r.high], display=display, lines=lines,
                    base_dir=base_path.parent, verb="search")
    for metric in falsify.criteria:
        if (reason := unknown_metric(metric)) is not None:
            _fail(display, lines, f"criteria.{metric}", reason)
    for metric, scale in falsify.margin.scales.items():
        key = f"margin.scales.{metric}"
        if metric not in falsify.criteria:
            _fail(display, lines, key, "is not a criterion; give the scale of a metric under 'criteria' ("
                  + ", ".join(falsify.criteria) + ")")
        if not (math.isfinite(scale) and scale > 0):
            _fail(display, lines, key, f"a scale must be a positive number, got {scale}")
    scales = {}
    for metric, criterion in falsify.criteria.items():
        given = falsify.margin.scales.get(metric, default_scale(criterion))
        if given is None:
            _fail(display, lines, f"criteria.{metric}", f"its bound is 0, which cannot scale its slack; "
                  f"give 'margin: {{scales: {{{metric}: S}}}}' in the metric's unit")
        else:
            scales[metric] = float(given)
    text = path.read_text(encoding="utf-8-sig")
    return FalsifyPlan(falsify=falsify, path=path, text=text, base_path=base_path, base_data=base_data,
                       vehicle=vehicle, scales=scales)
