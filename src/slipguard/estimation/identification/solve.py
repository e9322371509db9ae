"""The fit itself: nonlinear least squares from several starts, the refit of the determined parameters.

:func:`fit` runs ``scipy.optimize.least_squares`` (trust-region reflective,
log coordinates) from the given start and, when that does not reach the
noise, from others drawn around it; the best is polished at the tolerance
asked for, assessed (:mod:`.uncertainty`), and the model to hand over is
refitted with only the determined parameters (or, with ``keep="all"``, its
parameters that ran to a bound moved off it).
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from slipguard._api import positional_deprecated
from slipguard.errors import EstimationError
from slipguard.estimation.identification._names import KEEP
from slipguard.estimation.identification.problem import (
    _DIFF_STEP,
    _TINY,
    DEFAULT_FREE,
    FN_CUTOFF,
    _check_free,
    _Coordinates,
    _ordered,
    _Problem,
    fit_scenario,
    simulate_ft,
)
from slipguard.estimation.identification.result import FitResult
from slipguard.estimation.identification.uncertainty import (
    MISFIT_RATIO,
    _assess,
    _Assessed,
    _handover_checks,
)
from slipguard.io.log_model import Log, as_log
from slipguard.noise import white_noise_std
from slipguard.scenario.schema import Contact, Scenario
from slipguard.sim.simulate import DEFAULT_TOLERANCE, Tolerance

if TYPE_CHECKING:  # pragma: no cover
    from scipy.optimize import OptimizeResult

__all__ = ["fit", "KEEP", "START_SPREAD"]

#: the optimiser's stopping tolerances: a relative change of the cost below _FTOL changes chi^2 by less
#: than 1e-6 n, a relative step below _XTOL is far below the smallest relative standard error measured (6e-5)
_FTOL, _XTOL, _GTOL = 1e-6, 1e-6, 1e-8
#: the integrator tolerance of the search (the polish and the verdicts use the one asked for)
_ROUGH = Tolerance(rtol=1e-4, velocity=1e-13, bristle=1e-12)
#: extra starting points are drawn within this factor of the given one
START_SPREAD = 1.5


@positional_deprecated(2, ("free",))
def fit(
    data: Log | Any,
    contact: Contact,
    *,
    free: Sequence[str] | str = DEFAULT_FREE,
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
    data : Log, Run or mapping
        The recorded log (``t``, ``ft``, ``fn``; ``base`` and ``load``
        optional): a :class:`~slipguard.io.logs.Log`, or what
        :func:`slipguard.io.logs.as_log` makes one of (a simulated run, a
        mapping or table of columns).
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
    data = as_log(data)
    if keep not in KEEP:
        msg = f"keep = {keep!r}; expected one of {', '.join(KEEP)}"
        raise EstimationError(msg)
    names = _check_free(free, contact)
    measured = np.asarray(data.ft, dtype=float)
    n = int(np.isfinite(measured).sum())
    if n <= len(names):
        msg = f"{data.source}: {n} samples for {len(names)} free parameters; expected more samples than parameters"
        raise EstimationError(msg)
    replay = fit_scenario(data, contact, fn_cutoff=fn_cutoff)
    notes: list[str] = []
    if mu_from_log:
        contact = _mu_start(data, contact, names, notes)
    coords = _Coordinates.build(names, contact)
    workers = max(1, min(workers or os.cpu_count() or 1, len(names)))
    problem = _Problem(replay, coords, measured, tol, workers)
    # the search runs at a looser integrator tolerance (half the time of a stiff contact's simulation, 1e-7 N
    # off); the best fit is then polished, and its Jacobian taken, at the tolerance asked for
    rough = _Problem(replay, coords, measured, _ROUGH, workers) if tol == DEFAULT_TOLERANCE else problem
    noise = white_noise_std(measured)
    sols = []
    for k, x0 in enumerate(_starts(coords, starts, seed)):
        # the first fit gets the whole budget; the extra starts probe for rival minima (unless the first
        # reaches the noise with every parameter determined), with half of it each
        sols.append(
            _solve(rough, coords, max_nfev if k == 0 else max(1, max_nfev // 2), _sliding_stage(rough, coords, x0))
        )
        if (
            k == 0
            and starts > 1
            and _reached_noise(sols[0], n, noise)
            and all(_assess(rough, coords, sols).good.values())
        ):
            # the rival check (rule 5) can only demote a parameter; with every one determined by rules 1-4 at
            # the noise there is no other minimum to look for (measured: on a load ramp with sigma0, sigma1, nu0
            # poorly determined, a single start also called mu_s determined, 26 % off)
            notes.append(
                f"the first start reached the noise (RMS {_rms(sols[0], n):.3g} N) with every parameter "
                f"determined: the {starts - 1} other start(s) were not needed"
            )
            break
    if rough is not problem:
        best = min(range(len(sols)), key=lambda i: float(sols[i].cost))
        polished = _solve(problem, coords, max_nfev, sols[best].x)
        sols[best] = polished if polished.status != 0 or sols[best].status == 0 else _keep_status(polished)
    full = _assess(problem, coords, sols)
    nfev = problem.nfev + (rough.nfev if rough is not problem else 0)
    limits: dict[str, float] = {}
    written, sub = names, full
    if keep == "determined":
        written, sub, extra = _refit_determined(replay, measured, tol, workers, coords, full, max_nfev, notes)
        nfev += extra
    else:
        written, sub, limits, extra = _bound_scan(replay, measured, tol, workers, coords, full, max_nfev, noise, notes)
        nfev += extra
    result = _result(data, problem, coords, full, sub, written, keep, nfev, noise, notes, object_mass, limits)
    result = _with_elapsed(result, time.perf_counter() - t_start)
    return _handover_checks(data, result, refuse)


def _bound_scan(
    replay: Scenario,
    measured: NDArray[np.float64],
    tol: Tolerance,
    workers: int,
    coords: _Coordinates,
    full: _Assessed,
    max_nfev: int,
    noise: float,
    notes: list[str],
) -> tuple[tuple[str, ...], _Assessed, dict[str, float], int]:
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
        base = _ordered(start, {**{n: full.est[n] for n in rest}, **limits})
        if rest:
            sub_coords = _Coordinates.build(rest, base)
            problem = _Problem(replay.replace(contact=base), sub_coords, measured, tol, max(1, min(workers, len(rest))))
            trial = _assess(problem, sub_coords, [_solve(problem, sub_coords, max(1, max_nfev // 3), sub_coords.x0())])
            nfev += problem.nfev
            rms = trial.rms
        else:
            r = simulate_ft(replay.replace(contact=base), np.asarray(replay.grip.components[0].params["t"]), tol)
            rms = float(np.sqrt(np.nanmean((r - measured) ** 2)))
            nfev += 1
        tried.append(f"{', '.join(f'{n} = {v:.3g}' for n, v in limits.items())}: RMS {rms:.3g} N")
        if rms <= target:
            notes.append(
                f"{', '.join(at)} ran to a bound: moved from the start a decade at a time towards the "
                f"estimate, {', '.join(rest) or 'nothing'} refitted ({'; '.join(tried)}), written at the "
                f"first that fits to within 20 % of the full fit ({full.rms:.3g} N); the log bounds it "
                f"from one side only"
            )
            return coords.free, trial, limits, nfev
    notes.append(
        f"{', '.join(at)} ran to a bound and no decade short of it fits ({'; '.join(tried)}): left at the start"
    )
    return rest, full, {}, nfev


def _keep_status(sol: OptimizeResult) -> OptimizeResult:
    """A polish that used its whole budget from a converged search: converged all the same (status 2)."""
    sol["status"] = 2  # OptimizeResult is a dict whose keys read as attributes
    return sol


def _with_elapsed(result: FitResult, elapsed: float) -> FitResult:
    from dataclasses import replace

    return replace(result, elapsed=elapsed)


def _rms(sol: OptimizeResult, n: int) -> float:
    return math.sqrt(2.0 * float(sol.cost) / n)


def _reached_noise(sol: OptimizeResult, n: int, noise: float) -> bool:
    """The fit converged (not at its evaluation limit) to a residual at the noise level."""
    return bool(sol.status > 0 and noise > 0 and _rms(sol, n) <= MISFIT_RATIO * noise)


def _mu_start(log: Log, contact: Contact, names: tuple[str, ...], notes: list[str]) -> Contact:
    """The start with mu_d from the log's sliding plateau (mu_s scaled alike), where the log is an exploration."""
    if "mu_d" not in names:
        return contact
    from slipguard.estimation.exploration import read_breakaway

    try:
        point, _ = read_breakaway(log, contact, source=log.source)
    except EstimationError:
        return contact  # not an exploration: the given start
    mu_d = float(point.ratio_d)
    if not (math.isfinite(mu_d) and mu_d > 0):
        return contact
    mu_s = contact.mu_s
    if "mu_s" in names:
        mu_s = max(mu_d * contact.mu_s / contact.mu_d, float(point.ratio))
    mu_d = min(mu_d, mu_s)
    notes.append(
        f"start: mu_d = {mu_d:.4g} from the log's sliding plateau (given {contact.mu_d:.4g})"
        + (f", mu_s = {mu_s:.4g} (given {contact.mu_s:.4g})" if "mu_s" in names else "")
    )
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
        values = dict(zip(first, (float(v) for v in origin * np.exp(sub)), strict=True))
        return _ordered(start, values, lower_mu_d="mu_s" not in coords.free)

    def residuals(sub: NDArray[np.float64]) -> NDArray[np.float64]:
        return problem.residuals(coords.encode(contact(sub)))

    hi = np.full(len(first), -math.log(_TINY))
    if "mu_d" in first and "mu_s" not in coords.free:
        hi[first.index("mu_d")] = math.log(start.mu_s / start.mu_d)
    step = np.full(len(first), _DIFF_STEP)  # the relative step of each coordinate
    sol = least_squares(
        residuals,
        np.zeros(len(first)),
        bounds=(np.full(len(first), math.log(_TINY)), hi),
        method="trf",
        diff_step=step,
        max_nfev=20 * len(first),
        xtol=1e-6,
        ftol=1e-8,
    )
    lo, hi_all = coords.bounds()
    return np.clip(coords.encode(contact(sol.x)), lo, hi_all)


def _solve(problem: _Problem, coords: _Coordinates, max_nfev: int, start: NDArray[np.float64]) -> OptimizeResult:
    from scipy.optimize import least_squares

    lo, hi = coords.bounds()
    x0 = np.clip(start, lo, hi)
    try:
        sol = least_squares(
            problem.residuals,
            x0,
            jac=problem.jacobian,
            bounds=(lo, hi),
            method="trf",
            x_scale=1.0,
            max_nfev=max_nfev,
            xtol=_XTOL,
            ftol=_FTOL,
            gtol=_GTOL,
        )
    except (ValueError, np.linalg.LinAlgError) as exc:
        msg = f"the fit failed: {exc}"
        raise EstimationError(msg) from exc
    if sol.status < 0 or not np.all(np.isfinite(sol.x)):
        msg = f"the fit failed: {sol.message}"
        raise EstimationError(msg)
    return sol


def _refit_determined(
    replay: Scenario,
    measured: NDArray[np.float64],
    tol: Tolerance,
    workers: int,
    coords: _Coordinates,
    full: _Assessed,
    max_nfev: int,
    notes: list[str],
) -> tuple[tuple[str, ...], _Assessed, int]:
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
        chosen = {n: values[n] for n in kept}
        passed = chosen.get("mu_d", coords.start.mu_d) > chosen.get("mu_s", coords.start.mu_s)
        base = _ordered(coords.start, chosen, lower_mu_d="mu_d" not in kept)
        if passed and "mu_d" in kept:  # mu_s kept at a start below the fitted mu_d
            notes.append(f"mu_s raised from its start to mu_d = {base.mu_d:.4g} (mu_d <= mu_s)")
        elif passed:  # mu_d kept at a start above the fitted mu_s
            notes.append(f"mu_d lowered from its start to mu_s = {base.mu_s:.4g} (mu_d <= mu_s)")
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


def _result(
    log: Log,
    problem: _Problem,
    coords: _Coordinates,
    full: _Assessed,
    sub: _Assessed,
    written: tuple[str, ...],
    keep: str,
    nfev: int,
    noise: float,
    notes: list[str],
    object_mass: float | str | None,
    limits: dict[str, float],
) -> FitResult:
    names = coords.free
    est, se, good, why = dict(full.est), dict(full.se), dict(full.good), dict(full.why)
    for name, reason in full.fell.items():
        good[name], why[name] = False, reason
    for name in written:  # the values written come from the refit (the same fit with keep="all")
        if name in sub.est:
            est[name], se[name], good[name], why[name] = sub.est[name], sub.se[name], sub.good[name], sub.why[name]
    contact = _ordered(coords.start, {**{n: est[n] for n in written if n not in limits}, **limits})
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
            warnings.append(
                f"{name} = {value:.4g} written is far outside plausible friction ({MU_PLAUSIBLE[0]:g} "
                f"to {MU_PLAUSIBLE[1]:g}){why_not}"
            )
    if noise > 0 and rms > MISFIT_RATIO * noise:
        warnings.append(
            f"the residual RMS {rms:.3g} N is {rms / noise:.2g} x the noise of ft ({noise:.3g} N): a "
            f"local minimum (start elsewhere) or a model that cannot reproduce this log; "
            f"the standard errors are not to be trusted"
        )
    return FitResult(
        contact=contact,
        estimates={k: est[k] for k in names},
        std_errors=se,
        well_determined=good,
        rms=rms,
        n_samples=int(problem.valid.sum()),
        simulated=simulated,
        t=np.asarray(log.t, dtype=float),
        measured=np.asarray(log.ft, dtype=float),
        fn=problem.replay.grip(problem.t),
        start=coords.start,
        correlation=corr,
        reasons=why,
        free=names,
        nfev=nfev,
        elapsed=0.0,
        message=str(getattr(full.sol, "message", "")),
        inputs=problem.replay.replace(contact=contact),
        source=log.source,
        noise=noise,
        warnings=tuple(warnings),
        written=written,
        keep=keep,
        rms_all=full.rms,
        notes=tuple(notes),
        noise_n=white_noise_std(np.asarray(log.fn, dtype=float)),
    )
