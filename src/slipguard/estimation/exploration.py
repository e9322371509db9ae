"""Friction coefficient by exploration (docs/method.md section 3; docs/exploration.md).

The finger presses an unknown object with a known normal force and is slid
(or loaded) tangentially until the contact slips.  At the break-away the ratio
|ft|/fn is the friction coefficient the contact sustains; the sliding plateau
that follows gives the kinetic one.  Repeated at several normal forces, the
least-squares slopes through the origin of the break-away |ft| against fn, and
of the plateau |ft| against fn, are mu_hat and mu_hat_d, with their standard
errors.

How one run is read (every step from the measured ``t, ft, fn[, base]`` only):

1. The ratio ``s = |ft| / fn`` is smoothed by a centred moving mean of
   ``smooth`` seconds (lost samples skipped).
2. **Announcement.** The slip detector (:func:`slipguard.estimation.detect`)
   runs over the log; its first alarm announces the slip.  The announcement
   must be **confirmed** by the force itself: the ratio stops climbing, i.e.
   over ``hold`` seconds it stays within a band of
   ``max(flat * s, 6 noise)`` while at the top of what it has reached, and,
   where the base position is known and moving, it rises by less than a third
   of what a stuck pad would have transmitted for that motion
   (``k_s = k sigma0 / (k + sigma0)`` times the base's travel).  Without the
   detector's alarm the confirmation alone announces the slip.  Neither: the
   log shows no break-away, an :class:`~slipguard.errors.EstimationError`.
3. **Follow-through.** At the alarm the force is still climbing (LuGre's
   bristles approach the sliding limit asymptotically: about 5 % below the
   plateau on the default contact), so the break-away is not read at the
   alarm.  The slip event is followed from the announcement until the ratio
   collapses below ``release`` times its peak (the tangential drive removed)
   or the log ends; the kinetic ratio is the mean of ``s`` over the last half
   of it.
4. **Break-away** (:func:`peak_bound`).  The largest ``s`` over the event is a
   static (Stribeck) peak only if it stands above the plateau's mean by more
   than the largest excursion noise alone gives over that many samples,
   ``delta = sigma_s (sqrt(2 ln N) + z) + sigma_s sqrt(w / N_p)``.  Then the
   break-away is the top of the first excursion of ``s`` above
   ``plateau + delta`` (the first break-away, not a later stick-slip cycle).
   Otherwise no peak is resolved (``peak_resolved`` False): the break-away
   is read at the onset of sliding, the first sample where ``s`` reaches
   ``plateau - delta`` (the knee), and its ratio is the plateau's, not the
   maximum of noise (which would bias mu_hat upward).
5. **Plateau.** That last half must be a sliding plateau
   (:func:`check_plateau`): a steady ratio, and the contact shown to slide
   over it (the base travelling one way far beyond what a stuck pad could
   take while the force stays flat, or the detector's alarm).  Otherwise the
   run is not an exploration (nothing slid, a shake, a slip that
   accelerates) and is refused with the reason.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from slipguard.errors import EstimationError
from slipguard.io.log_model import Log, as_log
from slipguard.noise import white_noise_std
from slipguard.scenario.schema import Contact

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = [
    "BreakAway",
    "FrictionEstimate",
    "ExplorationSettings",
    "explore",
    "read_breakaway",
    "slope_through_origin",
    "moving_mean",
    "plot_exploration",
    "check_plateau",
    "MU_PLAUSIBLE",
    "mu_warning",
    "peak_bound",
]

#: friction coefficients outside this range are implausible for a fingertip on an object (warned about)
MU_PLAUSIBLE = (0.05, 2.5)


def mu_warning(mu: float | None, what: str = "mu") -> str | None:
    """A warning when a friction coefficient is far outside plausible friction, else None.

    Parameters
    ----------
    mu : float or None
        The friction coefficient (dimensionless); None: nothing to check.
    what : str
        How to name it in the message (``"--mu"``, ``"mu_hat"``).

    Returns
    -------
    str or None
        The warning, or None when ``mu`` lies in :data:`MU_PLAUSIBLE`.
    """
    lo, hi = MU_PLAUSIBLE
    if mu is None or not math.isfinite(mu) or lo <= mu <= hi:
        return None
    side = (
        "too high: the grip controller will grip too lightly and the cone will alarm too late"
        if mu > hi
        else "too low: the grip controller will grip far too hard"
    )
    return (
        f"{what} = {mu:g} is far outside plausible friction ({lo:g} to {hi:g}); {side}. "
        f"Check it (an exploration of a run that never slid, or a typo)"
    )


@dataclass(frozen=True)
class ExplorationSettings:
    """Tuning of the break-away reading (module docstring).

    Parameters
    ----------
    smooth : float
        Width of the centred moving mean of |ft|/fn, s.
    hold : float
        How long the ratio must stay flat to confirm a slip, s.
    flat : float
        Relative width of the flat band.
    near_top : float
        The flat ratio must be at least this fraction of its running maximum.
    follow : float
        Fraction of what a stuck pad would transmit for the base's travel
        below which the force no longer follows the base.
    release : float
        The slip event ends where the ratio falls below this fraction of its peak.
    min_force : float
        Smallest |ft| of a break-away, in noise standard deviations.
    min_fn : float
        Smallest normal force at which the ratio is read, N.
    method : str or None
        Detector that announces the slip (None: the confirmation alone).
    plateau : float
        Shortest sliding plateau (the last half of the slip event), s.
    steady : float
        Largest drift of the ratio over the plateau (mean of its last third
        minus mean of its first third), relative to its mean.
    monotonic : float
        Over the plateau the base's net travel must be at least this
        fraction of the path it covered (a slide, not a shake).
    beyond : float
        ... and at least this fraction of the pad's elastic deflection at the
        plateau force, ``|ft| / k_s`` (so that a stuck pad would have raised
        |ft| by a clear amount; it must not have).
    alarmed : float
        Without kinematic evidence, the detector's alarm must be on over at
        least this fraction of the plateau.
    peak_z : float
        Margin, in noise standard deviations of the smoothed ratio, by which
        a static peak must exceed the largest excursion expected of noise
        (:func:`peak_bound`).
    """

    smooth: float = 0.015
    hold: float = 0.05
    flat: float = 0.03
    near_top: float = 0.9
    follow: float = 1.0 / 3.0
    release: float = 0.5
    min_force: float = 20.0
    min_fn: float = 0.05
    method: str | None = "kf"
    plateau: float = 0.1
    steady: float = 0.05
    monotonic: float = 0.8
    beyond: float = 0.25
    alarmed: float = 0.5
    peak_z: float = 3.0


@dataclass(frozen=True)
class BreakAway:
    """One run's break-away point and sliding plateau.

    Parameters
    ----------
    t : float
        Time of the break-away, s: the static peak of |ft|/fn where one is
        resolved, else the onset of sliding (the knee).
    ft : float
        |ft| there (smoothed), N; without a resolved peak the plateau's ratio
        times ``fn`` (the noise at one sample is not read as friction).
    fn : float
        fn there (smoothed), N.
    t_alarm : float
        When the slip was announced, s.
    ratio_alarm : float
        |ft|/fn (smoothed) at the announcement.
    ft_d, fn_d : float
        Mean |ft| and fn over the last half of the slip event, N.
    t_end : float
        End of the slip event, s.
    source : str
        Which run or log it came from.
    evidence : str
        What shows that the contact slid over the plateau (see
        :func:`check_plateau`).
    peak_resolved : bool
        Whether a static peak stands above the plateau beyond the noise.
    peak_excess : float
        Largest smoothed |ft|/fn over the slip event minus the plateau's mean
        ratio (dimensionless).
    peak_bound : float
        The excess noise alone may reach, ``delta`` of :func:`peak_bound`
        (dimensionless).
    """

    t: float
    ft: float
    fn: float
    t_alarm: float
    ratio_alarm: float
    ft_d: float
    fn_d: float
    t_end: float
    source: str = ""
    evidence: str = ""
    peak_resolved: bool = True
    peak_excess: float = math.nan
    peak_bound: float = math.nan

    @property
    def ratio(self) -> float:
        """|ft|/fn at the break-away."""
        return self.ft / self.fn

    @property
    def ratio_d(self) -> float:
        """Mean |ft| over mean fn on the sliding plateau."""
        return self.ft_d / self.fn_d


@dataclass(frozen=True)
class FrictionEstimate:
    """The friction coefficients found by exploration.

    Parameters
    ----------
    mu, mu_std : float
        Break-away friction coefficient and its standard error.
    mu_d, mu_d_std : float
        Kinetic (sliding plateau) coefficient and its standard error.
    points : list of BreakAway
        One per run, in the order given.
    traces : list of dict
        Per run, ``t, ft, fn`` and the smoothed ratio (for the figure).
    """

    mu: float
    mu_std: float
    mu_d: float
    mu_d_std: float
    points: list[BreakAway]
    traces: list[dict[str, Any]] = field(default_factory=list, repr=False)

    def as_dict(self) -> dict[str, Any]:
        """``mu, mu_std, mu_d, mu_d_std`` and ``points`` (``t, ft, fn``, ``peak_resolved``, ...), NaN as None."""

        def num(x: float) -> float | None:
            return None if not math.isfinite(x) else float(x)

        return {
            "mu": num(self.mu),
            "mu_std": num(self.mu_std),
            "mu_d": num(self.mu_d),
            "mu_d_std": num(self.mu_d_std),
            "points": [
                {
                    "t": p.t,
                    "ft": p.ft,
                    "fn": p.fn,
                    "t_alarm": p.t_alarm,
                    "ft_d": p.ft_d,
                    "fn_d": p.fn_d,
                    "source": p.source,
                    "evidence": p.evidence,
                    "peak_resolved": p.peak_resolved,
                    "peak_excess": num(p.peak_excess),
                    "peak_bound": num(p.peak_bound),
                }
                for p in self.points
            ],
        }

    def plot(self, path: str | Path | None = None) -> Figure:
        """Each run's forces with its break-away, and the fitted lines (:func:`plot_exploration`).

        Parameters
        ----------
        path : str or Path, optional
            Where to save the figure.
        """
        return plot_exploration(self, path)


# --------------------------------------------------------------------------- pure pieces


def moving_mean(x: NDArray[np.float64], width: int) -> NDArray[np.float64]:
    """Centred moving mean over ``width`` samples, NaNs skipped (NaN where a window has none).

    Parameters
    ----------
    x : ndarray
        The signal.
    width : int
        Window length, samples (>= 1; an even width is made odd).
    """
    width = max(int(width), 1) | 1
    ok = np.isfinite(x)
    kernel = np.ones(width)
    num = np.convolve(np.where(ok, x, 0.0), kernel, mode="same")
    den = np.convolve(ok.astype(float), kernel, mode="same")
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(den > 0, num / np.maximum(den, 1.0), np.nan)


def slope_through_origin(x: Sequence[float], y: Sequence[float]) -> tuple[float, float]:
    """Least-squares slope of y = b x and its standard error.

    ``b = sum(x y) / sum(x^2)``; ``se = sqrt(sum((y - b x)^2) / (n - 1) / sum(x^2))``
    (NaN for a single point).

    Parameters
    ----------
    x, y : sequence of float
        The points.

    Returns
    -------
    (float, float)
        Slope and standard error.
    """
    xa, ya = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    if xa.size == 0 or xa.shape != ya.shape:
        msg = "no exploration points to fit (each run must show a break-away)"
        raise EstimationError(msg)
    sxx = float(np.sum(xa * xa))
    if not sxx > 0:
        msg = "the exploration points all have zero normal force"
        raise EstimationError(msg)
    b = float(np.sum(xa * ya)) / sxx
    if xa.size < 2:
        return b, math.nan
    return b, math.sqrt(float(np.sum((ya - b * xa) ** 2)) / (xa.size - 1) / sxx)


def peak_bound(sigma: float, n_event: int, n_plateau: int, width: int, z: float = 3.0) -> float:
    """How far above the plateau's mean noise alone may carry the smoothed ratio's maximum.

    The maximum of ``N`` samples of Gaussian noise of standard deviation
    ``sigma`` stays below ``sigma sqrt(2 ln N)`` but with vanishing
    probability (a bound for independent samples, hence also for the
    correlated samples of a moving mean); ``z`` more standard deviations
    are the margin, and the plateau's mean itself is uncertain by
    ``sigma sqrt(w / N_p)`` (``N_p / w`` independent means):

    ``delta = sigma (sqrt(2 ln N) + z) + sigma sqrt(w / N_p)``.

    Parameters
    ----------
    sigma : float
        Noise standard deviation of the smoothed ratio |ft|/fn (dimensionless).
    n_event : int
        Samples over which the maximum is taken (the slip event).
    n_plateau : int
        Samples averaged into the plateau's mean.
    width : int
        Width of the moving mean, samples.
    z : float
        Margin, standard deviations.

    Returns
    -------
    float
        ``delta`` (dimensionless); a peak of the ratio is a static peak only
        above ``plateau + delta``.
    """
    n, m = max(int(n_event), 2), max(int(n_plateau), 1)
    return float(sigma) * (math.sqrt(2.0 * math.log(n)) + float(z) + math.sqrt(max(int(width), 1) / m))


def _stuck_stiffness(contact: Contact | None) -> float:
    """Tangential stiffness of a stuck contact, N/m: the pad in series with the bristles."""
    if contact is None:
        return math.nan
    if contact.rigid_pad:
        return float(contact.sigma0)
    return float(contact.k * contact.sigma0 / (contact.k + contact.sigma0))


def _confirm(
    s: NDArray[np.float64],
    aft: NDArray[np.float64],
    base: NDArray[np.float64] | None,
    start: int,
    n_hold: int,
    noise_s: NDArray[np.float64],
    ks: float,
    st: ExplorationSettings,
    min_ft: float,
) -> int | None:
    """First index >= ``start`` where the ratio is flat at its top for ``n_hold`` samples (None: never)."""
    n = len(s)
    if n <= n_hold:
        return None
    filled = np.where(np.isfinite(s), s, -np.inf)
    top = np.maximum.accumulate(filled)
    for i in range(max(start, 0), n - n_hold):
        si = s[i]
        if not (np.isfinite(si) and aft[i] >= min_ft and si >= st.near_top * top[i + n_hold]):
            continue
        win = s[i : i + n_hold + 1]
        win = win[np.isfinite(win)]
        band = max(st.flat * si, 6.0 * noise_s[i])
        if win.size < n_hold // 2 or float(win.max() - win.min()) > band:
            continue
        if base is not None and math.isfinite(ks):
            travel = abs(float(base[i + n_hold] - base[i]))
            if travel * ks > 3.0 * band * max(aft[i] / si, 1e-9):
                rise = float(np.nanmax(aft[i : i + n_hold + 1]) - np.nanmin(aft[i : i + n_hold + 1]))
                if rise >= st.follow * ks * travel:
                    continue
        return i
    return None


def _columns(
    log: Log,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], NDArray[np.float64] | None]:
    t, ft, fn = log.t, log.ft, log.fn
    if not (t.ndim == ft.ndim == fn.ndim == 1 and len(t) == len(ft) == len(fn)):
        msg = "the exploration log's columns t, ft, fn must be 1-D and of one length"
        raise EstimationError(msg)
    if len(t) < 3 or not np.all(np.isfinite(t)) or np.any(np.diff(t) <= 0):
        msg = "the exploration log's times must be finite, strictly increasing and at least 3"
        raise EstimationError(msg)
    base = log.base if log.has_base else None
    if base is not None and (base.shape != t.shape or not np.all(np.isfinite(base))):
        base = None
    return t, ft, fn, base


def _announcement(
    log: Log, t: NDArray[np.float64], contact: Contact | None, st: ExplorationSettings
) -> tuple[int | None, NDArray[np.bool_] | None]:
    """Index of the detector's first alarm (None: none, or no detector), and its alarm (None: no detector)."""
    if st.method is None or contact is None:
        return None, None
    from slipguard.estimation.detector import detect

    alarm = np.asarray(detect(log, contact, method=st.method).alarm, dtype=bool)
    hits = np.flatnonzero(alarm)
    return (int(hits[0]) if hits.size else None), alarm


def _thirds(x: NDArray[np.float64]) -> tuple[float, float]:
    """Means of the first and the last third of ``x`` (NaN skipped)."""
    k = max(len(x) // 3, 1)
    return float(np.nanmean(x[:k])), float(np.nanmean(x[-k:]))


def _log_stiffness(aft: NDArray[np.float64], base: NDArray[np.float64], stop: int, top: float) -> float:
    """The stuck stiffness seen in the log, N/m: slope of |ft| against the base while |ft| rose to half ``top``.

    Read over the samples before ``stop`` where |ft| lies between 10 % and
    50 % of ``top`` (the loading, far from the break-away); NaN when the base
    did not move there.
    """
    idx = np.flatnonzero((aft[:stop] > 0.1 * top) & (aft[:stop] < 0.5 * top))
    if idx.size < 5:
        return math.nan
    b, f = base[idx], aft[idx]
    ok = np.isfinite(f)
    b, f = b[ok], f[ok]
    db = b - b.mean()
    sbb = float(db @ db)
    if f.size < 5 or not sbb > 0:
        return math.nan
    return abs(float(db @ (f - f.mean())) / sbb)


def check_plateau(
    s: NDArray[np.float64],
    aft: NDArray[np.float64],
    base: NDArray[np.float64] | None,
    window: slice,
    dt: float,
    noise_s: float,
    ks: float,
    fixed: bool | None,
    alarm: NDArray[np.bool_] | None,
    st: ExplorationSettings,
    name: str,
) -> str:
    """Check that the contact reached a sliding plateau over ``window``; say what shows it.

    A plateau is a ratio that is steady over at least ``st.plateau`` s (no
    drift above ``st.steady``), with the contact shown to slide over it:
    kinematically (a fixed or unknown object, the base travelling one way,
    net travel at least ``st.monotonic`` of its path and ``st.beyond`` times
    the elastic deflection ``|ft| / k_s``, while |ft| rises by less than
    ``st.follow`` of what a stuck pad would transmit), or, lacking that, by
    the detector's alarm over at least ``st.alarmed`` of the plateau.

    Parameters
    ----------
    s, aft : ndarray
        Smoothed |ft|/fn, and smoothed |ft| (N).
    base : ndarray or None
        Base position, m (None: not recorded or not moving).
    window : slice
        The plateau's samples (the last half of the slip event).
    dt : float
        Sample interval, s.
    noise_s : float
        Noise standard deviation of the smoothed ratio on the plateau.
    ks : float
        Stuck tangential stiffness, N/m (NaN: unknown).
    fixed : bool or None
        Whether the object is fixed (None: unknown, no contact given).
    alarm : ndarray of bool or None
        The detector's alarm (None: no detector ran).
    st : ExplorationSettings
        The thresholds.
    name : str
        The run, for messages.

    Returns
    -------
    str
        What shows the slide (stored as :attr:`BreakAway.evidence`).

    Raises
    ------
    EstimationError
        The run reached no sliding plateau (the reason says why).
    """
    seg = s[window]
    n = int(np.isfinite(seg).sum())
    length = n * dt
    if length < st.plateau:
        msg = (
            f"{name}: not an exploration: the slip lasts {length:.3f} s after it is announced, "
            f"shorter than a sliding plateau of {st.plateau:g} s (slide longer)"
        )
        raise EstimationError(msg)
    first, last = _thirds(seg)
    mean = float(np.nanmean(seg))
    if abs(last - first) > max(st.steady * mean, 6.0 * noise_s):
        how = "rises" if last > first else "falls"
        msg = (
            f"{name}: not an exploration: |ft|/fn never settles on a sliding plateau; over the slip's last "
            f"{length:.2f} s it {how} from {first:.3f} to {last:.3f} (more than {100 * st.steady:g} %). "
            f"A slip that accelerates (a load ramped to gross slip: the sliding speed, and with it the viscous "
            f"friction, grows) gives no friction coefficient; slide the finger at a steady speed, or fit mu_d "
            f"and sigma2 to the log (fit with free=('mu_d', 'sigma2'))"
        )
        raise EstimationError(msg)
    kin = ""
    if base is not None and fixed is not False:
        b = base[window]
        net, path = abs(float(b[-1] - b[0])), float(np.sum(np.abs(np.diff(b))))
        f_first, f_last = _thirds(aft[window])
        force = float(np.nanmean(aft[window]))
        if path > 0 and net < st.monotonic * path:
            kin = (
                f"the base moved back and forth over the plateau (net travel {1e3 * net:.3g} mm of a "
                f"{1e3 * path:.3g} mm path): a shake, not a slide"
            )
        elif not math.isfinite(ks):
            kin = "the pad's stuck stiffness is unknown (no contact given and no loading seen in the log)"
        elif ks * net < st.beyond * force:
            kin = (
                f"the base travelled {1e3 * net:.3g} mm over the plateau, less than {st.beyond:g} of the "
                f"pad's elastic deflection at {force:.3g} N "
                f"({1e3 * force / ks:.3g} mm at {ks:.4g} N/m)"
            )
        elif abs(f_last - f_first) >= st.follow * ks * net:
            kin = (
                f"|ft| follows the base over the plateau ({abs(f_last - f_first):.3g} N for "
                f"{1e3 * net:.3g} mm): the pad is stuck"
            )
        else:
            return (
                f"the base travelled {1e3 * net:.3g} mm over the {length:.2f} s plateau (a stuck pad would have "
                f"added {ks * net:.3g} N) with |ft| flat and |ft|/fn steady at {mean:.4f}"
            )
    elif base is None:
        kin = "no base motion is recorded"
    else:
        kin = "the object is free, so the base's motion says nothing of sliding"
    if alarm is not None:
        on = float(np.mean(alarm[window]))
        if on >= st.alarmed:
            return f"the detector's alarm is on over {100 * on:.0f} % of the {length:.2f} s plateau"
        det = f"; the detector's alarm is on over only {100 * on:.0f} % of it"
    else:
        det = "; no detector ran (give the contact)"
    msg = (
        f"{name}: not an exploration: nothing shows the contact sliding over the plateau where |ft|/fn = "
        f"{mean:.4f}: {kin}{det}. A steady ratio alone may be a held load (nothing slid); an exploration "
        f"slides the finger over a fixed object with the base position recorded"
    )
    raise EstimationError(msg)


def read_breakaway(
    log: Any, contact: Contact | None = None, settings: ExplorationSettings | None = None, source: str = ""
) -> tuple[BreakAway, dict[str, Any]]:
    """The break-away point and sliding plateau of one exploration run.

    Parameters
    ----------
    log : Log, Run or mapping
        A :class:`~slipguard.io.logs.Log`, or what :func:`slipguard.io.logs.as_log`
        makes one of (columns ``t`` (s), ``ft``, ``fn`` (N) and optionally ``base`` (m)).
    contact : Contact, optional
        The contact's model parameters (for the detector and the stuck
        stiffness); without it only the force confirms the slip.
    settings : ExplorationSettings, optional
        Tuning.
    source : str
        Name used in messages.

    Returns
    -------
    BreakAway, dict
        The point, and the trace ``t, ft, fn, ratio`` for the figure.

    Raises
    ------
    EstimationError
        When the run shows no break-away, or no sliding plateau after it
        (:func:`check_plateau`).
    """
    st = settings or ExplorationSettings()
    name = source or str(getattr(log, "source", "") or "log")
    log = as_log(log)
    t, ft, fn, base = _columns(log)
    dt = float(np.median(np.diff(t)))
    aft, fnc = np.abs(ft), np.where(fn > st.min_fn, fn, np.nan)
    width = max(int(round(st.smooth / dt)), 1)
    ft_s, fn_s = moving_mean(aft, width), moving_mean(fnc, width)
    with np.errstate(invalid="ignore", divide="ignore"):
        s = ft_s / fn_s
    sigma_t, sigma_n = white_noise_std(ft), white_noise_std(fn)
    with np.errstate(invalid="ignore", divide="ignore"):
        noise_s = np.sqrt(sigma_t**2 + (s * sigma_n) ** 2) / np.abs(fn_s) / math.sqrt(width | 1)
    noise_s = np.where(np.isfinite(noise_s), noise_s, 0.0)
    min_ft = st.min_force * max(sigma_t, 1e-4) / math.sqrt(width | 1)
    n_hold = max(int(round(st.hold / dt)), 2)
    moving = base is not None and float(np.ptp(base)) > 0
    alarm, alarms = _announcement(Log._viewed(t, ft, fn, base, name), t, contact, st)
    ks = _stuck_stiffness(contact)
    confirmed = _confirm(
        s, ft_s, base if moving else None, 0 if alarm is None else alarm, n_hold, noise_s, ks, st, min_ft
    )
    if confirmed is None and alarm is not None:
        # a Stribeck drop: after the alarm the ratio falls from its peak, so the flat top came before it
        confirmed = _confirm(s, ft_s, base if moving else None, 0, n_hold, noise_s, ks, st, min_ft)
    if confirmed is None:
        when = "" if alarm is None else f" after the detector's alarm at t = {t[alarm]:.3f} s"
        msg = (
            f"{name}: no break-away: |ft|/fn never stops climbing{when} (the contact did not slip; "
            f"slide further, or load harder)"
        )
        raise EstimationError(msg)
    i_a = confirmed if alarm is None else min(alarm, confirmed)
    sw = np.where(np.isfinite(s), s, -np.inf)
    peak_so_far = np.maximum.accumulate(sw[i_a:])
    collapsed = np.flatnonzero(sw[i_a:] < st.release * peak_so_far)
    i_end = i_a + int(collapsed[0]) - 1 if collapsed.size else len(t) - 1
    i_end = max(i_end, i_a)
    i_peak = i_a + int(np.argmax(sw[i_a : i_end + 1]))
    half = slice((i_a + i_end + 1) // 2, i_end + 1)
    if moving and contact is None:
        assert base is not None  # noqa: S101 - narrowing for typing
        ks = _log_stiffness(ft_s, base, i_a, float(np.nanmean(ft_s[half])))
    fixed = None if contact is None else contact.fixed_object
    evidence = check_plateau(
        s, ft_s, base if moving else None, half, dt, float(np.nanmedian(noise_s[half])), ks, fixed, alarms, st, name
    )
    ft_d, fn_d = float(np.nanmean(aft[half])), float(np.nanmean(fnc[half]))
    plateau = ft_d / fn_d
    n_plateau = int(np.isfinite(s[half]).sum())
    delta = peak_bound(float(np.nanmedian(noise_s[half])), i_end - i_a + 1, n_plateau, width | 1, st.peak_z)
    excess = float(sw[i_peak]) - plateau
    resolved = excess > delta
    if resolved:
        # the top of the first excursion above plateau + delta: the first break-away, not a later stick-slip cycle
        i_up = i_a + int(np.flatnonzero(sw[i_a : i_end + 1] > plateau + delta)[0])
        below = np.flatnonzero(sw[i_up : i_end + 1] <= plateau + delta)
        i_down = i_up + int(below[0]) if below.size else i_end + 1
        i_break = i_up + int(np.argmax(sw[i_up:i_down]))
        ft_b, fn_b = float(ft_s[i_break]), float(fn_s[i_break])
    else:
        # no static peak: the onset of sliding, where the ratio first reaches the plateau within the noise bound
        reached = np.flatnonzero((sw[: i_end + 1] >= plateau - delta) & (ft_s[: i_end + 1] >= min_ft))
        i_break = int(reached[0]) if reached.size else i_a
        fn_b = float(fn_s[i_break]) if math.isfinite(float(fn_s[i_break])) else fn_d
        ft_b = plateau * fn_b
    point = BreakAway(
        t=float(t[i_break]),
        ft=ft_b,
        fn=fn_b,
        t_alarm=float(t[i_a]),
        ratio_alarm=float(s[i_a]),
        ft_d=ft_d,
        fn_d=fn_d,
        t_end=float(t[i_end]),
        source=name,
        evidence=evidence,
        peak_resolved=bool(resolved),
        peak_excess=excess,
        peak_bound=delta,
    )
    trace = {"t": t, "ft": ft, "fn": fn, "ratio": s, "source": name}
    return point, trace


def _items(runs_or_logs: Any) -> list[Any]:
    if isinstance(runs_or_logs, (str, Path, dict)) or hasattr(runs_or_logs, "ft"):
        return [runs_or_logs]
    return list(runs_or_logs)


def _as_log(item: Any) -> tuple[Any, Contact | None, str]:
    """A log (a Run for scenarios, which are simulated), its contact and its name."""
    from slipguard.scenario.schema import Scenario

    if isinstance(item, (str, Path, Scenario)):
        from slipguard.sim import simulate

        item = simulate(item)
    scenario = getattr(item, "scenario", None)
    contact = scenario.contact if scenario is not None else None
    name = scenario.label if scenario is not None else str(getattr(item, "source", "") or "log")
    return item, contact, name


def explore(
    data: Iterable[Any] | Any, contact: Contact | None = None, *, settings: ExplorationSettings | None = None
) -> FrictionEstimate:
    """Estimate the friction coefficients from exploration runs.

    Parameters
    ----------
    data : Run, Log, mapping, Scenario, str, or an iterable of them
        Exploration runs at one or several normal forces: simulated runs,
        recorded logs (columns ``t, ft, fn[, base]``), or scenarios (files or
        built-in names, simulated here).  Only the measured ``t, ft, fn,
        base`` are read.
    contact : Contact, optional
        The contact's model parameters (default: a run's own scenario's, for
        simulated runs).  The detector and the stuck-stiffness test need it.
    settings : ExplorationSettings, optional
        Tuning of the break-away reading.

    Returns
    -------
    FrictionEstimate
        mu (break-away) and mu_d (plateau), each the least-squares slope
        through the origin over the runs, with standard errors (NaN for one
        run), and the break-away points.

    Raises
    ------
    EstimationError
        No runs, a run without a break-away, or unusable columns.
    """
    items = _items(data)
    if not items:
        msg = "no exploration runs or logs given: at least one is needed"
        raise EstimationError(msg)
    points: list[BreakAway] = []
    traces: list[dict[str, Any]] = []
    for k, item in enumerate(items):
        log, own, name = _as_log(item)
        point, trace = read_breakaway(
            log, contact if contact is not None else own, settings, name if name != "log" else f"log {k + 1}"
        )
        points.append(point)
        traces.append(trace)
    mu, mu_std = slope_through_origin([p.fn for p in points], [p.ft for p in points])
    mu_d, mu_d_std = slope_through_origin([p.fn_d for p in points], [p.ft_d for p in points])
    return FrictionEstimate(mu, mu_std, mu_d, mu_d_std, points, traces)


# --------------------------------------------------------------------------- figure


def plot_exploration(estimate: FrictionEstimate, path: str | Path | None = None) -> Figure:
    """Draw an exploration: each run's forces with its break-away; the fitted lines.

    Parameters
    ----------
    estimate : FrictionEstimate
        What :func:`explore` returned (with its traces).
    path : str or Path, optional
        Write the figure there (and close it).
    """
    from slipguard.plot.exploration import plot_exploration as draw

    return draw(estimate, path)
