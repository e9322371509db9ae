"""Compiled evaluation of a sampled stick model for any interval, from a table.

:class:`slipguard.estimation.stick_model.SampledTable` builds the arrays; the
functions here combine them (see its docstring for the method and the error
bound).  An entry ``E`` (m, m + 2 + c m) packs ``F | B | Q_0 | .. | Q_c-1``:
the transition, the input matrix for ``(xb, vb)`` and one process-noise
covariance per noise channel (unit spectral density).  Two entries over
``ta`` and ``tb`` compose exactly into the entry over ``ta + tb``::

    F = Fb Fa,   B = Fb Ba + Bb [[1, ta], [0, 1]],   Q = Fb Qa Fb' + Qb.

The time-invariant model's entries commute, so the order is free.

Intervals near the nominal one (the jitter band of ``SampledTable``) skip the
composition: :func:`band_into` evaluates a Taylor polynomial in ``dt - t_j``
about the centre ``t_j`` of the band's segment that holds ``dt``, one Horner
pass over both filters' packed matrices (or, for the band gain's step, over
``F'``, ``B`` and the band gains only).
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
from numba import types as nt

from slipguard._jit import njit
from slipguard.estimation._layout import (
    COL_BAND_ON,
    COL_BAND_S,
    COL_BAND_TOL,
    MAT_B0,
    MAT_BAND_K,
    MAT_BAND_S,
    MAT_FT,
    MAT_Q,
    MAT_SLIDE,
)

__all__ = ["compose", "sampled", "sampled_into", "fill", "band_into", "gain_states", "build"]

if TYPE_CHECKING:  # the annotations, for mypy (numba compiles to the signatures of the decorators)
    from numpy.typing import NDArray

    _A = NDArray[np.float64]

# one explicit signature per function, as in the detector's kernel: each compiles once
_F8 = nt.float64
_M = nt.float64[:, ::1]
_T = nt.float64[:, :, ::1]
_T4 = nt.float64[:, :, :, ::1]


@njit((_M, _F8, _M, _M, _M), cache=True)
def compose(Ea: _A, ta: float, Eb: _A, E: _A, tmp: _A) -> None:
    """Write into ``E`` the entry over ``ta + tb`` from ``Ea`` (over ``ta``) and ``Eb`` (over ``tb``).

    ``E`` must not alias the inputs; ``tmp`` is an (m, m) work array.
    """
    m = Ea.shape[0]
    w = Ea.shape[1]
    nc = (w - m - 2) // m
    # F | B: Eb's F times Ea's F | B (loops ordered so the innermost ones are independent)
    for i in range(m):
        for j in range(m + 2):
            E[i, j] = 0.0
        for k in range(m):
            f = Eb[i, k]
            for j in range(m + 2):
                E[i, j] += f * Ea[k, j]
        E[i, m] += Eb[i, m]
        E[i, m + 1] += ta * Eb[i, m] + Eb[i, m + 1]
    for c in range(nc):
        o = m + 2 + c * m
        # tmp = Fb Qa, then Q = tmp Fb' + Qb
        for i in range(m):
            for j in range(m):
                tmp[i, j] = 0.0
            for k in range(m):
                f = Eb[i, k]
                for j in range(m):
                    tmp[i, j] += f * Ea[k, o + j]
        # Q is symmetric (Qb exactly so): one triangle, mirrored
        for i in range(m):
            for j in range(i + 1):
                v = Eb[i, o + j]
                for k in range(m):
                    v += tmp[i, k] * Eb[j, k]
                E[i, o + j] = v
                E[j, o + i] = v


@njit((_F8, _F8, _T, _T, _T, _T, _M, _M, _M), cache=True)
def sampled_into(dt: float, h: float, poly: _A, fine: _A, coarse: _A, powers: _A, E: _A, E2: _A, tmp: _A) -> None:
    """The entry over ``dt`` (s) into ``E`` (``E2``, ``tmp``: work arrays).

    ``dt = q T + j1 H + j2 h + eps`` with ``h`` the fine table's step,
    ``H = J2 h`` the coarse table's, ``T = J1 H`` its span and
    ``0 <= eps < h`` (to rounding): the entry over ``eps`` is the Taylor
    polynomial ``poly``, the others are read from the tables, and bit ``i``
    of ``q`` adds the entry over ``2^i T``.
    """
    J2 = fine.shape[0]
    J1 = coarse.shape[0] - 1
    H = J2 * h
    T = J1 * H
    q = int(np.floor(dt / T))
    if q < 0:
        q = 0
    r = dt - q * T
    j1 = min(max(int(np.floor(r / H)), 0), J1)
    r -= j1 * H
    j2 = min(max(int(np.floor(r / h)), 0), J2 - 1)
    eps = r - j2 * h
    p = poly.shape[0] - 1
    m, w = poly.shape[1], poly.shape[2]
    for i in range(m):  # Horner in eps, every entry at once
        for j in range(w):
            E2[i, j] = poly[p, i, j]
    for k in range(p - 1, -1, -1):
        for i in range(m):
            for j in range(w):
                E2[i, j] = E2[i, j] * eps + poly[k, i, j]
    compose(E2, eps, fine[j2], E, tmp)
    done = eps + j2 * h
    in2 = False  # the result is in E
    if j1 != 0:  # beyond the fine table's span: a coarse step
        compose(E, done, coarse[j1], E2, tmp)
        in2 = True
    done += j1 * H
    i = 0
    while q > 0:
        if q & 1:
            if in2:
                compose(E2, done, powers[i], E, tmp)
            else:
                compose(E, done, powers[i], E2, tmp)
            in2 = not in2
            done += T * 2.0**i
        q >>= 1
        i += 1
    if in2:  # a loop: a slice assignment compiles its shape-mismatch message (seconds)
        for i in range(E.shape[0]):
            for j in range(E.shape[1]):
                E[i, j] = E2[i, j]


@njit((_F8, _F8, _T, _T, _T, _T), cache=True)
def sampled(dt: float, h: float, poly: _A, fine: _A, coarse: _A, powers: _A) -> _A:
    """The packed entry ``F | B | Q_0 | ..`` over ``dt`` (s) (see :func:`sampled_into`)."""
    m, w = poly.shape[1], poly.shape[2]
    E = np.empty((m, w))
    sampled_into(dt, h, poly, fine, coarse, powers, E, np.empty((m, w)), np.empty((m, m)))
    return E


@njit((nt.float64[:, :, :, ::1], nt.int64, nt.float64[::1], _M, _F8, _T, _T, _T, _T), cache=True)
def fill(mats: _A, k0: int, dts: _A, weights: _A, h: float, poly: _A, fine: _A, coarse: _A, powers: _A) -> None:
    """Write the packed ``F' | Q | B | slide Q`` of both filters for ``dts`` into ``mats[:, k0:]``.

    ``weights[f, c]`` is filter f's spectral density on noise channel c
    (``f = 2``: the extra noise while alarmed), N^2/s; the layout is the
    detector kernel's (``mats[f, k]``, the rows ``MAT_`` of :mod:`~slipguard.estimation._layout`, the model's m
    states first).
    """
    m, w = poly.shape[1], poly.shape[2]
    nc = (w - m - 2) // m
    E = np.empty((m, w))
    E2 = np.empty((m, w))
    tmp = np.empty((m, m))
    for a in range(dts.shape[0]):
        sampled_into(dts[a], h, poly, fine, coarse, powers, E, E2, tmp)
        k = k0 + a
        for f in range(2):
            o = mats[f, k]
            for i in range(m):
                o[MAT_B0, i] = E[i, m]
                o[MAT_B0 + 1, i] = E[i, m + 1]
                for j in range(m):
                    o[MAT_FT + j, i] = E[i, j]
                    v = 0.0
                    s = 0.0
                    for c in range(nc):
                        q = E[i, m + 2 + c * m + j]
                        v += weights[f, c] * q
                        s += weights[2, c] * q
                    o[MAT_Q + i, j] = v
                    o[MAT_SLIDE + i, j] = s
            o[MAT_BAND_S, COL_BAND_ON] = 0.0  # outside the jitter band: no band gain (the time-varying filter)


@njit(nt.int64(nt.int64), cache=True)
def gain_states(L: int) -> int:
    """The model's state count m of a band gain table with ``L`` entries per coefficient (see :func:`band_into`)."""
    m = 1
    while m * m + 2 * m + 2 * (m + 3) < L:
        m += 1
    return m


@njit((_T4, nt.int64, _F8, _F8, _F8, _T, _F8, _T, nt.float64[::1], nt.boolean), cache=True)
def band_into(
    mats: _A, k: int, dt: float, lo: float, seg: float, kband: _A, fseg: float, fband: _A, v: _A, full: bool
) -> bool:
    """Write both filters' packed matrices for ``dt`` (s) into ``mats[:, k]`` from the jitter band, if it holds ``dt``.

    ``fband[j, :, e]`` (segments of ``fseg`` s from ``lo``) holds the
    coefficients (in ``dt - t_j``, order 0 first, ``t_j`` the segment's
    centre) of entry ``e``, in the kernel's terms: ``F'`` (m x m, row by
    row), the two rows of ``B``, then per filter its band gain ``K(dt)``
    (m), the inflated innovation variance, the flag that the band gain
    holds and its hand-over tolerance (the rows ``MAT_BAND_K``,
    ``MAT_BAND_S``; docs/detection.md, section 1.3).  ``kband[j, :, e]``
    (segments of ``seg`` s) holds the Taylor coefficients of the same
    ``F'`` and ``B``, then the upper triangles (row by row) of the fast
    filter's, the slow filter's and the alarmed ``Q``, of which only the
    ``Q`` are read here.  The padding states are left as they are (zero).
    ``v`` is a work array of at least ``max(kband.shape[2],
    fband.shape[2])`` entries.  With ``full`` False the ``Q`` rows are not
    written (they keep what they held): what the band gain's step reads.
    Returns False (and writes nothing) when ``dt`` is outside the band.
    """
    G = fband.shape[0]
    if G == 0 or not dt >= lo:
        return False
    j = int((dt - lo) / fseg)
    if j >= G:
        return False
    d = dt - (lo + (j + 0.5) * fseg)
    c = fband[j]
    p = c.shape[0] - 1
    L = c.shape[1]
    m = gain_states(L)
    for e in range(L):  # Horner in d over every entry at once (independent entries: the inner loop pipelines)
        v[e] = c[p, e]
    for q in range(p - 1, -1, -1):
        for e in range(L):
            v[e] = v[e] * d + c[q, e]
    e = 0
    for a in range(m):  # F' and B: the same for both filters
        for b in range(m):
            mats[0, k, MAT_FT + a, b] = v[e]
            mats[1, k, MAT_FT + a, b] = v[e]
            e += 1
    for r in range(2):
        for b in range(m):
            mats[0, k, MAT_B0 + r, b] = v[e]
            mats[1, k, MAT_B0 + r, b] = v[e]
            e += 1
    for f in range(2):  # each filter's band gain, variance, flag and tolerance
        for b in range(m):
            mats[f, k, MAT_BAND_K, b] = v[e]
            e += 1
        mats[f, k, MAT_BAND_S, COL_BAND_S] = v[e]
        mats[f, k, MAT_BAND_S, COL_BAND_ON] = v[e + 1]
        mats[f, k, MAT_BAND_S, COL_BAND_TOL] = v[e + 2]
        e += 3
    if not full:
        return True
    j = min(max(int((dt - lo) / seg), 0), kband.shape[0] - 1)
    d = dt - (lo + (j + 0.5) * seg)
    c = kband[j]
    p = c.shape[0] - 1
    o = m * m + 2 * m  # the Q triangles' first entry
    L = c.shape[1]
    for e in range(o, L):
        v[e] = c[p, e]
    for q in range(p - 1, -1, -1):
        for e in range(o, L):
            v[e] = v[e] * d + c[q, e]
    e = o
    for f in range(2):  # each filter's Q
        for a in range(m):
            for b in range(a, m):
                mats[f, k, MAT_Q + a, b] = v[e]
                mats[f, k, MAT_Q + b, a] = v[e]
                e += 1
    for a in range(m):  # the extra noise while alarmed, the same for both
        for b in range(a, m):
            x = v[e]
            mats[0, k, MAT_SLIDE + a, b] = x
            mats[0, k, MAT_SLIDE + b, a] = x
            mats[1, k, MAT_SLIDE + a, b] = x
            mats[1, k, MAT_SLIDE + b, a] = x
            e += 1
    return True


@njit((_M, _F8, _T, _T, _T), cache=True)
def build(step: _A, h: float, fine: _A, coarse: _A, powers: _A) -> None:
    """Fill the tables from the exact entry ``step`` over ``h`` (s): multiples, then doublings.

    ``fine[j]`` is the entry over ``j h`` (``fine[0]`` the identity, set by
    the caller), ``coarse[j]`` over ``j J2 h`` and ``powers[i]`` over
    ``2^i J1 J2 h``.
    """
    J2 = fine.shape[0]
    J1 = coarse.shape[0] - 1
    m = fine.shape[1]
    tmp = np.empty((m, m))
    for j in range(1, J2):
        compose(fine[j - 1], (j - 1) * h, step, fine[j], tmp)
    big = np.empty_like(step)
    compose(fine[J2 - 1], (J2 - 1) * h, step, big, tmp)
    H = J2 * h
    for j in range(1, J1 + 1):
        compose(coarse[j - 1], (j - 1) * H, big, coarse[j], tmp)
    powers[0] = coarse[J1]
    T = J1 * H
    for i in range(1, powers.shape[0]):
        compose(powers[i - 1], T * 2.0 ** (i - 1), powers[i - 1], powers[i], tmp)
