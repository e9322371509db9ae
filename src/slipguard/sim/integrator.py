"""The compiled integrator of the contact model (see docs/model.md).

A linearly implicit Rosenbrock method of order 2 with an embedded order-3
error estimate and a continuous extension (Shampine & Reichelt, "The MATLAB
ODE suite", 1997; the scheme of MATLAB's ode23s), with the model's analytic
Jacobian and time derivative.  It is L-stable, so the stiff bristle-pad modes
cost no step-size restriction; the step follows the local error, never steps
over a discontinuity of the inputs (the ``stops``) and reads the outputs off
the continuous extension.

Everything here is scalar code for numba (``nogil``), so batches run on
threads.  Packed parameter vector ``p`` (see :func:`pack_contact`)::

    p = [m, k, beta, M, sigma0, sigma1, sigma2, mu_s, mu_d, nu0, rigid, fixed]
"""

from __future__ import annotations

import math

import numba as nb
import numpy as np
from numpy.typing import NDArray

from slipguard.scenario.schema import Contact

__all__ = ["pack_contact", "integrate", "signal_eval", "rhs_jac", "force_gains"]

_D = 1.0 / (2.0 + math.sqrt(2.0))
_E32 = 6.0 + math.sqrt(2.0)
_NS = 5  # states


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


def force_gains(p: NDArray[np.float64]) -> NDArray[np.float64]:
    """Force per unit error of each state, N/m or N s/m: scales the tolerances."""
    vel = max(p[2] + p[5] + p[6], 1e-3)
    return np.array([max(p[1], 1e-3), vel, p[4], max(p[5] + p[6], 1e-3), p[4]])


@nb.njit(cache=True, nogil=True)
def signal_eval(comps: NDArray[np.float64], table: NDArray[np.float64], t: float, tseg: float) -> tuple[float, float, float]:
    """Value, first and second time derivative of a packed signal at ``t``.

    ``tseg`` is a time inside the current integration segment: steps switch
    on it, so a step at a segment boundary belongs to the segment after it.
    """
    val = 0.0
    d1 = 0.0
    d2 = 0.0
    for i in range(comps.shape[0]):
        code = int(comps[i, 0])
        if code == 0:
            val += comps[i, 1]
        elif code == 1:
            if tseg >= comps[i, 1]:
                val += comps[i, 2]
        elif code == 2:
            rate, start, stop = comps[i, 1], comps[i, 2], comps[i, 3]
            tc = min(max(t, start), stop)
            val += rate * (tc - start)
            if start <= tseg < stop:
                d1 += rate
        elif code == 3:
            amp, freq, phase, start = comps[i, 1], comps[i, 2], comps[i, 3], comps[i, 4]
            if tseg >= start:
                w = 2.0 * math.pi * freq
                arg = w * (t - start) + phase
                val += amp * math.sin(arg)
                d1 += amp * w * math.cos(arg)
                d2 -= amp * w * w * math.sin(arg)
        else:
            off, n = int(comps[i, 1]), int(comps[i, 2])
            tt = table[off : off + n]
            vv = table[off + n : off + 2 * n]
            if t <= tt[0]:
                val += vv[0]
            elif t >= tt[n - 1]:
                val += vv[n - 1]
            else:
                j = np.searchsorted(tt, t, side="right") - 1
                val += vv[j] + (vv[j + 1] - vv[j]) * (t - tt[j]) / (tt[j + 1] - tt[j])
            if tt[0] <= tseg < tt[n - 1]:
                j = np.searchsorted(tt, tseg, side="right") - 1
                d1 += (vv[j + 1] - vv[j]) / (tt[j + 1] - tt[j])
    return val, d1, d2


@nb.njit(cache=True, nogil=True)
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
    xb, dxb, ddxb, load, dload = u[0], u[1], u[2], u[3], u[4]
    F = u[5] * u[7]
    dF = u[6] * u[7] + u[5] * u[8]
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
    if F > 0.0:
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
    if F > 0.0:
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


@nb.njit(cache=True, nogil=True)
def _inputs(t, tseg, sig_c, sig_t, u):  # type: ignore[no-untyped-def]
    """Fill ``u`` (see :func:`rhs_jac`) from the four packed signals."""
    xb, dxb, ddxb = signal_eval(sig_c[0], sig_t[0], t, tseg)
    ld, dld, _ = signal_eval(sig_c[1], sig_t[1], t, tseg)
    fn, dfn, _ = signal_eval(sig_c[2], sig_t[2], t, tseg)
    sc, dsc, _ = signal_eval(sig_c[3], sig_t[3], t, tseg)
    u[0] = xb
    u[1] = dxb
    u[2] = ddxb
    u[3] = ld
    u[4] = dld
    u[5] = fn
    u[6] = dfn
    u[7] = sc
    u[8] = dsc


@nb.njit(cache=True, nogil=True)
def _lu(a, piv):  # type: ignore[no-untyped-def]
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


@nb.njit(cache=True, nogil=True)
def _solve(a, piv, b):  # type: ignore[no-untyped-def]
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


@nb.njit(cache=True, nogil=True)
def integrate(
    t_out: NDArray[np.float64],
    stops: NDArray[np.float64],
    p: NDArray[np.float64],
    sig_c: tuple,  # type: ignore[type-arg]
    sig_t: tuple,  # type: ignore[type-arg]
    rtol: float,
    atol: NDArray[np.float64],
    h_max: float,
) -> tuple[NDArray[np.float64], int, int]:
    """Integrate from rest at ``t_out[0]`` and return the states at ``t_out``.

    Parameters
    ----------
    t_out : ndarray
        Increasing output times, s.
    stops : ndarray
        Increasing times the step must land on (input discontinuities); must
        end at or after ``t_out[-1]``.
    p : ndarray
        Packed contact (:func:`pack_contact`).
    sig_c, sig_t : tuple of ndarray
        Packed base, load, grip and mu_scale signals.
    rtol : float
        Relative tolerance.
    atol : ndarray
        Absolute tolerance per state.
    h_max : float
        Largest step, s.

    Returns
    -------
    states : ndarray, shape (len(t_out), 5)
    steps, rejected : int
        Accepted and rejected steps.
    """
    n_out = t_out.shape[0]
    out = np.zeros((n_out, _NS))
    y = np.zeros(_NS)
    ynew = np.zeros(_NS)
    f0 = np.zeros(_NS)
    f1 = np.zeros(_NS)
    f2 = np.zeros(_NS)
    k1 = np.zeros(_NS)
    k2 = np.zeros(_NS)
    k3 = np.zeros(_NS)
    tv = np.zeros(_NS)
    tmp = np.zeros(_NS)
    jac = np.zeros((_NS, _NS))
    w = np.zeros((_NS, _NS))
    piv = np.zeros(_NS, dtype=np.int64)
    u = np.zeros(9)
    d = _D
    t = t_out[0]
    i_out = 0
    i_stop = 0
    while i_stop < stops.shape[0] and stops[i_stop] <= t:
        i_stop += 1
    t_end = t_out[n_out - 1]
    seg_end = stops[i_stop] if i_stop < stops.shape[0] else t_end
    i_out = 1
    h_try = min(1e-5, h_max)
    steps = 0
    rejected = 0
    while i_out < n_out:
        seg_end = stops[i_stop] if i_stop < stops.shape[0] else t_end
        tseg = 0.5 * (t + seg_end)
        h = h_try
        last = False
        if t + h >= seg_end - 1e-12 * max(1.0, abs(seg_end)):
            h = seg_end - t
            last = True
        _inputs(t, tseg, sig_c, sig_t, u)
        rhs_jac(t, y, p, u, f0, jac, tv, True)
        for i in range(_NS):
            for j in range(_NS):
                w[i, j] = -h * d * jac[i, j]
            w[i, i] += 1.0
        _lu(w, piv)
        for i in range(_NS):
            k1[i] = f0[i] + h * d * tv[i]
        _solve(w, piv, k1)
        for i in range(_NS):
            tmp[i] = y[i] + 0.5 * h * k1[i]
        _inputs(t + 0.5 * h, tseg, sig_c, sig_t, u)
        rhs_jac(t + 0.5 * h, tmp, p, u, f1, jac, k3, False)
        for i in range(_NS):
            k2[i] = f1[i] - k1[i]
        _solve(w, piv, k2)
        for i in range(_NS):
            k2[i] += k1[i]
            ynew[i] = y[i] + h * k2[i]
        _inputs(t + h, tseg, sig_c, sig_t, u)
        rhs_jac(t + h, ynew, p, u, f2, jac, k3, False)
        for i in range(_NS):
            k3[i] = f2[i] - _E32 * (k2[i] - f1[i]) - 2.0 * (k1[i] - f0[i]) + h * d * tv[i]
        _solve(w, piv, k3)
        err = 0.0
        for i in range(_NS):
            e = h / 6.0 * (k1[i] - 2.0 * k2[i] + k3[i])
            sc = atol[i] + rtol * max(abs(y[i]), abs(ynew[i]))
            err = max(err, abs(e) / sc)
        if err <= 1.0 or h <= 1e-14:
            t_new = seg_end if last else t + h
            while i_out < n_out and t_out[i_out] <= t_new + 1e-12 * max(1.0, abs(t_new)):
                th = (t_out[i_out] - t) / h
                c1 = th * (1.0 - th) / (1.0 - 2.0 * d)
                c2 = th * (th - 2.0 * d) / (1.0 - 2.0 * d)
                for i in range(_NS):
                    out[i_out, i] = y[i] + h * (c1 * k1[i] + c2 * k2[i])
                i_out += 1
            t = t_new
            for i in range(_NS):
                y[i] = ynew[i]
            steps += 1
            fac = 5.0 if err == 0.0 else min(5.0, 0.8 * err ** (-1.0 / 3.0))
            if last:
                i_stop += 1
                # a step cut short by a stop says little: keep the proposal
                h_try = min(max(h_try, h * fac), h_max)
            else:
                h_try = min(h * max(fac, 0.2), h_max)
        else:
            rejected += 1
            h_try = h * max(0.2, 0.8 * err ** (-1.0 / 3.0))
    return out, steps, rejected
