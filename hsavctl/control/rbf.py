"""Gaussian radial-basis-function networks (paper eq. 9, spec section 4).

A network is W^T xi(s) with xi_j(s) = exp(-|s - c_j|^2 / eta^2), evaluated on inputs s scaled to
the operating envelope ([-1, 1] on each axis). Centres are spread over that box with a scrambled
Sobol set (spec section 8: centres on the diagonal cannot represent functions of alpha = x2 - x1).
"""

from __future__ import annotations

import math
import warnings

import numpy as np
from numba import njit
from scipy.stats import qmc


@njit(cache=True, fastmath=False)
def rbf_eval(weights: np.ndarray, centres: np.ndarray, inv_eta2: float, s: np.ndarray,
             xi: np.ndarray) -> float:
    """Write xi(s) into ``xi`` and return W^T xi(s). centres: (N, d); s: (d,) scaled input."""
    n, d = centres.shape
    acc = 0.0
    for j in range(n):
        d2 = 0.0
        for k in range(d):
            diff = s[k] - centres[j, k]
            d2 += diff * diff
        e = math.exp(-d2 * inv_eta2)
        xi[j] = e
        acc += weights[j] * e
    return acc


def basis_matrix(centres: np.ndarray, eta: float, s: np.ndarray) -> np.ndarray:
    """xi(s) for many points at once: s (M, d) -> (M, N). For fitting and tests, not the core."""
    d2 = ((s[:, None, :] - centres[None, :, :]) ** 2).sum(axis=2)
    return np.exp(-d2 / (eta * eta))


def sobol_centres(n_nodes: int, dim: int, seed: int) -> np.ndarray:
    """``n_nodes`` scrambled-Sobol centres in [-1, 1]^dim, reproducible from ``seed``."""
    sampler = qmc.Sobol(d=dim, scramble=True, seed=seed)
    m = max(0, math.ceil(math.log2(max(n_nodes, 1))))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        pts = sampler.random_base2(m)[:n_nodes]
    return 2.0 * pts - 1.0


def grid_centres(n_nodes: int, dim: int) -> np.ndarray:
    """Centres on a regular grid filling [-1, 1]^dim, the first ``n_nodes`` of the smallest grid
    with at least that many points (kept for comparison with the Sobol layout)."""
    per_axis = max(1, math.ceil(n_nodes ** (1.0 / dim) - 1e-9))
    axis = np.linspace(-1.0, 1.0, per_axis) if per_axis > 1 else np.zeros(1)
    mesh = np.stack(np.meshgrid(*([axis] * dim), indexing="ij"), axis=-1).reshape(-1, dim)
    return mesh[:n_nodes].copy()


def diagonal_centres(n_nodes: int, dim: int) -> np.ndarray:
    """Centres on the diagonal (every input equal), as much of the literature does (spec 8)."""
    s = np.linspace(-1.0, 1.0, n_nodes) if n_nodes > 1 else np.zeros(1)
    return np.repeat(s[:, None], dim, axis=1)


def least_squares_weights(centres: np.ndarray, eta: float, s: np.ndarray, target: np.ndarray,
                          ridge: float = 1e-8) -> tuple[np.ndarray, float]:
    """Ridge least-squares weights fitting W^T xi(s) to ``target``; returns (weights, rms error)."""
    phi = basis_matrix(centres, eta, s)
    a = phi.T @ phi
    a[np.diag_indices_from(a)] += ridge * max(np.trace(a) / a.shape[0], 1e-300)
    w = np.linalg.solve(a, phi.T @ target)
    resid = phi @ w - target
    return w, float(np.sqrt(np.mean(resid * resid)))
