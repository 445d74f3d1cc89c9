"""Scrambled Sobol points with numpy alone, equal bit for bit to ``scipy.stats.qmc.Sobol``.

``scrambled_sobol(n, dim, seed)`` returns the array that
``scipy.stats.qmc.Sobol(d=dim, scramble=True, seed=seed).random(n)`` returns (and, for
``n = 2**m``, ``.random_base2(m)``), for ``dim`` up to ``MAX_DIM``. hsavctl places its network
centres and least-squares fit points with it (docs/design-choices.md) so that building the
networks does not import ``scipy.stats`` (about 1.5 s of docstring parsing at import).

The construction, as scipy's (Joe & Kuo 2008 direction numbers, criterion D(6); the linear matrix
scramble and digital shift of Matousek 1998):

1. Direction numbers ``v[k, j]`` (30 bits, the most significant first): dimension 0 is the van
   der Corput sequence (``v = 2**(29 - j)``); dimension k >= 1 starts from the published initial
   values ``m_1 .. m_s`` of its primitive polynomial of degree s and coefficients a, and continues
   with the recurrence of Bratley & Fox (1988, Algorithm 659).
2. Scrambling, from ``numpy.random.default_rng(seed)``, drawn in scipy's order: first a
   (dim, 30) array of bits for the digital shift (bit j of the shift is element j), then a
   (dim, 30, 30) array of bits whose lower triangle, with ones on the diagonal, is the linear
   matrix scramble ``L`` of each dimension. Both draws are ``integers(2, dtype=uint32)`` as in
   scipy (numpy draws a 32- or 64-bit integer type from 32-bit words, the same stream; 8- and
   16-bit types and bool would take other bits).
   Digit i of a scrambled direction number (i = 0 the most significant) is the parity of
   ``L[i, :] . digits(v)``.
3. Points in Gray-code order: point i is the shift XORed with the scrambled direction numbers
   of the bits set in ``i ^ (i >> 1)``, times 2**-30.
"""

from __future__ import annotations

import numpy as np

BITS = 30  # scipy's default: at most 2**30 points, each coordinate a multiple of 2**-30
MAX_POINTS = 2**BITS

# Joe & Kuo's new-joe-kuo-6.21201 (https://web.maths.unsw.edu.au/~fkuo/sobol/), its dimensions 2 to
# MAX_DIM (indices 1 to MAX_DIM - 1 here; index 0 needs no numbers): (degree s of the primitive
# polynomial, its inner coefficients a as an integer, initial values m_1 .. m_s).
_JOE_KUO = (
    (1, 0, (1,)),
    (2, 1, (1, 3)),
    (3, 1, (1, 3, 1)),
    (3, 2, (1, 1, 1)),
    (4, 1, (1, 1, 3, 3)),
    (4, 4, (1, 3, 5, 13)),
    (5, 2, (1, 1, 5, 5, 17)),
)
MAX_DIM = 1 + len(_JOE_KUO)


def _direction_numbers(dim: int) -> np.ndarray:
    """Unscrambled direction numbers (dim, BITS) as integers, column j weighted 2**(BITS-1-j)."""
    v = np.zeros((dim, BITS), dtype=np.int64)
    v[0] = 1
    for k, (s, a, m_init) in enumerate(_JOE_KUO[: dim - 1], start=1):
        m = list(m_init)
        for j in range(s, BITS):
            new = m[j - s] ^ (m[j - s] << s)
            for i in range(1, s):
                if (a >> (s - 1 - i)) & 1:
                    new ^= m[j - i] << i
            m.append(new)
        v[k] = m
    return v << np.arange(BITS - 1, -1, -1, dtype=np.int64)


def _digits(x: np.ndarray) -> np.ndarray:
    """The BITS binary digits of integers ``x`` (...,) as (..., BITS), the most significant first."""
    return (x[..., None] >> np.arange(BITS - 1, -1, -1, dtype=np.int64)) & 1


def scrambled_sobol(n: int, dim: int, seed: int) -> np.ndarray:
    """The first ``n`` points (n, dim) in [0, 1) of the scrambled Sobol sequence from ``seed``
    (an int or anything ``numpy.random.default_rng`` takes), equal to scipy's
    ``qmc.Sobol(d=dim, scramble=True, seed=seed).random(n)``. Balance needs n a power of two;
    other n are allowed (scipy warns about them; this function does not)."""
    if not 1 <= dim <= MAX_DIM:
        raise ValueError(f"scrambled Sobol points: dimension {dim} is outside 1..{MAX_DIM}, the dimensions "
                         f"whose direction numbers hsavctl ships (hsavctl/control/sobol.py)")
    if not 0 <= n <= MAX_POINTS:
        raise ValueError(f"scrambled Sobol points: n = {n} is outside 0..2**{BITS}")
    rng = np.random.default_rng(seed)
    shift_bits = rng.integers(2, size=(dim, BITS), dtype=np.uint32).astype(np.int64)
    lower = np.tril(rng.integers(2, size=(dim, BITS, BITS), dtype=np.uint32).astype(np.int64))
    lower[:, np.arange(BITS), np.arange(BITS)] = 1
    shift = shift_bits @ (np.int64(1) << np.arange(BITS, dtype=np.int64))  # element j is bit j

    # Scramble: digits of L v (mod 2), then back to integers, column j of v at a time.
    digits = _digits(_direction_numbers(dim))  # (dim, BITS columns, BITS digits)
    scrambled = (lower @ digits.transpose(0, 2, 1)) & 1  # (dim, BITS digits, BITS columns)
    sv = (scrambled << np.arange(BITS - 1, -1, -1, dtype=np.int64)[:, None]).sum(axis=1)  # (dim, BITS)

    # Gray-code order by reflection: point 2**b + i = point 2**b - 1 - i XOR column b.
    q = shift[None, :]
    b = 0
    while len(q) < n:
        q = np.concatenate([q, q[::-1] ^ sv[:, b]])
        b += 1
    return q[:n] * (1.0 / MAX_POINTS)
