"""Exact open-loop response of a delayed plant to a multirate piecewise-constant input."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._validation import as_vector, check_integer, check_scalar, fmt, readonly
from .lifting import LiftedPlant

__all__ = [
    "OpenLoopResponse",
    "fine_offsets",
    "open_loop_response",
    "propagate",
    "recurse",
    "recurse_driven",
]


@dataclass(frozen=True, eq=False)
class OpenLoopResponse:
    """Exact response at the frame instants and on a fine grid.

    Leading batch dimensions ``...`` of the input are kept in every signal.

    Attributes
    ----------
    t : ndarray, shape (F,)
        Hardware frame instants ``t0 + i T_f`` (s).
    x : ndarray, shape (..., F, n)
        Plant state ``x(t_i)``.
    y : ndarray, shape (..., F)
        Sampled output ``y(t_i)``.
    u : ndarray, shape (..., F, N)
        The input, as given (``u[i, j-1]`` issued at ``t_i + mu_{j-1} T_f``).
    t_fine : ndarray, shape (P,)
        Fine-grid instants (s).
    x_fine : ndarray, shape (..., P, n)
        Plant state at ``t_fine``, exact.
    y_fine : ndarray, shape (..., P)
        Plant output at ``t_fine``, exact.
    final_state : ndarray, shape (..., n_z)
        Frame-rate state ``z`` after the last frame (plant state and the inputs still
        in flight), to continue a simulation.
    """

    t: NDArray[np.float64]
    x: NDArray[np.float64]
    y: NDArray[np.float64]
    u: NDArray[np.float64]
    t_fine: NDArray[np.float64]
    x_fine: NDArray[np.float64]
    y_fine: NDArray[np.float64]
    final_state: NDArray[np.float64]


def fine_offsets(lifted: LiftedPlant, points_per_input: int) -> NDArray[np.float64]:
    """Offsets (s) from the frame instant of ``K`` equally spaced points per input interval.

    Input interval ``j`` contributes ``mu_{j-1} + (mu_j - mu_{j-1}) q / K``, q = 0..K-1
    (times ``T_f``), so a frame has ``N K`` points and the frame instant is the first.
    """
    K = check_integer("fine", points_per_input, minimum=1)
    mu = lifted.timing.mu
    q = np.arange(K) / K
    return ((mu[:-1, None] + np.diff(mu)[:, None] * q[None, :]).reshape(-1)) * lifted.period


def propagate(
    frame_A: NDArray[np.float64],
    frame_B: NDArray[np.float64],
    z0: NDArray[np.float64],
    u: NDArray[np.float64],
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Run ``z[i+1] = frame_A z[i] + frame_B u[i]``; batch dimensions lead.

    Returns the states ``z[0..F-1]`` (shape (..., F, n_z)) and ``z[F]``.
    """
    return recurse(frame_A, z0, u @ frame_B.T)


_CHUNK = 32
# When the chunked recursion beats stepping frame by frame (measured, q = 8 states):
# for one run from about 400 frames, for 2 and 4 runs from about 2,000 and 5,000; from
# 8 runs on never, as its work per step grows with the chunk length and the runs.
_CHUNK_RUNS = 4
_CHUNK_FRAMES = 512  # times the number of runs squared


def _chunked_is_faster(runs: int, frames: int) -> bool:
    return runs <= _CHUNK_RUNS and frames >= _CHUNK_FRAMES * runs * runs


def recurse(
    A: NDArray[np.float64], w0: NDArray[np.float64], b: NDArray[np.float64]
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Linear recursion ``w[i+1] = A w[i] + b[i]`` with batch dimensions leading ``b``.

    Parameters
    ----------
    A : ndarray, shape (q, q)
    w0 : ndarray, shape (..., q)
    b : ndarray, shape (..., F, q)

    Returns
    -------
    w : ndarray, shape (..., F, q)
        ``w[0..F-1]``.
    w_end : ndarray, shape (..., q)
        ``w[F]``.

    Notes
    -----
    Long runs are cut into chunks of ``L`` steps. Within a chunk,
    ``w[c L + k] = A^k w[c L] + sum_{l<k} A^{k-1-l} b[c L + l]``; the forced part of
    every chunk is one matrix product with a block-Toeplitz matrix of powers of
    ``A``, so only the chunk starts need a Python-level recursion (``F / L``
    steps). The result equals the step-by-step recursion up to rounding.
    """
    q = A.shape[0]
    batch = b.shape[:-2]
    F = b.shape[-2]
    w0 = np.broadcast_to(w0, (*batch, q))
    if F < 4 * _CHUNK:
        w = np.empty((*batch, F, q))
        x = np.array(w0, dtype=float)
        At = A.T
        for i in range(F):
            w[..., i, :] = x
            x = x @ At + b[..., i, :]
        return w, x
    L = _CHUNK
    C = -(-F // L)
    pad = C * L - F
    bb = np.concatenate([b, np.zeros((*batch, pad, q))], axis=-2) if pad else b
    bb = bb.reshape(*batch, C, L * q)
    powers = np.empty((L + 1, q, q))
    powers[0] = np.eye(q)
    for k in range(1, L + 1):
        powers[k] = A @ powers[k - 1]
    # Toeplitz[k, :, l, :] = A^{k-1-l} for l < k: the forced response at step k of a chunk
    toeplitz = np.zeros((L + 1, q, L, q))
    for k in range(1, L + 1):
        for l in range(k):
            toeplitz[k, :, l, :] = powers[k - 1 - l]
    forced = bb @ toeplitz.reshape((L + 1) * q, L * q).T  # (..., C, (L+1) q)
    forced = forced.reshape(*batch, C, L + 1, q)
    starts = np.empty((*batch, C + 1, q))
    starts[..., 0, :] = w0
    AL = powers[L].T
    for c in range(C):
        starts[..., c + 1, :] = starts[..., c, :] @ AL + forced[..., c, L, :]
    free = np.einsum("...ci,kji->...ckj", starts[..., :C, :], powers[:L])
    w = (free + forced[..., :L, :]).reshape(*batch, C * L, q)[..., :F, :]
    w_end = w[..., F - 1, :] @ A.T + b[..., F - 1, :]
    return w, w_end


def recurse_driven(A: NDArray[np.float64], Bx: NDArray[np.float64], S: NDArray[np.float64]) -> None:
    """Linear recursion ``w[i+1] = A w[i] + Bx x[i]`` for a batch of runs, in place.

    Parameters
    ----------
    A : ndarray, shape (q, q) or (R, q, q)
        Shared, or one matrix per run.
    Bx : ndarray, shape (q, p) or (R, q, p)
    S : ndarray, shape (F, q + p, R)
        Frame by frame, the state ``w[i]`` (rows ``:q``) and the input ``x[i]`` (rows
        ``q:``) of every run, the runs last. On entry ``S[0, :q]`` holds ``w[0]`` and
        ``S[:, q:]`` the inputs; the states ``S[1:, :q]`` are filled in.

    Notes
    -----
    With the runs as the last, contiguous axis every operation works on rows of ``R``
    numbers, and one matrix product ``[A, Bx] @ [w[i]; x[i]]`` per frame advances all
    runs. Few runs of a long recursion with a shared ``A`` go to :func:`recurse`
    instead, which needs only ``F / L`` Python-level steps.
    """
    F, _, R = S.shape
    q = A.shape[-1]
    per_run = A.ndim == 3 or Bx.ndim == 3
    if not per_run and _chunked_is_faster(R, F):
        b = np.moveaxis(S[:, q:, :], -1, 0) @ Bx.T  # (R, F, q)
        W = recurse(A, S[0, :q, :].T, b)[0]
        S[:, :q, :] = np.moveaxis(W, 0, -1)
        return
    p = S.shape[1] - q
    if per_run:  # A_ext[j, k, r]: row k, column j of run r's [A, Bx]
        A_ext = np.concatenate(
            [np.broadcast_to(A, (R, q, q)), np.broadcast_to(Bx, (R, q, p))], axis=-1
        )
        A_ext = np.ascontiguousarray(A_ext.transpose(2, 1, 0))
        for i in range(F - 1):
            np.einsum("jkr,jr->kr", A_ext, S[i], out=S[i + 1, :q])
    else:
        A_ext = np.concatenate([A, Bx], axis=-1)
        for i in range(F - 1):
            np.matmul(A_ext, S[i], out=S[i + 1, :q])


def open_loop_response(
    lifted: LiftedPlant,
    u: ArrayLike,
    *,
    x0: ArrayLike | None = None,
    t0: float = 0.0,
    fine: int | None = 10,
    t_eval: ArrayLike | None = None,
) -> OpenLoopResponse:
    """Exact response of the lifted plant to frames of ``N`` held inputs.

    Parameters
    ----------
    lifted : LiftedPlant
        From :func:`multirate.lift`; its matrix exponentials are reused.
    u : array_like, shape (..., F, N)
        Input frames; ``u[..., i, j-1]`` is issued at ``t0 + (i + mu_{j-1}) T_f`` and
        reaches the plant ``tau`` later. Leading dimensions are independent runs.
    x0 : array_like, shape (..., n) or (..., n_z), optional
        Initial plant state at ``t0`` (zero by default). With length ``n``, the
        inputs before ``t0`` are zero; with length ``n_z`` it is the full frame-rate
        state ``z`` including the inputs still in flight (e.g. ``final_state`` of an
        earlier response).
    t0 : float, optional
        Time of the first frame instant (s); may be negative (preview frames).
    fine : int or None, optional
        Points per input interval on the fine grid (default 10). Ignored if
        ``t_eval`` is given.
    t_eval : array_like, optional
        Instants (s) in ``[t0, t0 + F T_f + tau]`` at which to evaluate instead of the
        regular fine grid (the state until ``tau`` after the last frame depends only
        on the given inputs).

    Returns
    -------
    OpenLoopResponse

    Notes
    -----
    Exact: the frame-rate state is advanced with the lifted matrices and every
    fine-grid value is a matrix product with a precomputed exact state map
    (:meth:`LiftedPlant.state_map`); there is no Python loop per fine sample.

    Examples
    --------
    A unit input on the double integrator for one frame of length 1:

    >>> import numpy as np
    >>> from multirate import FrameTiming, Plant, lift, open_loop_response
    >>> L = lift(Plant([[0, 1], [0, 0]], [[0], [1]], [[1, 0]]),
    ...          FrameTiming.uniform(1.0, inputs=2))
    >>> r = open_loop_response(L, np.ones((1, 2)), fine=2)
    >>> r.t_fine
    array([0.  , 0.25, 0.5 , 0.75])
    >>> r.y_fine
    array([0.     , 0.03125, 0.125  , 0.28125])
    >>> r.final_state
    array([0.5, 1. ])
    """
    if not isinstance(lifted, LiftedPlant):
        raise TypeError(
            "lifted must be a multirate.LiftedPlant (use multirate.lift(plant, timing)); "
            f"got {type(lifted).__name__}"
        )
    U = np.asarray(u, dtype=float)
    N, n, n_z = lifted.N, lifted.n, lifted.n_z
    if U.ndim == 1 and N == 1:
        U = U[:, None]
    if U.ndim < 2 or U.shape[-1] != N or U.shape[-2] < 1:
        raise ValueError(
            f"u must have shape (..., frames, N) with N = {N} and frames >= 1; got shape {U.shape}"
        )
    if not np.all(np.isfinite(U)):
        raise ValueError("u must contain only finite numbers; got NaN or inf")
    t0 = check_scalar("t0", t0, unit="s")
    z0 = _initial_state(x0, n, n_z, U.shape[:-2])
    T, F = lifted.period, U.shape[-2]

    zs, z_end = propagate(lifted.frame_A, lifted.frame_B, z0, U)
    t = t0 + T * np.arange(F)
    x = zs[..., :n]
    y = zs @ lifted.frame_C[0] + U @ lifted.frame_D[0]

    v = np.concatenate([zs, U], axis=-1)  # (..., F, n_z + N)
    if t_eval is not None:
        te = as_vector("t_eval", t_eval)
        rel = te - t0
        t_hi = F * T + lifted.delay  # the last frame's inputs fix the state until then
        if np.any(rel < -1e-12 * T) or np.any(rel > t_hi + 1e-12 * T):
            raise ValueError(
                f"t_eval must lie in [t0, t0 + frames T_f + tau] = [{t0:.6g}, {t0 + t_hi:.6g}]"
                f" s; got {fmt(te)}"
            )
        idx = np.clip(np.floor(rel / T).astype(int), 0, F - 1)
        s = np.clip(rel - idx * T, 0.0, T + lifted.delay)
        psi = lifted.state_map(s)
        out = lifted.output_map(s)
        vi = v[..., idx, :]
        x_fine = np.einsum("...pb,pab->...pa", vi, psi)
        y_fine = np.einsum("...pb,pb->...p", vi, out[:, 0, :])
        t_fine = te
    else:
        if fine is None:
            raise ValueError("fine must be an integer >= 1 when t_eval is not given; got None")
        s = fine_offsets(lifted, fine)
        psi = lifted.state_map(s)
        out = lifted.output_map(s)
        x_fine = np.einsum("...fb,kab->...fka", v, psi).reshape(*v.shape[:-2], F * s.size, n)
        y_fine = np.einsum("...fb,kb->...fk", v, out[:, 0, :]).reshape(*v.shape[:-2], F * s.size)
        t_fine = (t[:, None] + s[None, :]).reshape(-1)

    return OpenLoopResponse(
        t=readonly(t),
        x=readonly(x),
        y=readonly(y),
        u=readonly(U),
        t_fine=readonly(t_fine),
        x_fine=readonly(x_fine),
        y_fine=readonly(y_fine),
        final_state=readonly(z_end),
    )


def _initial_state(
    x0: ArrayLike | None, n: int, n_z: int, batch: tuple[int, ...]
) -> NDArray[np.float64]:
    if x0 is None:
        return np.zeros((*batch, n_z))
    X = np.asarray(x0, dtype=float)
    if X.ndim == 0 or X.shape[-1] not in (n, n_z):
        raise ValueError(
            f"x0 must have length n = {n} (plant state) or n_z = {n_z} (with inputs in "
            f"flight) in its last dimension; got shape {X.shape}"
        )
    if not np.all(np.isfinite(X)):
        raise ValueError(f"x0 must contain only finite numbers; got {fmt(X)}")
    if X.shape[-1] == n and n != n_z:
        X = np.concatenate([X, np.zeros((*X.shape[:-1], n_z - n))], axis=-1)
    try:
        return np.broadcast_to(X, (*batch, n_z)).copy()
    except ValueError:
        raise ValueError(
            f"x0 batch shape {X.shape[:-1]} does not broadcast to the batch shape of u, {batch}"
        ) from None
