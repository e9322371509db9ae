"""Layout of the detector kernel's packed arrays, and the generator of its unrolled steps.

Every slot of the scalar state ``sc`` (``SC_``) and of the parameters
``par`` (``PAR_``), every row of the packed matrices (``MAT_``, ``ST_``,
``ROW_``/``COL_``) and every code (``STATUS_``, ``K_``) is named here, once.

The steady-state path of the detector is unrolled (every coefficient a named
local, no loops) so that the compiler keeps it in registers;
:func:`generated_module` writes that code, which lives in
:mod:`slipguard.estimation._unrolled` (a test checks that the two agree).
Regenerate with ``python -m slipguard.estimation._layout``.
"""

from __future__ import annotations

import functools
from collections.abc import Callable

__all__ = [
    "NMAX", "N_SC", "N_PAR", "N_CST", "N_MAT", "ST_ROWS", "NPRED",
    # sc: the scalar state
    "SC_XB_PREV", "SC_STARTED", "SC_G_FAST", "SC_G_SLOW", "SC_LATCH", "SC_TV", "SC_STAT", "SC_XB_PREV2",
    "SC_XB_PREV3", "SC_NBASE", "SC_STATUS", "SC_SINCE_USED", "SC_FIRST_INTERVAL", "SC_LOST", "SC_OUTLIERS",
    "SC_STARTS", "SC_SINCE_START",
    # par: the parameters
    "PAR_KAPPA", "PAR_H", "PAR_MU", "PAR_NEAR", "PAR_RELEASE", "PAR_SLIDE", "PAR_TV_TOL", "PAR_OFF", "PAR_INIT_LOAD",
    "PAR_INIT_RATE", "PAR_LOAD_INDEX", "PAR_INV_H", "PAR_INV_SD", "PAR_GATE_MASS", "PAR_GATE_LIMIT", "PAR_MAX_GAP",
    "PAR_OUTLIER_Z", "PAR_OUTLIER_MU", "PAR_OUTLIER_MARGIN", "PAR_SETTLE", "PAR_SETTLE_LEVEL",
    # status codes of a sample, interval slots of mats
    "STATUS_USED", "STATUS_LOST", "STATUS_OUTLIER", "STATUS_START", "K_NOMINAL", "K_OWN",
    # rows of mats[f, k], st[f] and cst[f]
    "MAT_FT", "MAT_Q", "MAT_B0", "MAT_B1", "MAT_SLIDE", "ST_P", "ST_X", "ST_XP", "ST_FP", "ST_PC", "ST_K",
    "ROW_P", "ROW_POST", "ROW_C", "ROW_K", "ROW_DSR", "COL_D0", "COL_D1", "COL_S", "COL_R", "ROW_E0", "ROW_E1",
    "ROW_V0", "ROW_PHI", "ROW_G0", "ROW_G1", "ROW_GX", "ROW_H", "ROW_HB", "ROW_PX", "ROW_PB", "ROW_W", "ROW_U",
    "ROW_V",
    "generated_module",
]  # fmt: skip

# Every slot, row and code of the detector kernel's packed arrays, named once.  The kernels
# (:mod:`slipguard.estimation._kernel`, ``_logic``, ``_unrolled``, ``_sampling``) read these
# module-level integers as compile-time constants, so naming them costs nothing at run time;
# :class:`slipguard.estimation.detector._Design` fills the arrays by the same names.  A slot
# of a pair (one per filter: f = 0 the fast-load filter, f = 1 the slow-load one) is named
# by its first entry, the other at ``+ f`` (``+ 2 f`` for the two CUSUM sums of a filter).

#: every model is padded to this many states (the padding states stay 0)
NMAX = 6

# --- sc: the scalar state of one detector (a float64 vector, zeroed by ``fresh_state``)
SC_XB_PREV = 0  # the base position at the last sample, m
SC_STARTED = 1  # 1.0 while the filters run (0: nothing to predict from, the next usable sample starts them)
SC_G_FAST = 2  # the fast filter's CUSUM sums g+ and g- (this slot and the next), standard deviations
SC_G_SLOW = 4  # the slow filter's g+ and g- (this slot and the next)
SC_LATCH = 6  # 1.0 while the latched alarm (the two CUSUM terms) is on
SC_TV = 7  # + f: 1.0 while filter f runs the time-varying covariance (0: the steady gain)
# slot 9 is unused
SC_STAT = 10  # the last sample's statistic
SC_XB_PREV2 = 11  # the base sample before SC_XB_PREV, m
SC_XB_PREV3 = 12  # the one before that, m
SC_NBASE = 13  # how many consecutive regularly spaced base samples SC_XB_PREV, _PREV2, _PREV3 hold (0-3)
SC_STATUS = 14  # what became of the last sample: a STATUS_ code
SC_SINCE_USED = 15  # time since the last used sample, s
SC_FIRST_INTERVAL = 16  # 1.0 between a start and its first interval (the start state may move with the base)
SC_LOST = 17  # count of lost samples (a non-finite ft, fn or base)
SC_OUTLIERS = 18  # count of outliers (treated as lost)
SC_STARTS = 19  # count of (re)starts of the filters
SC_SINCE_START = 20  # time since the last start, s (counted up to PAR_SETTLE)
N_SC = 21

# --- par: the detector's parameters (a read-only float64 vector, built by ``_Design``)
PAR_KAPPA = 0  # the CUSUM's drift kappa, standard deviations
PAR_H = 1  # + f: filter f's CUSUM threshold h, standard deviations
PAR_MU = 3  # the friction estimate mu_hat (0: none)
PAR_NEAR = 4  # the utilisation |ft| / (mu_hat fn) from which the slow filter may raise the alarm
PAR_RELEASE = 5  # the utilisation below which a latched alarm may release
PAR_SLIDE = 6  # the load's noise while alarmed, N^2/s (unused by the kernel: it is in mats' MAT_SLIDE rows)
PAR_TV_TOL = 7  # the hand-back tolerance of the time-varying filter
PAR_OFF = 8  # the fraction of h_fast below which the fast term releases the latch
PAR_INIT_LOAD = 9  # the load's variance at a start, N^2
PAR_INIT_RATE = 10  # the load rate's variance setting, (N/s)^2 (unused by the kernel: it is in ROW_V0)
PAR_LOAD_INDEX = 11  # the index of the load state (unused by the kernel)
PAR_INV_H = 12  # + f: 1 / h of filter f
PAR_INV_SD = 14  # + f: 1 / sqrt(S) of filter f at steady state, 1/N
PAR_GATE_MASS = 16  # the acceleration gate's M / dt^2, kg/s^2 (0: the predictive cone is off)
PAR_GATE_LIMIT = 17  # gate * mu_hat
PAR_MAX_GAP = 18  # the longest stretch without data the filters bridge, s
PAR_OUTLIER_Z = 19  # a force beyond the bound is an outlier past this many innovation standard deviations
PAR_OUTLIER_MU = 20  # the outlier bound's friction coefficient: |ft| > PAR_OUTLIER_MU fn + PAR_OUTLIER_MARGIN
PAR_OUTLIER_MARGIN = 21  # outlier_z * noise, N
PAR_SETTLE = 22  # the settling time after a start, s
PAR_SETTLE_LEVEL = 23  # the statistic at which the alarm rises while settling
N_PAR = 24

# --- codes
STATUS_USED = 0  # the sample updated the filters
STATUS_LOST = 1  # a non-finite ft, fn or base: the filters predicted only
STATUS_OUTLIER = 2  # beyond the outlier bound and unexplained by the fast filter: treated as lost
STATUS_START = 3  # the filters (re)started on it
K_NOMINAL = 0  # mats[f, K_NOMINAL]: the model sampled at the nominal interval
K_OWN = 1  # mats[f, K_OWN]: the model of the current irregular interval

# --- rows of mats[f, k] (N_MAT, NMAX): filter f's sampled model for interval slot k
MAT_FT = 0  # NMAX rows: F transposed, mats[f, k, MAT_FT + j, i] = F[i, j]
MAT_Q = NMAX  # NMAX rows: the process noise Q
MAT_B0 = 2 * NMAX  # the column of B of the base position
MAT_B1 = 2 * NMAX + 1  # the column of B of the base velocity
MAT_SLIDE = 2 * NMAX + 2  # NMAX rows: the extra process noise while alarmed
N_MAT = 3 * NMAX + 2

# --- rows of st[f] (ST_ROWS, NMAX): filter f's state
ST_P = 0  # NMAX rows: the covariance P (the posterior once a sample is done)
ST_X = NMAX  # the posterior state x
ST_XP = NMAX + 1  # the predicted state
ST_FP = NMAX + 2  # NMAX work rows of the time-varying update: F P
ST_PC = 2 * NMAX + 2  # a work row: P C'
ST_K = 2 * NMAX + 3  # a work row: the gain K
ST_ROWS = 2 * NMAX + 4

# --- rows of cst[f] (N_CST, NMAX): filter f's constants
ROW_P = 0  # NMAX rows: the steady prior covariance P_ss
ROW_POST = NMAX  # NMAX rows: the steady posterior covariance
ROW_C = 2 * NMAX  # the output row C
ROW_K = 2 * NMAX + 1  # the steady gain K
ROW_DSR = 2 * NMAX + 2  # [D0, D1, S, R] in the columns COL_D0 .. COL_R
COL_D0, COL_D1, COL_S, COL_R = 0, 1, 2, 3  # D's base position and velocity terms, steady innovation variance, R
ROW_E0 = 2 * NMAX + 3  # the stuck equilibrium per newton of ft (it is E0 ft + E1 xb)
ROW_E1 = 2 * NMAX + 4  # ... per metre of base
ROW_V0 = 2 * NMAX + 5  # the start-up variance of the velocities and the load rate
#: the steady-state recursion of the posterior
#: state, ``x+ = Phi x + g0 xb_prev + g1 vb + gx xb + K ft`` and the
#: innovation ``e = ft - (h x + hb0 xb_prev + hb1 vb + D0 xb + D1 vb)``
ROW_PHI = 2 * NMAX + 6  # NMAX rows: Phi transposed
ROW_G0, ROW_G1, ROW_GX, ROW_H, ROW_HB = (ROW_PHI + NMAX + i for i in range(5))
#: horizons of the predictive cone (docs/detection.md, section 5.1): T/NPRED, 2T/NPRED, ..., T
NPRED = 4
#: rows of ``cst[1]`` (the slow filter) that predict ft at each horizon h (column h),
#: ``ft(t + h) = px[:, h] . x + pb[:, h] . (xb[i], xb[i-1], xb[i-2], xb[i-3])``:
#: NMAX rows of state coefficients, then 4 rows of base-sample ones
ROW_PX = ROW_HB + 1
ROW_PB = ROW_PX + NMAX
#: NMAX rows: the observability Gramian of the steady filter's posterior recursion (the hand-back test)
ROW_W = ROW_PB + 4
#: the start-up direction of an unknown common velocity at a fixed ft (``ROW_U``) and the velocity
#: states themselves (``ROW_V``, ones and zeros)
ROW_U = ROW_W + NMAX
ROW_V = ROW_U + 1
N_CST = ROW_V + 1


def _tree(terms: list[str]) -> str:
    """The sum of ``terms`` as a balanced tree of additions (a short chain of dependent adds)."""
    while len(terms) > 1:
        terms = [f"({terms[i]} + {terms[i + 1]})" if i + 1 < len(terms) else terms[i] for i in range(0, len(terms), 2)]
    return terms[0]


def _predict_source(n: int) -> str:
    """Source of an unrolled prediction ``xp = F x + B u`` and ``C xp + D u``."""
    lines = ["def _predict(m, c, x, xp, xb_prev, xb, vb):"]
    lines += [f"    x{j} = x[{j}]" for j in range(n)]
    for i in range(n):
        terms = " + ".join(f"m[{j}, {i}] * x{j}" for j in range(n))
        lines.append(f"    p{i} = m[{MAT_B0}, {i}] * xb_prev + m[{MAT_B1}, {i}] * vb + {terms}")
    lines += [f"    xp[{i}] = p{i}" for i in range(n)]
    terms = " + ".join(f"c[{ROW_C}, {i}] * p{i}" for i in range(n))
    lines.append(f"    return c[{ROW_DSR}, {COL_D0}] * xb + c[{ROW_DSR}, {COL_D1}] * vb + {terms}")
    return "\n".join(lines) + "\n"


def _steady_terms(n: int, coef: Callable[[int, int], str], s: str, xb_prev: str, vb: str, xb: str,
                  ft: str) -> tuple[str, list[str]]:
    """The steady step's innovation and new posterior state as expressions, ``coef(row, col)`` the coefficients.

    Each sum is a balanced tree, the terms of the known inputs apart from
    those of the state: the state's chain from one sample to the next is a
    product and three additions deep rather than ten.  :func:`_steady_source`
    and :func:`_loop_source` use the same expressions, so the streaming and
    the batch steps agree to the bit.
    """
    pred = _tree([f"{coef(ROW_H, j)} * {s}{j}" for j in range(n)])
    known = _tree([f"{coef(ROW_HB, 0)} * {xb_prev}", f"{coef(ROW_HB, 1)} * {vb}", f"{coef(ROW_DSR, COL_D0)} * {xb}",
                   f"{coef(ROW_DSR, COL_D1)} * {vb}"])  # fmt: skip
    e = f"{ft} - ({pred} + {known})"
    rows = []
    for i in range(n):
        state = _tree([f"{coef(ROW_PHI + j, i)} * {s}{j}" for j in range(n)])
        known = _tree([f"{coef(ROW_G0, i)} * {xb_prev}", f"{coef(ROW_G1, i)} * {vb}", f"{coef(ROW_GX, i)} * {xb}",
                       f"{coef(ROW_K, i)} * {ft}"])  # fmt: skip
        rows.append(f"{state} + {known}")
    return e, rows


def _steady_source(n: int, filters: tuple[str, ...]) -> str:
    """Source of the unrolled steady-state step of the given filters (indices as text)."""
    name = "_steady2" if len(filters) == 2 else "_steady1"
    args = "cst, st, ft, xb_prev, xb, vb" if len(filters) == 2 else "cst, st, f, ft, xb_prev, xb, vb"
    lines = [f"def {name}({args}):"]
    out = []
    for a, f in enumerate(filters):
        lines += [f"    s{a}_{j} = st[{f}, {ST_X}, {j}]" for j in range(n)]
        coef = functools.partial("cst[{}, {}, {}]".format, f)
        e, rows = _steady_terms(n, coef, f"s{a}_", "xb_prev", "vb", "xb", "ft")
        lines.append(f"    e{a} = {e}")
        lines += [f"    st[{f}, {ST_X}, {i}] = {rows[i]}" for i in range(n)]
        out.append(f"e{a}")
    lines.append(f"    return {', '.join(out)}")
    return "\n".join(lines) + "\n"


def _predictive_source(n: int) -> str:
    """Source of the predictive cone (docs/detection.md, section 5.1): its gate and its statistic.

    ``_gate`` is open when the base's acceleration puts more force on the
    object than the cone's margin, ``M |a_base| >= gate mu_hat fn``, with
    ``a_base`` the second derivative at sample i of the cubic through the
    base samples ``b0..b3 = xb[i], xb[i-1], xb[i-2], xb[i-3]`` (``par[PAR_GATE_MASS]``
    is ``M / dt^2``, ``par[PAR_GATE_LIMIT]`` is ``gate mu_hat``).  ``_predictive``, called
    only while it is open, is the largest of ``|ft|`` and the predicted
    ``|ft|`` at the NPRED horizons, over ``near mu_hat fn`` (the alarm level
    is 1); ``x0..`` is the slow filter's posterior state.
    """
    xs = ", ".join(f"x{j}" for j in range(n))
    L = ["def _gate(pg, pl, fn, b0, b1, b2, b3):",
         "    return fn > 0.0 and pg * abs(2.0 * b0 - 5.0 * b1 + 4.0 * b2 - b3) >= pl * fn",
         "", "",
         f"@njit((_R3, _RV) + (_F8,) * {6 + n}, cache=True)",
         f"def _predictive(cst, par, ft, fn, b0, b1, b2, b3, {xs}):",
         "    u = abs(ft)"]
    for h in range(NPRED):  # horizon h in column h: the compiler may pack the NPRED sums
        terms = " + ".join(f"cst[1, {ROW_PX + j}, {h}] * x{j}" for j in range(n))
        bterms = " + ".join(f"cst[1, {ROW_PB + j}, {h}] * b{j}" for j in range(4))
        L.append(f"    p{h} = {terms} + {bterms}")
    L += [f"    u = max(u, abs(p{h}))" for h in range(NPRED)]
    L.append("    return u / (par[PAR_NEAR] * (par[PAR_MU] * fn))")
    return "\n".join(L) + "\n"


def _loop_source(n: int) -> str:
    """Source of the batch loop over steady-state samples, coefficients held in locals.

    It computes exactly what :func:`step` computes on its steady-state path
    (the same expressions in the same order) and stops after the first sample
    that leaves it (an alarm of the latch), or before one that cannot take it
    (a lost sample, an irregular interval, a force beyond the outlier bound
    ``par[PAR_OUTLIER_MU] fn + par[PAR_OUTLIER_MARGIN]`` that :func:`step` must test).  The predictive cone's alarm does
    not latch, so it stays on this path.  Returns the index of the next sample.
    """
    L = ["def _steady_loop(cst, par, st, sc, ft, fn, xb, kidx, dt, i0, residual, statistic, alarm):"]
    for a in range(2):
        L += [f"    s{a}_{j} = st[{a}, {ST_X}, {j}]" for j in range(n)]
        L += [f"    H{a}_{j} = cst[{a}, {ROW_H}, {j}]" for j in range(n)]
        L += [f"    HB{a}_{j} = cst[{a}, {ROW_HB}, {j}]" for j in range(2)]
        L += [f"    D{a}_{j} = cst[{a}, {ROW_DSR}, {j}]" for j in (COL_D0, COL_D1)]
        for i in range(n):
            L += [f"    P{a}_{j}_{i} = cst[{a}, {ROW_PHI + j}, {i}]" for j in range(n)]
            L += [f"    G0{a}_{i} = cst[{a}, {ROW_G0}, {i}]", f"    G1{a}_{i} = cst[{a}, {ROW_G1}, {i}]",
                  f"    GX{a}_{i} = cst[{a}, {ROW_GX}, {i}]", f"    K{a}_{i} = cst[{a}, {ROW_K}, {i}]"]
    L += ["    kappa = par[PAR_KAPPA]", "    capf = 2.0 * par[PAR_H]", "    caps = 2.0 * par[PAR_H + 1]",
          "    iz0 = par[PAR_INV_SD]", "    iz1 = par[PAR_INV_SD + 1]",
          "    gp0 = sc[SC_G_FAST]", "    gm0 = sc[SC_G_FAST + 1]", "    gp1 = sc[SC_G_SLOW]",
          "    gm1 = sc[SC_G_SLOW + 1]", "    xb_prev = sc[SC_XB_PREV]",
          "    b2 = sc[SC_XB_PREV2]", "    b3 = sc[SC_XB_PREV3]", "    nb = sc[SC_NBASE]",
          "    pg = par[PAR_GATE_MASS]", "    pl = par[PAR_GATE_LIMIT]", "    pon = pg > 0.0",
          "    omu = par[PAR_OUTLIER_MU]", "    omm = par[PAR_OUTLIER_MARGIN]",
          "    i = i0", "    N = ft.shape[0]", "    stat = sc[SC_STAT]",
          "    while i < N:",
          "        f_t = ft[i]", "        f_n = fn[i]", "        x_b = xb[i]",
          "        if kidx[i] != K_NOMINAL or not (math.isfinite(f_t) and math.isfinite(f_n) and math.isfinite(x_b)):",
          "            break",
          "        if f_n > 0.0 and abs(f_t) > omu * f_n + omm:",
          "            break",
          "        vb = (x_b - xb_prev) / dt"]
    for a in range(2):
        def local(r: int, c: int, a: int = a) -> str:
            if r == ROW_H:
                return f"H{a}_{c}"
            if r == ROW_HB:
                return f"HB{a}_{c}"
            if r == ROW_DSR:
                return f"D{a}_{c}"
            if ROW_PHI <= r < ROW_PHI + n:
                return f"P{a}_{r - ROW_PHI}_{c}"
            return {ROW_G0: "G0", ROW_G1: "G1", ROW_GX: "GX", ROW_K: "K"}[r] + f"{a}_{c}"

        e, rows = _steady_terms(n, local, f"s{a}_", "xb_prev", "vb", "x_b", "f_t")
        L.append(f"        e{a} = {e}")
        L += [f"        t{a}_{i} = {rows[i]}" for i in range(n)]
        L += [f"        s{a}_{i} = t{a}_{i}" for i in range(n)]
    s1 = ", ".join(f"s1_{j}" for j in range(n))
    L += ["        z0 = e0 * iz0", "        z1 = e1 * iz1",
          "        gp0 = min(max(0.0, gp0 + z0 - kappa), capf)", "        gm0 = min(max(0.0, gm0 - z0 - kappa), capf)",
          "        gp1 = min(max(0.0, gp1 + z1 - kappa), caps)", "        gm1 = min(max(0.0, gm1 - z1 - kappa), caps)",
          "        stat, on = _alarm(par, f_t, f_n, max(gp0, gm0), max(gp1, gm1), False)",
          "        pred = 0.0",
          "        if pon and nb >= 3.0 and _gate(pg, pl, f_n, x_b, xb_prev, b2, b3):",
          f"            pred = _predictive(cst, par, f_t, f_n, x_b, xb_prev, b2, b3, {s1})",
          "        b3 = b2", "        b2 = xb_prev", "        xb_prev = x_b", "        nb = min(nb + 1.0, 3.0)",
          "        stat = max(stat, pred)",
          "        residual[i] = e1", "        statistic[i] = stat", "        alarm[i] = on or pred >= 1.0",
          "        i += 1",
          "        if on:", "            sc[SC_LATCH] = 1.0", "            break"]
    for a in range(2):
        L += [f"    st[{a}, {ST_X}, {j}] = s{a}_{j}" for j in range(n)]
    L += ["    sc[SC_G_FAST] = gp0", "    sc[SC_G_FAST + 1] = gm0", "    sc[SC_G_SLOW] = gp1",
          "    sc[SC_G_SLOW + 1] = gm1", "    sc[SC_XB_PREV] = xb_prev",
          "    sc[SC_XB_PREV2] = b2", "    sc[SC_XB_PREV3] = b3", "    sc[SC_NBASE] = nb",
          "    sc[SC_STAT] = stat", "    return i"]
    return "\n".join(L) + "\n"




#: the names the generated code reads (compile-time constants there)
_GENERATED_NAMES = ("K_NOMINAL", "PAR_GATE_LIMIT", "PAR_GATE_MASS", "PAR_H", "PAR_INV_SD", "PAR_KAPPA", "PAR_MU",
                    "PAR_NEAR", "PAR_OUTLIER_MARGIN", "PAR_OUTLIER_MU", "SC_G_FAST", "SC_G_SLOW", "SC_LATCH",
                    "SC_NBASE", "SC_STAT", "SC_XB_PREV", "SC_XB_PREV2", "SC_XB_PREV3")  # fmt: skip


def _names() -> str:
    """The import list of the generated module, one name a line."""
    return ",\n    ".join(_GENERATED_NAMES)


def generated_module() -> str:
    """The text of :mod:`slipguard.estimation._unrolled`."""
    head = (
        '"""Unrolled steady-state steps of the detector: GENERATED by ``python -m slipguard.estimation._layout``.\n\n'
        'Do not edit; see :mod:`slipguard.estimation._layout`.\n"""\n\n'
        "# ruff: noqa\n# fmt: off\nimport math\n\nfrom numba import types as nt\n\n"
        "from slipguard._jit import njit\nfrom slipguard.estimation._layout import (\n"
        f"    {_names()},\n)\nfrom slipguard.estimation._logic import alarm as _alarm\n\n"
        "# one explicit signature each (compiled once, at import, or loaded from the cache);\n"
        "# no inline=\"always\": LLVM inlines the small callees when it links them\n"
        "# (\"R\": read only here; a writable array converts to it)\n"
        "_F8 = nt.float64\n_V = nt.float64[::1]\n_A3 = nt.float64[:, :, ::1]\n_VA = nt.float64[:]\n"
        "_RV = nt.Array(nt.float64, 1, \"C\", readonly=True)\n_RM = nt.Array(nt.float64, 2, \"C\", readonly=True)\n"
        "_R3 = nt.Array(nt.float64, 3, \"C\", readonly=True)\n_RVA = nt.Array(nt.float64, 1, \"A\", readonly=True)\n\n"
    )
    loop_sig = ("(_R3, _RV, _A3, _V, _RVA, _RVA, _RVA, nt.Array(nt.int32, 1, \"A\", readonly=True), _F8, nt.int64,"
                " _VA, _VA, nt.boolean[:])")
    parts = [("@njit((_RM, _RM, _V, _V, _F8, _F8, _F8), cache=True)\n", _predict_source(NMAX)),
             ("@njit((_F8,) * 7, cache=True)\n", _predictive_source(NMAX)),
             ("@njit((_R3, _A3, nt.int64, _F8, _F8, _F8, _F8), cache=True)\n", _steady_source(NMAX, ("f",))),
             (f"@njit({loop_sig}, cache=True)\n", _loop_source(NMAX))]
    return head + "\n\n".join(deco + src for deco, src in parts)


if __name__ == "__main__":  # pragma: no cover
    from pathlib import Path

    Path(__file__).with_name("_unrolled.py").write_text(generated_module(), encoding="utf-8")
