"""Gaussian radial-basis-function networks (paper eq. 9).

A network is W^T xi(s) with xi_j(s) = exp(-|s - c_j|^2 / eta^2), evaluated on inputs s scaled to
the operating envelope ([-1, 1] on each axis). Centres are spread over that box with a scrambled
Sobol set (docs/design-choices.md: centres on the diagonal cannot represent functions of alpha = x2 - x1).
"""

from __future__ import annotations

import math

import numpy as np
from llvmlite import ir
from numba import types
from numba.extending import intrinsic
from threadpoolctl import threadpool_limits

from hsavctl.control.sobol import scrambled_sobol
from hsavctl.jit import compiled

LOG2E = 1.4426950408889634
LN2_HI = 6.93147180369123816490e-01  # ln 2 split in two for an exact range reduction (fdlibm)
LN2_LO = 1.90821492927058770002e-10


@intrinsic
def _bits_as_float64(typingctx, x):
    """Reinterpret an int64's bits as a float64 (LLVM bitcast), for building 2^k."""
    sig = types.float64(types.int64)

    def codegen(context, builder, signature, args):
        return builder.bitcast(args[0], ir.DoubleType())

    return sig, codegen


@compiled(inline=True, cache=False)
def exp_nonpositive(x: float) -> float:
    """exp(x) for x <= 0, branch-free so that LLVM vectorises loops over it (libm's exp does not
    vectorise without SVML). Range reduction x = k ln2 + r, |r| <= ln2/2, and the degree-12
    Taylor polynomial of exp(r) evaluated by Estrin's scheme: a tree of depth 5 instead of
    Horner's chain of 12, because the small networks (5 to 41 nodes: one to six vectors) are
    bound by the chain's latency, not by throughput. The 1 is added last. Relative error below
    4e-16 (tests/test_controller.py). Values below exp(-700) are returned as exp(-700)."""
    x = -700.0 if x < -700.0 else x  # max(x, -700.0), as numba lowers it (NaN stays NaN); its own max compiles apart
    kf = math.floor(x * LOG2E + 0.5)
    r = (x - kf * LN2_HI) - kf * LN2_LO
    r2 = r * r
    r4 = r2 * r2
    p23 = 1.0 / 2.0 + r * (1.0 / 6.0)
    p45 = 1.0 / 24.0 + r * (1.0 / 120.0)
    p67 = 1.0 / 720.0 + r * (1.0 / 5040.0)
    p89 = 1.0 / 40320.0 + r * (1.0 / 362880.0)
    p1011 = 1.0 / 3628800.0 + r * (1.0 / 39916800.0)
    q47 = p45 + r2 * p67
    q811 = p89 + r2 * p1011
    p = 1.0 + (r + (r2 * p23 + r4 * (q47 + r4 * (q811 + r4 * (1.0 / 479001600.0)))))
    return p * _bits_as_float64((np.int64(kf) + 1023) << 52)  # type: ignore[call-arg]  # a numba intrinsic


@compiled("vector", called_from="python")
def rbf_eval_update(weights: np.ndarray, centres_t: np.ndarray, inv_eta2: float, s0: float, s1: float, s2: float,
                    gain: float, sigma: float, coef: float, dw: np.ndarray) -> float:
    """Return W^T xi(s) and write the update law dW = gain (coef xi(s) - sigma W) into ``dw`` in
    the same pass over the nodes (paper eqs. 18, 19, 31, 32 have this form), so that xi is never
    stored. s = (s0, s1, s2) the scaled inputs (s2 unused by a network on two inputs). Only the
    first ``weights.shape[0]`` columns of ``centres_t`` (d, N') are used."""
    d = centres_t.shape[0]
    n = weights.shape[0]
    c0 = centres_t[0]
    c1 = centres_t[1]
    acc = 0.0
    if d == 2:
        for j in range(n):
            a = s0 - c0[j]
            b = s1 - c1[j]
            x = exp_nonpositive(-(a * a + b * b) * inv_eta2)
            w = weights[j]
            acc += w * x
            dw[j] = gain * (coef * x - sigma * w)
    else:
        c2 = centres_t[2]
        for j in range(n):
            a = s0 - c0[j]
            b = s1 - c1[j]
            e = s2 - c2[j]
            x = exp_nonpositive(-(a * a + b * b + e * e) * inv_eta2)
            w = weights[j]
            acc += w * x
            dw[j] = gain * (coef * x - sigma * w)
    return acc


def basis_matrix(centres: np.ndarray, eta: float, s: np.ndarray) -> np.ndarray:
    """xi(s) for many points at once: s (M, d) -> (M, N). For fitting and tests, not the core."""
    d2 = ((s[:, None, :] - centres[None, :, :]) ** 2).sum(axis=2)
    return np.exp(-d2 / (eta * eta))


def sobol_centres(n_nodes: int, dim: int, seed: int) -> np.ndarray:
    """``n_nodes`` scrambled-Sobol centres in [-1, 1]^dim, reproducible from ``seed``: the first
    ``n_nodes`` of the next power of two of points (hsavctl.control.sobol, equal to scipy's
    ``qmc.Sobol(d=dim, scramble=True, seed=seed).random_base2(m)``)."""
    m = max(0, math.ceil(math.log2(max(n_nodes, 1))))
    return 2.0 * scrambled_sobol(2**m, dim, seed)[:n_nodes] - 1.0


def grid_centres(n_nodes: int, dim: int) -> np.ndarray:
    """Centres on a regular grid filling [-1, 1]^dim, the first ``n_nodes`` of the smallest grid
    with at least that many points (kept for comparison with the Sobol layout)."""
    per_axis = max(1, math.ceil(n_nodes ** (1.0 / dim) - 1e-9))
    axis = np.linspace(-1.0, 1.0, per_axis) if per_axis > 1 else np.zeros(1)
    mesh = np.stack(np.meshgrid(*([axis] * dim), indexing="ij"), axis=-1).reshape(-1, dim)
    return mesh[:n_nodes].copy()


def diagonal_centres(n_nodes: int, dim: int) -> np.ndarray:
    """Centres on the diagonal (every input equal), as much of the literature does
    (docs/design-choices.md, "Network centres and widths")."""
    s = np.linspace(-1.0, 1.0, n_nodes) if n_nodes > 1 else np.zeros(1)
    return np.repeat(s[:, None], dim, axis=1)


# One BLAS thread: with n threads the products below sum in an order that depends on n, and this
# ridge system (condition about 1e8) turns that round-off into 2.6e-5 of the g1 weights (of up to
# 156): a run's numbers then depended on the machine's core count and on whether a sweep's worker
# (one thread) or the main process fitted first. g1's fit (4096 points, 201 nodes) takes 43 ms
# with one thread, as with two.
@threadpool_limits.wrap(limits=1, user_api="blas")
def least_squares_weights(centres: np.ndarray, eta: float, s: np.ndarray, target: np.ndarray,
                          ridge: float = 1e-8, s_exact: np.ndarray | None = None,
                          target_exact: float | None = None) -> tuple[np.ndarray, float]:
    """Ridge least-squares weights fitting W^T xi(s) to ``target``; returns (weights, rms error).

    With ``s_exact`` (one scaled point) the fit is constrained to be exact there (a Lagrange
    multiplier): the trim point, so that a run starting in trim starts with no network error and
    the DSC filters receive no initial jump (docs/design-choices.md, initial weights).
    """
    phi = basis_matrix(centres, eta, s)
    a = phi.T @ phi
    a[np.diag_indices_from(a)] += ridge * max(np.trace(a) / a.shape[0], 1e-300)
    b = phi.T @ target
    if s_exact is None:
        w = np.linalg.solve(a, b)
    else:
        if target_exact is None:
            raise ValueError("s_exact needs target_exact, the value the fit must take there")
        phi0 = basis_matrix(centres, eta, np.atleast_2d(s_exact))[0]
        n = a.shape[0]
        kkt = np.zeros((n + 1, n + 1))
        kkt[:n, :n] = a
        kkt[:n, n] = phi0
        kkt[n, :n] = phi0
        rhs = np.concatenate([b, [float(target_exact)]])
        w = np.linalg.solve(kkt, rhs)[:n]
    resid = phi @ w - target
    return w, float(np.sqrt(np.mean(resid * resid)))
