"""The compiled per-sample step of the Kalman-filter slip detector.

One step of two Kalman filters on the same stick model (a fast-load and a
slow-load one, docs/detection.md section 3), their CUSUMs and the alarm latch.
The streaming detector calls :func:`step` once per sample; the batch detector
calls :func:`run`, which loops over the same :func:`step`, so both give the
same numbers.

Packed arrays (built by :mod:`slipguard.estimation.detector`), laid out so
that the steady-state path reads contiguous rows:

- ``mats[f, k]`` (filters, dt table, 2n + 2, n): rows ``0..n-1`` are ``F``
  transposed (``mats[f, k, j, i] = F[i, j]``), rows ``n..2n-1`` are ``Q``,
  rows ``2n`` and ``2n+1`` are the columns of ``B`` (base position and
  velocity) of filter ``f`` for sample interval number ``k`` (0: nominal);
- ``cst[f]`` (2n + 6, n): rows ``P_ss`` (n rows, steady prior covariance),
  ``P_post`` (n rows, steady posterior covariance), ``C``, ``K``,
  ``[D0, D1, S, R]``, ``E0``, ``E1`` (the stuck equilibrium is
  ``E0 ft + E1 xb``), ``V0`` (start-up variance of the velocities and the
  load rate), then the steady-state recursion (``ROW_PHI`` on);
- ``par``: kappa, h_fast, h_slow, mu_hat (0: none), near, release, slide
  (load variance added per sample while alarmed, N^2), tv tolerance, off
  fraction, initial-load variance (N^2), unused, load index, 1 / h_fast,
  1 / h_slow, 1 / sqrt(S) of both filters at steady state (1/N);
- ``st[f]`` (n + 2, n): rows ``P`` (n rows), ``x``, predicted ``x``;
- ``sc``: xb_prev, started, g+ and g- of both filters, alarm, tv flags,
  last statistic.
"""

from __future__ import annotations

import math

import numba
import numpy as np

__all__ = ["step", "run", "N_SC", "N_PAR", "NMAX", "N_CST", "ROW_PHI", "ROW_G0", "ROW_G1", "ROW_GX", "ROW_H", "ROW_HB"]

N_SC = 11
N_PAR = 16

#: every model is padded to this many states (the padding states stay 0)
NMAX = 6
#: rows of ``cst[f]`` that hold the steady-state recursion of the posterior
#: state, ``x+ = Phi x + g0 xb_prev + g1 vb + gx xb + K ft`` and the
#: innovation ``e = ft - (h x + hb0 xb_prev + hb1 vb + D0 xb + D1 vb)``
ROW_PHI = 2 * NMAX + 6  # NMAX rows: Phi transposed
ROW_G0, ROW_G1, ROW_GX, ROW_H, ROW_HB = (ROW_PHI + NMAX + i for i in range(5))
N_CST = ROW_HB + 1


def _predict_source(n: int) -> str:
    """Source of an unrolled prediction ``xp = F x + B u`` and ``C xp + D u``."""
    lines = ["def _predict(m, c, x, xp, xb_prev, xb, vb):"]
    lines += [f"    x{j} = x[{j}]" for j in range(n)]
    for i in range(n):
        terms = " + ".join(f"m[{j}, {i}] * x{j}" for j in range(n))
        lines.append(f"    p{i} = m[{2 * n}, {i}] * xb_prev + m[{2 * n + 1}, {i}] * vb + {terms}")
    lines += [f"    xp[{i}] = p{i}" for i in range(n)]
    terms = " + ".join(f"c[{2 * n}, {i}] * p{i}" for i in range(n))
    lines.append(f"    return c[{2 * n + 2}, 0] * xb + c[{2 * n + 2}, 1] * vb + {terms}")
    return "\n".join(lines) + "\n"


def _steady_source(n: int, filters: tuple[str, ...]) -> str:
    """Source of the unrolled steady-state step of the given filters (indices as text)."""
    name = "_steady2" if len(filters) == 2 else "_steady1"
    args = "cst, st, ft, xb_prev, xb, vb" if len(filters) == 2 else "cst, st, f, ft, xb_prev, xb, vb"
    lines = [f"def {name}({args}):"]
    out = []
    for a, f in enumerate(filters):
        lines += [f"    s{a}_{j} = st[{f}, {n}, {j}]" for j in range(n)]
        terms = " + ".join(f"cst[{f}, {ROW_H}, {j}] * s{a}_{j}" for j in range(n))
        lines.append(f"    e{a} = ft - ({terms} + cst[{f}, {ROW_HB}, 0] * xb_prev + cst[{f}, {ROW_HB}, 1] * vb"
                     f" + cst[{f}, {2 * n + 2}, 0] * xb + cst[{f}, {2 * n + 2}, 1] * vb)")
        for i in range(n):
            terms = " + ".join(f"cst[{f}, {ROW_PHI + j}, {i}] * s{a}_{j}" for j in range(n))
            lines.append(f"    st[{f}, {n}, {i}] = {terms} + cst[{f}, {ROW_G0}, {i}] * xb_prev"
                         f" + cst[{f}, {ROW_G1}, {i}] * vb + cst[{f}, {ROW_GX}, {i}] * xb"
                         f" + cst[{f}, {2 * n + 1}, {i}] * ft")
        out.append(f"e{a}")
    lines.append(f"    return {', '.join(out)}")
    return "\n".join(lines) + "\n"


def _loop_source(n: int) -> str:
    """Source of the batch loop over steady-state samples, coefficients held in locals.

    It computes exactly what :func:`step` computes on its steady-state path
    (the same expressions in the same order) and stops after the first sample
    that leaves it (an alarm), or before one that cannot take it (a lost
    sample, an irregular interval).  Returns the index of the next sample.
    """
    L = ["def _steady_loop(cst, par, st, sc, ft, fn, xb, kidx, dt, i0, residual, statistic, alarm):"]
    for a in range(2):
        L += [f"    s{a}_{j} = st[{a}, {n}, {j}]" for j in range(n)]
        L += [f"    H{a}_{j} = cst[{a}, {ROW_H}, {j}]" for j in range(n)]
        L += [f"    HB{a}_{j} = cst[{a}, {ROW_HB}, {j}]" for j in range(2)]
        L += [f"    D{a}_{j} = cst[{a}, {2 * n + 2}, {j}]" for j in range(2)]
        for i in range(n):
            L += [f"    P{a}_{j}_{i} = cst[{a}, {ROW_PHI + j}, {i}]" for j in range(n)]
            L += [f"    G0{a}_{i} = cst[{a}, {ROW_G0}, {i}]", f"    G1{a}_{i} = cst[{a}, {ROW_G1}, {i}]",
                  f"    GX{a}_{i} = cst[{a}, {ROW_GX}, {i}]", f"    K{a}_{i} = cst[{a}, {2 * n + 1}, {i}]"]
    L += ["    kappa = par[0]", "    capf = 2.0 * par[1]", "    caps = 2.0 * par[2]",
          "    iz0 = par[14]", "    iz1 = par[15]",
          "    gp0 = sc[2]", "    gm0 = sc[3]", "    gp1 = sc[4]", "    gm1 = sc[5]", "    xb_prev = sc[0]",
          "    i = i0", "    N = ft.shape[0]", "    stat = sc[10]",
          "    while i < N:",
          "        f_t = ft[i]", "        f_n = fn[i]", "        x_b = xb[i]",
          "        if kidx[i] != 0 or math.isnan(f_t) or math.isnan(f_n) or math.isnan(x_b):",
          "            break",
          "        vb = (x_b - xb_prev) / dt"]
    for a in range(2):
        terms = " + ".join(f"H{a}_{j} * s{a}_{j}" for j in range(n))
        L.append(f"        e{a} = f_t - ({terms} + HB{a}_0 * xb_prev + HB{a}_1 * vb + D{a}_0 * x_b + D{a}_1 * vb)")
        for i in range(n):
            terms = " + ".join(f"P{a}_{j}_{i} * s{a}_{j}" for j in range(n))
            L.append(f"        t{a}_{i} = {terms} + G0{a}_{i} * xb_prev + G1{a}_{i} * vb + GX{a}_{i} * x_b + K{a}_{i} * f_t")
        L += [f"        s{a}_{i} = t{a}_{i}" for i in range(n)]
    L += ["        xb_prev = x_b",
          "        z0 = e0 * iz0", "        z1 = e1 * iz1",
          "        gp0 = min(max(0.0, gp0 + z0 - kappa), capf)", "        gm0 = min(max(0.0, gm0 - z0 - kappa), capf)",
          "        gp1 = min(max(0.0, gp1 + z1 - kappa), caps)", "        gm1 = min(max(0.0, gm1 - z1 - kappa), caps)",
          "        stat, on = _alarm(par, sc, f_t, f_n, max(gp0, gm0), max(gp1, gm1), False)",
          "        residual[i] = e1", "        statistic[i] = stat", "        alarm[i] = on",
          "        i += 1",
          "        if on:", "            sc[6] = 1.0", "            break"]
    for a in range(2):
        L += [f"    st[{a}, {n}, {j}] = s{a}_{j}" for j in range(n)]
    L += ["    sc[2] = gp0", "    sc[3] = gm0", "    sc[4] = gp1", "    sc[5] = gm1", "    sc[0] = xb_prev",
          "    sc[10] = stat", "    return i"]
    return "\n".join(L) + "\n"


_ns: dict[str, object] = {}
exec(_predict_source(NMAX), _ns)  # noqa: S102 - generated from fixed templates
exec(_steady_source(NMAX, ("0", "1")), _ns)  # noqa: S102
exec(_steady_source(NMAX, ("f",)), _ns)  # noqa: S102
_predict = numba.njit(cache=False)(_ns["_predict"])
_steady2 = numba.njit(cache=False, inline="always")(_ns["_steady2"])
_steady1 = numba.njit(cache=False)(_ns["_steady1"])


@numba.njit(cache=True)
def _start(cst, par, st, f, ft, xb):  # type: ignore[no-untyped-def]
    n = st.shape[2]
    for i in range(n):
        st[f, n, i] = cst[f, 2 * n + 3, i] * ft + cst[f, 2 * n + 4, i] * xb
    # the load (with the stuck state it implies) is unknown at start, and so
    # are the velocities and the load's rate: widen their variances
    for i in range(n):
        for j in range(n):
            st[f, i, j] = cst[f, i, j] + cst[f, 2 * n + 3, i] * cst[f, 2 * n + 3, j] * par[9]
        st[f, i, i] += cst[f, 2 * n + 5, i]


@numba.njit(cache=True)
def _tv_update(mats, cst, par, st, f, k, ft, alarmed, e):  # type: ignore[no-untyped-def]
    """Time-varying covariance: predict, then a Joseph-form update when ft is finite.

    Returns the innovation variance S (negative when the covariance has
    converged back to its steady state).
    """
    n = st.shape[2]
    C = cst[f, 2 * n].copy()
    R = cst[f, 2 * n + 2, 3]
    F = mats[f, k, :n].T.copy()
    Pn = F @ st[f, :n].copy() @ F.T + mats[f, k, n : 2 * n]
    P = 0.5 * (Pn + Pn.T)
    if alarmed:
        li = int(par[11])
        P[li, li] += par[6]
    PC = P @ C
    S = C @ PC + R
    if math.isnan(ft):
        st[f, :n] = P
        st[f, n] = st[f, n + 1]
        return S
    K = PC / S
    IKC = np.eye(n) - np.outer(K, C)
    Pu = IKC @ P @ IKC.T + R * np.outer(K, K)
    err = 0.0
    ref = 0.0
    for i in range(n):
        st[f, n, i] = st[f, n + 1, i] + K[i] * e
        for j in range(n):
            v = 0.5 * (Pu[i, j] + Pu[j, i])
            st[f, i, j] = v
            err = max(err, abs(v - cst[f, n + i, j]))
            ref = max(ref, abs(cst[f, n + i, j]))
    if k == 0 and not alarmed and err <= par[7] * ref:
        return -S
    return S


@numba.njit(cache=True)
def _filter(mats, cst, par, st, sc, f, k, ft, xb, vb, alarmed):  # type: ignore[no-untyped-def]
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
    S = _tv_update(mats, cst, par, st, f, k, ft, alarmed, e)
    if S < 0.0:
        S = -S
        sc[tv_i] = 0.0
    return e, S


@numba.njit(cache=True, inline="always")
def _cusum(sc, i, z, kappa, cap):  # type: ignore[no-untyped-def]
    gp = min(max(0.0, sc[i] + z - kappa), cap)
    gm = min(max(0.0, sc[i + 1] - z - kappa), cap)
    sc[i] = gp
    sc[i + 1] = gm
    return max(gp, gm)


@numba.njit(cache=True, inline="always")
def _alarm(par, sc, ft, fn, gf, gs, alarmed):  # type: ignore[no-untyped-def]
    """The statistic (alarm level 1) and the latched alarm."""
    mu = par[3]
    limit = mu * max(fn, 0.0)  # mu_hat fn, N
    stat = gf * par[12]
    if mu > 0.0 and abs(ft) >= par[4] * limit:
        stat = max(stat, gs * par[13])
    if not alarmed:
        alarmed = stat >= 1.0
    else:
        alarmed = gf >= par[8] * par[1] or (mu > 0.0 and abs(ft) >= par[5] * limit)
    return stat, alarmed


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
        xb = sc[0]
    vb = (xb - sc[0]) / dt
    alarmed = sc[6] != 0.0
    if k == 0 and not lost and not alarmed and sc[7] == 0.0 and sc[8] == 0.0:
        e0, e1 = _steady2(cst, st, ft, sc[0], xb, vb)
        sc[0] = xb
        z0 = e0 * par[14]
        z1 = e1 * par[15]
    else:
        e0, s0 = _filter(mats, cst, par, st, sc, 0, k, ft, xb, vb, alarmed)
        e1, s1 = _filter(mats, cst, par, st, sc, 1, k, ft, xb, vb, alarmed)
        sc[0] = xb
        if lost:
            return math.nan, sc[10], alarmed
        z0 = e0 / math.sqrt(s0)
        z1 = e1 / math.sqrt(s1)
    kappa = par[0]
    gf = _cusum(sc, 2, z0, kappa, 2.0 * par[1])
    gs = _cusum(sc, 4, z1, kappa, 2.0 * par[2])
    stat, alarmed = _alarm(par, sc, ft, fn, gf, gs, alarmed)
    sc[6] = 1.0 if alarmed else 0.0
    sc[10] = stat
    return e1, stat, alarmed


_ns["_alarm"] = _alarm
_ns["math"] = math
exec(_loop_source(NMAX), _ns)  # noqa: S102 - generated from a fixed template
_steady_loop = numba.njit(cache=False)(_ns["_steady_loop"])


@numba.njit(cache=False)
def run(mats, cst, par, st, sc, ft, fn, xb, kidx, dts, residual, statistic, alarm):  # type: ignore[no-untyped-def]
    """:func:`step` over whole arrays; writes the three outputs in place.

    Runs of steady-state samples go through the generated loop, which
    computes the same numbers as :func:`step` with its coefficients in
    registers.
    """
    i = 0
    N = ft.shape[0]
    while i < N:
        if sc[1] != 0.0 and sc[6] == 0.0 and sc[7] == 0.0 and sc[8] == 0.0 and kidx[i] == 0:
            j = _steady_loop(cst, par, st, sc, ft, fn, xb, kidx, dts[0], i, residual, statistic, alarm)
            if j > i:
                i = j
                continue
        k = kidx[i]
        r, s, a = step(mats, cst, par, st, sc, ft[i], fn[i], xb[i], k, dts[k])
        residual[i] = r
        statistic[i] = s
        alarm[i] = a
        i += 1
