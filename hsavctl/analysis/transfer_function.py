"""One SISO channel of a linear model as poles, zeros and gain: :class:`TransferFunction`, which
``LinearModel.transfer_function`` returns."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hsavctl.analysis import modes as M

__all__ = ["TransferFunction"]


def _removed(all_poles: np.ndarray, kept: np.ndarray) -> np.ndarray:
    """The eigenvalues of ``all_poles`` left over after matching each of ``kept`` to its nearest."""
    left = list(np.asarray(all_poles, dtype=complex))
    for p in kept:
        left.pop(int(np.argmin([abs(q - p) for q in left])))
    return np.sort_complex(np.array([M._clean(complex(q)) for q in left], dtype=complex))


@dataclass(frozen=True)
class TransferFunction:
    """G(s) = gain prod(s - zeros) / prod(s - poles) of one channel, in the units of its names
    (``altitude_ft`` / ``elevator_rad``: ft per rad)."""

    output: str
    input: str
    poles: np.ndarray
    zeros: np.ndarray
    gain: float
    removed_poles: np.ndarray
    """Eigenvalues of A not in this channel (cancelled by zeros), for ``minimal=True``."""
    tolerance: float
    """Relative singular-value tolerance under which a mode counted as cancelled (0: none removed)."""

    @property
    def numerator(self) -> np.ndarray:
        """Coefficients in s, highest power first (``scipy.signal.freqs(num, den)``, MATLAB ``tf``)."""
        return self.gain * np.real(np.poly(self.zeros)) if self.zeros.size else np.array([self.gain])

    @property
    def denominator(self) -> np.ndarray:
        return np.real(np.poly(self.poles))

    def __call__(self, s: complex | np.ndarray) -> complex | np.ndarray:
        """G(s) at ``s`` (e.g. 1j * omega)."""
        s = np.asarray(s, dtype=complex)
        num = np.prod(s[..., None] - self.zeros, axis=-1) if self.zeros.size else np.ones_like(s)
        return self.gain * num / np.prod(s[..., None] - self.poles, axis=-1)

    def as_dict(self) -> dict:
        pair = lambda zs: [[float(z.real), float(z.imag)] for z in zs]  # noqa: E731
        return {"output": self.output, "input": self.input, "poles": pair(self.poles), "zeros": pair(self.zeros),
                "gain": self.gain, "removed_poles": pair(self.removed_poles), "tolerance": self.tolerance}
