"""Uncertainty and verdicts of a fit: standard errors, correlations, per-parameter and whole-fit verdicts.

The covariance is s^2 (J^T J)^-1 at the solution (a null direction of J
gives an infinite standard error); a parameter is poorly determined by the
rules of :func:`_verdicts`, by a rival fit as good (:func:`_rivals`) or by
running to a bound; a whole fit is refused when it does not reproduce the
log or builds no slip detector (:func:`_handover_checks`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

from slipguard.errors import EstimationError
from slipguard.estimation.identification.problem import _TINY, _Coordinates, _Problem
from slipguard.estimation.identification.result import FitRefusedError, FitResult, _relative
from slipguard.io.logs import Log
from slipguard.scenario.schema import Contact

if TYPE_CHECKING:  # pragma: no cover
    from scipy.optimize import OptimizeResult

__all__ = ["REL_SE_LIMIT", "CORR_LIMIT", "FOLLOW_CORR", "MISFIT_RATIO", "MISFIT_REFUSE", "MISFIT_SIGNAL"]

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
#: an estimate this close to a bound (in the log coordinates, i.e. a relative 1 %) ran to it
_AT_BOUND = 0.01
#: singular values of the column-normalised Jacobian below this (relative) are a null direction
_NULL_RCOND = 1e-8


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


def _verdicts(
    free: tuple[str, ...], est: dict[str, float], se: dict[str, float], corr: NDArray[np.float64]
) -> tuple[dict[str, bool], dict[str, str]]:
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


def _rivals(
    problem: _Problem,
    coords: _Coordinates,
    sols: list[OptimizeResult],
    best: OptimizeResult,
    s2: float,
    se: dict[str, float],
) -> dict[str, str]:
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
                found[name] = (
                    f"another start fits as well (delta chi2 = {delta:.2g} <= {limit:.3g}) with "
                    f"{name} = {values[name]:.4g}, {gap / se[name]:.3g} standard errors away"
                )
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


def _assess(problem: _Problem, coords: _Coordinates, sols: list[OptimizeResult]) -> _Assessed:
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
    return _Assessed(
        sol,
        np.asarray(sol.x, dtype=float),
        {k: est[k] for k in names},
        se,
        corr,
        good,
        why,
        math.sqrt(float(r @ r) / n),
        warnings,
    )


def _at_bounds(coords: _Coordinates, x: NDArray[np.float64]) -> dict[str, str]:
    """Parameters whose estimate ran to a bound of the fit (a relative 1 % from it)."""
    lo, hi = coords.bounds()
    values = coords.values(x)
    out: dict[str, str] = {}
    for i, name in enumerate(coords.free):
        if coords.ratio and name == "mu_d" and hi[i] - x[i] < _AT_BOUND:
            # mu_d = mu_s: no Stribeck drop in the log; it is mu_s that the log then does not determine
            out.setdefault(
                "mu_s", f"ran to its bound mu_s = mu_d ({values['mu_d']:.4g}): the log shows no Stribeck drop"
            )
        elif name == "mu_d" and hi[i] - x[i] < _AT_BOUND:
            out[name] = f"ran to its bound mu_d <= mu_s (the fixed mu_s = {coords.start.mu_s:.4g}): free mu_s too"
        elif name == "mu_s" and "mu_d" not in coords.free and x[i] - lo[i] < _AT_BOUND:
            out[name] = f"ran to its bound mu_s >= mu_d (the fixed mu_d = {coords.start.mu_d:.4g}): free mu_d too"
        elif hi[i] - x[i] < _AT_BOUND or x[i] - lo[i] < _AT_BOUND:
            side, bound = ("upper", hi[i]) if hi[i] - x[i] < _AT_BOUND else ("lower", lo[i])
            limit = coords._origin(name) * math.exp(float(bound))
            out[name] = (
                f"ran to its {side} bound {limit:.4g} (the fit allows {_TINY:g} to {1 / _TINY:g} times "
                f"its start): the log does not hold it"
            )
    return out


def _misfit(rms: float, noise: float, measured: NDArray[np.float64]) -> bool:
    """A residual RMS far above the noise and a visible part of ft (:data:`MISFIT_REFUSE`, :data:`MISFIT_SIGNAL`)."""
    signal = float(np.sqrt(np.nanmean(measured**2)))
    return bool(noise > 0 and rms > MISFIT_REFUSE * noise and rms > MISFIT_SIGNAL * signal)


def _family_hint(log: Log, start: Contact) -> str:
    """Why a model might not reproduce the log, and what to try."""
    has_load = log.load is not None and bool(np.any(np.nan_to_num(log.load) != 0))
    if start.fixed_object:
        return (
            'the start\'s object is fixed (M = "fixed"): if the object was free (held, lifted, loaded), '
            "start from a contact with its mass M and give the log's load"
        )
    if log.has_base and not has_load:
        return (
            f"the start's object is free (M = {start.M:g} kg) but the log has a base and no load: if the "
            f'finger slid over a fixed (held) object, start from a contact with M = "fixed" '
            f"(e.g. --contact explore-fn3; use --object-mass to detect on a free object later)"
        )
    return (
        f"check the object's mass (M = {start.M:g} kg in the start) and the load's sign and units; "
        f'an object held fixed needs M = "fixed"'
    )


def _handover_checks(log: Log, result: FitResult, refuse: bool) -> FitResult:
    """Refuse (or, with ``refuse=False``, flag) a model that cannot be handed over."""
    problems: list[str] = []
    ft = np.asarray(log.ft, dtype=float)
    signal = float(np.sqrt(np.nanmean(ft**2)))
    rule = (
        f"refused above {MISFIT_REFUSE:g} x the noise and {100 * MISFIT_SIGNAL:g} % of the RMS of ft ({signal:.3g} N)"
    )
    if _misfit(result.rms_all, result.noise, ft):
        problems.append(
            f"{log.source}: the fit does not reproduce the log: residual RMS {result.rms_all:.3g} N, "
            f"{result.rms_all / result.noise:.3g} x the noise of ft ({result.noise:.3g} N), "
            f"{100 * result.rms_all / signal:.2g} % of ft; {rule}. A wrong model family (a free object fitted as "
            f"fixed or the reverse) or a wrong object mass: {_family_hint(log, result.start)}"
        )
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
            "decade from its start that fits)"
        )
    elif not result.written:
        problems.append(
            f"{log.source}: none of the free parameters ({', '.join(result.free)}) is determined by "
            f"this log, so there is nothing to write; the reasons: "
            + "; ".join(f"{n}: {result.reasons[n]}" for n in result.free)
            + " (--keep all writes the estimates anyway)"
        )
    else:
        failure = _detector_failure(result.contact, log)
        if failure:
            problems.append(
                f"{log.source}: the fitted model builds no slip detector ({failure}); "
                f"fix the parameters it names, free fewer, or --keep determined"
            )
    if not problems:
        return _with_notes(result, "the model written builds a slip detector (checked)")
    if refuse:
        raise FitRefusedError(problems[0], result)
    return _with_notes(result, warnings=problems)


def _with_notes(result: FitResult, note: str | None = None, warnings: list[str] | None = None) -> FitResult:
    from dataclasses import replace

    return replace(
        result, notes=result.notes + ((note,) if note else ()), warnings=result.warnings + tuple(warnings or ())
    )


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
