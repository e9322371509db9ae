"""LuGre friction, equations (4)-(6) of the method, in numpy.

These vectorised forms serve the ground truth, the reference solution and the
docs; the compiled integrator has its own scalar copy of the same formulas
(:mod:`slipguard.sim.integrator`), checked against these in the tests.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = ["stribeck", "friction_force", "bristle_rate", "steady_state_friction", "CONTACT_FORCE_MIN"]

#: below this normal force (times mu_scale), N, there is no contact: g = 0.
#: The format says fn <= 0; the floor keeps s(v) and s**2 far from underflow
#: (a nanonewton is far below any sensor's resolution).
CONTACT_FORCE_MIN = 1e-9


def stribeck(v: ArrayLike, fn: ArrayLike, mu_s: float, mu_d: float, nu0: float) -> NDArray[np.float64]:
    """Stribeck curve s(v) = mu_d fn + fn (mu_s - mu_d) exp(-(v / nu0)^2), N.

    Parameters
    ----------
    v : array_like
        Relative sliding velocity x2 - x4, m/s.
    fn : array_like
        Normal force (already multiplied by any ``mu_scale``), N.
    mu_s, mu_d : float
        Static and kinetic friction coefficients.
    nu0 : float
        Stribeck velocity, m/s.
    """
    v = np.asarray(v, dtype=float)
    fn = np.asarray(fn, dtype=float)
    return fn * (mu_d + (mu_s - mu_d) * np.exp(-((v / nu0) ** 2)))


def bristle_rate(v: ArrayLike, z: ArrayLike, s: ArrayLike, sigma0: float) -> NDArray[np.float64]:
    """Bristle dynamics n = v - sigma0 |v| z / s, m/s (eq. 5)."""
    v, z, s = (np.asarray(a, dtype=np.float64) for a in (v, z, s))
    return v - sigma0 * np.abs(v) * z / s


def friction_force(
    v: ArrayLike, z: ArrayLike, s: ArrayLike, sigma0: float, sigma1: float, sigma2: float
) -> NDArray[np.float64]:
    """LuGre friction force g = sigma0 z + sigma1 dz/dt + sigma2 v, N (eq. 4).

    Where ``s <= 0`` (no contact) the force is zero.
    """
    v, z, s = (np.asarray(a, dtype=np.float64) for a in (v, z, s))
    contact = s > 0
    safe = np.where(contact, s, 1.0)
    g = sigma0 * z + sigma1 * bristle_rate(v, z, safe, sigma0) + sigma2 * v
    return np.where(contact, g, 0.0)


def steady_state_friction(
    v: ArrayLike, fn: float, mu_s: float, mu_d: float, nu0: float, sigma2: float
) -> NDArray[np.float64]:
    """Steady-state friction at constant sliding velocity, Fss(v) = sign(v) s(v) + sigma2 v, N."""
    v = np.asarray(v, dtype=np.float64)
    ss: NDArray[np.float64] = np.sign(v) * stribeck(v, fn, mu_s, mu_d, nu0) + sigma2 * v
    return ss
