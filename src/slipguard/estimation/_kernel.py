"""The compiled per-sample step of the Kalman-filter slip detector.

One step of two Kalman filters on the same stick model (a fast-load and a
slow-load one, docs/detection.md section 3), their CUSUMs and the alarm latch.
The streaming detector calls :func:`step` once per sample; the batch detector
calls :func:`run`, which loops over the same :func:`step`, so both give the
same numbers.

Packed arrays (built by :mod:`slipguard.estimation.detector`):

- ``mats[f, k]`` (filters, dt table, n, 2n + 2): ``F | Q | B`` of filter ``f``
  for sample interval number ``k`` (0: the nominal interval);
- ``cst[f]`` (n, 2n + 6): ``P_ss | P_post | C | K | [D0, D1, S, R, -] | E0 | E1 | V0``
  where ``P_ss`` is the steady prior covariance, ``P_post`` the steady
  posterior one, ``E`` maps ``(ft, xb)`` to the stuck equilibrium state and
  ``V0`` is the start-up variance added to the velocities and the load rate;
- ``par``: kappa, h_fast, h_slow, mu_hat (0: none), near, release, slide
  (load variance added per sample while alarmed, N^2), tv tolerance, off
  fraction, initial-load variance (N^2), unused,
  load index;
- ``st[f]`` (n, n + 1): ``P | x``;
- ``sc``: xb_prev, started, g+ and g- of both filters, alarm, tv flags,
  last statistic.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["step", "run", "N_SC", "N_PAR"]

N_SC = 11
N_PAR = 12


@numba.njit(cache=True)
def _start(cst, par, st, f, ft, xb):  # type: ignore[no-untyped-def]
    n = st.shape[1]
    li = int(par[11])
    for i in range(n):
        st[f, i, n] = cst[f, i, 2 * n + 3] * ft + cst[f, i, 2 * n + 4] * xb
        for j in range(n):
            st[f, i, j] = cst[f, i, j]
    # the load (with the stuck state it implies) is unknown at start, and so
    # are the velocities and the load's rate: widen their variances
    for i in range(n):
        for j in range(n):
            st[f, i, j] += cst[f, i, 2 * n + 3] * cst[f, j, 2 * n + 3] * par[9]
        st[f, i, i] += cst[f, i, 2 * n + 5]


@numba.njit(cache=True)
def _filter(mats, cst, par, st, sc, f, k, ft, xb, vb, alarmed):  # type: ignore[no-untyped-def]
    """Predict and update filter f; returns (innovation, its variance)."""
    n = st.shape[1]
    tv_i = 7 + f
    if sc[tv_i] == 0.0 and (k != 0 or math.isnan(ft) or alarmed):
        sc[tv_i] = 1.0
        for i in range(n):
            for j in range(n):
                st[f, i, j] = cst[f, i, n + j]
    tv = sc[tv_i] != 0.0
    x = np.empty(n)
    for i in range(n):
        acc = mats[f, k, i, 2 * n] * sc[0] + mats[f, k, i, 2 * n + 1] * vb
        for j in range(n):
            acc += mats[f, k, i, j] * st[f, j, n]
        x[i] = acc
    C = cst[f, :, 2 * n]
    D0 = cst[f, 0, 2 * n + 2]
    D1 = cst[f, 1, 2 * n + 2]
    R = cst[f, 3, 2 * n + 2]
    yhat = D0 * xb + D1 * vb
    for i in range(n):
        yhat += C[i] * x[i]
    if tv:
        P = np.empty((n, n))
        FP = mats[f, k, :, :n] @ st[f, :, :n]
        Pn = FP @ mats[f, k, :, :n].T + mats[f, k, :, n : 2 * n]
        for i in range(n):
            for j in range(n):
                P[i, j] = 0.5 * (Pn[i, j] + Pn[j, i])
        if alarmed:
            li = int(par[11])
            P[li, li] += par[6]
        PC = P @ C
        S = C @ PC + R
    else:
        S = cst[f, 2, 2 * n + 2]
    e = ft - yhat
    if math.isnan(ft):
        for i in range(n):
            st[f, i, n] = x[i]
            if tv:
                for j in range(n):
                    st[f, i, j] = P[i, j]
        return e, S
    if tv:
        K = PC / S
        IKC = np.eye(n) - np.outer(K, C)
        Pu = IKC @ P @ IKC.T + R * np.outer(K, K)
        err = 0.0
        ref = 0.0
        for i in range(n):
            st[f, i, n] = x[i] + K[i] * e
            for j in range(n):
                v = 0.5 * (Pu[i, j] + Pu[j, i])
                st[f, i, j] = v
                err = max(err, abs(v - cst[f, i, n + j]))
                ref = max(ref, abs(cst[f, i, n + j]))
        if k == 0 and not alarmed and err <= par[7] * ref:
            sc[tv_i] = 0.0
    else:
        for i in range(n):
            st[f, i, n] = x[i] + cst[f, i, 2 * n + 1] * e
    return e, S


@numba.njit(cache=True)
def _cusum(sc, i, z, kappa, cap):  # type: ignore[no-untyped-def]
    gp = min(max(0.0, sc[i] + z - kappa), cap)
    gm = min(max(0.0, sc[i + 1] - z - kappa), cap)
    sc[i] = gp
    sc[i + 1] = gm
    return max(gp, gm)


@numba.njit(cache=True)
def step(mats, cst, par, st, sc, ft, fn, xb, k, dt):  # type: ignore[no-untyped-def]
    """One sample: returns (residual N, statistic, alarm).

    ``k`` indexes the interval in ``mats`` and ``dt`` is its length, s.
    """
    lost = math.isnan(ft) or math.isnan(fn) or math.isnan(xb)
    if sc[1] == 0.0:
        if lost:
            return math.nan, 0.0, False
        _start(cst, par, st, 0, ft, xb)
        _start(cst, par, st, 1, ft, xb)
        sc[0] = xb
        sc[1] = 1.0
        sc[7] = 1.0
        sc[8] = 1.0
        return 0.0, 0.0, False
    if lost:
        ft = math.nan
        xb_use = sc[0]
    else:
        xb_use = xb
    vb = (xb_use - sc[0]) / dt
    alarmed = sc[6] != 0.0
    e0, s0 = _filter(mats, cst, par, st, sc, 0, k, ft, xb_use, vb, alarmed)
    e1, s1 = _filter(mats, cst, par, st, sc, 1, k, ft, xb_use, vb, alarmed)
    sc[0] = xb_use
    if lost:
        return math.nan, sc[10], alarmed
    kappa = par[0]
    hf = par[1]
    hs = par[2]
    gf = _cusum(sc, 2, e0 / math.sqrt(s0), kappa, 2.0 * hf)
    gs = _cusum(sc, 4, e1 / math.sqrt(s1), kappa, 2.0 * hs)
    mu = par[3]
    armed = False
    u = 0.0
    if mu > 0.0:
        u = abs(ft) / (mu * max(fn, 1e-12))
        armed = u >= par[4]
    stat = gf / hf
    if armed:
        stat = max(stat, gs / hs)
    if not alarmed:
        alarmed = stat >= 1.0
    else:
        keep = gf >= par[8] * hf
        if mu > 0.0 and u >= par[5]:
            keep = True
        alarmed = keep
    sc[6] = 1.0 if alarmed else 0.0
    sc[10] = stat
    return e1, stat, alarmed


@numba.njit(cache=True)
def run(mats, cst, par, st, sc, ft, fn, xb, kidx, dts, residual, statistic, alarm):  # type: ignore[no-untyped-def]
    """:func:`step` over whole arrays; writes the three outputs in place."""
    for i in range(ft.shape[0]):
        r, s, a = step(mats, cst, par, st, sc, ft[i], fn[i], xb[i], kidx[i], dts[kidx[i]])
        residual[i] = r
        statistic[i] = s
        alarm[i] = a
