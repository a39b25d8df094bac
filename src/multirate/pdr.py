"""Perfect disturbance rejection (paper section 2.3, eqs. 19-34, Fig. 7)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import scipy.linalg
import scipy.optimize
from numpy.typing import ArrayLike, NDArray

from ._validation import fmt, readonly
from .disturbance import DisturbanceModel, augment
from .lifting import LiftedPlant, checked_inverse, lift
from .observer import GopinathObserver, gopinath_observer, place
from .plant import Plant, as_plant
from .systems import DiscreteSystem
from .timing import FrameTiming, _ensure_timing

__all__ = [
    "DisturbanceRejectionController",
    "MatchContinuous",
    "PlaceFramePoles",
    "butterworth_poles",
    "checked_regulator",
    "default_observer_poles",
    "default_regulator",
    "design_pdr",
    "min_norm_place",
    "observer_controller",
]

# Default poles (see design_pdr): a critically damped regulator at this fraction of the
# frame rate (397 Hz for the HDD's T_s = 138.54 us), n - 1 observer poles this much
# faster, and the q disturbance-estimate poles this much slower.
DEFAULT_REGULATOR_BANDWIDTH = 0.055
DEFAULT_OBSERVER_SPEEDUP = 3.0
DEFAULT_DISTURBANCE_SLOWDOWN = 8.0


def butterworth_poles(order: int, radius: float) -> NDArray[np.complex128]:
    """Butterworth pattern ``radius e^{j (pi/2 + pi (2k+1) / (2 order))}``, k = 0..order-1.

    Complex poles come in exact conjugate pairs; an odd order adds ``-radius``.
    """
    k = np.arange(order // 2)
    upper = radius * np.exp(1j * (np.pi / 2 + np.pi * (2 * k + 1) / (2 * order)))
    mid = [complex(-radius)] if order % 2 else []
    return np.concatenate([upper, mid, np.conj(upper[::-1])])


@dataclass(frozen=True, eq=False)
class MatchContinuous:
    """Rule (a) for the redundant ``F_p``: match a continuous closed loop at every instant.

    ``F_p`` makes ``A_tilde_pk + B_tilde_pk F_p = exp(A_cl nu_k T_f)`` for k = 1..M,
    where ``A_cl = A_p - b_p k_c`` is the continuous state feedback with closed-loop
    ``poles``; the solution is unique (``F_p = B_tilde_p^{-1} (E - A_tilde_p)``) and the
    frame-rate regulator poles are ``exp(poles T_f)``.

    Parameters
    ----------
    poles : array_like, shape (n,)
        Continuous-time poles (rad/s, real parts < 0).
    """

    poles: NDArray[np.complex128]

    def __post_init__(self) -> None:
        p = np.atleast_1d(np.asarray(self.poles, dtype=complex))
        if np.any(~np.isfinite(p)) or np.any(p.real >= 0):
            raise ValueError(
                f"continuous regulator poles must have negative real parts (rad/s); got {fmt(p)}"
            )
        object.__setattr__(self, "poles", readonly(p))


@dataclass(frozen=True, eq=False)
class PlaceFramePoles:
    """Rule (b): place the frame-rate poles of ``A_tilde_pM + B_tilde_pM F_p`` with least norm.

    Among all ``F_p`` that give these eigenvalues, the one with the smallest Frobenius
    norm (in the plant's own state coordinates) is taken, by constrained optimization
    from a single-input start.

    Parameters
    ----------
    poles : array_like, shape (n,)
        Frame-rate poles (z-plane, inside the unit circle).
    """

    poles: NDArray[np.complex128]

    def __post_init__(self) -> None:
        p = np.atleast_1d(np.asarray(self.poles, dtype=complex))
        if np.any(~np.isfinite(p)) or np.any(np.abs(p) >= 1.0):
            raise ValueError(
                f"frame-rate regulator poles must lie inside the unit circle; got {fmt(p)}"
            )
        object.__setattr__(self, "poles", readonly(p))


def default_regulator(n: int, period: float) -> MatchContinuous:
    """n continuous poles at ``-w_r``, ``w_r = 2 pi DEFAULT_REGULATOR_BANDWIDTH / T``."""
    return MatchContinuous(np.full(n, -_regulator_bandwidth(period), dtype=complex))


def default_observer_poles(n: int, q: int, period: float) -> NDArray[np.complex128]:
    """Frame-rate observer poles: ``n - 1`` at ``-3 w_r``, Butterworth(q) at ``w_r / 8``."""
    w_r = _regulator_bandwidth(period)
    s = np.concatenate(
        [
            np.full(n - 1, -DEFAULT_OBSERVER_SPEEDUP * w_r, dtype=complex),
            butterworth_poles(q, w_r / DEFAULT_DISTURBANCE_SLOWDOWN),
        ]
    )
    return np.exp(s * period)


def _regulator_bandwidth(period: float) -> float:
    return 2 * np.pi * DEFAULT_REGULATOR_BANDWIDTH / period


def checked_regulator(
    regulator: MatchContinuous | PlaceFramePoles | None, n: int, period: float
) -> MatchContinuous | PlaceFramePoles:
    """The regulator rule, defaulted and checked (type and number of poles)."""
    if regulator is None:
        return default_regulator(n, period)
    if not isinstance(regulator, MatchContinuous | PlaceFramePoles):
        raise TypeError(
            f"regulator must be MatchContinuous or PlaceFramePoles; got {type(regulator).__name__}"
        )
    if regulator.poles.size != n:
        raise ValueError(
            f"regulator needs n = {n} poles (one per plant state); got {regulator.poles.size}"
        )
    return regulator


def observer_controller(
    obs: GopinathObserver,
    F: NDArray[np.float64],
    period: float,
    *,
    E_x: NDArray[np.float64] | None = None,
    E_w: NDArray[np.float64] | None = None,
    S_w: NDArray[np.float64] | None = None,
    S_u: NDArray[np.float64] | None = None,
) -> DiscreteSystem:
    """Eq. (34): ``u = F x_hat`` around a Gopinath observer, as a system ``y -> u``.

    With remembered inputs ``w`` (inputs in flight; ``w[i+1] = S_w w + S_u u``), the
    observer's known inputs are ``[w; u]`` and the control acts on the predicted
    state ``E_x x_hat + E_w w``. Without them (the defaults) this is eq. (34) exactly.
    """
    na = obs.C_hat.shape[0]
    E_x = np.eye(na) if E_x is None else E_x
    n_u = F.shape[0]
    n_w = 0 if E_w is None else E_w.shape[1]
    E_w = np.zeros((E_x.shape[0], 0)) if E_w is None else E_w
    S_w = np.zeros((0, 0)) if S_w is None else S_w
    S_u = np.zeros((0, n_u)) if S_u is None else S_u
    J_w, J_u = obs.J_hat[:, :n_w], obs.J_hat[:, n_w:]
    FC = F @ E_x @ obs.C_hat  # u from the observer state
    Fd = F @ E_x @ obs.d_hat  # u from y directly
    Fw = F @ E_w  # u from the remembered inputs
    qv = obs.A_hat.shape[0]
    Aq = np.zeros((qv + n_w, qv + n_w))
    Aq[:qv, :qv] = obs.A_hat + J_u @ FC
    Aq[:qv, qv:] = J_w + J_u @ Fw
    Aq[qv:, :qv] = S_u @ FC
    Aq[qv:, qv:] = S_w + S_u @ Fw
    Bq = np.concatenate([obs.b_hat + J_u @ Fd, S_u @ Fd])[:, None]
    return DiscreteSystem(Aq, Bq, np.hstack([FC, Fw]), Fd[:, None], period)


@dataclass(frozen=True, eq=False)
class DisturbanceRejectionController:
    """Perfect disturbance rejection controller (eqs. 27-34); built by :func:`design_pdr`.

    Attributes
    ----------
    plant : Plant
        Design plant (without the disturbance model).
    disturbance : DisturbanceModel
    lifted : LiftedPlant
        The augmented plant of eqs. (22)-(23), lifted.
    A_tilde_p, A_tilde_pd, B_tilde_p : ndarray
        Blocks of eq. (32): shapes (n M, n), (n M, q), (n M, N).
    F_p : ndarray, shape (N, n)
    F_d : ndarray, shape (N, q)
        ``-B_tilde_p^{-1} A_tilde_pd`` (eq. 33).
    F : ndarray, shape (N, n + q)
        ``[F_p, F_d]`` (eq. 27).
    observer : GopinathObserver
        On the frame-rate model of the augmented state at the sampling instants.
    controller : DiscreteSystem
        Eq. (34) from ``y[i]`` to ``u[i]`` (dt = T_f, 1 input, N outputs), extended by
        the remembered inputs when there is a delay. Plug it into
        :func:`multirate.simulate` as ``feedback`` unchanged.
    regulator : MatchContinuous or PlaceFramePoles
        The rule used for ``F_p``.
    """

    plant: Plant
    disturbance: DisturbanceModel
    lifted: LiftedPlant
    A_tilde_p: NDArray[np.float64]
    A_tilde_pd: NDArray[np.float64]
    B_tilde_p: NDArray[np.float64]
    F_p: NDArray[np.float64]
    F_d: NDArray[np.float64]
    F: NDArray[np.float64]
    observer: GopinathObserver
    controller: DiscreteSystem
    regulator: MatchContinuous | PlaceFramePoles

    @property
    def regulator_poles(self) -> NDArray[np.complex128]:
        """Frame-rate regulator poles: eigenvalues of ``A_tilde_pM + B_tilde_pM F_p``."""
        n, M = self.plant.order, self.lifted.M
        rows = slice((M - 1) * n, M * n)
        return np.linalg.eigvals(self.A_tilde_p[rows] + self.B_tilde_p[rows] @ self.F_p)

    @property
    def observer_poles(self) -> NDArray[np.complex128]:
        """Frame-rate observer poles."""
        return self.observer.poles

    def to_control(self) -> Any:
        """The controller (eq. 34) as ``control.StateSpace``."""
        return self.controller.to_control()

    def __repr__(self) -> str:
        L = self.lifted
        return (
            f"DisturbanceRejectionController(n={self.plant.order}, q={self.disturbance.order}, "
            f"N={L.N}, M={L.M}, delay={L.delay!r})"
        )


def min_norm_place(A: ArrayLike, B: ArrayLike, poles: ArrayLike) -> NDArray[np.float64]:
    """Least-Frobenius-norm ``F`` with ``eig(A + B F) = poles`` for a multi-input pair.

    Parameters
    ----------
    A : array_like, shape (n, n)
    B : array_like, shape (n, m)
    poles : array_like, shape (n,)

    Notes
    -----
    Minimizes ``||F||_F^2`` subject to the characteristic polynomial of ``A + B F``
    equalling ``prod (z - p_k)`` (SLSQP), starting from single-input placement through
    ``B 1``. The result is checked: its eigenvalues match to 1e-8.
    """
    A = np.asarray(A, dtype=float)
    B = np.asarray(B, dtype=float)
    p = np.atleast_1d(np.asarray(poles, dtype=complex))
    n, m = B.shape
    want = np.real(np.poly(p))
    ones = np.ones(m) / m
    k0 = place(A, B @ ones, p)
    F0 = -np.outer(ones, k0)
    scale = max(np.max(np.abs(F0)), 1e-300)

    def unpack(x: NDArray[np.float64]) -> NDArray[np.float64]:
        return x.reshape(m, n) * scale

    def cons(x: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.real(np.poly(A + B @ unpack(x)))[1:] - want[1:]

    res = scipy.optimize.minimize(
        lambda x: float(x @ x),
        F0.ravel() / scale,
        jac=lambda x: 2 * x,
        constraints=[{"type": "eq", "fun": cons}],
        method="SLSQP",
        options={"maxiter": 500, "ftol": 1e-14},
    )
    F = unpack(res.x)
    got = np.sort_complex(np.linalg.eigvals(A + B @ F))
    if not np.allclose(got, np.sort_complex(p), rtol=1e-8, atol=1e-8):
        F = F0  # the optimizer failed; the single-input placement is exact
    return F


def design_pdr(
    plant: Any,
    timing: FrameTiming,
    disturbance: DisturbanceModel,
    *,
    regulator: MatchContinuous | PlaceFramePoles | None = None,
    observer: ArrayLike | None = None,
) -> DisturbanceRejectionController:
    """Design the perfect disturbance rejection controller (eqs. 22-34).

    Parameters
    ----------
    plant : Plant or python-control system
        SISO design plant (its input delay is handled exactly).
    timing : FrameTiming
        ``N = n M`` (n = plant order) so that ``B_tilde_p`` is invertible.
    disturbance : DisturbanceModel
        E.g. ``disturbance.step() + disturbance.sinusoid(120)`` (model (A) of eq. 37).
    regulator : MatchContinuous or PlaceFramePoles, optional
        Rule for the redundant ``F_p`` (end of section 2.3). Default:
        ``MatchContinuous`` with all n continuous poles at ``-w_r``,
        ``w_r = 2 pi 0.055 / T_f`` (critically damped; 397 Hz for the HDD).
    observer : array_like, optional
        Frame-rate poles of the minimal-order observer, ``n + q - 1`` of them. Default:
        ``exp(s T_f)`` of ``n - 1`` poles at ``s = -3 w_r`` (the plant part, faster than
        the regulator) and a Butterworth pattern of order ``q`` and radius ``w_r / 8``
        (the disturbance estimate: slow, or the internal model eats the phase margin
        at crossover).

    Returns
    -------
    DisturbanceRejectionController

    Raises
    ------
    ValueError
        ``N != n M``, poles of the wrong count or outside the stable region, an
        augmented model that is not observable.
    SingularDesignError
        ``B_tilde_p`` singular (too few input changes before an evaluation instant).

    Notes
    -----
    *Perfect rejection.* ``F_d`` cancels the disturbance's effect on the plant state at
    every evaluation instant (eq. 30), so once the observer and regulator transients
    have decayed, ``x_p(i T_f + tau + nu_k T_f) = 0`` for every k.

    *Delay.* The state at ``i T_f + tau``, when this frame's inputs start to act, does
    not depend on ``u[i]``: the controller predicts it as ``E [x_hat(i T_f); w[i]]``
    from the observer's estimate at the sampling instant and the inputs ``w`` it issued
    earlier that are still in flight, which it keeps as extra states. Without delay
    the controller is exactly eq. (34).

    *Defaults.* For the paper's HDD (``K/s^2``, T_s = 138.54 us, T_d = 76.7 us) they give
    an open-loop crossover of 486 Hz with 39 deg phase margin for model (A) and 458 Hz
    with 40 deg for model (B), for N = 2 and 4 alike (the frame-rate loop is the same;
    N changes the inter-sample response). They were chosen by a sweep over regulator
    bandwidth and observer speeds for a crossover near the paper's 500 Hz.

    Examples
    --------
    >>> from multirate import design_pdr, disturbance, hdd
    >>> pdr = design_pdr(hdd.nominal_plant(), hdd.timing(inputs=4),
    ...                  disturbance.step() + disturbance.sinusoid(120.0))
    >>> pdr.F_d.shape, pdr.controller.n_outputs
    ((4, 3), 4)
    >>> bool(abs(pdr.regulator_poles).max() < 1)
    True
    """
    p = as_plant(plant).require_siso()
    t_ = _ensure_timing(timing)
    if not isinstance(disturbance, DisturbanceModel):
        raise TypeError(
            f"disturbance must be a multirate DisturbanceModel; got {type(disturbance).__name__}"
        )
    n, q = p.order, disturbance.order
    na = n + q
    T, N, M = t_.period, t_.N, t_.M
    if N != n * M:
        raise ValueError(
            f"perfect disturbance rejection needs N = n M input changes per frame; got N = {N}, "
            f"plant order n = {n}, M = {M}: use N = {n * M} or a timing with M = N / n "
            + ("(N is not a multiple of n)" if N % n else f"= {N // n}")
        )
    L = lift(augment(p, disturbance), t_)
    rows = np.concatenate([np.arange(k * na, k * na + n) for k in range(M)])
    A_tp = L.A_tilde[rows, :n]
    A_tpd = L.A_tilde[rows, n:]
    B_tp = L.B_tilde[rows]
    Binv = checked_inverse(B_tp, "B_tilde_p", t_, n)
    F_d = -Binv @ A_tpd

    # ------------------------------------------------------------- regulator
    regulator = checked_regulator(regulator, n, T)
    if isinstance(regulator, MatchContinuous):
        k_c = place(p.A, p.B[:, 0], regulator.poles)
        A_cl = p.A - np.outer(p.B[:, 0], k_c)
        E = np.vstack([scipy.linalg.expm(A_cl * nu * T) for nu in t_.nu])
        F_p = Binv @ (E - A_tp)
    else:
        last = slice((M - 1) * n, M * n)
        F_p = min_norm_place(A_tp[last], B_tp[last], regulator.poles)
    F = np.hstack([F_p, F_d])

    # ------------------------------------------------------------- observer
    if observer is None:
        obs_z = default_observer_poles(n, q, T)
    else:
        obs_z = np.atleast_1d(np.asarray(observer, dtype=complex))
    Phi = L.frame_A[:na, :na]
    G = np.hstack([L.frame_A[:na, na:], L.frame_B[:na]])  # known inputs: [w; u]
    obs = gopinath_observer(Phi, G, L.frame_C[:, :na], obs_z)

    # ------------------------------------------------------------- eq. (34), with delay
    controller = observer_controller(
        obs,
        F,
        T,
        E_x=L.E[:, :na],
        E_w=L.E[:, na:],
        S_w=L.frame_A[na:, na:],
        S_u=L.frame_B[na:],
    )
    return DisturbanceRejectionController(
        plant=p,
        disturbance=disturbance,
        lifted=L,
        A_tilde_p=readonly(A_tp),
        A_tilde_pd=readonly(A_tpd),
        B_tilde_p=readonly(B_tp),
        F_p=readonly(F_p),
        F_d=readonly(F_d),
        F=readonly(F),
        observer=obs,
        controller=controller,
        regulator=regulator,
    )
