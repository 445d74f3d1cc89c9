"""The pure expansion of a sweep: its grid points, its draws and the points of one arm.

A validated :class:`~hsavctl.sweep.schema.Sweep` in, values out (no files are read).

Reproducibility: every draw follows from ``seed`` alone.

* random / monte-carlo: sample ``s`` draws from ``numpy.random.default_rng(SeedSequence(seed,
  spawn_key=(s,)))`` -- the ``s``-th child of ``SeedSequence(seed).spawn(...)`` -- one value per
  distribution parameter in file order. A sample's draw therefore depends on neither the number of
  samples nor the grid axes.
* sobol / latin-hypercube: one scrambled ``scipy.stats.qmc`` sequence of ``samples`` points over the
  distribution parameters, seeded with ``SeedSequence(seed)``; a point's coordinate ``u`` in [0, 1)
  maps to ``low + u (high - low)`` (uniform) or the normal's inverse CDF at ``u`` (normal).

Grid axes (``values``) are crossed with the samples: ``point = grid_point * samples + sample``,
and every grid point sees the same draws (common random numbers, so that the axes compare alike).
A frozen vehicle set (``vehicles:``, :mod:`hsavctl.sweep.vehicle_set`) takes the place of the draws:
its row ``s`` is sample ``s``.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from typing import Any

from hsavctl.sweep.schema import SAMPLED_METHODS, Sweep

__all__ = ["grid_points", "draw_samples", "expand_points"]

# u is clipped into [_U_EPS, 1 - _U_EPS] before the normal's inverse CDF, so that a (measure-zero)
# coordinate of exactly 0 cannot map to -inf.
_U_EPS = 1e-12


def grid_points(sweep: Sweep) -> list[dict[str, Any]]:
    """The cartesian product of the ``values`` axes, in file order (last axis fastest)."""
    axes = [(name, p.grid_values) for name, p in sweep.parameters.items() if p.kind == "values"]
    names = [n for n, _ in axes]
    return [dict(zip(names, combo, strict=True)) for combo in itertools.product(*[v for _, v in axes])]


def draw_samples(sweep: Sweep) -> list[dict[str, float]]:
    """``samples`` draws of the distribution parameters (see the module docstring); ``[{}]`` for grid."""
    if sweep.method not in SAMPLED_METHODS:
        return [{}]
    import numpy as np

    dists = [(name, p) for name, p in sweep.parameters.items() if p.kind != "values"]
    n = int(sweep.samples or 0)
    if sweep.method in ("random", "monte-carlo"):
        out = []
        for s in range(n):
            rng = np.random.default_rng(np.random.SeedSequence(sweep.seed, spawn_key=(s,)))
            draw = {}
            for name, p in dists:
                if p.kind == "uniform":
                    low, high = p.uniform_bounds
                    draw[name] = float(rng.uniform(low, high))
                else:
                    dist = p.normal_dist
                    draw[name] = float(rng.normal(dist.mean, dist.std))
            out.append(draw)
        return out
    from scipy.stats import norm, qmc

    rng = np.random.default_rng(np.random.SeedSequence(sweep.seed))
    d = len(dists)
    if sweep.method == "sobol":
        # Sobol points keep their balance in blocks of powers of two: draw the next one, keep n
        u = qmc.Sobol(d=d, scramble=True, rng=rng).random_base2(max(0, math.ceil(math.log2(n))))[:n]
    else:
        u = qmc.LatinHypercube(d=d, rng=rng).random(n)
    out = []
    for row in u:
        draw = {}
        for (name, p), x in zip(dists, row, strict=True):  # a point has one coordinate per distribution
            if p.kind == "uniform":
                lo, hi = p.uniform_bounds
                draw[name] = float(lo + x * (hi - lo))
            else:
                x = min(max(float(x), _U_EPS), 1.0 - _U_EPS)
                dist = p.normal_dist
                draw[name] = float(norm.ppf(x, loc=dist.mean, scale=dist.std))
        out.append(draw)
    return out


def expand_points(sweep: Sweep, vehicle_set: Sequence[Mapping[str, float]] | None = None,
                  ) -> list[tuple[int, int | None, dict[str, Any]]]:
    """Every point of one arm as ``(point, sample, values)``: grid points crossed with the samples
    (the rows of ``vehicle_set`` when given, else the draws).

    ``values`` holds every swept parameter in file order, then the set's columns. ``sample`` is
    None for grid without a vehicle set.
    """
    grid = grid_points(sweep)
    samples = [dict(row) for row in vehicle_set] if vehicle_set is not None else draw_samples(sweep)
    sampled = sweep.method in SAMPLED_METHODS or vehicle_set is not None
    order = list(sweep.parameters) + (list(samples[0]) if vehicle_set else [])
    out = []
    for g, point in enumerate(grid):
        for s, draw in enumerate(samples):
            merged = {**point, **draw}
            out.append((g * len(samples) + s, s if sampled else None, {k: merged[k] for k in order}))
    return out

