"""The linear stick-phase model of the contact that the slip detector is built on.

In stick the LuGre term ``-sigma0 |v| x5 / s`` of equations (4)-(5) is
negligible, so equations (1)-(3) become linear time-invariant: the pad is tied
to the base by its spring ``k`` and damper ``beta``, the object to the pad by
the bristles' spring ``sigma0`` and damper ``sigma1 + sigma2``, and the unknown
external load acts on the object.  See docs/detection.md, section 1.

The model is continuous, ``dx/dt = A x + B u + G w`` with the known input
``u = (xb, vb)`` (base position, m, and velocity, m/s) held constant over a
sample interval, and the measured tangential force ``ft = C x + D u``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import expm, matrix_balance, qr, schur, solve_sylvester

from slipguard.errors import EstimationError
from slipguard.scenario.schema import Contact

__all__ = ["StickModel", "stick_model", "discretise", "DiscreteModel", "reduce_fast", "FAST_LIMIT", "SampledTable"]

#: a mode decaying by more than ``exp(-FAST_LIMIT)`` within one sample is
#: faster than the sampling resolves: :func:`reduce_fast` makes it quasi-static
FAST_LIMIT = 12.0


@dataclass(frozen=True)
class StickModel:
    """A continuous linear stick model.

    Parameters
    ----------
    A : ndarray, shape (n, n)
        State matrix, 1/s.
    B : ndarray, shape (n, 2)
        Input matrix for ``u = (xb, vb)``.
    G : ndarray, shape (n, p)
        How the process noise ``w`` (forces, N) enters.
    C : ndarray, shape (n,)
        Output row: ``ft = C x + D u``.
    D : ndarray, shape (2,)
        Feed-through of the base input to ft.
    states : tuple of str
        Names of the states.
    load_index : int
        Index of the unknown-load state (N).
    fast : tuple of complex
        Eigenvalues, 1/s, of the modes :func:`reduce_fast` made quasi-static
        (empty for the full model).
    """

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    G: NDArray[np.float64]
    C: NDArray[np.float64]
    D: NDArray[np.float64]
    states: tuple[str, ...]
    load_index: int
    fast: tuple[complex, ...] = ()

    @property
    def n(self) -> int:
        """Number of states."""
        return len(self.states)

    def equilibrium(self, ft: float, xb: float = 0.0) -> NDArray[np.float64]:
        """The state at rest, stuck, reading ``ft`` (N) with the base at ``xb`` (m).

        Solves ``A x + B (xb, 0) = 0`` with the load state fixed so that the
        output is ``ft``.
        """
        n = self.n
        u = np.array([xb, 0.0])
        # unknowns: all states; equations: the n - 1 non-load rows of the
        # dynamics and the output equation
        rows = [i for i in range(n) if i != self.load_index and self.states[i] != "load_rate"]
        rate = np.zeros((1, n))
        rate[0, self.states.index("load_rate")] = 1.0  # at rest the load is steady
        lhs = np.vstack([self.A[rows], self.C[None, :], rate])
        rhs = np.concatenate([-self.B[rows] @ u, [ft - self.D @ u], [0.0]])
        return np.linalg.solve(lhs, rhs)


def _compliant_free(c: Contact) -> StickModel:
    m, k, beta, mass = c.m, c.k, c.beta, c.object_mass
    s0, s12 = c.sigma0, c.sigma1 + c.sigma2
    # states: x1 pad position, x2 pad velocity, x4 object velocity, x5 bristle, L load
    A = np.zeros((5, 5))
    A[0, 1] = 1.0
    A[1] = [-k / m, -(beta + s12) / m, s12 / m, -s0 / m, 0.0]
    A[2] = [0.0, s12 / mass, -s12 / mass, s0 / mass, 1.0 / mass]
    A[3] = [0.0, 1.0, -1.0, 0.0, 0.0]
    B = np.zeros((5, 2))
    B[1] = [k / m, beta / m]
    G = np.zeros((5, 1))
    G[4, 0] = 1.0
    C = np.array([k, beta, 0.0, 0.0, 0.0])
    D = np.array([-k, -beta])
    return StickModel(A, B, G, C, D, ("x1", "x2", "x4", "x5", "load"), 4)


def _compliant_fixed(c: Contact) -> StickModel:
    m, k, beta = c.m, c.k, c.beta
    s0, s12 = c.sigma0, c.sigma1 + c.sigma2
    # states: x1 pad position, x2 pad velocity, d unknown force on the pad
    # (it holds sigma0 times the stick point, and whatever else pushes the pad)
    A = np.zeros((3, 3))
    A[0, 1] = 1.0
    A[1] = [-(k + s0) / m, -(beta + s12) / m, 1.0 / m]
    B = np.zeros((3, 2))
    B[1] = [k / m, beta / m]
    G = np.zeros((3, 1))
    G[2, 0] = 1.0
    C = np.array([k, beta, 0.0])
    D = np.array([-k, -beta])
    return StickModel(A, B, G, C, D, ("x1", "x2", "load"), 2)


def _rigid_free(c: Contact) -> StickModel:
    mass, s0, s12 = c.object_mass, c.sigma0, c.sigma1 + c.sigma2
    # states: x4 object velocity, x5 bristle, L load; the pad moves with the base
    A = np.array([[-s12 / mass, s0 / mass, 1.0 / mass], [-1.0, 0.0, 0.0], [0.0, 0.0, 0.0]])
    B = np.array([[0.0, s12 / mass], [0.0, 1.0], [0.0, 0.0]])
    G = np.array([[0.0], [0.0], [1.0]])
    # ft = -g = -(sigma0 x5 + s12 (vb - x4))
    C = np.array([s12, -s0, 0.0])
    D = np.array([0.0, -s12])
    return StickModel(A, B, G, C, D, ("x4", "x5", "load"), 2)


def _with_load_rate(base: StickModel) -> StickModel:
    """Append the load's rate of change as a state: the load is an integrated random walk."""
    n = base.n
    A = np.zeros((n + 1, n + 1))
    A[:n, :n] = base.A
    A[base.load_index, n] = 1.0
    B = np.vstack([base.B, np.zeros((1, 2))])
    G = np.zeros((n + 1, 2))
    G[base.load_index, 0] = 1.0
    G[n, 1] = 1.0
    C = np.concatenate([base.C, [0.0]])
    return StickModel(A, B, G, C, base.D.copy(), (*base.states, "load_rate"), base.load_index)


def stick_model(contact: Contact) -> StickModel:
    """The continuous stick-phase model of a contact.

    Parameters
    ----------
    contact : Contact
        The contact's parameters (a scenario's ``[contact]``).

    Returns
    -------
    StickModel
        Compliant pad and free object: states (x1, x2, x4, x5, load,
        load_rate); compliant pad on a fixed object: (x1, x2, load,
        load_rate), the load being the unknown force on the pad; rigid pad:
        (x4, x5, load, load_rate).  The process noise ``w`` has two
        components: a white force on the load (N) and a white rate on the
        load's rate (N/s).
    """
    if contact.rigid_pad and contact.fixed_object:
        msg = "a rigid pad on a fixed object has no dynamics to estimate"
        raise EstimationError(msg)
    if contact.rigid_pad:
        base = _rigid_free(contact)
    elif contact.fixed_object:
        base = _compliant_fixed(contact)
    else:
        base = _compliant_free(contact)
    return _with_load_rate(base)


@dataclass(frozen=True)
class DiscreteModel:
    """The stick model sampled with period ``dt`` (input held over the interval).

    Parameters
    ----------
    F : ndarray, shape (n, n)
        State transition.
    B : ndarray, shape (n, 2)
        Input matrix for ``u = (xb, vb)``: the base position at the start of
        the interval and its velocity over it.
    Q : ndarray, shape (n, n)
        Process-noise covariance of one interval.
    C, D : ndarray
        Output row and feed-through (as in :class:`StickModel`).
    dt : float
        Sample interval, s.
    """

    F: NDArray[np.float64]
    B: NDArray[np.float64]
    Q: NDArray[np.float64]
    C: NDArray[np.float64]
    D: NDArray[np.float64]
    dt: float


def _van_loan(model: StickModel, dt: float, qc: NDArray[np.float64]) -> tuple[NDArray[np.float64], ...]:
    """F, B and Q over ``dt`` (s) from two exponentials (safe while ``|lambda| dt`` is moderate)."""
    n = model.n
    big = np.zeros((n + 2, n + 2))
    big[:n, :n] = model.A
    big[:n, n:] = model.B
    big[n, n + 1] = 1.0  # the base moves at vb over the interval: xb(t) = xb0 + vb t
    e = expm(big * dt)
    van = np.zeros((2 * n, 2 * n))
    van[:n, :n] = -model.A
    van[:n, n:] = qc
    van[n:, n:] = model.A.T
    ev = expm(van * dt)
    return e[:n, :n], e[:n, n:], ev[n:, n:].T @ ev[:n, n:]


def _compose(
    a: tuple[NDArray[np.float64], ...], b: tuple[NDArray[np.float64], ...], ta: float
) -> tuple[NDArray[np.float64], ...]:
    """The sampled model over ``ta + tb`` from those over ``ta`` (first) and ``tb``.

    ``F = Fb Fa``, ``B = Fb Ba + Bb [[1, ta], [0, 1]]`` (the base has moved
    ``vb ta`` when the second interval starts) and ``Q = Fb Qa Fb' + Qb``;
    each of ``a``, ``b`` is ``(F, B, Q...)`` with any number of Q's.
    """
    Fa, Ba, *Qa = a
    Fb, Bb, *Qb = b
    B = Fb @ Ba + np.column_stack([Bb[:, 0], ta * Bb[:, 0] + Bb[:, 1]])
    return (Fb @ Fa, B, *(Fb @ qa @ Fb.T + qb for qa, qb in zip(Qa, Qb, strict=True)))


#: the direct (two-exponential) sampling is used while ``max |lambda| dt`` stays below this
_DIRECT = 6.0


def discretise(model: StickModel, dt: float, q: NDArray[np.float64] | float) -> DiscreteModel:
    """Exact sampling, with Van Loan's process-noise integral.

    Over an interval the base moves at constant velocity ``vb`` from ``xb``
    (its position is held to first order, its velocity to zero order), so
    ``x[k+1] = F x[k] + B (xb[k], vb)`` exactly for a stuck contact.  An
    interval long against the model's fastest mode (a gap of seconds) is
    sampled over ``dt / 2^s`` and composed ``s`` times, so that the result
    stays finite for any ``dt`` (Van Loan's exponential of ``-A`` alone would
    overflow).

    Parameters
    ----------
    model : StickModel
        The continuous model.
    dt : float
        Sample interval, s, > 0 and finite.
    q : float or ndarray, shape (p,)
        Spectral densities of the process noise ``w``, N^2/s.

    Returns
    -------
    DiscreteModel
    """
    if not (dt > 0 and math.isfinite(dt)):
        msg = f"the sample interval must be > 0 s and finite, got {dt!r}"
        raise EstimationError(msg)
    qc = model.G @ np.diag(np.atleast_1d(np.asarray(q, dtype=float))) @ model.G.T
    fastest = float(np.max(np.abs(np.linalg.eigvals(model.A)), initial=0.0))
    s = 0 if fastest * dt <= _DIRECT else math.ceil(math.log2(fastest * dt / _DIRECT))
    h = dt / 2.0**s
    F, Bd, Q = _van_loan(model, h, qc)
    for _ in range(s):
        F, Bd, Q = _compose((F, Bd, Q), (F, Bd, Q), h)
        h *= 2.0
    Q = 0.5 * (Q + Q.T)
    return DiscreteModel(F, Bd, Q, model.C.copy(), model.D.copy(), float(dt))


def reduce_fast(model: StickModel, dt: float, limit: float = FAST_LIMIT) -> StickModel:
    """Make the modes faster than the sampling resolves quasi-static (singular perturbation).

    A mode with ``Re(lambda) dt < -limit`` decays by more than
    ``exp(-limit)`` within one sample: the data cannot see it, and keeping
    it makes the filter's Riccati equation numerically singular.  The model
    is block-diagonalised (a real Schur form of the balanced ``A``, decoupled
    by a Sylvester equation) into slow and fast parts; the fast part is
    replaced by its quasi-static response to the base, exact for a base
    moving at constant velocity, so the DC gains (the stuck equilibrium, the
    static force per metre of base and per newton of load) are those of the
    full model.  The slow part is expressed in a subset of the physical
    states (always the load and its rate), chosen by a pivoted QR of the
    slow subspace, so the reduced states keep their names.

    Parameters
    ----------
    model : StickModel
        The full continuous model.
    dt : float
        Sample interval, s.
    limit : float
        Decay per sample, in e-folds, beyond which a mode is fast.

    Returns
    -------
    StickModel
        ``model`` itself when no mode is fast, else the reduced model, whose
        ``fast`` holds the eliminated eigenvalues (1/s).
    """
    lam = np.linalg.eigvals(model.A)
    is_fast = lam.real * dt < -limit
    if not is_fast.any():
        return model
    n = model.n
    Ab, (scale, _) = matrix_balance(model.A, permute=False, separate=True)
    T, U, r = schur(Ab, output="real", sort=lambda re, im: re * dt >= -limit)
    A11, A12, A22 = T[:r, :r], T[:r, r:], T[r:, r:]
    X = solve_sylvester(A11, -A22, -A12)  # A11 X - X A22 = -A12 decouples the blocks
    Vs = scale[:, None] * U[:, :r]
    Vf = scale[:, None] * (U[:, :r] @ X + U[:, r:])
    Ws = (U[:, :r].T - X @ U[:, r:].T) / scale[None, :]
    Wf = U[:, r:].T / scale[None, :]
    keep = [model.load_index, model.states.index("load_rate")]
    others = [i for i in range(n) if i not in keep]
    if r > len(keep):
        # the physical states that best span the slow subspace
        _, _, piv = qr((Vs[others] / np.linalg.norm(Vs[others], axis=1, keepdims=True)).T, pivoting=True)
        keep += [others[i] for i in piv[: r - len(keep)]]
    keep = sorted(keep)
    M = Vs[keep]  # slow coordinates -> the kept physical states
    Minv = np.linalg.inv(M)
    A22i = np.linalg.inv(A22)
    WfB = Wf @ model.B
    # the fast part's quasi-static response to u = (xb, vb) with xb' = vb:
    # z_f = -A22^-1 Wf B u - A22^-2 Wf B (vb, 0)
    shift = np.column_stack([np.zeros(n - r), WfB[:, 0]])
    D = model.D - model.C @ Vf @ (A22i @ WfB + A22i @ A22i @ shift)
    A = M @ A11 @ Minv
    states = tuple(model.states[i] for i in keep)
    return StickModel(
        A,
        M @ Ws @ model.B,
        M @ Ws @ model.G,
        model.C @ Vs @ Minv,
        D,
        states,
        states.index(model.states[model.load_index]),
        tuple(complex(v) for v in lam[is_fast]),
    )


_Arr = NDArray[np.float64]
#: what :meth:`SampledTable.args` gives: h (s), poly, fine, coarse, powers
TableArgs = tuple[float, _Arr, _Arr, _Arr, _Arr]


class SampledTable:
    """The sampled model ``(F, B, Q)`` as a function of the interval, cheap for any ``dt``.

    Exact sampling needs matrix exponentials per interval; a log whose
    intervals all differ would need them per sample.  The table instead
    holds the exact entries over multiples of a fine step ``h`` and a coarse
    step ``H = J2 h`` (spanning ``span * dt0``; a single table of the fine
    step when it needs at most ``SINGLE`` entries), and over ``2^i`` times
    that span (for long intervals, up to ``2^48`` spans); an interval is split as
    ``dt = q T + j1 H + j2 h + eps`` and its entry composed exactly from the
    tables and from a Taylor polynomial of order ``ORDER`` over the rest
    ``0 <= eps < h`` (see :mod:`slipguard.estimation._sampling`).

    Error bound.  In the balanced realisation ``A~ = D^-1 A D`` the step is
    ``h = THETA / (2 ||A~||_2)``, so the truncated terms of ``F(eps)`` and
    of the noise integral ``Q(eps) = sum_k eps^(k+1) / (k+1)! L^k(G q G')``,
    ``L(X) = A X + X A'`` (``||L|| <= 2 ||A~||``), are bounded relative to
    the leading ones by ``THETA^(ORDER+1) / (ORDER+1)! * e^THETA``
    (:attr:`bound`, about 1e-15).  The compositions are exact algebra; they
    add rounding only.  Every entry is finite for any finite ``dt``: no
    exponential of ``-A`` is formed.

    The jitter band.  Intervals in ``[BAND[0] dt0, BAND[1] dt0)`` (a clock
    whose intervals vary by up to +-30 %) skip the composition: the band is
    cut into ``G`` segments of ``seg`` s with centres ``t_j``, and each holds
    the Taylor coefficients of the entry in ``d = dt - t_j``, ``|d| <=
    seg / 2``, of order ``p`` (:attr:`band_order`, the lowest from
    ``BAND_ORDER`` that needs at most ``BAND_MAX`` segments): ``[F B](t_j + d) = [F B](t_j) e^(Z
    d)`` with ``Z`` the generator augmented by the base's ``(xb, vb)`` and
    ``Q(t_j + d) = Q(t_j) + sum_k d^k / k! L^(k-1)(Q'(t_j))``, ``Q'(t_j) =
    L(Q(t_j)) + G q G'``.  In the balanced realisation of ``Z`` the
    truncated terms are bounded by ``b_FB = theta^(p+1) / (p+1)! e^theta``
    of ``||[F B](t_j)||`` (``theta = ||Z~|| seg / 2``) and by ``b_Q =
    phi^p / (p+1)! e^phi`` of ``(seg / 2) ||Q'(t_j)||`` (``phi = ||A~||
    seg``, ``||L~|| <= 2 ||A~||``); ``seg`` is chosen so that both are at
    most ``BAND_TOL`` (:attr:`band_bound` holds the larger).  Evaluating
    one interval is one Horner pass over the ``m x (m + 2 + c m)`` entries.

    Parameters
    ----------
    model : StickModel
        The continuous model.
    dt0 : float
        Nominal interval, s.
    span : float
        The direct tables cover ``(0, span * dt0]``.
    """

    #: order of the Taylor polynomial over the rest of an interval
    ORDER = 12
    #: 2 ||A~|| h
    THETA = 0.25
    #: at most this many fine steps in the span make a single table (else fine and coarse ones)
    SINGLE = 4096
    #: the jitter band, in nominal intervals
    BAND = (0.7, 1.3)
    #: lowest and highest order of the band's Taylor polynomials (a faster model needs a higher one)
    BAND_ORDER, BAND_ORDER_MAX = 8, 16
    #: largest relative truncation bound of the band's polynomials
    BAND_TOL = 1.0e-15
    #: at most this many segments (a model too fast for them at the highest order gets no band:
    #: the composition serves)
    BAND_MAX = 128

    def __init__(self, model: StickModel, dt0: float, span: float = 2.0) -> None:
        m, c = model.n, model.G.shape[1]
        Ab, (scale, _) = matrix_balance(model.A, permute=False, separate=True)
        norm = max(float(np.linalg.norm(Ab, 2)), 1e-300)
        steps = max(math.ceil(span * dt0 * 2.0 * norm / self.THETA), 1)  # fine steps in span * dt0
        if steps <= self.SINGLE:  # one table over the span: one composition per interval within it
            J2, J1 = steps, 1
        else:
            J2 = max(math.ceil(math.sqrt(steps)), 1)
            J1 = max(math.ceil(steps / J2), 1)
        self.h = span * dt0 / (J1 * J2)
        self.dt0, self.scale = float(dt0), scale
        self.bound = self.THETA ** (self.ORDER + 1) / math.factorial(self.ORDER + 1) * math.exp(self.THETA)
        p = self.ORDER
        # Taylor coefficients of the entry over eps
        Z = np.zeros((m + 2, m + 2))
        Z[:m, :m], Z[:m, m:], Z[m, m + 1] = model.A, model.B, 1.0
        X = np.stack([np.outer(model.G[:, i], model.G[:, i]) for i in range(c)])
        poly = (np.zeros((p + 1, m, m)), np.zeros((p + 1, m, 2)), np.zeros((p + 1, c, m, m)))
        Zk, Lk, fact = np.eye(m + 2), X.copy(), 1.0
        for k in range(p + 1):
            poly[0][k], poly[1][k] = Zk[:m, :m] / fact, Zk[:m, m:] / fact
            if k + 1 <= p:
                poly[2][k + 1] = Lk / (fact * (k + 1))
                Lk = model.A @ Lk + Lk @ model.A.T
            Zk, fact = Zk @ Z, fact * (k + 1)
        # the exact entry over h, then its multiples and doublings (compiled compositions)
        from slipguard.estimation._sampling import build

        step = _pack(self._exact(model, self.h))
        w = step.shape[1]
        self.fine, self.coarse, self.powers = np.zeros((J2, m, w)), np.zeros((J1 + 1, m, w)), np.zeros((48, m, w))
        for table in (self.fine, self.coarse):
            table[0] = _pack(self._identity(m, c))
        build(step, self.h, self.fine, self.coarse, self.powers)
        T = J1 * J2 * self.h
        self.poly = np.ascontiguousarray(np.stack([_pack(e) for e in zip(*poly, strict=True)]))
        self.longest = T * (2.0**48 - 1.0)
        self.m, self.channels = m, c
        self._build_band(model)

    def _build_band(self, model: StickModel) -> None:
        """The Taylor coefficients of the jitter band's segments (see the class docstring)."""
        from slipguard.estimation._sampling import sampled

        m, c = self.m, self.channels
        Z = np.zeros((m + 2, m + 2))
        Z[:m, :m], Z[:m, m:], Z[m, m + 1] = model.A, model.B, 1.0
        _, (dz, _) = matrix_balance(Z, permute=False, separate=True)
        nz = max(float(np.linalg.norm(Z * dz[None, :] / dz[:, None], 2)), 1e-300)
        na = max(float(np.linalg.norm(model.A * dz[None, :m] / dz[:m, None], 2)), 1e-300)
        lo, hi = self.BAND[0] * self.dt0, self.BAND[1] * self.dt0

        def bound(seg: float, p: int) -> float:
            theta, phi = 0.5 * nz * seg, na * seg
            return max(
                theta ** (p + 1) / math.factorial(p + 1) * math.exp(theta),
                phi**p / math.factorial(p + 1) * math.exp(phi),
            )

        # the lowest order from BAND_ORDER up whose segments number at most BAND_MAX
        for p in range(self.BAND_ORDER, self.BAND_ORDER_MAX + 1):
            seg = 2.0 / na  # shorten until the bound holds (it falls like seg^p)
            while bound(seg, p) > self.BAND_TOL:
                seg *= 0.9
            G = math.ceil((hi - lo) / seg)
            if G <= self.BAND_MAX:
                break
        seg = (hi - lo) / max(G, 1)
        self.band_lo, self.band_seg, self.band_bound, self.band_order = lo, seg, bound(seg, p), p
        w = self.poly.shape[2]
        self.band = np.zeros((0, p + 1, m, w))
        if G > self.BAND_MAX:
            self.band_lo = self.band_seg = 0.0
            return
        X = np.stack([np.outer(model.G[:, i], model.G[:, i]) for i in range(c)])
        band = np.zeros((G, p + 1, m, w))
        Zk = [np.linalg.matrix_power(Z, k) / math.factorial(k) for k in range(p + 1)]
        for j in range(G):
            E = sampled(lo + (j + 0.5) * self.band_seg, *self.args())
            FB = E[:, : m + 2]
            for k in range(p + 1):
                band[j, k, :, : m + 2] = FB @ Zk[k]
            for i in range(c):
                o = m + 2 + i * m
                Q = E[:, o : o + m]
                band[j, 0, :, o : o + m] = Q
                D = model.A @ Q + Q @ model.A.T + X[i]  # Q' at the centre, then L^(k-1) of it
                for k in range(1, p + 1):
                    D = 0.5 * (D + D.T)
                    band[j, k, :, o : o + m] = D / math.factorial(k)
                    D = model.A @ D + D @ model.A.T
        self.band = np.ascontiguousarray(band)

    @staticmethod
    def _identity(m: int, c: int) -> tuple[NDArray[np.float64], ...]:
        return np.eye(m), np.zeros((m, 2)), np.zeros((c, m, m))

    @staticmethod
    def _exact(model: StickModel, h: float) -> tuple[NDArray[np.float64], ...]:
        # one discretisation per unit noise density: F and B are the same in each, Q one slice each
        dms = [discretise(model, h, q) for q in np.eye(model.G.shape[1])]
        return dms[-1].F, dms[-1].B, np.stack([dm.Q for dm in dms])

    def args(self) -> TableArgs:
        """``h`` and the packed arrays, as :func:`~slipguard.estimation._sampling.sampled` takes them after ``dt``.

        ``h`` (s), ``poly``, ``fine``, ``coarse``, ``powers``; the band is evaluated by :meth:`__call__` and, in
        the detector's terms, by :func:`~slipguard.estimation._sampling.band_into`.
        """
        return (self.h, self.poly, self.fine, self.coarse, self.powers)

    def in_band(self, dt: float) -> int:
        """The jitter band's segment that holds ``dt`` (s), or -1."""
        G = self.band.shape[0]
        if G == 0 or not dt >= self.band_lo:
            return -1
        j = int((dt - self.band_lo) / self.band_seg)
        return j if j < G else -1

    def __call__(self, dt: float) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
        """``(F, B, Q)`` over ``dt`` (s), ``Q`` of shape ``(c, n, n)`` (one per noise channel, unit density).

        Parameters
        ----------
        dt : float
            Interval, s, > 0 and at most :attr:`longest`.
        """
        from slipguard.estimation._sampling import sampled

        if not (dt > 0 and dt <= self.longest):
            msg = f"the sample interval must be > 0 s and at most {self.longest:.3g} s, got {dt!r}"
            raise EstimationError(msg)
        j = self.in_band(float(dt))
        if j >= 0:  # the band's Taylor polynomial (Horner over the packed entry)
            d = float(dt) - (self.band_lo + (j + 0.5) * self.band_seg)
            E = self.band[j, -1].copy()
            for k in range(self.band.shape[1] - 2, -1, -1):
                E = E * d + self.band[j, k]
        else:
            E = sampled(float(dt), *self.args())
        m = self.m
        return (
            E[:, :m],
            E[:, m : m + 2],
            np.stack([E[:, m + 2 + i * m : m + 2 + (i + 1) * m] for i in range(self.channels)]),
        )


def _pack(entry: tuple[NDArray[np.float64], ...]) -> NDArray[np.float64]:
    """``(F, B, Q)`` as one array ``F | B | Q_0 | Q_1 ..``."""
    F, B, Q = entry
    return np.concatenate([F, B, *Q], axis=1)
