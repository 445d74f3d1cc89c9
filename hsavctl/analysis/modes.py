"""Modes, transmission zeros and ranks of a linear model (see docs/linear-models.md).

Numerical conditioning: the plant's states span twelve orders of magnitude (altitude in ft beside
angles in rad), so every computation here works on the *scaled* model, each state divided by a
typical size and the result balanced (``scipy.linalg.matrix_balance``). Ranks and the minimal
realisation come from orthogonal (SVD) staircases with a relative tolerance; transmission zeros
are the finite generalised eigenvalues of the minimal realisation's system pencil, and only as many
as its relative degree allows (n_min - r for a SISO channel) are reported: the other finite
eigenvalues of the pencil are rounding images of zeros at infinity.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

RANK_RTOL = 1e-9  # singular values below this times the largest count as zero (scaled model)
ZERO_EIG_RTOL = 1e-12  # |lambda| below this times ||A|| is an eigenvalue at the origin

ENGINE_STATES = ("throttle", "throttle_rate_1_s")
SHORT_PERIOD_STATES = ("angle_of_attack_rad", "pitch_rate_rad_s")
PLANT_MODE_ORDER = ("short period", "phugoid", "height mode", "engine")


@dataclass(frozen=True)
class Mode:
    """One eigenvalue with its mode's name and its time scales."""

    name: str
    eigenvalue: complex  # [1/s]
    participation: dict[str, float]  # state name -> participation factor (sums to 1)

    @property
    def natural_frequency_rad_s(self) -> float:
        return abs(self.eigenvalue)

    @property
    def damping(self) -> float | None:
        """zeta = -Re / |lambda| (1 for a stable real root, -1 for an unstable one); None at 0."""
        w = abs(self.eigenvalue)
        return -self.eigenvalue.real / w if w > 0 else None

    @property
    def time_to_double_s(self) -> float | None:
        return math.log(2.0) / self.eigenvalue.real if self.eigenvalue.real > 0 else None

    @property
    def time_to_half_s(self) -> float | None:
        return math.log(2.0) / -self.eigenvalue.real if self.eigenvalue.real < 0 else None

    @property
    def period_s(self) -> float | None:
        return 2.0 * math.pi / abs(self.eigenvalue.imag) if self.eigenvalue.imag != 0 else None

    def as_dict(self) -> dict:
        return {"mode": self.name, "real_1_s": self.eigenvalue.real, "imag_rad_s": self.eigenvalue.imag,
                "natural_frequency_rad_s": self.natural_frequency_rad_s, "damping": self.damping,
                "time_to_double_s": self.time_to_double_s, "time_to_half_s": self.time_to_half_s,
                "period_s": self.period_s}


@dataclass(frozen=True)
class Zero:
    value: complex  # [1/s]

    @property
    def right_half_plane(self) -> bool:
        return self.value.real > 0

    def as_dict(self) -> dict:
        return {"real_1_s": self.value.real, "imag_rad_s": self.value.imag,
                "right_half_plane": self.right_half_plane}


@dataclass(frozen=True)
class ZeroSet:
    """The transmission zeros of one output / input channel, and how they were told apart."""

    output: str
    input: str
    zeros: tuple[Zero, ...]
    minimal_order: int  # states of the minimal realisation of this channel
    relative_degree: int | None  # None: the channel is identically zero
    discarded: tuple[complex, ...]  # finite pencil eigenvalues dropped as images of infinite zeros

    @property
    def any_right_half_plane(self) -> bool:
        return any(z.right_half_plane for z in self.zeros)

    def as_dict(self) -> dict:
        return {"output": self.output, "input": self.input, "zeros": [z.as_dict() for z in self.zeros],
                "right_half_plane": self.any_right_half_plane, "minimal_order": self.minimal_order,
                "relative_degree": self.relative_degree,
                "discarded_as_numerical": [[z.real, z.imag] for z in self.discarded]}


def scaled(a: np.ndarray, b: np.ndarray, c: np.ndarray, state_scale: np.ndarray, input_scale: np.ndarray,
           output_scale: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The model in scaled, balanced coordinates: x = T x~, u = Su u~, y = Sy y~."""
    from scipy.linalg import matrix_balance

    t = np.asarray(state_scale, dtype=float)
    a_s = a * t[None, :] / t[:, None]
    b_s = b * np.asarray(input_scale)[None, :] / t[:, None]
    c_s = c * t[None, :] / np.asarray(output_scale)[:, None]
    a_b, (perm_scale, _perm) = matrix_balance(a_s, permute=False, separate=True)
    d = perm_scale
    return a_b, b_s / d[:, None], c_s * d[None, :]


def _rank(m: np.ndarray, ref: float) -> int:
    if m.size == 0:
        return 0
    s = np.linalg.svd(m, compute_uv=False)
    return int(np.sum(s > RANK_RTOL * ref))


def reachable_basis(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Orthonormal basis of the controllable subspace (Krylov subspace of (A, B)), grown one block at
    a time with SVD deflation (an orthogonal staircase; no powers of A are formed)."""
    n = a.shape[0]
    ref = max(float(np.linalg.norm(a, 2)), float(np.linalg.norm(b, 2)), 1e-300)
    u, s, _ = np.linalg.svd(b, full_matrices=False)
    q = u[:, s > RANK_RTOL * ref]
    block = q
    while q.shape[1] < n and block.shape[1] > 0:
        new = a @ block
        new -= q @ (q.T @ new)
        new -= q @ (q.T @ new)  # re-orthogonalise
        u, s, _ = np.linalg.svd(new, full_matrices=False)
        block = u[:, s > RANK_RTOL * ref]
        q = np.hstack([q, block])
    return q


def ranks(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> tuple[int, int]:
    """(controllability rank, observability rank) of the (scaled) model."""
    return reachable_basis(a, b).shape[1], reachable_basis(a.T, c.T).shape[1]


def minimal(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The controllable and observable part (Kalman decomposition by orthogonal projections)."""
    qc = reachable_basis(a, b)
    a1, b1, c1 = qc.T @ a @ qc, qc.T @ b, c @ qc
    qo = reachable_basis(a1.T, c1.T)
    return qo.T @ a1 @ qo, qo.T @ b1, c1 @ qo


def siso_zeros(a: np.ndarray, b: np.ndarray, c: np.ndarray, output: str, input_: str, *,
               reduce: bool = True) -> ZeroSet:
    """Transmission zeros of one channel (b: n x 1, c: 1 x n, D = 0) of a scaled model; with
    ``reduce=False`` the invariant zeros of the model as given, which include a zero at every
    uncontrollable or unobservable pole (the decoupling zeros)."""
    from scipy.linalg import eigvals

    am, bm, cm = minimal(a, b, c) if reduce else (a, b, c)
    n = am.shape[0]
    if n == 0:
        return ZeroSet(output, input_, (), 0, None, ())
    # Relative degree: the first non-zero Markov parameter C A^(k-1) B, measured against the
    # size it would have (||C|| ||A||^(k-1) ||B||).
    na, nb, nc = float(np.linalg.norm(am, 2)), float(np.linalg.norm(bm)), float(np.linalg.norm(cm))
    r = None
    v = bm[:, 0]
    for k in range(1, n + 1):
        if abs(cm[0] @ v) > 1e-9 * nc * nb * max(na, 1e-300) ** (k - 1):
            r = k
            break
        v = am @ v
    # System pencil [[A, B], [C, 0]] - s [[I, 0], [0, 0]].
    big = np.block([[am, bm], [cm, np.zeros((1, 1))]])
    e = np.zeros_like(big)
    e[:n, :n] = np.eye(n)
    alpha, beta = eigvals(big, e, homogeneous_eigvals=True)
    finite = [complex(al / be) for al, be in zip(alpha, beta, strict=True) if abs(be) > 1e-12 * max(abs(al), 1e-300)]
    finite.sort(key=abs)
    keep = max(0, n - (r if r is not None else n))
    kept, dropped = finite[:keep], finite[keep:]
    return ZeroSet(output, input_, tuple(Zero(_clean(z)) for z in kept), n, r, tuple(dropped))


def _clean(z: complex, tol: float = 0.0) -> complex:
    """A root of a real polynomial: drop an imaginary part of rounding size."""
    if abs(z.imag) <= 1e-9 * abs(z) + tol:
        return complex(z.real, 0.0)
    return z


def participation(a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eigenvalues and participation factors |v_ki w_ik| (columns normalised to sum 1)."""
    from scipy.linalg import eig

    w, vl, vr = eig(a, left=True, right=True)
    # scipy's left eigenvectors satisfy vl^H a = w vl^H; normalise so that vl^H vr = I.
    scale = np.sum(vl.conj() * vr, axis=0)
    pf = np.abs(vr * vl.conj() / scale[None, :])
    pf /= pf.sum(axis=0, keepdims=True)
    return w, pf


def plant_modes(a: np.ndarray, state_names: list[str], state_scale: np.ndarray) -> list[Mode]:
    """The seven plant eigenvalues, named. The engine is the pair living on the throttle states and
    the short period the pair living most on alpha and q (participation factors). Of the three left,
    a complex pair is the phugoid and the real root the height mode; when all three are real, the
    height mode is the slowest (it is the root at the origin in level flight, see
    docs/linear-models.md)."""
    t = np.asarray(state_scale, dtype=float)
    a_s = a * t[None, :] / t[:, None]
    w, pf = participation(a_s)
    w = np.where(np.abs(w) < ZERO_EIG_RTOL * np.linalg.norm(a_s, 2), 0.0, w)
    index = {s: i for i, s in enumerate(state_names)}
    left = list(range(len(w)))
    names: dict[int, str] = {}
    for name, states in (("engine", ENGINE_STATES), ("short period", SHORT_PERIOD_STATES)):
        share = {j: pf[[index[s] for s in states], j].sum() for j in left}
        for j in sorted(left, key=lambda j: -share[j])[:2]:
            names[j] = name
            left.remove(j)
    complex_left = [j for j in left if w[j].imag != 0]
    if len(complex_left) >= 2:
        for j in left:
            names[j] = "phugoid" if j in complex_left[:2] else "height mode"
    else:
        slow = min(left, key=lambda j: abs(w[j]))
        for j in left:
            names[j] = "height mode" if j == slow else "phugoid"
    modes = [Mode(names[j], _clean(complex(w[j])), {s: float(pf[i, j]) for s, i in index.items()})
             for j in range(len(w))]
    modes.sort(key=lambda m: (PLANT_MODE_ORDER.index(m.name), -m.eigenvalue.real, -m.eigenvalue.imag))
    return modes


def grouped_modes(a: np.ndarray, state_names: list[str], groups: dict[str, str], state_scale: np.ndarray) -> list[Mode]:
    """Eigenvalues of a larger (closed-loop) model, each named by the group of states with the
    largest participation; ``groups`` maps a state name to its group's name."""
    t = np.asarray(state_scale, dtype=float)
    a_s = a * t[None, :] / t[:, None]
    w, pf = participation(a_s)
    names = sorted(set(groups.values()))
    modes = []
    for j in range(len(w)):
        share = {g: float(sum(pf[i, j] for i, s in enumerate(state_names) if groups[s] == g)) for g in names}
        top = max(share, key=share.__getitem__)
        modes.append(Mode(top, _clean(complex(w[j])), {s: float(pf[i, j]) for i, s in enumerate(state_names)}))
    modes.sort(key=lambda m: (-m.eigenvalue.real, -m.eigenvalue.imag))
    return modes
