"""The force the sensor reads, from the contact's states: one formula, a numpy form and a scalar twin.

:func:`tangential_force` (arrays, for a whole run) and
:func:`tangential_force_at` (one sample, for a closed loop stepped in Python)
compute the same thing with the same operations in the same order, and
:func:`contact_stribeck` is the Stribeck curve with the contact floor applied
(no contact, no friction).  Every simulator, the identification's replay and
the ground truth take the force from here.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import ArrayLike, NDArray

from slipguard.model.lugre import CONTACT_FORCE_MIN, friction_force, stribeck

if TYPE_CHECKING:  # pragma: no cover
    from slipguard.scenario.schema import Contact

__all__ = ["contact_stribeck", "tangential_force", "tangential_force_at"]


def contact_stribeck(contact: Contact, v: ArrayLike, f_lim: ArrayLike) -> NDArray[np.float64]:
    """The Stribeck curve s(v) of the contact, N; 0 where there is no contact.

    Parameters
    ----------
    contact : Contact
        The contact (mu_s, mu_d, nu0).
    v : array_like
        Relative sliding velocity x2 - x4, m/s.
    f_lim : array_like
        Normal force times ``mu_scale``, N; at or below
        :data:`~slipguard.model.lugre.CONTACT_FORCE_MIN` there is no contact.
    """
    f_lim = np.asarray(f_lim, dtype=float)
    touching = f_lim > CONTACT_FORCE_MIN
    s = stribeck(v, np.where(touching, f_lim, 1.0), contact.mu_s, contact.mu_d, contact.nu0)
    return np.where(touching, s, 0.0)


def tangential_force(
    contact: Contact, x: NDArray[np.float64], base: ArrayLike, dbase: ArrayLike, f_lim: ArrayLike
) -> NDArray[np.float64]:
    """The true tangential force the sensor reads, ``ft_true`` of format v1, N.

    A compliant pad reads its spring and damper, ``k (x1 - xb) + beta (x2 -
    xb')``; a rigid pad, which moves with the base, reads minus the LuGre
    friction (eq. 4) at ``v = xb' - x4``, 0 without contact.

    Parameters
    ----------
    contact : Contact
        The contact's parameters.
    x : ndarray, shape (n, 5)
        The states x1..x5 (m, m/s, m, m/s, m).
    base, dbase : array_like
        Base position (m) and velocity (m/s) at the same times.
    f_lim : array_like
        Normal force times ``mu_scale``, N.
    """
    x = np.asarray(x, dtype=float)
    base = np.asarray(base, dtype=float)
    dbase = np.asarray(dbase, dtype=float)
    if not contact.rigid_pad:
        ft: NDArray[np.float64] = contact.k * (x[:, 0] - base) + contact.beta * (x[:, 1] - dbase)
        return ft
    v = dbase - x[:, 3]
    s = contact_stribeck(contact, v, f_lim)
    return -friction_force(v, x[:, 4], s, contact.sigma0, contact.sigma1, contact.sigma2)


def tangential_force_at(contact: Contact, x: NDArray[np.float64], base: float, dbase: float, f_lim: float) -> float:
    """:func:`tangential_force` of one sample (the scalar twin), N.

    Parameters
    ----------
    contact : Contact
        The contact's parameters.
    x : ndarray, shape (5,)
        The states x1..x5 of the sample.
    base, dbase : float
        Base position (m) and velocity (m/s).
    f_lim : float
        Normal force times ``mu_scale``, N.
    """
    c = contact
    if not c.rigid_pad:
        return float(c.k * (x[0] - base) + c.beta * (x[1] - dbase))
    v = dbase - float(x[3])
    if not f_lim > CONTACT_FORCE_MIN:
        return 0.0
    s = f_lim * (c.mu_d + (c.mu_s - c.mu_d) * math.exp(-((v / c.nu0) ** 2)))
    z = float(x[4])
    return -(c.sigma0 * z + c.sigma1 * (v - c.sigma0 * abs(v) * z / s) + c.sigma2 * v)
