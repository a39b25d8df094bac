"""Disturbance models for perfect disturbance rejection (paper eqs. 19-23, 37).

A model is an autonomous generator ``x_d' = A_cd x_d``, ``d = c_cd x_d`` (eq. 21): it
says which signals the controller must reject (steps, sinusoids, harmonics), not
their amplitude or phase. Models add with ``+``; model (A) of eq. (37),
``1 / (s (s^2 + w_R^2))``, is ``step() + sinusoid(120)``.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg
from numpy.typing import ArrayLike, NDArray

from ._validation import as_matrix, as_vector, check_scalar, fmt, readonly
from .plant import Plant, as_plant

__all__ = ["DisturbanceModel", "augment", "harmonics", "sinusoid", "step"]


@dataclass(frozen=True, eq=False)
class DisturbanceModel:
    """Generator ``x_d' = A_cd x_d``, ``d = c_cd x_d`` of eq. (21).

    Parameters
    ----------
    A_cd : array_like, shape (q, q)
    c_cd : array_like, shape (q,)
    label : str, optional
        A name for reports (e.g. ``"step + 120 Hz"``).

    Raises
    ------
    ValueError
        If the generator is unstable (an eigenvalue with positive real part): a
        disturbance model describes persistent signals, which are marginal.
    """

    A_cd: NDArray[np.float64]
    c_cd: NDArray[np.float64]
    label: str = ""

    def __post_init__(self) -> None:
        A = as_matrix("A_cd", self.A_cd)
        q = A.shape[0]
        if A.shape != (q, q):
            raise ValueError(f"A_cd must be square; got shape {A.shape}")
        c = as_vector("c_cd", self.c_cd, size=q)
        eig = np.linalg.eigvals(A)
        scale = max(1.0, float(np.max(np.abs(eig))))
        if np.any(eig.real > 1e-9 * scale):
            raise ValueError(
                "the disturbance model must be marginally stable (eigenvalues on the "
                f"imaginary axis, persistent signals); got eigenvalues {fmt(eig)} with a "
                "positive real part"
            )
        object.__setattr__(self, "A_cd", readonly(A))
        object.__setattr__(self, "c_cd", readonly(c))

    @property
    def order(self) -> int:
        """Number of generator states ``q``."""
        return int(self.A_cd.shape[0])

    def __add__(self, other: DisturbanceModel) -> DisturbanceModel:
        if not isinstance(other, DisturbanceModel):
            return NotImplemented
        label = " + ".join(x for x in (self.label, other.label) if x)
        return DisturbanceModel(
            scipy.linalg.block_diag(self.A_cd, other.A_cd),
            np.concatenate([self.c_cd, other.c_cd]),
            label,
        )

    def to_control(self) -> Any:
        """The generator as ``control.StateSpace`` with no input (``B`` of zero columns)."""
        import control

        q = self.order
        return control.ss(self.A_cd, np.zeros((q, 1)), self.c_cd[None, :], 0)

    def __repr__(self) -> str:
        return f"DisturbanceModel(order={self.order}, label={self.label!r})"


def step() -> DisturbanceModel:
    """Constant disturbance: ``A_cd = 0``, ``c_cd = 1`` (model (B) of eq. 37, ``1/s``)."""
    return DisturbanceModel(np.zeros((1, 1)), np.ones(1), "step")


def sinusoid(freq_hz: float) -> DisturbanceModel:
    """Sinusoid of any amplitude and phase at ``freq_hz``: ``1 / (s^2 + w^2)``.

    Examples
    --------
    >>> from multirate import disturbance
    >>> model_a = disturbance.step() + disturbance.sinusoid(120.0)   # eq. (37), model (A)
    >>> model_a.order, model_a.label
    (3, 'step + 120 Hz')
    """
    f = check_scalar("freq_hz", freq_hz, positive=True, unit="Hz")
    w = 2 * np.pi * f
    return DisturbanceModel(np.array([[0.0, w], [-w, 0.0]]), np.array([1.0, 0.0]), f"{f:g} Hz")


def harmonics(fundamental_hz: float, orders: ArrayLike) -> DisturbanceModel:
    """Sinusoids at ``k f_0`` for each k in ``orders`` (high-order repeatable runout)."""
    f0 = check_scalar("fundamental_hz", fundamental_hz, positive=True, unit="Hz")
    ks = as_vector("orders", orders)
    if (
        ks.size == 0
        or np.any(ks <= 0)
        or np.any(ks != np.round(ks))
        or np.unique(ks).size != ks.size
    ):
        raise ValueError(f"orders must be distinct positive integers; got {fmt(ks)}")
    model = sinusoid(f0 * ks[0])
    for k in ks[1:]:
        model = model + sinusoid(f0 * k)
    return model


def augment(plant: Any, model: DisturbanceModel) -> Plant:
    """Augmented plant of eqs. (22)-(23): the disturbance enters as ``u - d``.

    ``A_c = [[A_cp, -b_cp c_cd], [0, A_cd]]``, ``b_c = [b_cp; 0]``, ``c_c = [c_cp, 0]``,
    state ``[x_p; x_d]``. The plant's input delay stays on ``u`` only: the
    disturbance is not delayed.
    """
    p = as_plant(plant).require_siso()
    if not isinstance(model, DisturbanceModel):
        raise TypeError(f"disturbance must be a DisturbanceModel; got {type(model).__name__}")
    n, q = p.order, model.order
    A = np.zeros((n + q, n + q))
    A[:n, :n] = p.A
    A[:n, n:] = -p.B @ model.c_cd[None, :]
    A[n:, n:] = model.A_cd
    B = np.vstack([p.B, np.zeros((q, 1))])
    C = np.hstack([p.C, np.zeros((1, q))])
    return Plant(A, B, C, p.D, delay=p.delay)
