"""Exogenous signals for simulation: steps, sinusoids, harmonics and random multisines.

Every signal is the output of an autonomous LTI generator ``x_d' = A x_d``,
``d = c x_d`` (the form of eq. 21) with a known state at ``t = 0``, so it is exact
in two ways: it can be evaluated in closed form at any instant (for runout added to
the measured position), and it can be appended to a plant's state so that its
effect through the plant dynamics is computed exactly by matrix exponentials (for
an input disturbance). Signals are defined for all ``t``; they add with ``+``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from ._validation import as_vector, check_integer, check_scalar, fmt, readonly

__all__ = ["Signal", "harmonics", "random_multisine", "sinusoid", "step"]


@dataclass(frozen=True, eq=False)
class Signal:
    """A sum of a constant and sinusoids ``offset + sum_i a_i sin(2 pi f_i t + phi_i)``.

    Use :func:`step`, :func:`sinusoid`, :func:`harmonics` or :func:`random_multisine`
    and add them with ``+``.

    Attributes
    ----------
    offset : float
    amplitudes, freq_hz, phases : ndarray, shape (q,)
        Amplitude, frequency (Hz, > 0) and phase (rad) of each sinusoid.
    """

    offset: float = 0.0
    amplitudes: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    freq_hz: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    phases: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))

    def __post_init__(self) -> None:
        a = as_vector("amplitudes", self.amplitudes)
        f = as_vector("freq_hz", self.freq_hz, size=a.size)
        p = as_vector("phases", self.phases, size=a.size)
        if np.any(f <= 0):
            raise ValueError(f"freq_hz must be > 0 Hz (use step() for a constant); got {fmt(f)}")
        object.__setattr__(self, "offset", check_scalar("offset", self.offset))
        object.__setattr__(self, "amplitudes", readonly(a))
        object.__setattr__(self, "freq_hz", readonly(f))
        object.__setattr__(self, "phases", readonly(p))

    def __add__(self, other: Signal) -> Signal:
        if not isinstance(other, Signal):
            return NotImplemented
        return Signal(
            self.offset + other.offset,
            np.concatenate([self.amplitudes, other.amplitudes]),
            np.concatenate([self.freq_hz, other.freq_hz]),
            np.concatenate([self.phases, other.phases]),
        )

    def __mul__(self, gain: float) -> Signal:
        g = check_scalar("gain", gain)
        return Signal(self.offset * g, self.amplitudes * g, self.freq_hz, self.phases)

    __rmul__ = __mul__

    def __call__(self, t: ArrayLike) -> NDArray[np.float64]:
        """Values at instants ``t`` (s), any shape; exact closed form."""
        tt = np.asarray(t, dtype=float)
        w = 2 * np.pi * self.freq_hz
        out = np.full(tt.shape, self.offset)
        for a, wi, p in zip(self.amplitudes, w, self.phases, strict=True):
            out = out + a * np.sin(wi * tt + p)
        return out

    # ------------------------------------------------------------ generator
    def generator(self) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``(A, c, x0)`` with ``d(t) = c e^{A t} x0``.

        A constant is the state ``[offset]`` with ``A = 0``; each sinusoid is a
        2-state oscillator ``[s, s'/w]`` with ``s = a sin(w t + phi)``.
        """
        w = 2 * np.pi * self.freq_hz
        blocks = [np.zeros((1, 1))] if self.offset != 0.0 else []
        c = [1.0] if self.offset != 0.0 else []
        x0 = [self.offset] if self.offset != 0.0 else []
        for a, wi, p in zip(self.amplitudes, w, self.phases, strict=True):
            blocks.append(np.array([[0.0, wi], [-wi, 0.0]]))
            c += [1.0, 0.0]
            x0 += [a * np.sin(p), a * np.cos(p)]
        A = scipy.linalg.block_diag(*blocks) if blocks else np.zeros((0, 0))
        return A, np.array(c), np.array(x0)

    def state(self, t: float) -> NDArray[np.float64]:
        """Generator state at time ``t`` (s)."""
        A, _, x0 = self.generator()
        return scipy.linalg.expm(A * float(t)) @ x0 if x0.size else x0

    @property
    def order(self) -> int:
        """Number of generator states."""
        return int(self.offset != 0.0) + 2 * self.amplitudes.size

    def __repr__(self) -> str:
        return (
            f"Signal(offset={self.offset!r}, sinusoids={self.amplitudes.size}, "
            f"freq_hz={fmt(self.freq_hz)})"
        )


def step(amplitude: float = 1.0) -> Signal:
    """A constant ``amplitude`` (for all t).

    >>> from multirate.signals import step
    >>> step(2.0)([0.0, 1.0])
    array([2., 2.])
    """
    return Signal(offset=amplitude)


def sinusoid(amplitude: float, freq_hz: float, phase: float = 0.0) -> Signal:
    """``amplitude sin(2 pi freq_hz t + phase)``.

    >>> from multirate.signals import sinusoid
    >>> sinusoid(1.0, 120.0)([0.0, 1 / 480]).round(12)
    array([0., 1.])
    """
    return Signal(0.0, [amplitude], [freq_hz], [phase])


def harmonics(
    fundamental_hz: float, amplitudes: ArrayLike, phases: ArrayLike | None = None
) -> Signal:
    """``sum_k a_k sin(2 pi k f_0 t + phi_k)``, k = 1..len(amplitudes) (high-order RRO)."""
    f0 = check_scalar("fundamental_hz", fundamental_hz, positive=True, unit="Hz")
    a = as_vector("amplitudes", amplitudes)
    p = np.zeros(a.size) if phases is None else as_vector("phases", phases, size=a.size)
    return Signal(0.0, a, f0 * np.arange(1, a.size + 1), p)


def random_multisine(
    rms: float,
    band_hz: tuple[float, float],
    *,
    lines: int = 64,
    rng: np.random.Generator | int | None = None,
) -> Signal:
    """Random-phase multisine with a flat spectrum in ``band_hz``, of the given RMS.

    A stationary, seeded stand-in for non-repeatable runout (NRRO) that is exact at
    every instant: ``lines`` sinusoids at frequencies drawn uniformly in the band,
    equal amplitudes ``rms sqrt(2 / lines)``, uniform random phases.
    """
    r = check_scalar("rms", rms, nonnegative=True)
    k = check_integer("lines", lines, minimum=1)
    lo = check_scalar("band_hz[0]", band_hz[0], positive=True, unit="Hz")
    hi = check_scalar("band_hz[1]", band_hz[1], positive=True, unit="Hz")
    if hi <= lo:
        raise ValueError(f"band_hz must be (low, high) with low < high; got {band_hz!r}")
    gen = rng if isinstance(rng, np.random.Generator) else np.random.default_rng(rng)
    f = np.sort(gen.uniform(lo, hi, k))
    p = gen.uniform(0, 2 * np.pi, k)
    return Signal(0.0, np.full(k, r * np.sqrt(2.0 / k)), f, p)
