"""Linear Kalman filter steps: steady-state gain, predict, Joseph-form update.

The filter is ``x[k+1] = F x[k] + B u[k] + w``, ``y[k] = C x[k] + D u[k] + v``
with one scalar measurement (the tangential force, N), ``cov w = Q`` and
``var v = R``.  The steady-state gain comes from the discrete algebraic Riccati
equation; the time-varying form (for lost samples, irregular sampling and
start-up) updates the covariance in Joseph form, which stays symmetric and
positive semi-definite in floating point.  See docs/detection.md, section 2.

The compiled steps work in place on 1-D state arrays and 2-D covariances.
"""

from __future__ import annotations

from typing import Any

import numba
import numpy as np
from numpy.typing import NDArray
from scipy.linalg import matrix_balance, solve_discrete_are

from slipguard.errors import EstimationError

__all__ = ["steady_state", "predict", "update_joseph", "gain"]


def steady_state(
    F: NDArray[np.float64], C: NDArray[np.float64], Q: NDArray[np.float64], R: float
) -> tuple[NDArray[np.float64], NDArray[np.float64], float]:
    """The steady-state prior covariance, gain and innovation variance.

    Solves the filter's discrete algebraic Riccati equation
    ``P = F P F' - F P C' (C P C' + R)^-1 C P F' + Q`` for the prior
    (predicted) covariance ``P``.

    Parameters
    ----------
    F : ndarray, shape (n, n)
        State transition.
    C : ndarray, shape (n,)
        Measurement row.
    Q : ndarray, shape (n, n)
        Process-noise covariance.
    R : float
        Measurement-noise variance, N^2, > 0.

    Returns
    -------
    P : ndarray, shape (n, n)
        Prior covariance.
    K : ndarray, shape (n,)
        Gain ``P C' / S``.
    S : float
        Innovation variance ``C P C' + R``, N^2.
    """
    if not R > 0:
        msg = f"the measurement-noise variance must be > 0, got {R!r}"
        raise EstimationError(msg)
    # first as posed; then, if that fails its check, in a balanced realisation
    # (a diagonal similarity that evens out the states' units: metres, m/s, N)
    P = _solve(F, C, Q, R, np.ones(len(C)))
    if P is None:
        _, (scale, _) = matrix_balance(F, permute=False, separate=True)
        P = _solve(F, C, Q, R, scale)
    if P is None:
        # a lightly damped mode near the unit circle defeats the Schur method's reordering: doubling
        P = _solve(F, C, Q, R, scale, doubling=True)
    if P is None:
        msg = (
            "the Riccati equation of the filter has no stabilising solution: the model sampled at this rate "
            "is not detectable from ft"
        )
        raise EstimationError(msg)
    S = float(C @ P @ C + R)
    return P, P @ C / S, S


def _doubling(
    F: NDArray[np.float64], C: NDArray[np.float64], Q: NDArray[np.float64], R: float, iterations: int = 200
) -> NDArray[np.float64]:
    """The prior covariance by the structured doubling algorithm (each step doubles the horizon).

    For ``P = A' P A - A' P B (R + B' P B)^-1 B' P A + Q`` with ``A = F'``,
    ``B = C'``: ``A0 = A``, ``G0 = B R^-1 B'``, ``H0 = Q``, then
    ``W = I + G H``, ``A <- A W^-1 A``, ``G <- G + A W^-1 G A'``,
    ``H <- H + A' H W^-1 A``; ``H`` converges to ``P`` (quadratically, or
    linearly when the filter's error dynamics have a pole on the unit circle).
    """
    n = len(C)
    A, G, H = F.T.copy(), np.outer(C, C) / R, Q.copy()
    eye = np.eye(n)
    for _ in range(iterations):
        W = eye + G @ H
        AW = np.linalg.solve(W.T, A.T).T  # A W^-1
        Hn = H + A.T @ H @ np.linalg.solve(W, A)
        G = G + AW @ G @ A.T
        A = AW @ A
        done = np.abs(Hn - H).max() <= 1e-14 * np.abs(Hn).max()
        H = 0.5 * (Hn + Hn.T)
        if done or not np.isfinite(H).all():
            break
    return H


def _solve(
    F: NDArray[np.float64],
    C: NDArray[np.float64],
    Q: NDArray[np.float64],
    R: float,
    d: NDArray[np.floating[Any]],
    doubling: bool = False,
) -> NDArray[np.float64] | None:
    """The stabilising prior covariance in the realisation ``x = diag(d) z``, checked; None if it fails."""
    Fz, Cz, Qz = F * d[None, :] / d[:, None], C * d, Q / np.outer(d, d)
    Qz = 0.5 * (Qz + Qz.T)
    try:
        with np.errstate(all="ignore"):
            if doubling:
                Pz = _doubling(Fz, Cz, Qz, R)
            else:
                Pz = solve_discrete_are(Fz.T, Cz[:, None], Qz, np.array([[R]]))
    except (ValueError, np.linalg.LinAlgError):
        return None
    Pz = 0.5 * (Pz + Pz.T)
    if not np.isfinite(Pz).all():
        return None
    Sz = float(Cz @ Pz @ Cz + R)
    Kz = Pz @ Cz / Sz
    # the Riccati equation holds and the filter's error dynamics are stable
    res = Fz @ (Pz - np.outer(Kz, Kz) * Sz) @ Fz.T + Qz - Pz
    scale = max(float(np.abs(Pz).max()), float(np.abs(Qz).max()), 1e-300)
    closed = Fz - Fz @ np.outer(Kz, Cz)
    if not (np.abs(res).max() <= 1e-8 * scale and np.abs(np.linalg.eigvals(closed)).max() < 1.0 + 1e-12):
        return None
    if np.linalg.eigvalsh(Pz).min() < -1e-9 * scale:
        return None
    return Pz * np.outer(d, d)


@numba.njit(cache=True)
def predict(
    x: NDArray[np.float64],
    P: NDArray[np.float64],
    F: NDArray[np.float64],
    Bu: NDArray[np.float64],
    Q: NDArray[np.float64],
) -> None:
    """Time update in place: ``x <- F x + Bu``, ``P <- F P F' + Q``.

    ``F`` may be a view (a block of a larger matrix, as
    :func:`~slipguard.estimation.stick_model.discretise` returns it): it is
    copied to a contiguous array first, which the matrix products need
    (numba otherwise copies it inside each product, and warns).
    """
    n = x.shape[0]
    F = np.ascontiguousarray(F)
    xn = F @ x + Bu
    Pn = F @ P @ F.T + Q
    for i in range(n):
        x[i] = xn[i]
        for j in range(n):
            P[i, j] = 0.5 * (Pn[i, j] + Pn[j, i])


@numba.njit(cache=True)
def gain(P: NDArray[np.float64], C: NDArray[np.float64], R: float) -> tuple[NDArray[np.float64], float]:
    """The gain ``K = P C' / S`` and innovation variance ``S = C P C' + R``."""
    PC = P @ C
    S = float(C @ PC) + R
    return PC / S, S


@numba.njit(cache=True)
def update_joseph(
    x: NDArray[np.float64], P: NDArray[np.float64], y: float, yhat: float, C: NDArray[np.float64], R: float
) -> tuple[float, float]:
    """Measurement update in place, Joseph form.

    ``P <- (I - K C) P (I - K C)' + K R K'``.

    Parameters
    ----------
    x, P : ndarray
        Prior state and covariance, overwritten by the posterior.
    y, yhat : float
        Measurement and its prediction ``C x + D u``, N.
    C : ndarray
        Measurement row.
    R : float
        Measurement-noise variance, N^2.

    Returns
    -------
    innovation : float
        ``y - yhat``, N.
    S : float
        Its predicted variance, N^2.
    """
    n = x.shape[0]
    K, S = gain(P, C, R)
    e = y - yhat
    IKC = np.eye(n) - np.outer(K, C)
    Pn = IKC @ P @ IKC.T + R * np.outer(K, K)
    for i in range(n):
        x[i] += K[i] * e
        for j in range(n):
            P[i, j] = 0.5 * (Pn[i, j] + Pn[j, i])
    return e, S
