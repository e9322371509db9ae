"""The least-squares problem of a fit: the model's inputs from the log, the free parameters, the residuals.

The log's measured fn (smoothed), base and load drive the model as ``table``
signals (:func:`fit_scenario`); the free parameters are searched in log
coordinates relative to their start (:class:`_Coordinates`); :class:`_Problem`
gives the residuals (simulated minus measured ft) and their forward-difference
Jacobian.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slipguard.errors import EstimationError
from slipguard.estimation.identification._names import DEFAULT_FREE, FITTABLE, FN_CUTOFF
from slipguard.io.log_model import Log, as_log
from slipguard.model.contact import tangential_force
from slipguard.scenario.schema import Contact, Scenario, Sensor
from slipguard.scenario.signals import Component, Signal
from slipguard.sim.simulate import DEFAULT_TOLERANCE, Tolerance, integrate_states

__all__ = ["FITTABLE", "DEFAULT_FREE", "FN_CUTOFF", "smooth_fn", "fit_scenario", "simulate_ft"]

#: the pad's parameters, unused with a rigid pad
_PAD = ("m", "k", "beta")
#: forward-difference step of the Jacobian in the log coordinates (a relative change)
_DIFF_STEP = 1e-4
#: bounds of a parameter, relative to its start: [_TINY, 1 / _TINY]
_TINY = 1e-3


def _fill_lost(t: NDArray[np.float64], values: NDArray[np.float64]) -> NDArray[np.float64]:
    """Lost samples (NaN) linearly interpolated from their neighbours."""
    ok = np.isfinite(values)
    if ok.all():
        return values.copy()
    return np.interp(t, t[ok], values[ok])


def smooth_fn(t: NDArray[np.float64], fn: NDArray[np.float64], cutoff: float | None) -> NDArray[np.float64]:
    """The normal force that drives the model: lost samples filled, then zero-phase low-passed.

    Parameters
    ----------
    t : ndarray
        Times, s.
    fn : ndarray
        Measured normal force, N (NaN at lost samples).
    cutoff : float or None
        Cut-off of a 2nd-order Butterworth run forwards and backwards (no
        phase lag), Hz; None or a cut-off at or above the Nyquist frequency:
        the raw samples.

    Returns
    -------
    ndarray
        fn, N.
    """
    from scipy.signal import butter, sosfiltfilt

    filled = _fill_lost(t, fn)
    rate = 1.0 / float(np.median(np.diff(t)))
    if cutoff is None or cutoff >= 0.5 * rate or filled.size < 16:
        return filled
    sos = butter(2, cutoff, fs=rate, output="sos")
    return np.asarray(sosfiltfilt(sos, filled), dtype=float)


def _table(t: NDArray[np.float64], values: NDArray[np.float64]) -> Signal:
    return Signal((Component("table", {"t": tuple(t.tolist()), "value": tuple(values.tolist())}),))


def fit_scenario(log: Log | Any, contact: Contact, *, fn_cutoff: float | None = FN_CUTOFF) -> Scenario:
    """The scenario that replays a log's inputs: fn, and the base and the load where the log has them.

    Time is shifted to start at 0 and the base to start at 0 (the model
    starts at rest with the pad at the base; it is invariant to a shift of
    the base).

    Parameters
    ----------
    log : Log, Run or mapping
        The recorded log (see :func:`slipguard.io.logs.as_log`).
    contact : Contact
        The contact to simulate.
    fn_cutoff : float or None
        Cut-off of the zero-phase smoothing of fn, Hz (see :func:`smooth_fn`).

    Raises
    ------
    EstimationError
        When the log lacks what the contact needs to move (a base for a fixed
        object, a base or a load otherwise) or has a load on a fixed object.
    """
    log = as_log(log)
    _check_columns(log, contact)
    t = np.asarray(log.t - log.t[0], dtype=float)
    grip = _table(t, smooth_fn(t, np.asarray(log.fn), fn_cutoff))
    base = _table(t, np.asarray(log.base - log.base[0])) if log.has_base else Signal()
    load = _table(t, np.asarray(log.load)) if _uses_load(log, contact) else Signal()
    name = f"replay of {log.source}"
    return Scenario(
        duration=float(t[-1]),
        contact=contact,
        sensor=Sensor(rate=log.rate),
        grip=grip,
        base=base,
        load=load,
        name=name,
        source="<fit>",
    )


def _uses_load(log: Log, contact: Contact) -> bool:
    return log.load is not None and not contact.fixed_object


def _check_columns(log: Log, contact: Contact) -> None:
    """The log has the inputs that move this contact."""
    if contact.fixed_object:
        if log.load is not None and np.any(log.load != 0):
            msg = (
                f"{log.source}: the log has a nonzero load column but the contact's object is fixed "
                f'(M = "fixed"): a load on a fixed object is an error; give the object\'s mass M'
            )
            raise EstimationError(msg)
        if not log.has_base:
            msg = (
                f'{log.source}: no base column; a fixed object (M = "fixed") moves only through the base, '
                f"so the log must record the base position (column base, or base_column='NAME')"
            )
            raise EstimationError(msg)
    elif not (log.has_base or log.load is not None):
        msg = (
            f"{log.source}: neither a base nor a load column; the model needs the input that drove the "
            f"contact (column base, m, or column load, N)"
        )
        raise EstimationError(msg)
    if not np.any(np.nan_to_num(log.fn) > 0):
        msg = f"{log.source}: fn is never positive: the pad never touches the object, nothing to fit"
        raise EstimationError(msg)


def _tangential_force(scenario: Scenario, t: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
    """The measured tangential force of format v1 from the states, N (:func:`slipguard.model.tangential_force`)."""
    f_lim = scenario.grip(t) * scenario.mu_scale(t)
    return tangential_force(scenario.contact, x, scenario.base(t), scenario.base.derivative(t), f_lim)


def simulate_ft(scenario: Scenario, t: NDArray[np.float64], tol: Tolerance = DEFAULT_TOLERANCE) -> NDArray[np.float64]:
    """The simulated tangential force at times ``t`` (s, from 0), N."""
    x, _ = integrate_states(scenario, t, tol)
    return _tangential_force(scenario, t, x)


def _ordered(start: Contact, values: Mapping[str, float], *, lower_mu_d: bool = False) -> Contact:
    """``start`` with ``values``, built with mu_d <= mu_s (a :class:`Contact` refuses mu_d > mu_s).

    Where mu_d would pass mu_s, mu_s is raised to mu_d (the fit's rule where a
    fitted mu_d passes a kept mu_s) or, with ``lower_mu_d``, mu_d is lowered to
    mu_s (a fixed mu_s, met by a bound to within rounding).
    """
    mu_s, mu_d = values.get("mu_s", start.mu_s), values.get("mu_d", start.mu_d)
    if mu_d > mu_s:
        values = {**values, "mu_d": mu_s} if lower_mu_d else {**values, "mu_s": mu_d}
    return start.replace(**values)


@dataclass(frozen=True)
class _Coordinates:
    """Log coordinates of the free parameters: x_i = ln(theta_i / theta_i,start), 0 at the start.

    Every parameter is positive (a free parameter of format v1 allowed to be
    0 is fitted > 0, down to 1e-3 of its start; up to 1e3 times it), relative changes are what
    matter (sigma0 is 1e4 N/m, nu0 1e-3 m/s), and a trust region of radius 1
    at the start limits the first steps to a factor e.  With both mu_s and
    mu_d free, mu_d's coordinate is ln of the ratio mu_d / mu_s, bounded
    above by ln 1: the format's mu_d <= mu_s holds by construction.
    """

    free: tuple[str, ...]
    start: Contact
    ratio: bool  # mu_d's coordinate is the ratio mu_d / mu_s

    @classmethod
    def build(cls, free: tuple[str, ...], start: Contact) -> _Coordinates:
        for name in free:
            if not getattr(start, name) > 0:
                msg = (
                    f"contact.{name} = {getattr(start, name)!r} cannot start a fit (it is fitted in "
                    f"log coordinates); give a positive first guess"
                )
                raise EstimationError(msg)
        return cls(free, start, "mu_s" in free and "mu_d" in free)

    def _origin(self, name: str) -> float:
        if self.ratio and name == "mu_d":
            return self.start.mu_d / self.start.mu_s
        return float(getattr(self.start, name))

    def x0(self) -> NDArray[np.float64]:
        return np.zeros(len(self.free))

    def encode(self, contact: Contact) -> NDArray[np.float64]:
        """The coordinates of a contact's free parameters."""
        theta = {n: float(getattr(contact, n)) for n in self.free}
        if self.ratio:
            theta["mu_d"] = contact.mu_d / contact.mu_s
        return np.array([math.log(theta[n] / self._origin(n)) for n in self.free])

    def values(self, x: NDArray[np.float64]) -> dict[str, float]:
        theta = {n: self._origin(n) * math.exp(float(v)) for n, v in zip(self.free, x, strict=True)}
        if self.ratio:
            theta["mu_d"] = theta["mu_d"] * theta["mu_s"]
        return theta

    def contact(self, x: NDArray[np.float64]) -> Contact:
        return _ordered(self.start, self.values(x), lower_mu_d="mu_s" not in self.free)

    def bounds(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        lo = np.full(len(self.free), math.log(_TINY))
        hi = np.full(len(self.free), -math.log(_TINY))
        if "mu_d" in self.free:  # mu_d <= mu_s: the ratio <= 1, or mu_d <= the fixed mu_s
            top = 1.0 if self.ratio else self.start.mu_s
            hi[self.free.index("mu_d")] = math.log(top / self._origin("mu_d"))
        elif "mu_s" in self.free:  # mu_s >= the fixed mu_d
            lo[self.free.index("mu_s")] = math.log(self.start.mu_d / self.start.mu_s)
        return lo, hi

    def dtheta_dx(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        """Jacobian of the physical parameters with respect to the coordinates."""
        theta = self.values(x)
        g = np.diag([theta[n] for n in self.free])
        if self.ratio:  # mu_d = r mu_s: d mu_d / d x_r = d mu_d / d x_s = mu_d
            g[self.free.index("mu_d"), self.free.index("mu_s")] = theta["mu_d"]
        return g


def _check_free(free: Sequence[str] | str, contact: Contact) -> tuple[str, ...]:
    """The free parameters as a tuple of unique known names, or one clear error."""
    names = tuple(n.strip() for n in free.split(",")) if isinstance(free, str) else tuple(free)
    names = tuple(n for n in names if n)
    if not names:
        msg = f"no free parameter given; expected some of {', '.join(FITTABLE)}"
        raise EstimationError(msg)
    for name in names:
        if name == "M":
            msg = 'M cannot be fitted (it is fixed, a mass or "fixed"); free some of ' + ", ".join(FITTABLE)
            raise EstimationError(msg)
        if name not in FITTABLE:
            msg = f"unknown parameter {name!r} in the free set; expected some of {', '.join(FITTABLE)}"
            raise EstimationError(msg)
        if contact.rigid_pad and name in _PAD:
            msg = f"{name} cannot be fitted with a rigid pad (the pad's m, k, beta are unused)"
            raise EstimationError(msg)
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        msg = f"parameter(s) {', '.join(dupes)} given twice in the free set"
        raise EstimationError(msg)
    return names


class _Problem:
    """Residuals and their forward-difference Jacobian (columns on threads)."""

    def __init__(
        self, replay: Scenario, coords: _Coordinates, measured: NDArray[np.float64], tol: Tolerance, workers: int
    ) -> None:
        self.replay = replay
        self.coords = coords
        self.t = np.asarray(replay.grip.components[0].params["t"], dtype=float)
        self.valid = np.isfinite(measured)
        self.target = measured[self.valid]
        self.tol = tol
        self.workers = workers
        self.nfev = 0
        self._cache: tuple[bytes, NDArray[np.float64]] | None = None

    def simulate(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        scenario = self.replay.replace(contact=self.coords.contact(x))
        ft = simulate_ft(scenario, self.t, self.tol)
        if not np.all(np.isfinite(ft)):
            msg = f"the simulation diverged at {self.coords.values(x)}; start the fit nearer to plausible values"
            raise EstimationError(msg)
        return ft

    def residuals(self, x: NDArray[np.float64]) -> NDArray[np.float64]:
        key = np.asarray(x, dtype=float).tobytes()
        if self._cache is not None and self._cache[0] == key:
            return self._cache[1]
        r = self.simulate(x)[self.valid] - self.target
        self.nfev += 1
        self._cache = (key, r)
        return r

    def jacobian(self, x: NDArray[np.float64], only: Sequence[int] | None = None) -> NDArray[np.float64]:
        """Forward differences of the residuals in the coordinates (all, or the columns ``only``)."""
        r0 = self.residuals(x)
        _, hi = self.coords.bounds()
        cols_at = list(range(x.size)) if only is None else list(only)
        steps = np.array([-_DIFF_STEP if x[i] + _DIFF_STEP > hi[i] else _DIFF_STEP for i in cols_at])
        shifted = [x + np.eye(x.size)[i] * h for i, h in zip(cols_at, steps, strict=True)]
        self.nfev += len(shifted)
        if self.workers > 1:
            with ThreadPoolExecutor(max_workers=self.workers) as pool:
                cols = list(pool.map(lambda xi: self.simulate(xi)[self.valid] - self.target, shifted))
        else:
            cols = [self.simulate(xi)[self.valid] - self.target for xi in shifted]
        return np.column_stack([(c - r0) / h for c, h in zip(cols, steps, strict=True)])
