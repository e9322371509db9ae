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

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray
from scipy.linalg import expm

from slipguard.errors import EstimationError
from slipguard.scenario.schema import Contact

__all__ = ["StickModel", "stick_model", "discretise", "DiscreteModel"]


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
    """

    A: NDArray[np.float64]
    B: NDArray[np.float64]
    G: NDArray[np.float64]
    C: NDArray[np.float64]
    D: NDArray[np.float64]
    states: tuple[str, ...]
    load_index: int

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


def discretise(model: StickModel, dt: float, q: NDArray[np.float64] | float) -> DiscreteModel:
    """Exact sampling, with Van Loan's process-noise integral.

    Over an interval the base moves at constant velocity ``vb`` from ``xb``
    (its position is held to first order, its velocity to zero order), so
    ``x[k+1] = F x[k] + B (xb[k], vb)`` exactly for a stuck contact.

    Parameters
    ----------
    model : StickModel
        The continuous model.
    dt : float
        Sample interval, s, > 0.
    q : float or ndarray, shape (p,)
        Spectral densities of the process noise ``w``, N^2/s.

    Returns
    -------
    DiscreteModel
    """
    if not dt > 0:
        msg = f"the sample interval must be > 0 s, got {dt!r}"
        raise EstimationError(msg)
    n = model.n
    big = np.zeros((n + 2, n + 2))
    big[:n, :n] = model.A
    big[:n, n:] = model.B
    big[n, n + 1] = 1.0  # the base moves at vb over the interval: xb(t) = xb0 + vb t
    e = expm(big * dt)
    F, Bd = e[:n, :n], e[:n, n:]
    qc = model.G @ np.diag(np.atleast_1d(np.asarray(q, dtype=float))) @ model.G.T
    van = np.zeros((2 * n, 2 * n))
    van[:n, :n] = -model.A
    van[:n, n:] = qc
    van[n:, n:] = model.A.T
    ev = expm(van * dt)
    Q = ev[n:, n:].T @ ev[:n, n:]
    Q = 0.5 * (Q + Q.T)
    return DiscreteModel(F, Bd, Q, model.C.copy(), model.D.copy(), float(dt))
