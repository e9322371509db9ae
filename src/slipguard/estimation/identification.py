"""Identification of the contact's parameters from a recorded log (docs/method.md, section 5).

The log's inputs (the measured normal force, the base position, the load when
the log has them) drive the model; its free parameters are fitted by
nonlinear least squares on the simulated against the measured tangential
force, with standard errors from the Jacobian at the solution and a verdict,
per parameter, on whether the log determines it at all.  See
docs/identification.md for the formulation, the choices and what each kind of
log excites (measured).
"""

from __future__ import annotations

import json
import math
import os
import time
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from slipguard.errors import EstimationError
from slipguard.io.logs import Log
from slipguard.io.tables import atomic_path
from slipguard.model.lugre import friction_force, stribeck
from slipguard.scenario.schema import Contact, Scenario, Sensor
from slipguard.scenario.signals import Component, Signal
from slipguard.sim.simulate import DEFAULT_TOLERANCE, Tolerance, integrate_states

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = [
    "fit",
    "FitResult",
    "fit_scenario",
    "scenario_toml",
    "FITTABLE",
    "DEFAULT_FREE",
    "REL_SE_LIMIT",
    "CORR_LIMIT",
    "FOLLOW_CORR",
    "MISFIT_RATIO",
    "START_SPREAD",
    "FN_CUTOFF",
    "MISFIT_REFUSE",
    "MISFIT_SIGNAL",
    "KEEP",
    "FitRefusedError",
]

#: parameters that may be fitted (M is fixed, a number or "fixed")
FITTABLE = ("m", "k", "beta", "sigma0", "sigma1", "sigma2", "mu_s", "mu_d", "nu0")
#: the default free set: the friction parameters of the LuGre model
DEFAULT_FREE = ("sigma0", "sigma1", "mu_s", "mu_d", "nu0")
#: a parameter whose relative standard error exceeds this is poorly determined
REL_SE_LIMIT = 0.05
#: a parameter this correlated with another (|r| >=) is poorly determined
CORR_LIMIT = 0.999
#: a parameter this correlated with a poorly determined one (|r| >=) is poorly determined too
FOLLOW_CORR = 0.95
#: a residual RMS above this multiple of ft's noise level (estimated from the log) gets a warning
MISFIT_RATIO = 1.2
#: a residual RMS above this multiple of ft's noise level ...
MISFIT_REFUSE = 5.0
#: ... and above this fraction of the RMS of the measured ft is a fit refused (the model cannot reproduce the log)
MISFIT_SIGNAL = 0.05
#: what a fit writes: only the determined parameters (the others at their start), or all of them
KEEP = ("determined", "all")
#: the optimiser's stopping tolerances: a relative change of the cost below _FTOL changes chi^2 by less
#: than 1e-6 n, a relative step below _XTOL is far below the smallest relative standard error measured (6e-5)
_FTOL, _XTOL, _GTOL = 1e-6, 1e-6, 1e-8
#: the integrator tolerance of the search (the polish and the verdicts use the one asked for)
_ROUGH = Tolerance(rtol=1e-4, velocity=1e-13, bristle=1e-12)
#: an estimate this close to a bound (in the log coordinates, i.e. a relative 1 %) ran to it
_AT_BOUND = 0.01
#: extra starting points are drawn within this factor of the given one
START_SPREAD = 1.5
#: default cut-off of the zero-phase low-pass applied to the measured fn, Hz
FN_CUTOFF = 50.0
#: the pad's parameters, unused with a rigid pad
_PAD = ("m", "k", "beta")
#: forward-difference step of the Jacobian in the log coordinates (a relative change)
_DIFF_STEP = 1e-4
#: bounds of a parameter, relative to its start: [_TINY, 1 / _TINY]
_TINY = 1e-3
#: singular values of the column-normalised Jacobian below this (relative) are a null direction
_NULL_RCOND = 1e-8


# ----------------------------------------------------------------------------
# the result


@dataclass(frozen=True, eq=False)
class FitResult:
    """The outcome of :func:`fit`.

    Attributes
    ----------
    contact : Contact
        The fitted contact (the fixed parameters as given).
    estimates : dict of str to float
        Fitted value of each free parameter, SI units.
    std_errors : dict of str to float
        Standard error of each estimate, same units (``inf`` when the log
        does not constrain it at all).
    well_determined : dict of str to bool
        False where the log cannot determine the parameter (see ``reasons``).
    rms : float
        Root mean square of the residual (simulated minus measured ft), N.
    n_samples : int
        Samples in the fit (lost samples left out).
    simulated : ndarray
        Simulated ft at the solution, N, one per log sample.
    t : ndarray
        Log times, s.
    measured : ndarray
        Measured ft, N (NaN at lost samples).
    fn : ndarray
        The normal force that drove the model, N (smoothed as asked).
    start : Contact
        The starting point of the fit.
    correlation : ndarray, shape (p, p)
        Correlation matrix of the estimates, in the order of ``free``.
    reasons : dict of str to str
        Why a parameter is poorly determined ("" when it is well determined).
    free : tuple of str
        The free parameters, in order.
    nfev : int
        Simulations run by the optimiser (Jacobian columns included).
    elapsed : float
        Wall-clock time of the fit, s.
    message : str
        The optimiser's termination message.
    inputs : Scenario
        The scenario that replays the log's inputs with the fitted contact.
    source : str
        The log's source, for labels.
    noise : float
        White-noise std of the measured ft estimated from the log itself, N.
    warnings : tuple of str
        What makes the whole fit suspect (a residual far above the noise:
        a local minimum, or a model that cannot reproduce the log).
    written : tuple of str
        The free parameters whose fitted values are in ``contact`` (with
        ``keep="determined"``, the well determined ones, refitted with the
        others at their start; with ``keep="all"``, every one).
    keep : str
        ``"determined"`` or ``"all"`` (see :func:`fit`).
    rms_all : float
        Residual RMS of the fit with every free parameter at its estimate, N
        (``rms`` is that of ``contact``, the model handed over).
    notes : tuple of str
        How the start was set from the log, what was refitted, the object
        set for detection, the detector check.
    """

    contact: Contact
    estimates: dict[str, float]
    std_errors: dict[str, float]
    well_determined: dict[str, bool]
    rms: float
    n_samples: int
    simulated: NDArray[np.float64]
    t: NDArray[np.float64]
    measured: NDArray[np.float64]
    fn: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    start: Contact = field(default_factory=Contact)
    correlation: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 0)))
    reasons: dict[str, str] = field(default_factory=dict)
    free: tuple[str, ...] = ()
    nfev: int = 0
    elapsed: float = 0.0
    message: str = ""
    inputs: Scenario | None = None
    source: str = "<log>"
    noise: float = 0.0
    warnings: tuple[str, ...] = ()
    written: tuple[str, ...] = ()
    keep: str = "all"
    rms_all: float = math.nan
    notes: tuple[str, ...] = ()

    @property
    def relative_errors(self) -> dict[str, float]:
        """Relative standard error of each estimate (``inf`` for an estimate of 0)."""
        return {n: _relative(self.std_errors[n], self.estimates[n]) for n in self.free}

    def summary(self) -> str:
        """One line per parameter (estimate, standard error, verdict), then the residual RMS."""
        lines = []
        width = max((len(n) for n in self.free), default=4)
        for name in self.free:
            value, se = self.estimates[name], self.std_errors[name]
            rel = _relative(se, value)
            rel_text = f"{100 * rel:.2g} %" if math.isfinite(rel) else "inf"
            verdict = "determined" if self.well_determined[name] else f"POORLY DETERMINED ({self.reasons[name]})"
            written = getattr(self.contact, name)
            if name in self.written and not math.isclose(written, value, rel_tol=1e-9):
                fate = f"-> written at {written:.6g}, moved off its bound (see the notes)"
            elif name in self.written and not self.well_determined[name]:
                fate = f"-> written (--keep all): {written:.6g}"
            elif name in self.written:
                fate = f"-> written: {getattr(self.contact, name):.6g}"
            else:
                fate = f"-> NOT written: kept at its start {getattr(self.contact, name):.6g}"
            lines.append(f"{name:<{width}} = {value:.6g} +/- {se:.3g} ({rel_text})  {verdict}  {fate}")
        lines.append(f"residual RMS {self.rms:.4g} N of the model written (all free parameters at their "
                     f"estimates: {self.rms_all:.4g} N), ft noise level {self.noise:.3g} N, over {self.n_samples} "
                     f"samples; {self.nfev} simulations, {self.elapsed:.2f} s")  # fmt: skip
        lines += [f"note: {n}" for n in self.notes]
        lines += [f"warning: {w}" for w in self.warnings]
        return "\n".join(lines)

    def to_scenario(self, template: Scenario | None = None) -> Scenario:
        """A scenario with the fitted contact.

        Parameters
        ----------
        template : Scenario, optional
            Keep everything of this scenario but its ``[contact]``.  Without
            it: the log's inputs as ``table`` signals over the log's duration
            (replaying the fit), the sensor at the log's rate with the
            residual RMS as its tangential noise.
        """
        if template is not None:
            return template.replace(contact=self.contact)
        if self.inputs is None:  # pragma: no cover - fit always sets it
            msg = "this FitResult has no inputs to write; pass a template scenario"
            raise EstimationError(msg)
        sensor = Sensor(rate=self.inputs.sensor.rate, noise_t=float(self.rms))
        return self.inputs.replace(contact=self.contact, sensor=sensor)

    def to_scenario_toml(self, template: Scenario | None = None) -> str:
        """The scenario of :meth:`to_scenario` as format-v1 TOML (loadable by ``load_scenario``).

        Parameters
        ----------
        template : Scenario, optional
            The scenario whose sensor, inputs and truth are kept (see :meth:`to_scenario`).
        """
        return scenario_toml(self.to_scenario(template))

    def write_scenario(self, path: str | Path, template: Scenario | None = None) -> Path:
        """Write :meth:`to_scenario_toml` to ``path`` atomically (no partial file on error).

        Parameters
        ----------
        path : str or Path
            The scenario file to write.
        template : Scenario, optional
            The scenario whose sensor, inputs and truth are kept (see :meth:`to_scenario`).
        """
        text = self.to_scenario_toml(template)
        path = Path(path)
        with atomic_path(path) as tmp:
            Path(tmp).write_text(text, encoding="utf-8")
        return path

    def plot(self, path: str | Path | None = None) -> Figure:
        """Report figure: measured and simulated ft with fn, and the residual below.

        Parameters
        ----------
        path : str or Path, optional
            Where to save the figure (closing it).
        """
        from slipguard.plotting import STYLE, _drawn, draw_measured, label_panel, legend_right, new_figure, styled

        def draw() -> Figure:
            fig, (ax, ax_r) = new_figure(2, title=f"fit of {Path(self.source).name}: {', '.join(self.free)}")
            draw_measured(ax, self.t, self.measured, self.simulated, true_label="ft simulated (fit)")
            ax.set_ylabel("ft (N)")
            twin = ax.twinx()
            twin.plot(self.t, self.fn, color=STYLE.color("fn"), lw=1.0, alpha=0.8, label="fn (model input, right)")
            twin.set_ylabel("fn (N)")
            twin.grid(False)
            # fn from 0 to a little above its largest value: its noise stays noise, not the panel's main curve
            fn = np.asarray(self.fn, dtype=float)
            fn = fn[np.isfinite(fn)]
            lo = min(0.0, float(fn.min())) if fn.size else 0.0
            hi = max(0.0, float(fn.max())) if fn.size else 1.0
            pad = 0.1 * (hi - lo) if hi > lo else 1.0
            twin.set_ylim(lo - (pad if lo < 0 else 0.0), hi + pad)
            label_panel(ax, 0, "tangential force, measured and simulated")
            legend_right(ax, extra=[twin])
            ax_r.plot(self.t, self.measured - self.simulated, color=STYLE.color("residual"), lw=0.8,
                      label=f"residual, RMS {1e3 * self.rms:.3g} mN")  # fmt: skip
            ax_r.axhline(0.0, color=STYLE.color("threshold"), lw=0.6)
            ax_r.set_ylabel("measured − simulated (N)")
            ax_r.set_xlabel("time t (s)")
            label_panel(ax_r, 1, "residual")
            legend_right(ax_r)
            return fig

        return _drawn(styled(draw), path)


def _relative(se: float, value: float) -> float:
    return se / abs(value) if value != 0 else math.inf


class FitRefusedError(EstimationError):
    """A fit whose model cannot be handed over: it does not reproduce the log, or builds no detector.

    Parameters
    ----------
    message : str
        The reason, with a hint.
    result : FitResult, optional
        The fit that was refused (for diagnosis: its summary and figure).
    """

    def __init__(self, message: str, result: FitResult | None = None) -> None:
        super().__init__(message)
        self.result = result


# ----------------------------------------------------------------------------
# the model's inputs from the log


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


def fit_scenario(log: Log, contact: Contact, *, fn_cutoff: float | None = FN_CUTOFF) -> Scenario:
    """The scenario that replays a log's inputs: fn, and the base and the load where the log has them.

    Time is shifted to start at 0 and the base to start at 0 (the model
    starts at rest with the pad at the base; it is invariant to a shift of
    the base).

    Parameters
    ----------
    log : Log
        The recorded log.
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
    _check_columns(log, contact)
    t = np.asarray(log.t - log.t[0], dtype=float)
    grip = _table(t, smooth_fn(t, np.asarray(log.fn), fn_cutoff))
    base = _table(t, np.asarray(log.base - log.base[0])) if log.has_base else Signal()
    load = _table(t, np.asarray(log.load)) if _uses_load(log, contact) else Signal()
    name = f"replay of {log.source}"
    return Scenario(duration=float(t[-1]), contact=contact, sensor=Sensor(rate=log.rate), grip=grip, base=base,
                    load=load, name=name, source="<fit>")  # fmt: skip


def _uses_load(log: Log, contact: Contact) -> bool:
    return log.load is not None and not contact.fixed_object


def _check_columns(log: Log, contact: Contact) -> None:
    """The log has the inputs that move this contact."""
    if contact.fixed_object:
        if log.load is not None and np.any(log.load != 0):
            msg = (f"{log.source}: the log has a nonzero load column but the contact's object is fixed "
                   f"(M = \"fixed\"): a load on a fixed object is an error; give the object's mass M")  # fmt: skip
            raise EstimationError(msg)
        if not log.has_base:
            msg = (f"{log.source}: no base column; a fixed object (M = \"fixed\") moves only through the base, "
                   f"so the log must record the base position (column base, or --base-column)")  # fmt: skip
            raise EstimationError(msg)
    elif not (log.has_base or log.load is not None):
        msg = (f"{log.source}: neither a base nor a load column; the model needs the input that drove the "
               f"contact (column base, m, or column load, N)")  # fmt: skip
        raise EstimationError(msg)
    if not np.any(np.nan_to_num(log.fn) > 0):
        msg = f"{log.source}: fn is never positive: the pad never touches the object, nothing to fit"
        raise EstimationError(msg)


def _tangential_force(scenario: Scenario, t: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
    """The measured tangential force of format v1 from the states, N."""
    c = scenario.contact
    if c.rigid_pad:
        v = x[:, 1] - x[:, 3]
        fn = scenario.grip(t)
        s = np.where(fn > 0, stribeck(v, np.maximum(fn, 1e-300), c.mu_s, c.mu_d, c.nu0), 0.0)
        return -friction_force(v, x[:, 4], s, c.sigma0, c.sigma1, c.sigma2)
    return c.k * (x[:, 0] - scenario.base(t)) + c.beta * (x[:, 1] - scenario.base.derivative(t))


def simulate_ft(scenario: Scenario, t: NDArray[np.float64], tol: Tolerance = DEFAULT_TOLERANCE) -> NDArray[np.float64]:
    """The simulated tangential force at times ``t`` (s, from 0), N."""
    x, _ = integrate_states(scenario, t, tol)
    return _tangential_force(scenario, t, x)


# ----------------------------------------------------------------------------
# the free parameters and their log coordinates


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
                msg = (f"contact.{name} = {getattr(start, name)!r} cannot start a fit (it is fitted in "
                       f"log coordinates); give a positive first guess")  # fmt: skip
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
        theta = {n: self._origin(n) * math.exp(float(v)) for n, v in zip(self.free, x)}
        if self.ratio:
            theta["mu_d"] = theta["mu_d"] * theta["mu_s"]
        return theta

    def contact(self, x: NDArray[np.float64]) -> Contact:
        return self.start.replace(**self.values(x))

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
            msg = "M cannot be fitted (it is fixed, a mass or \"fixed\"); free some of " + ", ".join(FITTABLE)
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


# ----------------------------------------------------------------------------
# the least-squares problem


class _Problem:
    """Residuals and their forward-difference Jacobian (columns on threads)."""

    def __init__(self, replay: Scenario, coords: _Coordinates, measured: NDArray[np.float64],
                 tol: Tolerance, workers: int) -> None:  # fmt: skip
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
        shifted = [x + np.eye(x.size)[i] * h for i, h in zip(cols_at, steps)]
        self.nfev += len(shifted)
        if self.workers > 1:
            with ThreadPoolExecutor(max_workers=self.workers) as pool:
                cols = list(pool.map(lambda xi: self.simulate(xi)[self.valid] - self.target, shifted))
        else:
            cols = [self.simulate(xi)[self.valid] - self.target for xi in shifted]
        return np.column_stack([(c - r0) / h for c, h in zip(cols, steps)])


def _covariance(jac: NDArray[np.float64], s2: float) -> NDArray[np.float64]:
    """s^2 (J^T J)^-1 through the SVD of the column-normalised J; a null direction gives inf."""
    norms = np.linalg.norm(jac, axis=0)
    p = jac.shape[1]
    cov = np.full((p, p), np.nan)
    live = norms > 0
    if not live.any():
        np.fill_diagonal(cov, np.inf)
        return cov
    jn = jac[:, live] / norms[live]
    _, sv, vt = np.linalg.svd(jn, full_matrices=False)
    null = sv < _NULL_RCOND * sv[0]
    inv = np.where(null, 0.0, 1.0 / np.where(null, 1.0, sv) ** 2)
    cn = (vt.T * inv) @ vt
    # parameters taking part in a null direction are not determined at all
    in_null = np.any(np.abs(vt[null]) > 0.1, axis=0) if null.any() else np.zeros(live.sum(), dtype=bool)
    sub = s2 * cn / np.outer(norms[live], norms[live])
    idx = np.flatnonzero(live)
    cov[np.ix_(idx, idx)] = sub
    for k, i in enumerate(idx):
        if in_null[k]:
            cov[i, :] = cov[:, i] = np.nan
            cov[i, i] = np.inf
    for i in np.flatnonzero(~live):
        cov[i, i] = np.inf
    return cov


def _verdicts(free: tuple[str, ...], est: dict[str, float], se: dict[str, float],
              corr: NDArray[np.float64]) -> tuple[dict[str, bool], dict[str, str]]:  # fmt: skip
    """Well determined or not, and why not, per parameter.

    Poorly determined: a null Jacobian direction; a relative standard error
    above :data:`REL_SE_LIMIT`; a correlation of at least :data:`CORR_LIMIT`
    with another parameter; or, in a second pass, a correlation of at least
    :data:`FOLLOW_CORR` with a poorly determined one (its precision then
    rests on a linearisation along a direction the log does not pin down;
    measured on a load ramp: mu_s at 4.4 % RSE but 24 % off, tied to nu0 by
    r = -0.97).
    """
    why: dict[str, str] = {}
    for i, name in enumerate(free):
        rel = _relative(se[name], est[name])
        others = [(abs(corr[i, j]), free[j]) for j in range(len(free)) if j != i and np.isfinite(corr[i, j])]
        worst = max(others, default=(0.0, ""))
        if not math.isfinite(se[name]):
            why[name] = "the log does not excite it: its Jacobian column is null or in a null direction"
        elif rel > REL_SE_LIMIT:
            why[name] = f"relative standard error {100 * rel:.3g} % > {100 * REL_SE_LIMIT:g} %"
        elif worst[0] >= CORR_LIMIT:
            why[name] = f"correlation {worst[0]:.5f} with {worst[1]} >= {CORR_LIMIT:g}"
        else:
            why[name] = ""
    poor = [j for j, n in enumerate(free) if why[n]]
    for i, name in enumerate(free):
        ties = [(abs(corr[i, j]), free[j]) for j in poor if np.isfinite(corr[i, j])]
        worst = max(ties, default=(0.0, ""))
        if not why[name] and worst[0] >= FOLLOW_CORR:
            why[name] = f"correlation {worst[0]:.3f} with the poorly determined {worst[1]} >= {FOLLOW_CORR:g}"
    return {n: not why[n] for n in free}, why


def _noise_level(ft: NDArray[np.float64]) -> float:
    """White-noise std of the measured ft, N: MAD of successive differences / (0.6745 sqrt 2)."""
    d = np.diff(ft)
    d = d[np.isfinite(d)]
    if d.size < 2:
        return 0.0
    return float(np.median(np.abs(d - np.median(d)))) / (0.6745 * math.sqrt(2.0))


def fit(
    log: Log,
    contact: Contact,
    free: Sequence[str] | str = DEFAULT_FREE,
    *,
    fn_cutoff: float | None = FN_CUTOFF,
    tol: Tolerance = DEFAULT_TOLERANCE,
    max_nfev: int = 100,
    workers: int | None = None,
    starts: int = 3,
    seed: int = 0,
    keep: str = "determined",
    object_mass: float | str | None = None,
    mu_from_log: bool = True,
    refuse: bool = True,
) -> FitResult:
    """Fit the free parameters of a contact to a recorded log by nonlinear least squares.

    The log's measured fn (smoothed, see :func:`smooth_fn`), base (when the
    log has one) and load (when it has one) drive the model as ``table``
    signals; the free parameters minimise the sum of squares of simulated
    minus measured ft over the samples that are not lost
    (``scipy.optimize.least_squares``, trust-region reflective, bounds of
    format v1, log coordinates relative to the starting values).

    Parameters
    ----------
    log : Log
        The recorded log (``t``, ``ft``, ``fn``; ``base`` and ``load`` optional).
    contact : Contact
        The starting point of the free parameters and the values of the
        fixed ones.
    free : sequence of str, or str
        Free parameters, any subset of :data:`FITTABLE` (a string is split
        at commas).
    fn_cutoff : float or None
        Cut-off of the zero-phase low-pass on fn, Hz (None: raw samples).
    tol : Tolerance
        Integrator tolerances of each simulation.
    max_nfev : int
        Most iterations of the optimiser (each simulates the log
        ``1 + len(free)`` times).
    workers : int, optional
        Threads computing the Jacobian's columns (default: the cores).
    starts : int
        Most starting points: the given one, then others within a factor
        :data:`START_SPREAD` of it, tried only when the first fit does not
        reach the noise.  The best fit is kept; a parameter on which another
        fit, as good within the 95 % confidence region (Delta chi^2),
        disagrees by more than two standard errors is poorly determined.
    seed : int
        Seed of the extra starting points.
    keep : {"determined", "all"}
        What the returned ``contact`` holds: ``"determined"`` (default) the
        well determined parameters, refitted with the others (poorly
        determined, or run to a bound) at their start values; ``"all"``
        every estimate.
    object_mass : float or "fixed", optional
        The object of the returned contact (its ``M``, kg), for detection
        on another object than the log's (a held-object exploration used on
        a free object); the fit itself uses ``contact.M``.
    mu_from_log : bool
        Start mu_d (and mu_s, scaled alike) from the log's sliding plateau,
        where the log is an exploration (:func:`~slipguard.estimation.exploration.read_breakaway`).
    refuse : bool
        Raise :class:`FitRefusedError` for a model that cannot be handed
        over (see Raises).  False: return it with the reason in ``warnings``.

    Returns
    -------
    FitResult

    Raises
    ------
    EstimationError
        An unknown or empty free set, a log lacking the needed columns, or a
        fit that fails.
    FitRefusedError
        The residual RMS of the model written stays above
        :data:`MISFIT_REFUSE` times ft's noise and above
        :data:`MISFIT_SIGNAL` of the RMS of ft (the model cannot reproduce
        the log: a wrong model family, free or fixed object, or a wrong
        mass); no free parameter is determined; or the model written builds
        no slip detector.
    """
    t_start = time.perf_counter()
    if keep not in KEEP:
        msg = f"keep = {keep!r}; expected one of {', '.join(KEEP)}"
        raise EstimationError(msg)
    names = _check_free(free, contact)
    measured = np.asarray(log.ft, dtype=float)
    n = int(np.isfinite(measured).sum())
    if n <= len(names):
        msg = f"{log.source}: {n} samples for {len(names)} free parameters; expected more samples than parameters"
        raise EstimationError(msg)
    replay = fit_scenario(log, contact, fn_cutoff=fn_cutoff)
    notes: list[str] = []
    if mu_from_log:
        contact = _mu_start(log, contact, names, notes)
    coords = _Coordinates.build(names, contact)
    workers = max(1, min(workers or os.cpu_count() or 1, len(names)))
    problem = _Problem(replay, coords, measured, tol, workers)
    # the search runs at a looser integrator tolerance (half the time of a stiff contact's simulation, 1e-7 N
    # off); the best fit is then polished, and its Jacobian taken, at the tolerance asked for
    rough = _Problem(replay, coords, measured, _ROUGH, workers) if tol == DEFAULT_TOLERANCE else problem
    noise = _noise_level(measured)
    sols = []
    for k, x0 in enumerate(_starts(coords, starts, seed)):
        # the first fit gets the whole budget; the extra starts probe for rival minima (unless the first
        # reaches the noise with every parameter determined), with half of it each
        sols.append(_solve(rough, coords, max_nfev if k == 0 else max(1, max_nfev // 2),
                           _sliding_stage(rough, coords, x0)))  # fmt: skip
        if k == 0 and starts > 1 and _reached_noise(sols[0], n, noise) and all(_assess(rough, coords, sols).good.values()):
            # the rival check (rule 5) can only demote a parameter; with every one determined by rules 1-4 at
            # the noise there is no other minimum to look for (measured: on a load ramp with sigma0, sigma1, nu0
            # poorly determined, a single start also called mu_s determined, 26 % off)
            notes.append(f"the first start reached the noise (RMS {_rms(sols[0], n):.3g} N) with every parameter "
                         f"determined: the {starts - 1} other start(s) were not needed")  # fmt: skip
            break
    if rough is not problem:
        best = min(range(len(sols)), key=lambda i: float(sols[i].cost))
        polished = _solve(problem, coords, max_nfev, sols[best].x)
        sols[best] = polished if polished.status != 0 or sols[best].status == 0 else _keep_status(polished)
    full = _assess(problem, coords, sols)
    nfev = problem.nfev + (rough.nfev if rough is not problem else 0)
    written, sub, limits = names, full, {}
    if keep == "determined":
        written, sub, extra = _refit_determined(replay, measured, tol, workers, coords, full, max_nfev, notes)
        nfev += extra
    else:
        written, sub, limits, extra = _bound_scan(replay, measured, tol, workers, coords, full, max_nfev, noise,
                                                  notes)  # fmt: skip
        nfev += extra
    result = _result(log, problem, coords, full, sub, written, keep, nfev, noise, notes, object_mass, limits)
    result = _with_elapsed(result, time.perf_counter() - t_start)
    return _handover_checks(log, result, refuse)


def _misfit(rms: float, noise: float, measured: NDArray[np.float64]) -> bool:
    """A residual RMS far above the noise and a visible part of ft (:data:`MISFIT_REFUSE`, :data:`MISFIT_SIGNAL`)."""
    signal = float(np.sqrt(np.nanmean(measured**2)))
    return bool(noise > 0 and rms > MISFIT_REFUSE * noise and rms > MISFIT_SIGNAL * signal)


def _bound_scan(replay: Scenario, measured: NDArray[np.float64], tol: Tolerance, workers: int,
                coords: _Coordinates, full: _Assessed, max_nfev: int, noise: float,
                notes: list[str]) -> tuple[tuple[str, ...], _Assessed, dict[str, float], int]:  # fmt: skip
    """With ``keep="all"``: the parameters that ran to a bound moved off it, a decade at a time from their start.

    The log bounds such a parameter from one side only (sigma0 at 1e3 times
    its start: a contact stiffer than the model can tell), and a model at
    the bound may build no detector.  It is moved from its start a decade at
    a time towards its estimate, the other parameters refitted each time
    (from their estimates), and written at the first decade whose residual
    is within 20 % of the full fit's (or of the noise).  None fits: the
    written set leaves them out (they are at their start) and the misfit
    check refuses the model.  Returns the names written, the last refit,
    the values so set and the simulations it took.
    """
    start = coords.start
    at = [n for n in coords.free if full.why[n].startswith(("ran to its upper", "ran to its lower"))]
    rest = tuple(n for n in coords.free if n not in at)
    if not at:
        return coords.free, full, {}, 0
    direction = {n: math.copysign(1.0, math.log(full.est[n] / getattr(start, n))) for n in at}
    target = 1.2 * max(full.rms, noise)
    nfev, tried = 0, []
    trial = full
    for decade in range(1, int(round(-math.log10(_TINY)))):
        limits = {n: float(getattr(start, n)) * 10.0 ** (direction[n] * decade) for n in at}
        base = start.replace(**{n: full.est[n] for n in rest}, **limits)
        if base.mu_d > base.mu_s:
            base = base.replace(mu_s=base.mu_d)
        if rest:
            sub_coords = _Coordinates.build(rest, base)
            problem = _Problem(replay.replace(contact=base), sub_coords, measured, tol, max(1, min(workers, len(rest))))
            trial = _assess(problem, sub_coords, [_solve(problem, sub_coords, max(1, max_nfev // 3),
                                                         sub_coords.x0())])  # fmt: skip
            nfev += problem.nfev
            rms = trial.rms
        else:
            r = simulate_ft(replay.replace(contact=base), np.asarray(replay.grip.components[0].params["t"]), tol)
            rms = float(np.sqrt(np.nanmean((r - measured) ** 2)))
            nfev += 1
        tried.append(f"{', '.join(f'{n} = {v:.3g}' for n, v in limits.items())}: RMS {rms:.3g} N")
        if rms <= target:
            notes.append(f"{', '.join(at)} ran to a bound: moved from the start a decade at a time towards the "
                         f"estimate, {', '.join(rest) or 'nothing'} refitted ({'; '.join(tried)}), written at the "
                         f"first that fits to within 20 % of the full fit ({full.rms:.3g} N); the log bounds it "
                         f"from one side only")  # fmt: skip
            return coords.free, trial, limits, nfev
    notes.append(f"{', '.join(at)} ran to a bound and no decade short of it fits ({'; '.join(tried)}): "
                 f"left at the start")  # fmt: skip
    return rest, full, {}, nfev


def _keep_status(sol):  # type: ignore[no-untyped-def]
    """A polish that used its whole budget from a converged search: converged all the same (status 2)."""
    sol.status = 2
    return sol


def _with_elapsed(result: FitResult, elapsed: float) -> FitResult:
    from dataclasses import replace

    return replace(result, elapsed=elapsed)


def _rms(sol, n: int) -> float:  # type: ignore[no-untyped-def]
    return math.sqrt(2.0 * float(sol.cost) / n)


def _reached_noise(sol, n: int, noise: float) -> bool:  # type: ignore[no-untyped-def]
    """The fit converged (not at its evaluation limit) to a residual at the noise level."""
    return bool(sol.status > 0 and noise > 0 and _rms(sol, n) <= MISFIT_RATIO * noise)


def _mu_start(log: Log, contact: Contact, names: tuple[str, ...], notes: list[str]) -> Contact:
    """The start with mu_d from the log's sliding plateau (mu_s scaled alike), where the log is an exploration."""
    if "mu_d" not in names:
        return contact
    from slipguard.estimation.exploration import read_breakaway

    data = {"t": log.t, "ft": log.ft, "fn": log.fn, "base": log.base if log.has_base else None}
    try:
        point, _ = read_breakaway(data, contact, source=log.source)
    except EstimationError:
        return contact  # not an exploration: the given start
    mu_d = float(point.ratio_d)
    if not (math.isfinite(mu_d) and mu_d > 0):
        return contact
    mu_s = contact.mu_s
    if "mu_s" in names:
        mu_s = max(mu_d * contact.mu_s / contact.mu_d, float(point.ratio))
    mu_d = min(mu_d, mu_s)
    notes.append(f"start: mu_d = {mu_d:.4g} from the log's sliding plateau (given {contact.mu_d:.4g})"
                 + (f", mu_s = {mu_s:.4g} (given {contact.mu_s:.4g})" if "mu_s" in names else ""))  # fmt: skip
    return contact.replace(mu_d=mu_d, mu_s=mu_s)


def _starts(coords: _Coordinates, starts: int, seed: int) -> list[NDArray[np.float64]]:
    """The given start, then ``starts - 1`` more drawn within a factor 1.5 of it (log-uniform, seeded)."""
    if starts < 1:
        msg = f"starts = {starts} must be >= 1"
        raise EstimationError(msg)
    rng = np.random.default_rng(seed)
    lo, hi = coords.bounds()
    x0 = coords.x0()
    spread = math.log(START_SPREAD)
    return [x0] + [np.clip(x0 + rng.uniform(-spread, spread, x0.size), lo, hi) for _ in range(starts - 1)]


def _sliding_stage(problem: _Problem, coords: _Coordinates, x0: NDArray[np.float64]) -> NDArray[np.float64]:
    """Stage 1: the parameters of the steady sliding force (mu_d, sigma2) alone, the others at ``x0``.

    The sliding plateau (mu_d fn + sigma2 v) dominates the residual of a
    log that slides; fitted first, it stops a wrong mu_d from dragging the
    transient's parameters into a far local minimum (measured: an
    exploration started 25 % off in mu_d ended at rms 18 mN instead of 4 mN
    without this stage).  mu_d is fitted in log coordinates with mu_s
    raised to it where it would pass mu_s (mu_d <= mu_s).
    """
    from scipy.optimize import least_squares

    first = [n for n in coords.free if n in ("mu_d", "sigma2")]
    if not first or len(first) == len(coords.free):
        return x0
    start = coords.contact(x0)
    origin = np.array([getattr(start, n) for n in first])

    def contact(sub: NDArray[np.float64]) -> Contact:
        values = dict(zip(first, origin * np.exp(sub)))
        c = start.replace(**values)
        return c.replace(mu_s=max(c.mu_s, c.mu_d)) if "mu_s" in coords.free else c

    def residuals(sub: NDArray[np.float64]) -> NDArray[np.float64]:
        return problem.residuals(coords.encode(contact(sub)))

    hi = np.full(len(first), -math.log(_TINY))
    if "mu_d" in first and "mu_s" not in coords.free:
        hi[first.index("mu_d")] = math.log(start.mu_s / start.mu_d)
    sol = least_squares(residuals, np.zeros(len(first)), bounds=(np.full(len(first), math.log(_TINY)), hi),
                        method="trf", diff_step=_DIFF_STEP, max_nfev=20 * len(first), xtol=1e-6, ftol=1e-8)  # fmt: skip
    lo, hi_all = coords.bounds()
    return np.clip(coords.encode(contact(sol.x)), lo, hi_all)


def _solve(problem: _Problem, coords: _Coordinates, max_nfev: int, start: NDArray[np.float64]):  # type: ignore[no-untyped-def]
    from scipy.optimize import least_squares

    lo, hi = coords.bounds()
    x0 = np.clip(start, lo, hi)
    try:
        sol = least_squares(problem.residuals, x0, jac=problem.jacobian, bounds=(lo, hi), method="trf",
                            x_scale=1.0, max_nfev=max_nfev, xtol=_XTOL, ftol=_FTOL, gtol=_GTOL)  # fmt: skip
    except (ValueError, np.linalg.LinAlgError) as exc:
        msg = f"the fit failed: {exc}"
        raise EstimationError(msg) from exc
    if sol.status < 0 or not np.all(np.isfinite(sol.x)):
        msg = f"the fit failed: {sol.message}"
        raise EstimationError(msg)
    return sol


def _rivals(problem: _Problem, coords: _Coordinates, sols: list, best, s2: float,  # type: ignore[no-untyped-def]
            se: dict[str, float]) -> dict[str, str]:
    """Parameters on which another fit of as good a cost disagrees by more than two standard errors."""
    from scipy.stats import chi2

    p = len(coords.free)
    best_cost = 2.0 * float(best.cost)
    limit = float(chi2.ppf(0.95, p))
    est = coords.values(best.x)
    found: dict[str, str] = {}
    for other in sols:
        delta = (2.0 * float(other.cost) - best_cost) / s2
        if other is best or delta > limit:
            continue
        values = coords.values(other.x)
        for name in coords.free:
            gap = abs(values[name] - est[name])
            if name not in found and gap > 2.0 * se[name]:
                found[name] = (f"another start fits as well (delta chi2 = {delta:.2g} <= {limit:.3g}) with "
                               f"{name} = {values[name]:.4g}, {gap / se[name]:.3g} standard errors away")  # fmt: skip
    return found


@dataclass
class _Assessed:
    """One fit's solution, standard errors, correlation and verdicts."""

    sol: object
    x: NDArray[np.float64]
    est: dict[str, float]
    se: dict[str, float]
    corr: NDArray[np.float64]
    good: dict[str, bool]
    why: dict[str, str]
    rms: float
    warnings: list[str]
    fell: dict[str, str] = field(default_factory=dict)  # determined in the full fit, not in the refit


def _assess(problem: _Problem, coords: _Coordinates, sols: list) -> _Assessed:  # type: ignore[type-arg]
    """The best of ``sols`` with its uncertainties and the verdict per parameter (rules 1-5, and bounds)."""
    names = coords.free
    sol = min(sols, key=lambda s: float(s.cost))
    r = problem.residuals(sol.x)
    n, p = r.size, len(names)
    s2 = float(r @ r) / max(n - p, 1)
    # the Jacobian with respect to the physical parameters (mu_d, not the ratio)
    jac = np.asarray(sol.jac, dtype=float) @ np.linalg.inv(coords.dtheta_dx(sol.x))
    cov = _covariance(jac, s2)
    se_arr = np.sqrt(np.maximum(np.diag(cov), 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = cov / np.outer(se_arr, se_arr)
    corr[~np.isfinite(corr)] = np.nan
    np.fill_diagonal(corr, 1.0)
    est = coords.values(sol.x)
    se = {name: float(se_arr[i]) for i, name in enumerate(names)}
    good, why = _verdicts(names, est, se, corr)
    for name, reason in _rivals(problem, coords, sols, sol, s2, se).items():
        if good[name]:
            good[name], why[name] = False, reason
    for name, reason in _at_bounds(coords, sol.x).items():
        good[name], why[name] = False, reason
    warnings = []
    if sol.status == 0:
        warnings.append(f"the optimiser stopped at its evaluation limit ({sol.message})")
    return _Assessed(sol, np.asarray(sol.x, dtype=float), {k: est[k] for k in names}, se, corr, good, why,
                     math.sqrt(float(r @ r) / n), warnings)  # fmt: skip


def _at_bounds(coords: _Coordinates, x: NDArray[np.float64]) -> dict[str, str]:
    """Parameters whose estimate ran to a bound of the fit (a relative 1 % from it)."""
    lo, hi = coords.bounds()
    values = coords.values(x)
    out: dict[str, str] = {}
    for i, name in enumerate(coords.free):
        if coords.ratio and name == "mu_d" and hi[i] - x[i] < _AT_BOUND:
            # mu_d = mu_s: no Stribeck drop in the log; it is mu_s that the log then does not determine
            out.setdefault("mu_s", f"ran to its bound mu_s = mu_d ({values['mu_d']:.4g}): the log shows no "
                                   f"Stribeck drop")  # fmt: skip
        elif name == "mu_d" and hi[i] - x[i] < _AT_BOUND:
            out[name] = f"ran to its bound mu_d <= mu_s (the fixed mu_s = {coords.start.mu_s:.4g}): free mu_s too"
        elif name == "mu_s" and "mu_d" not in coords.free and x[i] - lo[i] < _AT_BOUND:
            out[name] = f"ran to its bound mu_s >= mu_d (the fixed mu_d = {coords.start.mu_d:.4g}): free mu_d too"
        elif hi[i] - x[i] < _AT_BOUND or x[i] - lo[i] < _AT_BOUND:
            side, bound = ("upper", hi[i]) if hi[i] - x[i] < _AT_BOUND else ("lower", lo[i])
            limit = coords._origin(name) * math.exp(float(bound))
            out[name] = (f"ran to its {side} bound {limit:.4g} (the fit allows {_TINY:g} to {1 / _TINY:g} times "
                         f"its start): the log does not hold it")  # fmt: skip
    return out


def _refit_determined(replay: Scenario, measured: NDArray[np.float64], tol: Tolerance, workers: int,
                      coords: _Coordinates, full: _Assessed, max_nfev: int,
                      notes: list[str]) -> tuple[tuple[str, ...], _Assessed, int]:  # fmt: skip
    """The determined parameters refitted with the others at their start, until no more fall out.

    Returns the names written, their assessment and the simulations it took.
    """
    names = coords.free
    kept = tuple(n for n in names if full.good[n])
    if kept == names:
        return names, full, 0
    fell = full.fell
    nfev = 0
    sub = full
    values = full.est
    for _ in range(len(names)):
        if not kept:
            return (), sub, nfev
        dropped = [n for n in names if n not in kept]
        base = coords.start.replace(**{n: values[n] for n in kept})
        if "mu_d" in kept and base.mu_d > base.mu_s:  # mu_s kept at a start below the fitted mu_d
            base = base.replace(mu_s=base.mu_d)
            notes.append(f"mu_s raised from its start to mu_d = {base.mu_d:.4g} (mu_d <= mu_s)")
        sub_coords = _Coordinates.build(kept, base)
        problem = _Problem(replay.replace(contact=base), sub_coords, measured, tol, max(1, min(workers, len(kept))))
        sol = _solve(problem, sub_coords, max_nfev, sub_coords.x0())
        sub = _assess(problem, sub_coords, [sol])
        nfev += problem.nfev
        notes.append(f"refitted {', '.join(kept)} with {', '.join(dropped)} at the start: RMS {sub.rms:.4g} N")
        newly = tuple(n for n in kept if not sub.good[n])
        if not newly:
            break
        for name in newly:
            fell[name] = f"determined with the others free, but not with them at the start: {sub.why[name]}"
        values = sub.est
        kept = tuple(n for n in kept if sub.good[n])
    return kept, sub, nfev


def _result(log: Log, problem: _Problem, coords: _Coordinates, full: _Assessed, sub: _Assessed,
            written: tuple[str, ...], keep: str, nfev: int, noise: float, notes: list[str],
            object_mass: float | str | None, limits: dict[str, float]) -> FitResult:  # fmt: skip
    names = coords.free
    est, se, good, why = dict(full.est), dict(full.se), dict(full.good), dict(full.why)
    for name, reason in full.fell.items():
        good[name], why[name] = False, reason
    for name in written:  # the values written come from the refit (the same fit with keep="all")
        if name in sub.est:
            est[name], se[name], good[name], why[name] = sub.est[name], sub.se[name], sub.good[name], sub.why[name]
    contact = coords.start.replace(**{n: est[n] for n in written if n not in limits}, **limits)
    if contact.mu_d > contact.mu_s:
        contact = contact.replace(mu_s=contact.mu_d)
    simulated = simulate_ft(problem.replay.replace(contact=contact), problem.t, problem.tol)
    r = simulated[problem.valid] - problem.target
    rms = math.sqrt(float(r @ r) / r.size)
    if object_mass is not None:
        contact = contact.replace(M=object_mass)
        notes.append(f"object set for detection: M = {object_mass!r} (the fit used M = {coords.start.M!r})")
    corr = full.corr
    warnings = list(full.warnings) + [w for w in sub.warnings if w not in full.warnings]
    from slipguard.estimation.exploration import MU_PLAUSIBLE

    for name in ("mu_s", "mu_d"):
        value = float(getattr(contact, name))
        if name in written and not MU_PLAUSIBLE[0] <= value <= MU_PLAUSIBLE[1]:
            why_not = "" if good[name] else f" ({why[name]})"
            warnings.append(f"{name} = {value:.4g} written is far outside plausible friction ({MU_PLAUSIBLE[0]:g} "
                            f"to {MU_PLAUSIBLE[1]:g}){why_not}")  # fmt: skip
    if noise > 0 and rms > MISFIT_RATIO * noise:
        warnings.append(f"the residual RMS {rms:.3g} N is {rms / noise:.2g} x the noise of ft ({noise:.3g} N): a "
                        f"local minimum (start elsewhere) or a model that cannot reproduce this log; "
                        f"the standard errors are not to be trusted")  # fmt: skip
    return FitResult(
        contact=contact, estimates={k: est[k] for k in names}, std_errors=se, well_determined=good,
        rms=rms, n_samples=int(problem.valid.sum()), simulated=simulated, t=np.asarray(log.t, dtype=float),
        measured=np.asarray(log.ft, dtype=float), fn=problem.replay.grip(problem.t), start=coords.start,
        correlation=corr, reasons=why, free=names, nfev=nfev, elapsed=0.0, message=str(getattr(full.sol, "message", "")),
        inputs=problem.replay.replace(contact=contact), source=log.source, noise=noise, warnings=tuple(warnings),
        written=written, keep=keep, rms_all=full.rms, notes=tuple(notes),
    )  # fmt: skip


def _family_hint(log: Log, start: Contact) -> str:
    """Why a model might not reproduce the log, and what to try."""
    has_load = log.load is not None and bool(np.any(np.nan_to_num(log.load) != 0))
    if start.fixed_object:
        return ("the start's object is fixed (M = \"fixed\"): if the object was free (held, lifted, loaded), "
                "start from a contact with its mass M and give the log's load")  # fmt: skip
    if log.has_base and not has_load:
        return (f"the start's object is free (M = {start.M:g} kg) but the log has a base and no load: if the "
                f"finger slid over a fixed (held) object, start from a contact with M = \"fixed\" "
                f"(e.g. --contact explore-fn3; use --object-mass to detect on a free object later)")  # fmt: skip
    return (f"check the object's mass (M = {start.M:g} kg in the start) and the load's sign and units; "
            f"an object held fixed needs M = \"fixed\"")  # fmt: skip


def _handover_checks(log: Log, result: FitResult, refuse: bool) -> FitResult:
    """Refuse (or, with ``refuse=False``, flag) a model that cannot be handed over."""
    problems: list[str] = []
    ft = np.asarray(log.ft, dtype=float)
    signal = float(np.sqrt(np.nanmean(ft**2)))
    rule = (f"refused above {MISFIT_REFUSE:g} x the noise and {100 * MISFIT_SIGNAL:g} % of the RMS of ft "
            f"({signal:.3g} N)")  # fmt: skip
    if _misfit(result.rms_all, result.noise, ft):
        problems.append(
            f"{log.source}: the fit does not reproduce the log: residual RMS {result.rms_all:.3g} N, "
            f"{result.rms_all / result.noise:.3g} x the noise of ft ({result.noise:.3g} N), "
            f"{100 * result.rms_all / signal:.2g} % of ft; {rule}. A wrong model family (a free object fitted as "
            f"fixed or the reverse) or a wrong object mass: {_family_hint(log, result.start)}")  # fmt: skip
    elif _misfit(result.rms, result.noise, ft):
        dropped = [n for n in result.free if n not in result.written]
        problems.append(
            f"{log.source}: with only the determined parameters ({', '.join(result.written) or 'none'}) fitted and "
            f"{', '.join(dropped)} at the start, the model misfits the log (residual RMS {result.rms:.3g} N, "
            f"{result.rms / result.noise:.3g} x the noise; {rule}), while all the estimates fit to "
            f"{result.rms_all:.3g} N: the log needs what it cannot pin down ("
            + "; ".join(f"{n}: {result.reasons[n]}" for n in dropped)
            + "). Start from a contact nearer those estimates, fix them at values you trust (leave them out of "
              "--free), or --keep all (writes every estimate, one that ran to a bound moved off it to the first "
              "decade from its start that fits)")  # fmt: skip
    elif not result.written:
        problems.append(f"{log.source}: none of the free parameters ({', '.join(result.free)}) is determined by "
                        f"this log, so there is nothing to write; the reasons: "
                        + "; ".join(f"{n}: {result.reasons[n]}" for n in result.free)
                        + " (--keep all writes the estimates anyway)")  # fmt: skip
    else:
        failure = _detector_failure(result.contact, log)
        if failure:
            problems.append(f"{log.source}: the fitted model builds no slip detector ({failure}); "
                            f"fix the parameters it names, free fewer, or --keep determined")  # fmt: skip
    if not problems:
        return _with_notes(result, "the model written builds a slip detector (checked)")
    if refuse:
        raise FitRefusedError(problems[0], result)
    return _with_notes(result, warnings=problems)


def _with_notes(result: FitResult, note: str | None = None, warnings: list[str] | None = None) -> FitResult:
    from dataclasses import replace

    return replace(result, notes=result.notes + ((note,) if note else ()),
                   warnings=result.warnings + tuple(warnings or ()))  # fmt: skip


def _detector_failure(contact: Contact, log: Log) -> str:
    """Why a slip detector cannot be built on ``contact`` for this log ("" when it can)."""
    from slipguard.estimation.detector import DetectorSettings, _design, estimate_noise

    settings = DetectorSettings()
    rate = float(log.rate)
    noise = estimate_noise(np.asarray(log.ft, dtype=float), settings.noise_floor)
    try:
        for mu in (None, float(contact.mu_d)):
            _design(contact, rate, noise, mu, settings)
    except (EstimationError, ValueError, np.linalg.LinAlgError) as exc:
        return str(exc)
    return ""


# ----------------------------------------------------------------------------
# writing a scenario as format-v1 TOML


def _toml_value(value: object) -> str:
    if isinstance(value, str):
        return json.dumps(value)
    if isinstance(value, (tuple, list)):
        return "[" + ", ".join(_toml_value(v) for v in value) + "]"
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, int):
        return str(value)
    x = float(value)  # type: ignore[arg-type]
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return repr(x)


def _toml_table(header: str, items: dict[str, object]) -> list[str]:
    return ["", header, *(f"{k} = {_toml_value(v)}" for k, v in items.items())]


def _contact_items(c: Contact) -> dict[str, object]:
    items: dict[str, object] = {}
    if not c.rigid_pad:
        items.update(m=c.m, k=c.k, beta=c.beta)
    items["M"] = c.M if isinstance(c.M, str) else float(c.M)
    if c.rigid_pad:
        items["pad"] = "rigid"
    for key in ("sigma0", "sigma1", "sigma2", "mu_s", "mu_d", "nu0"):
        items[key] = getattr(c, key)
    return items


def scenario_toml(scenario: Scenario) -> str:
    """A scenario as format-v1 TOML text that ``load_scenario`` reads back to the same scenario.

    Parameters
    ----------
    scenario : Scenario
        Any scenario (its ``source`` is not written).

    Returns
    -------
    str
        The TOML text.
    """
    lines = []
    if scenario.name:
        lines.append(f"name = {_toml_value(scenario.name)}")
    lines.append(f"duration = {_toml_value(scenario.duration)}")
    lines += _toml_table("[contact]", _contact_items(scenario.contact))
    s = scenario.sensor
    lines += _toml_table("[sensor]", {"rate": s.rate, "noise_t": s.noise_t, "noise_n": s.noise_n, "seed": s.seed,
                                      "resolution": s.resolution, "delay": s.delay, "dropout": s.dropout})  # fmt: skip
    for key in ("load", "grip", "base", "mu_scale"):
        for comp in getattr(scenario, key).components:
            lines += _toml_table(f"[[{key}]]", {"kind": comp.kind, **comp.params})
    if scenario.actuator is not None:
        a = scenario.actuator
        lines += _toml_table("[actuator]", {"tau": a.tau, "rate_limit": a.rate_limit, "fn_min": a.fn_min,
                                            "fn_max": a.fn_max})  # fmt: skip
    tr = scenario.truth
    lines += _toml_table("[truth]", {"utilisation": tr.utilisation, "min_sliding_velocity": tr.min_sliding_velocity,
                                     "min_event": tr.min_event, "merge_gap": tr.merge_gap})  # fmt: skip
    return "\n".join(lines) + "\n"
