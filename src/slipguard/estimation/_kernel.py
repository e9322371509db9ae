"""The compiled per-sample step of the Kalman-filter slip detector.

One step of two Kalman filters on the same stick model (a fast-load and a
slow-load one, docs/detection.md section 3), their CUSUMs and the alarm latch.
The streaming detector calls :func:`step` once per sample; the batch detector
calls :func:`run`, which loops over the same :func:`step`, so both give the
same numbers.

Packed arrays (built by :mod:`slipguard.estimation.detector`), laid out so
that the steady-state path reads contiguous rows:

- ``mats[f, k]`` (filters, dt table, 3n + 2, n): rows ``0..n-1`` are ``F``
  transposed (``mats[f, k, j, i] = F[i, j]``), rows ``n..2n-1`` are ``Q``,
  rows ``2n`` and ``2n+1`` are the columns of ``B`` (base position and
  velocity), rows ``2n+2..3n+1`` the extra process noise while alarmed, of
  filter ``f`` for sample interval number ``k`` (0: nominal);
- ``cst[f]`` (2n + 6, n): rows ``P_ss`` (n rows, steady prior covariance),
  ``P_post`` (n rows, steady posterior covariance), ``C``, ``K``,
  ``[D0, D1, S, R]``, ``E0``, ``E1`` (the stuck equilibrium is
  ``E0 ft + E1 xb``), ``V0`` (start-up variance of the velocities and the
  load rate), then the steady-state recursion (``ROW_PHI`` on);
  and, in ``cst[1]`` only, the predictive cone's coefficients, horizon h
  in column h (``ROW_PX``: n rows, one per state, ``ROW_PB``: 4 rows, one
  per base sample ``xb[i], .., xb[i-3]``); then ``W`` (``ROW_W``, n rows:
  the observability Gramian of the steady recursion, for the hand-back
  test), ``U`` (``ROW_U``: the start-up direction of an unknown velocity at
  a fixed ft) and ``V`` (``ROW_V``: 1 on the velocity states);
- ``par``: kappa, h_fast, h_slow, mu_hat (0: none), near, release, slide
  (unused here: its noise is in ``mats``), tv tolerance, off
  fraction, initial-load variance (N^2), unused, load index, 1 / h_fast,
  1 / h_slow, 1 / sqrt(S) of both filters at steady state (1/N), the
  acceleration gate's ``M / dt^2`` (kg/s^2; 0: the predictive cone is off),
  ``gate * mu_hat``, ``max_gap`` (s), ``outlier_z``, ``outlier_mu``,
  ``outlier_z * noise`` (N), the settling time after a start (s) and the
  statistic at which the alarm rises while settling;
- ``st[f]`` (``ST_ROWS`` = 2n + 4, n): rows ``P`` (n rows), ``x``, predicted
  ``x``, then work rows of the time-varying update (``F P``: n rows, ``P C``,
  ``K``), so that the kernel allocates nothing per sample;
- ``sc``: xb_prev, started, g+ and g- of both filters, alarm (the latch of
  the two CUSUM terms), tv flags, last statistic, the two base samples
  before xb_prev, how many consecutive regular base samples ``sc[0], sc[11],
  sc[12]`` hold (0-3), what became of the last sample (0 used, 1 lost, 2
  outlier, 3 start), the time since the last used sample (s), a flag set
  between a start and its first interval, the counts of lost samples,
  outliers and starts, and the time since the last start (s, counted up to
  the settling time).

The predictive cone (docs/detection.md, section 5.1) is the third alarm
term: it does not latch and does not touch the filters; the alarm returned
is the latch OR it.
"""

from __future__ import annotations

import math

import numpy as np
from numba import types as nt

from slipguard._jit import njit

__all__ = ["step", "run", "ST_ROWS", "N_SC", "N_PAR", "NMAX", "N_CST", "NPRED", "ROW_PHI", "ROW_G0", "ROW_G1", "ROW_GX",
           "ROW_H", "ROW_HB", "ROW_PX", "ROW_PB", "ROW_W", "ROW_U", "ROW_V"]  # fmt: skip

from slipguard.estimation._layout import (
    N_CST,
    N_PAR,
    N_SC,
    NMAX,
    NPRED,
    ROW_G0,
    ROW_G1,
    ROW_GX,
    ROW_H,
    ROW_HB,
    ROW_PB,
    ROW_PHI,
    ROW_PX,
    ROW_U,
    ROW_V,
    ROW_W,
)
from slipguard.estimation._logic import alarm as _alarm
from slipguard.estimation._logic import cusum as _cusum
from slipguard.estimation._sampling import band_into, fill
from slipguard.estimation._unrolled import _gate, _predict, _predictive, _steady1, _steady_loop

#: rows of ``st[f]``: P, x, predicted x, and the work rows of :func:`_tv_update`
ST_ROWS = 2 * NMAX + 4

# One explicit signature per function: each compiles once (at import, or loads
# from the cache), whether the streaming detector or the batch loop calls it.
_F8 = nt.float64
_I8 = nt.int64
_V = nt.float64[::1]
_VA = nt.float64[:]
_A3 = nt.float64[:, :, ::1]
_A4 = nt.float64[:, :, :, ::1]
# read only here (a writable array converts to these; logs read from files may be read only)
_RV = nt.Array(nt.float64, 1, "C", readonly=True)
_R3 = nt.Array(nt.float64, 3, "C", readonly=True)
_R4 = nt.Array(nt.float64, 4, "C", readonly=True)
_RVA = nt.Array(nt.float64, 1, "A", readonly=True)
_M = nt.float64[:, ::1]


@njit((_R3, _RV, _A3, _I8, _F8, _F8), cache=True)
def _start(cst, par, st, f, ft, xb):  # type: ignore[no-untyped-def]  # numba kernel: typed by its signature
    n = st.shape[2]
    for i in range(n):
        st[f, n, i] = cst[f, 2 * n + 3, i] * ft + cst[f, 2 * n + 4, i] * xb
    # the load (with the stuck state it implies) is unknown at start, and so
    # are the velocities and the load's rate: widen their variances
    for i in range(n):
        for j in range(n):
            st[f, i, j] = cst[f, i, j] + cst[f, 2 * n + 3, i] * cst[f, 2 * n + 3, j] * par[9]
        st[f, i, i] += cst[f, 2 * n + 5, i]


@njit((_R3, _RV, _A3, _V, _F8, _F8), cache=True)
def _restart(cst, par, st, sc, ft, xb):  # type: ignore[no-untyped-def]  # numba kernel: typed by its signature
    """Start both filters from this sample, as at the first one (docs/detection.md, section 2.1)."""
    _start(cst, par, st, 0, ft, xb)
    _start(cst, par, st, 1, ft, xb)
    sc[0] = xb
    sc[1] = 1.0
    for i in range(2, 7):  # both CUSUMs and the latch
        sc[i] = 0.0
    sc[7] = 1.0
    sc[8] = 1.0
    sc[10] = 0.0
    sc[13] = 1.0
    sc[14] = 3.0
    sc[15] = 0.0
    sc[16] = 1.0
    sc[19] += 1.0
    sc[20] = 0.0


@njit((_R3, _A3, _F8), cache=True)
def _moving_start(cst, st, vb):  # type: ignore[no-untyped-def]  # numba kernel: typed by its signature
    """At the first interval after a start: the contact may already move with the base.

    The start state is at rest; a stuck free object on a base moving at
    ``vb`` (m/s) moves with it (``ROW_V``: the state's change per m/s; the
    force is unchanged, the damper sees no relative velocity), and an
    unknown share of that motion, of standard deviation ``|vb|``, is added
    along ``ROW_U``, the direction that keeps ``ft``.
    """
    n = st.shape[2]
    for f in range(2):
        for i in range(n):
            st[f, n, i] += vb * cst[f, ROW_V, i]
            for j in range(n):
                st[f, i, j] += vb * vb * cst[f, ROW_U, i] * cst[f, ROW_U, j]


@njit((_R4, _R3, _A3, _V, _I8, _I8, nt.boolean), cache=True)
def _innovation_variance(mats, cst, st, sc, f, k, alarmed):  # type: ignore[no-untyped-def]  # numba kernel: typed by its signature
    """Filter f's predicted innovation variance for this sample, N^2, without touching its state."""
    n = st.shape[2]
    if sc[7 + f] == 0.0 and k == 0 and not alarmed:
        return cst[f, 2 * n + 2, 2]
    m = mats[f, k]  # m[j, i] = F[i, j]
    C = cst[f, 2 * n]
    steady = sc[7 + f] == 0.0  # on the steady path the posterior covariance is the steady one
    # F' C, then C F P F' C + C Q C (+ the alarmed noise) + R
    g = st[f, n + 2]  # a work row
    for q in range(n):
        acc = 0.0
        for i in range(n):
            acc += m[q, i] * C[i]
        g[q] = acc
    S = cst[f, 2 * n + 2, 3]
    for i in range(n):
        for j in range(n):
            p = cst[f, n + i, j] if steady else st[f, i, j]
            S += g[i] * p * g[j] + C[i] * (m[n + i, j] + (m[2 * n + 2 + i, j] if alarmed else 0.0)) * C[j]
    return S


@njit((_R4, _R3, _RV, _A3, _I8, _I8, _F8, nt.boolean, _F8, _F8), cache=True)
def _tv_update(mats, cst, par, st, f, k, ft, alarmed, e, dt):  # type: ignore[no-untyped-def]  # numba kernel: typed by its signature
    """Time-varying covariance: predict, then a Joseph-form update when ft is finite.

    Returns the innovation variance S (negative when the filter may hand
    back to the steady-state gain: the hand-back test of
    docs/detection.md, section 2).  Allocates nothing: ``F P`` goes to the
    work rows ``st[f, WORK..WORK+n-1]``, ``P C`` and ``K`` to the rows after
    them.  Every loop runs over the padded ``NMAX`` states (a constant the
    compiler unrolls); each symmetric result (the prior, the update) is
    formed once per pair ``i <= j`` and mirrored.
    """
    n = NMAX
    m = mats[f, k]  # m[j, i] = F[i, j]
    P = st[f]
    C = cst[f, 2 * n]
    R = cst[f, 2 * n + 2, 3]
    W = n + 2  # FP: rows W..W+n-1; P C: row W+n; K: row W+n+1
    PC = P[W + n]
    K = P[W + n + 1]
    # FP = F P, FP[i, j] = sum_q F[i, q] P[q, j] (one accumulator per entry: the sums run in parallel)
    for i in range(n):
        for j in range(n):
            acc = 0.0
            for q in range(n):
                acc += m[q, i] * P[q, j]
            P[W + i, j] = acc
    # P = FP F' + Q (+ the extra noise while alarmed), one triangle, mirrored: P stays symmetric to the bit
    for i in range(n):
        for j in range(i, n):
            acc = m[n + i, j]
            if alarmed:
                acc += m[2 * n + 2 + i, j]
            for q in range(n):
                acc += P[W + i, q] * m[q, j]
            P[i, j] = acc
            P[j, i] = acc
    S = R
    for i in range(n):
        acc = 0.0
        for j in range(n):
            acc += P[i, j] * C[j]
        PC[i] = acc
        S += C[i] * acc
    if math.isnan(ft):
        for i in range(n):
            st[f, n, i] = st[f, n + 1, i]
        return S
    # Joseph form Pu = (I - K C) P (I - K C)' + R K K', with P symmetric:
    # Pu_ij = P_ij - K_i PC_j - K_j PC_i + (C P C' + R) K_i K_j, and S = C P C' + R
    for i in range(n):
        K[i] = PC[i] / S
    for i in range(n):
        st[f, n, i] = st[f, n + 1, i] + K[i] * e
    for i in range(n):
        ki = K[i]
        pi = PC[i]
        for j in range(i, n):
            v = P[i, j] - ki * PC[j] - K[j] * pi + S * ki * K[j]
            P[i, j] = v
            P[j, i] = v
    if k != 0 or alarmed:
        return S
    # hand back once the steady gain would change the later residuals by less
    # than tv_tol of one innovation (root of the sum of squares, through the
    # steady recursion's observability Gramian W) and S by less than tv_tol
    Sss = cst[f, 2 * n + 2, 2]
    tol = par[7]
    if abs(S - Sss) > tol * Sss:
        return S
    w = 0.0
    for i in range(n):
        di = K[i] - cst[f, 2 * n + 1, i]
        for j in range(n):
            w += di * cst[f, ROW_W + i, j] * (K[j] - cst[f, 2 * n + 1, j])
    if S * w <= tol * tol * Sss:
        return -S
    return S


@njit((_R4, _R3, _RV, _A3, _V, _I8, _I8, _F8, _F8, _F8, nt.boolean, _F8), cache=True)
def _filter(mats, cst, par, st, sc, f, k, ft, xb, vb, alarmed, dt):  # type: ignore[no-untyped-def]  # numba kernel: typed by its signature
    """Predict and update filter f; returns (innovation N, its variance N^2)."""
    n = st.shape[2]
    tv_i = 7 + f
    if sc[tv_i] == 0.0 and (k != 0 or math.isnan(ft) or alarmed):
        sc[tv_i] = 1.0
        for i in range(n):
            for j in range(n):
                st[f, i, j] = cst[f, n + i, j]
    if sc[tv_i] == 0.0:
        return _steady1(cst, st, f, ft, sc[0], xb, vb), cst[f, 2 * n + 2, 2]
    e = ft - _predict(mats[f, k], cst[f], st[f, n], st[f, n + 1], sc[0], xb, vb)
    S = _tv_update(mats, cst, par, st, f, k, ft, alarmed, e, dt)
    if S < 0.0 and sc[20] < par[22]:
        S = -S  # settling after a start (step): stay on the time-varying path
    if S < 0.0:
        S = -S
        sc[tv_i] = 0.0
    return e, S


@njit((_R4, _R3, _RV, _A3, _V, _I8, _F8, _F8, nt.boolean, _F8), cache=True)
def _lost(mats, cst, par, st, sc, k, xb, dt, alarmed, status):  # type: ignore[no-untyped-def]  # numba kernel: typed by its signature
    """A sample without a usable force: both filters predict and do not update.

    After ``max_gap`` (``par[18]``, s) without data the filters stop; the
    next usable sample starts them again.
    """
    sc[14] = status
    sc[15] += dt
    if status == 2.0:
        sc[18] += 1.0
    else:
        sc[17] += 1.0
    sc[13] = 0.0  # the base history restarts after a lost sample
    if sc[15] > par[18]:
        sc[1] = 0.0
        sc[0] = xb
        return math.nan, 0.0, False
    vb = (xb - sc[0]) / dt
    _filter(mats, cst, par, st, sc, 0, k, math.nan, xb, vb, alarmed, dt)
    _filter(mats, cst, par, st, sc, 1, k, math.nan, xb, vb, alarmed, dt)
    sc[0] = xb
    return math.nan, sc[10], alarmed


@njit((_R4, _R3, _RV, _A3, _V, _F8, _F8, _F8, _I8, _F8), cache=True)
def step(mats, cst, par, st, sc, ft, fn, xb, k, dt):  # type: ignore[no-untyped-def]  # numba kernel: typed by its signature
    """One sample: returns (residual N, statistic, alarm).

    ``k`` indexes the interval in ``mats`` and ``dt`` is its length, s.
    ``sc[14]`` tells what became of the sample: 0 used, 1 lost (a non-finite
    value), 2 an outlier (treated as lost), 3 the filters (re)started on it.
    """
    usable = math.isfinite(ft) and math.isfinite(fn)
    if not math.isfinite(xb):  # the base is unknown: hold it, the sample is lost
        xb = sc[0]
        usable = False
        sc[13] = 0.0
    if sc[1] != 0.0 and sc[15] + dt > par[18]:
        sc[1] = 0.0  # a gap longer than the filters bridge
    if sc[1] == 0.0:
        # nothing to predict from: a force beyond the outlier bound cannot start the filters
        outlier = usable and fn > 0.0 and abs(ft) > par[20] * fn + par[21]
        if not usable or outlier:
            sc[14] = 2.0 if outlier else 1.0
            if outlier:
                sc[18] += 1.0
            else:
                sc[17] += 1.0
            sc[15] += dt
            sc[0] = xb
            return math.nan, 0.0, False
        _restart(cst, par, st, sc, ft, xb)
        return 0.0, 0.0, False
    alarmed = sc[6] != 0.0
    if not usable:
        return _lost(mats, cst, par, st, sc, k, xb, dt, alarmed, 1.0)
    b1 = sc[0]
    b2 = sc[11]
    vb = (xb - sc[0]) / dt
    if sc[16] != 0.0:
        _moving_start(cst, st, vb)
        sc[16] = 0.0
    n = st.shape[2]
    if fn > 0.0 and abs(ft) > par[20] * fn + par[21]:
        # beyond what the normal force allows: an outlier if the fast filter cannot explain it either
        e = ft - _predict(mats[0, k], cst[0], st[0, n], st[0, n + 1], sc[0], xb, vb)
        if abs(e) > par[19] * math.sqrt(_innovation_variance(mats, cst, st, sc, 0, k, alarmed)):
            return _lost(mats, cst, par, st, sc, k, xb, dt, alarmed, 2.0)
    sc[14] = 0.0
    sc[15] = 0.0
    if k == 0 and not alarmed and sc[7] == 0.0 and sc[8] == 0.0:
        # the two filters' steady steps (one compiled function; the compiler inlines both calls)
        e0 = _steady1(cst, st, 0, ft, sc[0], xb, vb)
        e1 = _steady1(cst, st, 1, ft, sc[0], xb, vb)
        sc[0] = xb
        z0 = e0 * par[14]
        z1 = e1 * par[15]
    else:
        e0, s0 = _filter(mats, cst, par, st, sc, 0, k, ft, xb, vb, alarmed, dt)
        e1, s1 = _filter(mats, cst, par, st, sc, 1, k, ft, xb, vb, alarmed, dt)
        sc[0] = xb
        z0 = e0 / math.sqrt(s0)
        z1 = e1 / math.sqrt(s1)
    kappa = par[0]
    gf = _cusum(sc, 2, z0, kappa, 2.0 * par[1])
    gs = _cusum(sc, 4, z1, kappa, 2.0 * par[2])
    was = alarmed
    stat, alarmed = _alarm(par, ft, fn, gf, gs, alarmed)
    # settling after a start: the initial state is a guess, so the alarm rises only at par[23]
    settling = sc[20] < par[22]
    if settling:
        sc[20] += dt
        if alarmed and not was and stat < par[23]:
            alarmed = False
    sc[6] = 1.0 if alarmed else 0.0
    # the predictive cone: four regularly spaced base samples, the slow filter's posterior
    pred = 0.0
    if par[16] > 0.0 and k == 0 and sc[13] >= 3.0 and _gate(par[16], par[17], fn, xb, b1, b2, sc[12]):
        pred = _predictive(cst, par, ft, fn, xb, b1, b2, sc[12],
                           st[1, n, 0], st[1, n, 1], st[1, n, 2], st[1, n, 3], st[1, n, 4], st[1, n, 5])  # fmt: skip
    if k == 0:
        sc[12] = b2
        sc[11] = b1
        sc[13] = min(sc[13] + 1.0, 3.0)
    else:
        sc[13] = 1.0  # an irregular interval: the history restarts from this sample
    stat = max(stat, pred)
    sc[10] = stat
    return e1, stat, alarmed or pred >= (par[23] if settling else 1.0)


@njit((_A4, _R3, _RV, _A3, _V, _RVA, _RVA, _RVA, nt.Array(nt.int32, 1, "A", readonly=True), _RVA, _F8, _M,
             _F8, _A3, _A3, _A3, _A3, _F8, _F8, _A3, _VA, _VA, nt.boolean[:], nt.int8[:]), cache=True)
def run(mats, cst, par, st, sc, ft, fn, xb, kidx, dtv, dt0, weights, h, poly, fine, coarse, powers, lo, seg, kband,  # type: ignore[no-untyped-def]  # numba kernel: typed by its signature
        residual, statistic, alarm, status):
    """:func:`step` over whole arrays; writes the four outputs in place.

    ``kidx[i]`` is 0 for a sample at the nominal interval ``dt0`` (s) and 1
    for one at its own interval ``dtv[i]`` (s): its sampled model is written
    into ``mats[:, 1]`` from the table (``weights`` to ``kband``: the
    jitter band, :func:`slipguard.estimation._sampling.band_into`, else the
    composition, ``fill``) when it differs
    from the one there; an interval longer than ``max_gap`` needs none (the
    filters start again).  ``status`` (int8, zeroed by the caller) gets
    what became of each sample (``sc[14]`` of :func:`step`; samples of the
    steady path are 0).  Runs of steady-state samples go through the
    generated loop, which computes the same numbers as :func:`step` with its
    coefficients in registers.
    """
    i = 0
    N = ft.shape[0]
    v = np.empty(max(kband.shape[2], 1))
    one = np.empty(1)
    slot = math.nan  # the interval whose model is in mats[:, 1]
    while i < N:
        if sc[1] != 0.0 and sc[6] == 0.0 and sc[7] == 0.0 and sc[8] == 0.0 and sc[15] == 0.0 and kidx[i] == 0:
            j = _steady_loop(cst, par, st, sc, ft, fn, xb, kidx, dt0, i, residual, statistic, alarm)
            if j > i:
                i = j
                continue
        if kidx[i] == 0:
            r, s, a = step(mats, cst, par, st, sc, ft[i], fn[i], xb[i], 0, dt0)
        else:
            dt = dtv[i]
            if dt != slot and dt <= par[18]:
                if not band_into(mats, 1, dt, lo, seg, kband, v):  # outside the band: the composed table
                    one[0] = dt
                    fill(mats, 1, one, weights, h, poly, fine, coarse, powers)
                slot = dt
            r, s, a = step(mats, cst, par, st, sc, ft[i], fn[i], xb[i], 1, dt)
        residual[i] = r
        statistic[i] = s
        alarm[i] = a
        status[i] = np.int8(sc[14])
        i += 1
