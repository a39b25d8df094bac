"""The feedforward a design hands to the simulator: frame instants, inputs, nominal output."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["Feedforward"]


@dataclass(frozen=True, eq=False)
class Feedforward:
    """A feedforward to replay: frame instants ``t``, inputs ``u0``, nominal output ``y0``.

    Every design's ``feedforward(...)`` returns one (or a subclass with more detail), and
    :func:`multirate.simulate` takes it as ``feedforward=``; build one directly for your
    own offline inputs.

    Attributes
    ----------
    t : ndarray, shape (F,)
        Frame instants (s), spaced by the frame period.
    u0 : ndarray, shape (F, N) or (R, F, N)
        Inputs; ``u0[i, j-1]`` is issued at ``t[i] + mu_{j-1} T_f``.
    y0 : ndarray, shape (F,) or (R, F)
        The nominal output the feedback compares the measurement with
        (``u = u0 + C2 (y_meas - y0)``).
    initial_feedback_state : ndarray, shape (q,), optional
        Initial state of the feedback controller the feedforward was designed with
        (the initial value compensation of a mode switch); used by
        :func:`multirate.simulate` unless it is given one explicitly.
    """

    t: NDArray[np.float64]
    u0: NDArray[np.float64]
    y0: NDArray[np.float64]
    initial_feedback_state: NDArray[np.float64] | None = None
