"""The compiled integrator of the contact model (see docs/model.md).

RODAS4 (Hairer & Wanner, *Solving ODEs II*, section IV.7): a linearly
implicit, L-stable, stiffly accurate Rosenbrock method of order 4 with an
embedded order-3 solution for the error estimate and a continuous extension of
order 3, fed with the model's analytic Jacobian and time derivative.  Being
L-stable it pays no step-size restriction for the stiff bristle-pad modes;
the step follows the local error, never steps over a discontinuity of the
inputs (the ``stops``), and the outputs are read off the continuous extension.

Everything here is scalar code for numba (``nogil``), so batches run on
threads.  Packed parameter vector ``p`` (see :func:`pack_contact`)::

    p = [m, k, beta, M, sigma0, sigma1, sigma2, mu_s, mu_d, nu0, rigid, fixed]
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numba import types as nt
from numpy.typing import NDArray

from slipguard._jit import njit
from slipguard._slots import (
    CODE_ACTUATOR,
    CODE_CONSTANT,
    CODE_RAMP,
    CODE_SINE,
    CODE_STEP,
    CODE_TABLE,
    N_INPUTS,
    U_BASE,
    U_BASE_D1,
    U_BASE_D2,
    U_GRIP,
    U_GRIP_D1,
    U_LOAD,
    U_LOAD_D1,
    U_MU,
    U_MU_D1,
)
from slipguard.model.lugre import CONTACT_FORCE_MIN
from slipguard.scenario.schema import Contact

if TYPE_CHECKING:  # pragma: no cover
    from slipguard.scenario.signals import Signal

__all__ = ["pack_contact", "pack_inputs", "integrate", "signal_eval", "rhs_jac"]

# RODAS4 coefficients (Hairer & Wanner 1996, transformed form of rodas.f)
_GAMMA = 0.25
_A = np.array(
    [
        [0.0, 0.0, 0.0, 0.0, 0.0],
        [1.544, 0.0, 0.0, 0.0, 0.0],
        [0.9466785280815826, 0.2557011698983284, 0.0, 0.0, 0.0],
        [3.314825187068521, 2.896124015972201, 0.9986419139977817, 0.0, 0.0],
        [1.221224509226641, 6.019134481288629, 12.53708332932087, -0.6878860361058950, 0.0],
    ]
)
_C = np.array(
    [
        [0.0, 0.0, 0.0, 0.0, 0.0],
        [-5.6688, 0.0, 0.0, 0.0, 0.0],
        [-2.430093356833875, -0.2063599157091915, 0.0, 0.0, 0.0],
        [-0.1073529058151375, -9.594562251023355, -20.47028614809616, 0.0, 0.0],
        [7.496443313967647, -10.24680431464352, -33.99990352819905, 11.70890893206160, 0.0],
        [8.083246795921522, -7.981132988064893, -31.52159432874371, 16.31930543123136, -6.058818238834054],
    ]
)
_CT = np.array([0.0, 0.386, 0.21, 0.63, 1.0, 1.0])
_DT = np.array([0.25, -0.1043, 0.1035, -0.0362, 0.0, 0.0])
_H = np.array(
    [
        [10.12623508344586, -7.487995877610167, -34.80091861555747, -7.992771707568823, 1.025137723295662, 0.0],
        [-0.6762803392801253, 6.087714651680015, 16.43084320892478, 24.76722511418386, -6.594389125716872, 0.0],
    ]
)
_NS = 5  # states

# One explicit signature per compiled function: each compiles once (at import,
# or loads from the cache).  Arrays that come from the caller take any layout
# (``_VA``, ``_MA``); the integrator's own scratch arrays are contiguous.
_F8 = nt.float64
_V = nt.float64[::1]
_VA = nt.float64[:]
_M = nt.float64[:, ::1]
_MA = nt.float64[:, :]
_IV = nt.int64[::1]
# read only here (a writable array converts to these)
_RVA = nt.Array(nt.float64, 1, "A", readonly=True)
_RMA = nt.Array(nt.float64, 2, "A", readonly=True)
# what mypy sees of them: float arrays of any rank, and the pivots
_Arr = NDArray[np.float64]
_Piv = NDArray[np.int64]


def pack_contact(contact: Contact) -> NDArray[np.float64]:
    """The contact's parameters as the compiled code's vector ``p``."""
    return np.array(
        [
            contact.m,
            contact.k,
            contact.beta,
            1.0 if contact.fixed_object else float(contact.M),
            contact.sigma0,
            contact.sigma1,
            contact.sigma2,
            contact.mu_s,
            contact.mu_d,
            contact.nu0,
            1.0 if contact.rigid_pad else 0.0,
            1.0 if contact.fixed_object else 0.0,
        ],
        dtype=np.float64,
    )


@njit((_RVA, _F8), cache=True, nogil=True)
def _actuator_row(row: NDArray[np.float64], t: float) -> tuple[float, float, float]:
    """The actuator's normal force on one sample interval (``CODE_ACTUATOR``, :mod:`slipguard._slots`).

    ``row = [5, t0, fn0, c, tau, rate_limit]``: from ``fn0`` at ``t0`` the
    force follows the held command ``c`` through a first-order lag ``tau``
    whose rate is capped at ``rate_limit`` (see docs/model.md, "Actuator").
    """
    t0, fn0, c, tau, rate = row[1], row[2], row[3], row[4], row[5]
    dt = max(t - t0, 0.0)
    e0 = c - fn0
    sg = 1.0 if e0 > 0.0 else -1.0
    if tau <= 0.0:
        if not rate < math.inf:
            return c, 0.0, 0.0
        if rate * dt < abs(e0):
            return fn0 + sg * rate * dt, sg * rate, 0.0
        return c, 0.0, 0.0
    t_sat = (abs(e0) - rate * tau) / rate if rate < math.inf else -1.0
    if dt < t_sat:
        return fn0 + sg * rate * dt, sg * rate, 0.0
    e = e0 if t_sat <= 0.0 else sg * rate * tau
    decay = math.exp(-(dt - max(t_sat, 0.0)) / tau)
    return c - e * decay, e / tau * decay, -e / (tau * tau) * decay


@njit((_RVA, _F8), cache=True, nogil=True)
def _after(tt: _Arr, t: float) -> int:
    """The number of entries of the increasing ``tt`` that are <= ``t`` (``searchsorted`` side right)."""
    lo = 0
    hi = tt.shape[0]
    while lo < hi:
        mid = (lo + hi) // 2
        if tt[mid] <= t:
            lo = mid + 1
        else:
            hi = mid
    return lo


@njit((_RVA, _RVA, _F8, _F8), cache=True, nogil=True)
def _eval_row(
    row: NDArray[np.float64], table: NDArray[np.float64], t: float, tseg: float
) -> tuple[float, float, float]:
    """Value, first and second derivative of one packed component at ``t``."""
    code = int(row[0])
    if code == CODE_CONSTANT:
        return row[1], 0.0, 0.0
    if code == CODE_STEP:
        return (row[2] if tseg >= row[1] else 0.0), 0.0, 0.0
    if code == CODE_RAMP:
        rate, start, stop = row[1], row[2], row[3]
        d1 = rate if start <= tseg < stop else 0.0
        return rate * (min(max(t, start), stop) - start), d1, 0.0
    if code == CODE_SINE:
        amp, start = row[1], row[4]
        if tseg < start:
            return 0.0, 0.0, 0.0
        w = 2.0 * math.pi * row[2]
        arg = w * (t - start) + row[3]
        sa = amp * math.sin(arg)
        return sa, amp * w * math.cos(arg), -w * w * sa
    if code == CODE_ACTUATOR:
        return _actuator_row(row, t)
    # CODE_TABLE
    off, n = int(row[1]), int(row[2])
    tt = table[off : off + n]
    vv = table[off + n : off + 2 * n]
    if t <= tt[0]:
        val = vv[0]
    elif t >= tt[n - 1]:
        val = vv[n - 1]
    else:
        j = _after(tt, t) - 1
        val = vv[j] + (vv[j + 1] - vv[j]) * (t - tt[j]) / (tt[j + 1] - tt[j])
    d1 = 0.0
    if tt[0] <= tseg < tt[n - 1]:
        j = _after(tt, tseg) - 1
        d1 = (vv[j + 1] - vv[j]) / (tt[j + 1] - tt[j])
    return val, d1, 0.0


@njit((_RMA, _RVA, _F8, _F8), cache=True, nogil=True)
def signal_eval(
    comps: NDArray[np.float64], table: NDArray[np.float64], t: float, tseg: float
) -> tuple[float, float, float]:
    """Value, first and second time derivative of a packed signal at ``t``.

    ``comps`` and ``table`` are what :func:`slipguard.scenario.signals.pack`
    returns.  ``tseg`` is a time inside the current integration segment: the
    derivative and steps switch on it, so a step at a segment boundary belongs
    to the segment after it.
    """
    val = 0.0
    d1 = 0.0
    d2 = 0.0
    for i in range(comps.shape[0]):
        a, b, c = _eval_row(comps[i], table, t, tseg)
        val += a
        d1 += b
        d2 += c
    return val, d1, d2


def pack_inputs(signals: tuple[Signal, Signal, Signal, Signal]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Pack the base, load, grip and mu_scale signals into one table for :func:`integrate`.

    Returns ``rows`` of shape (n, 7), ``[slot, code, p1, ..., p5]`` where slot
    is the position of the signal's value in the input vector ``u`` (``U_BASE``,
    ``U_LOAD``, ``U_GRIP``, ``U_MU`` of :mod:`slipguard._slots`; its derivative
    is the slot after it), and the concatenated ``table`` data.
    """
    from slipguard.scenario.signals import pack

    rows = []
    tables = []
    offset = 0
    for slot, signal in zip((U_BASE, U_LOAD, U_GRIP, U_MU), signals, strict=True):
        comps, table = pack(signal)
        comps = comps.copy()
        comps[comps[:, 0] == CODE_TABLE, 1] += offset
        rows.append(np.column_stack([np.full(len(comps), float(slot)), comps]))
        tables.append(table)
        offset += len(table)
    return np.vstack(rows), np.concatenate(tables)


@njit((_F8, _RVA, _RVA, _RVA, _VA, _MA, _VA, nt.boolean), cache=True, nogil=True)
def rhs_jac(
    t: float,
    y: NDArray[np.float64],
    p: NDArray[np.float64],
    u: NDArray[np.float64],
    f: NDArray[np.float64],
    jac: NDArray[np.float64],
    ft: NDArray[np.float64],
    want_jac: bool,
) -> None:
    """Right-hand side ``f``, Jacobian ``jac`` and time derivative ``ft``.

    ``u`` holds the inputs at ``t`` and their time derivatives:
    ``[xb, xb', xb'', load, load', fn, fn', scale, scale']``.
    Prescribed states (a rigid pad's x1, x2; a fixed object's x3, x4) have
    zero rows: they are read from the inputs here and written by the caller
    when it builds the outputs.
    """
    m, k, beta, M = p[0], p[1], p[2], p[3]
    s0, s1, s2 = p[4], p[5], p[6]
    mus, mud, nu0 = p[7], p[8], p[9]
    rigid, fixed = p[10] > 0.5, p[11] > 0.5
    xb, dxb, ddxb = u[U_BASE], u[U_BASE_D1], u[U_BASE_D2]
    load, dload = u[U_LOAD], u[U_LOAD_D1]
    F = u[U_GRIP] * u[U_MU]
    dF = u[U_GRIP_D1] * u[U_MU] + u[U_GRIP] * u[U_MU_D1]
    x1, x2, x4, z = y[0], y[1], y[3], y[4]
    if rigid:
        x1, x2 = xb, dxb
    if fixed:
        x4 = 0.0
    v = x2 - x4
    for i in range(_NS):
        f[i] = 0.0
        ft[i] = 0.0
        if want_jac:
            for j in range(_NS):
                jac[i, j] = 0.0
    # friction g(v, z, t) with its partial derivatives
    if F > CONTACT_FORCE_MIN:
        e = math.exp(-((v / nu0) ** 2))
        s = F * (mud + (mus - mud) * e)
        ds_dv = F * (mus - mud) * e * (-2.0 * v / (nu0 * nu0))
        ds_dt = dF * (mud + (mus - mud) * e)
        a = abs(v)
        sg = 1.0 if v > 0.0 else (-1.0 if v < 0.0 else 0.0)
        n = v - s0 * a * z / s
        dn_dz = -s0 * a / s
        dn_dv = 1.0 - s0 * z * (sg / s - a * ds_dv / (s * s))
        dn_dt = s0 * a * z * ds_dt / (s * s)
    else:
        n = -z * s0 / max(s1, 1e-6 * s0)
        dn_dz = -s0 / max(s1, 1e-6 * s0)
        dn_dv = 0.0
        dn_dt = 0.0
    if F > CONTACT_FORCE_MIN:
        g = s0 * z + s1 * n + s2 * v
        dg_dz = s0 + s1 * dn_dz
        dg_dv = s2 + s1 * dn_dv
        dg_dt = s1 * dn_dt
    else:
        g = 0.0
        dg_dz = 0.0
        dg_dv = 0.0
        dg_dt = 0.0
    # dv/dt through prescribed motion (rigid pad: v = xb' - x4)
    dv_dt = ddxb if rigid else 0.0
    f[4] = n
    ft[4] = dn_dt + dn_dv * dv_dt
    if want_jac:
        jac[4, 4] = dn_dz
        if not rigid:
            jac[4, 1] = dn_dv
        if not fixed:
            jac[4, 3] = -dn_dv
    if not rigid:
        f[0] = x2
        f[1] = (-k * (x1 - xb) - beta * (x2 - dxb) - g) / m
        ft[1] = (k * dxb + beta * ddxb - dg_dt) / m
        if want_jac:
            jac[0, 1] = 1.0
            jac[1, 0] = -k / m
            jac[1, 1] = (-beta - dg_dv) / m
            jac[1, 4] = -dg_dz / m
            if not fixed:
                jac[1, 3] = dg_dv / m
    if not fixed:
        f[2] = x4
        f[3] = (g + load) / M
        ft[3] = (dg_dt + dg_dv * dv_dt + dload) / M
        if want_jac:
            jac[2, 3] = 1.0
            jac[3, 4] = dg_dz / M
            jac[3, 3] = -dg_dv / M
            if not rigid:
                jac[3, 1] = dg_dv / M


@njit((_F8, _F8, _RMA, _RVA, _V), cache=True, nogil=True)
def _inputs(t: float, tseg: float, rows: _Arr, table: _Arr, u: _Arr) -> None:
    """Fill ``u`` (see :func:`rhs_jac`) from the packed inputs of :func:`pack_inputs`.

    Constants, ramps and sines, the common components, are evaluated inline;
    the rest through :func:`_eval_row`.
    """
    for i in range(N_INPUTS):
        u[i] = 0.0
    for i in range(rows.shape[0]):
        slot = int(rows[i, 0])
        code = rows[i, 1]
        if code == CODE_CONSTANT:
            u[slot] += rows[i, 2]
            continue
        if code == CODE_RAMP:
            rate, start, stop = rows[i, 2], rows[i, 3], rows[i, 4]
            u[slot] += rate * (min(max(t, start), stop) - start)
            if start <= tseg < stop:
                u[slot + 1] += rate
            continue
        if code == CODE_SINE:
            start = rows[i, 5]
            if tseg >= start:
                amp = rows[i, 2]
                w = 2.0 * math.pi * rows[i, 3]
                arg = w * (t - start) + rows[i, 4]
                sa = amp * math.sin(arg)
                u[slot] += sa
                u[slot + 1] += amp * w * math.cos(arg)
                if slot == U_BASE:
                    u[U_BASE_D2] -= w * w * sa
            continue
        a, b, c = _eval_row(rows[i, 1:], table, t, tseg)
        u[slot] += a
        u[slot + 1] += b
        if slot == U_BASE:
            u[U_BASE_D2] += c


@njit((_M, _IV), cache=True, nogil=True)
def _lu(a: _Arr, piv: _Piv) -> None:
    """In-place LU with partial pivoting of a small matrix."""
    n = a.shape[0]
    for c in range(n):
        r = c
        big = abs(a[c, c])
        for i in range(c + 1, n):
            if abs(a[i, c]) > big:
                big = abs(a[i, c])
                r = i
        piv[c] = r
        if r != c:
            for j in range(n):
                tmp = a[c, j]
                a[c, j] = a[r, j]
                a[r, j] = tmp
        d = a[c, c]
        for i in range(c + 1, n):
            a[i, c] /= d
            li = a[i, c]
            if li != 0.0:
                for j in range(c + 1, n):
                    a[i, j] -= li * a[c, j]


@njit((_M, _IV, _V), cache=True, nogil=True)
def _solve(a: _Arr, piv: _Piv, b: _Arr) -> None:
    """Solve with the factors of :func:`_lu`, ``b`` in place."""
    n = a.shape[0]
    for c in range(n):
        r = piv[c]
        if r != c:
            tmp = b[c]
            b[c] = b[r]
            b[r] = tmp
    for i in range(n):
        acc = b[i]
        for j in range(i):
            acc -= a[i, j] * b[j]
        b[i] = acc
    for i in range(n - 1, -1, -1):
        acc = b[i]
        for j in range(i + 1, n):
            acc -= a[i, j] * b[j]
        b[i] = acc / a[i, i]


@njit((_F8, _F8, _F8, _V, _RVA, _RMA, _RVA, _V, _M, _V, _V, _M, _IV, _M, _V, _V, _V), cache=True, nogil=True)
def _rodas4_step(
    t: float,
    h: float,
    tseg: float,
    y: _Arr,
    p: _Arr,
    rows: _Arr,
    table: _Arr,
    f0: _Arr,
    jac: _Arr,
    tv: _Arr,
    u: _Arr,
    w: _Arr,
    piv: _Piv,
    stages: _Arr,
    ytmp: _Arr,
    ftmp: _Arr,
    scratch: _Arr,
) -> None:
    """One RODAS4 step from (t, y): fills ``stages`` (6, n); returns nothing.

    ``f0``, ``jac`` and ``tv`` are f, its Jacobian and its time derivative at
    (t, y).  The new solution is y + sum_j A[4, j] K_j + K_5 + K_6 and K_6 is
    the error estimate.
    """
    fac = 1.0 / (h * _GAMMA)
    for i in range(_NS):
        for j in range(_NS):
            w[i, j] = -jac[i, j]
        w[i, i] += fac
    _lu(w, piv)
    for s in range(6):
        if s == 0:
            for i in range(_NS):
                ftmp[i] = f0[i]
        else:
            for i in range(_NS):
                acc = y[i]
                for j in range(min(s, 5)):
                    acc += _A[min(s, 4), j] * stages[j, i]
                if s == 5:
                    acc += stages[4, i]
                ytmp[i] = acc
            ts = t + _CT[s] * h
            if s != 5:  # stages 5 and 6 are both at t + h
                _inputs(ts, tseg, rows, table, u)
            rhs_jac(ts, ytmp, p, u, ftmp, jac, scratch, False)
        for i in range(_NS):
            acc = ftmp[i] + h * _DT[s] * tv[i]
            for j in range(s):
                acc += _C[s, j] / h * stages[j, i]
            stages[s, i] = acc
        _solve(w, piv, stages[s])


@njit((_RVA, _RVA, _RVA, _RMA, _RVA, _F8, _RVA, _F8, _RVA, _F8), cache=True, nogil=True)
def integrate(
    t_out: NDArray[np.float64],
    stops: NDArray[np.float64],
    p: NDArray[np.float64],
    rows: NDArray[np.float64],
    table: NDArray[np.float64],
    rtol: float,
    atol: NDArray[np.float64],
    h_max: float,
    y0: NDArray[np.float64],
    h0: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], float, int, int]:
    """Integrate from ``y0`` at ``t_out[0]`` and return the states at ``t_out``.

    Parameters
    ----------
    t_out : ndarray
        Increasing output times, s.
    stops : ndarray
        Increasing times the step must land on (input discontinuities); the
        last one is at or after ``t_out[-1]``.
    p : ndarray
        Packed contact (:func:`pack_contact`).
    rows, table : tuple of ndarray
        Packed base, load, grip and mu_scale signals.
    rtol : float
        Relative tolerance.
    atol : ndarray
        Absolute tolerance per state.
    h_max : float
        Largest step, s.
    y0 : ndarray
        The states at ``t_out[0]``.
    h0 : float
        First step to try, s (the ``h_end`` of a previous call continues it).

    Returns
    -------
    states : ndarray, shape (len(t_out), 5)
    y_end : ndarray
        The states at ``t_out[-1]``.
    h_end : float
        The step proposed for continuing, s.
    steps, rejected : int
        Accepted and rejected steps.
    """
    n_out = t_out.shape[0]
    out = np.zeros((n_out, _NS))
    y = y0.copy()
    for i in range(_NS):  # a loop: a slice assignment compiles its shape-mismatch message
        out[0, i] = y[i]
    ynew = np.zeros(_NS)
    f0 = np.zeros(_NS)
    tv = np.zeros(_NS)
    ytmp = np.zeros(_NS)
    ftmp = np.zeros(_NS)
    scratch = np.zeros(_NS)
    stages = np.zeros((6, _NS))
    jac = np.zeros((_NS, _NS))
    w = np.zeros((_NS, _NS))
    piv = np.zeros(_NS, dtype=np.int64)
    u = np.zeros(9)
    t = t_out[0]
    t_end = t_out[n_out - 1]
    i_stop = 0
    while i_stop < stops.shape[0] and stops[i_stop] <= t:
        i_stop += 1
    i_out = 1
    h_try = min(h0, h_max)
    steps = 0
    rejected = 0
    fresh = False  # f0, jac, tv hold the values at (t, y) of this segment
    just_rejected = False
    while i_out < n_out:
        seg_end = stops[i_stop] if i_stop < stops.shape[0] else t_end
        tseg = 0.5 * (t + seg_end)
        h = h_try
        last = False
        if t + h >= seg_end - 1e-12 * max(1.0, abs(seg_end)):
            h = seg_end - t
            last = True
        if not fresh:
            _inputs(t, tseg, rows, table, u)
            rhs_jac(t, y, p, u, f0, jac, tv, True)
            fresh = True
        _rodas4_step(t, h, tseg, y, p, rows, table, f0, jac, tv, u, w, piv, stages, ytmp, ftmp, scratch)
        err = 0.0
        for i in range(_NS):
            ynew[i] = ytmp[i] + stages[5, i]
            sc = atol[i] + rtol * max(abs(y[i]), abs(ynew[i]))
            err = max(err, abs(stages[5, i]) / sc)
        if err <= 1.0 or h <= 1e-14:
            t_new = seg_end if last else t + h
            while i_out < n_out and t_out[i_out] <= t_new + 1e-12 * max(1.0, abs(t_new)):
                th = (t_out[i_out] - t) / h
                th1 = 1.0 - th
                for i in range(_NS):
                    c1 = 0.0
                    c2 = 0.0
                    for j in range(6):
                        c1 += _H[0, j] * stages[j, i]
                        c2 += _H[1, j] * stages[j, i]
                    out[i_out, i] = th1 * y[i] + th * (ynew[i] + th1 * (c1 + th * c2))
                i_out += 1
            t = t_new
            for i in range(_NS):
                y[i] = ynew[i]
            fresh = False
            steps += 1
            fac = 6.0 if err == 0.0 else min(6.0, 0.9 * err ** (-0.25))
            if just_rejected:  # no growth right after a rejection (Hairer & Wanner)
                fac = min(fac, 1.0)
            just_rejected = False
            if last:
                i_stop += 1
                # a step cut short by a stop says little: keep the proposal
                h_try = min(max(h_try, h * fac), h_max)
            else:
                h_try = min(h * max(fac, 0.2), h_max)
        else:
            rejected += 1
            just_rejected = True
            h_try = h * max(0.2, 0.9 * err ** (-0.25))
    return out, y, h_try, steps, rejected
