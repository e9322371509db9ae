"""The slip-avoidance grip controller (method.md section 4; derivation in docs/control.md).

The law, per sample, from what a robot has (the measured ``ft``, ``fn``, the
base position, the contact model, the friction estimate mu_hat and the
actuator's known lag and bounds)::

    F, F'  = |ft| tracked by alpha-beta filters (level: 30 Hz; rate: 5 Hz),
             F the largest level of the last 25 ms (the envelope of what the
             actuator cannot follow)
    D      = F + T_lead * max(F', 0) + K_r * |r|          dynamic demand, N
    D      = max(D, F_hold)        while a slip is announced (the load the contact held)
    target = clip((1 + delta) * D / mu_hat, fn_min, fn_max)
    fn_cmd = max(target, fn_cmd_prev - release_rate * dt)   (never drops faster)
    on a slip (the detector's alarm rises) a slip episode opens:
        F_hold  = the load the contact held before (a peak-hold of F)
        fn_cmd >= (1 + boost) fn at once, and never falls while the episode lasts
        mu_hat <- the median |ft| / fn over the samples where the contact is
                  seen sliding (|ft| tied to fn while fn moves), if well below
                  the mu_hat the episode started with
        while |ft| stays below (1 - deficit) F_hold for ``escalate`` seconds
        (the contact still slides and transmits less than the load), the
        floor rises again by (1 + boost)
      the episode closes once the alarm is off, the force is back to the held
      load (or the window shows the contact stuck) and ``min_episode`` passed;
      then F_hold is dropped (stuck again, |ft| is the load).

``T_lead = tau + (1 + delay) / rate`` is how long the command takes to become
grip (the actuator's lag, the zero-order hold of one sample and the sensor's
delay), so the grip leads a rising load instead of trailing it; ``r`` is the
slip detector's residual (N), what the stuck-contact model cannot explain:
the dynamic part of the load the contact is about to have to carry.

Every piece is a pure function of plain floats, so that it can be checked by
hand; :class:`GripController` strings them together with a
:class:`~slipguard.estimation.detector.SlipDetector`.
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass
from statistics import median

from slipguard.errors import EstimationError
from slipguard.scenario.schema import Actuator, Contact

__all__ = ["GripSettings", "GripController", "lead_time", "tracker_gains", "track", "demand", "grip_target",
           "release_limit", "mu_on_slip", "sliding_ratio", "is_stuck", "speed_up_command", "WindowMax", "peak_hold", "check_mu"]  # fmt: skip


# --------------------------------------------------------------------------- pure pieces


def check_mu(mu: float, name: str = "mu") -> float:
    """``mu`` as a float, or an :class:`EstimationError` unless it is finite and > 0."""
    try:
        value = float(mu)
    except (TypeError, ValueError):
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        msg = f"the friction estimate {name} must be a finite number > 0, got {mu!r}"
        raise EstimationError(msg)
    return value


def lead_time(actuator: Actuator, rate: float, delay: int = 0) -> float:
    """How far ahead the command must look, s: ``tau + (1 + delay) / rate``.

    A first-order lag follows a ramp ``tau`` behind it; the command is held
    one sample; the sensor reports ``delay`` samples late.

    Parameters
    ----------
    actuator : Actuator
        The actuator (its ``tau``, s).
    rate : float
        Sensor and control rate, Hz.
    delay : int
        Sensor delay, samples.
    """
    return float(actuator.tau) + (1.0 + float(delay)) / float(rate)


def tracker_gains(bandwidth: float, dt: float) -> tuple[float, float]:
    """Gains (alpha, beta) of a critically damped alpha-beta tracker.

    The continuous observer with both poles at ``-omega`` (``omega = 2 pi
    bandwidth``) has gains ``2 omega`` and ``omega^2``; discretised,
    ``alpha = 1 - exp(-2 omega dt)`` and ``beta = (omega dt)^2``.

    Parameters
    ----------
    bandwidth : float
        Tracking bandwidth, Hz.
    dt : float
        Sample interval, s.
    """
    w = 2.0 * math.pi * bandwidth
    return 1.0 - math.exp(-2.0 * w * dt), (w * dt) ** 2


def track(level: float, rate: float, z: float, dt: float, alpha: float, beta: float) -> tuple[float, float]:
    """One step of an alpha-beta tracker: predict ``dt`` ahead, correct with ``z``.

    Parameters
    ----------
    level, rate : float
        Previous level (N) and rate (N/s).
    z : float
        The new measurement, N (NaN: predict only).
    dt : float
        Sample interval, s.
    alpha, beta : float
        Gains (:func:`tracker_gains`).

    Returns
    -------
    (float, float)
        The new level and rate.
    """
    pred = level + rate * dt
    if not math.isfinite(z):
        return pred, rate
    e = z - pred
    return pred + alpha * e, rate + beta * e / dt


def demand(load: float, load_rate: float, residual: float, lead: float, k_r: float) -> float:
    """Tangential force the grip must hold ``lead`` seconds from now, N.

    ``|load| + lead * max(rate, 0) + k_r * |residual|`` (a NaN residual counts 0).

    Parameters
    ----------
    load : float
        Present tangential force, N.
    load_rate : float
        Its rate of change (of the magnitude), N/s.
    residual : float
        Detector residual, N.
    lead : float
        Lead time, s (:func:`lead_time`).
    k_r : float
        Weight of the residual.
    """
    r = abs(residual) if math.isfinite(residual) else 0.0
    return abs(load) + lead * max(load_rate, 0.0) + k_r * r


def grip_target(force: float, mu: float, delta: float, fn_min: float, fn_max: float) -> float:
    """``clip((1 + delta) * force / mu, fn_min, fn_max)``, N: the grip that holds ``force`` with margin delta."""
    return min(max((1.0 + delta) * force / mu, fn_min), fn_max)


def release_limit(previous: float, target: float, release_rate: float, dt: float) -> float:
    """The command: ``target``, but never more than ``release_rate * dt`` below ``previous`` (N)."""
    return max(target, previous - release_rate * dt)


def mu_on_slip(mu_hat: float, ratio: float, tol: float, floor: float) -> float:
    """The friction estimate after a sliding contact showed ``ratio = |ft| / fn``.

    While the contact slides the tangential force is the friction force,
    ``|ft| = mu fn``: the ratio is what the surface gives now.  It replaces
    ``mu_hat`` (never below ``floor``) when it is more than ``tol`` (relative)
    below it; otherwise ``mu_hat`` stays (a ratio within the tolerance is the
    same surface, read through the pad's dynamics).  A NaN ratio leaves
    ``mu_hat`` unchanged.

    Parameters
    ----------
    mu_hat : float
        Present estimate.
    ratio : float
        |ft|/fn of the sliding contact (:func:`sliding_ratio`).
    tol : float
        Relative drop below ``mu_hat`` that counts as a new surface.
    floor : float
        Lowest estimate.
    """
    if not (math.isfinite(ratio) and ratio < (1.0 - tol) * mu_hat):
        return mu_hat
    return max(ratio, floor)


def sliding_ratio(ft: Sequence[float], fn: Sequence[float], steady: float, excite: float) -> float:
    """|ft|/fn over a short window if it shows a sliding contact, else NaN.

    A sliding contact transmits ``|ft| = mu fn`` whatever fn does; a stuck one
    transmits the load whatever fn does.  So where fn changed over the window
    by more than ``excite`` (relative) while |ft|/fn stayed within ``steady``
    (relative) of its mean, with ft of one sign, the mean ratio is the
    friction coefficient of the sliding contact (method.md: ft = a + b fn,
    b = mu while sliding, b = 0 stuck).

    Parameters
    ----------
    ft, fn : sequence of float
        The window's measured forces, N.
    steady : float
        Largest relative spread of the ratio.
    excite : float
        Smallest relative change of fn.

    Returns
    -------
    float
        The mean ratio, or NaN when the window does not show sliding.
    """
    n = len(ft)
    if n < 2 or len(fn) != n:
        return math.nan
    ratios = []
    for a, b in zip(ft, fn, strict=True):
        if not (math.isfinite(a) and math.isfinite(b) and b > 0):
            return math.nan
        ratios.append(a / b)
    if not (all(r > 0 for r in ratios) or all(r < 0 for r in ratios)):
        return math.nan
    mags = [abs(r) for r in ratios]
    mean = sum(mags) / n
    lo, hi = min(fn), max(fn)
    if hi - lo < excite * hi or max(mags) - min(mags) > 2.0 * steady * mean:
        return math.nan
    return mean


def is_stuck(ft: Sequence[float], fn: Sequence[float], steady: float, excite: float) -> bool:
    """Whether a window shows a stuck contact: fn changed by ``excite`` (relative), |ft| by less than ``steady``.

    The complement of :func:`sliding_ratio`: stuck, the transmitted force is
    the load and ignores the grip.

    Parameters
    ----------
    ft, fn : sequence of float
        The window's measured forces, N.
    steady : float
        Largest relative change of |ft|.
    excite : float
        Smallest relative change of fn.
    """
    if len(ft) < 2 or len(fn) != len(ft) or not all(math.isfinite(x) for x in (*ft, *fn)):
        return False
    mags = [abs(x) for x in ft]
    hi_n, hi_t = max(fn), max(mags)
    return hi_n > 0 and hi_n - min(fn) >= excite * hi_n and hi_t - min(mags) <= 2.0 * steady * hi_t


def speed_up_command(target: float, fn: float, gain: float, fn_max: float) -> float:
    """A command that drives a first-order lag ``1 + gain`` times faster towards ``target`` (N).

    With ``dfn/dt = (c - fn) / tau`` and ``c = target + gain (target - fn)``,
    ``dfn/dt = (1 + gain)(target - fn) / tau``: the lag's time constant becomes
    ``tau / (1 + gain)`` and fn still settles at ``target``.  Only upwards
    (a falling target is followed as it is) and within ``fn_max``; a NaN fn
    leaves the target.

    Parameters
    ----------
    target : float
        The grip wanted, N.
    fn : float
        The measured grip, N.
    gain : float
        Overshoot gain, >= 0.
    fn_max : float
        Actuator bound, N.
    """
    if not math.isfinite(fn) or target <= fn:
        return target
    return min(target + gain * (target - fn), fn_max)


class WindowMax:
    """The maximum of the last ``n`` values, O(1) amortised per value (a monotonic queue).

    Parameters
    ----------
    n : int
        Window length, samples (>= 1).
    """

    def __init__(self, n: int) -> None:
        self.n = max(int(n), 1)
        self._q: deque[tuple[int, float]] = deque()
        self._i = 0

    def push(self, value: float) -> float:
        """Add a value (NaN is skipped) and return the window's maximum (NaN while empty)."""
        i, q = self._i, self._q
        self._i += 1
        if math.isfinite(value):
            while q and q[-1][1] <= value:
                q.pop()
            q.append((i, value))
        while q and q[0][0] <= i - self.n:
            q.popleft()
        return q[0][1] if q else math.nan


def peak_hold(peak: float, value: float, decay: float, dt: float) -> float:
    """A peak that follows ``value`` up at once and decays by ``decay * dt`` (N)."""
    if not math.isfinite(value):
        return peak
    return max(value, peak - decay * dt)


# --------------------------------------------------------------------------- the controller


@dataclass(frozen=True)
class GripSettings:
    """Gains of the grip law (docs/control.md, "Choosing the constants").

    Parameters
    ----------
    delta : float
        Safety margin on the friction cone.
    k_r : float
        Weight of the detector's residual |r| (N per N).
    bandwidth : float
        Bandwidth of the alpha-beta tracker whose level is |ft|, Hz.
    envelope : float
        The law holds the largest tracked |ft| of the last ``envelope``
        seconds: what oscillates faster than the actuator can follow is held
        at its peaks, not chased through its zero crossings.
    rate_bandwidth : float
        Bandwidth of the alpha-beta tracker whose rate feeds the lead, Hz:
        below ``1 / (2 pi tau)``, where a lead of tau still approximates the
        lag's phase (docs/control.md).
    release_rate : float
        Fastest the command may fall, N/s.
    boost : float
        On a slip the command rises at once to at least ``(1 + boost) fn``.
    tol : float
        A sliding |ft|/fn replaces mu_hat when it is this much (relative) below it.
    mu_floor : float
        Lowest mu_hat.
    hold_decay : float
        Decay of the remembered load peak, N/s.
    window : int
        Samples of the sliding and stuck tests (:func:`sliding_ratio`, :func:`is_stuck`).
    steady : float
        Relative spread of |ft|/fn (sliding) or |ft| (stuck) allowed over the window.
    excite : float
        Relative change of fn over the window needed to tell sliding from stuck.
    deficit : float
        The contact transmits less than the held load by this fraction: it slides.
    escalate : float
        How long a deficit may last in a slip episode before the floor rises again, s.
    min_episode : float
        Shortest slip episode, s.
    speed_up : float
        In a slip episode the command overshoots by ``speed_up (target - fn)``,
        which shortens the actuator's lag from tau to tau / (1 + speed_up)
        (:func:`speed_up_command`).
    """

    delta: float = 0.2
    k_r: float = 0.5
    bandwidth: float = 30.0
    rate_bandwidth: float = 5.0
    envelope: float = 0.025
    release_rate: float = 60.0
    boost: float = 0.5
    tol: float = 0.1
    mu_floor: float = 0.02
    hold_decay: float = 2.0
    window: int = 5
    steady: float = 0.03
    excite: float = 0.02
    deficit: float = 0.1
    escalate: float = 0.03
    min_episode: float = 0.05
    speed_up: float = 3.0


class GripController:
    """A streaming slip-avoidance controller: one :meth:`update` per sensor sample.

    Parameters
    ----------
    contact : Contact
        The contact's model parameters (for the detector).
    rate : float
        Sensor and control rate, Hz.
    mu : float
        Friction estimate mu_hat (from exploration), > 0.
    method : str
        Detector method (``"kf"`` or a detector baseline).
    actuator : Actuator, optional
        The grip actuator (lag, rate limit, bounds), as the robot knows it
        (default: ideal, 0-20 N).
    delay : int
        Sensor delay, samples, if known.
    noise : float, optional
        Noise std on ft, N (default: the detector estimates it).
    settings : GripSettings, optional
        Gains of the law.

    Attributes
    ----------
    residual : float
        The detector's last residual, N.
    alarm : bool
        Whether the detector announces a slip.
    mu_hat : float
        The present friction estimate.
    episode : bool
        Whether a slip episode is open (module docstring).
    """

    def __init__(self, contact: Contact, rate: float, mu: float, method: str = "kf", actuator: Actuator | None = None,
                 delay: int = 0, noise: float | None = None, settings: GripSettings | None = None) -> None:  # fmt: skip
        from slipguard.estimation.detector import SlipDetector

        self.mu0 = check_mu(mu)
        if not (math.isfinite(rate) and rate > 0):
            msg = f"the control rate must be > 0 Hz, got {rate!r}"
            raise EstimationError(msg)
        self.contact, self.rate, self.method = contact, float(rate), method
        self.actuator = actuator or Actuator()
        self.settings = s = settings or GripSettings()
        self.dt = 1.0 / self.rate
        self.lead = lead_time(self.actuator, self.rate, delay)
        self.gains = tracker_gains(s.bandwidth, self.dt)
        self.slow_gains = tracker_gains(s.rate_bandwidth, self.dt)
        self.detector = SlipDetector(contact, self.rate, method, mu=self.mu0, noise=noise)
        self.mu_hat = self.mu0
        self.residual = math.nan
        self.alarm = False
        self.episode = False
        self._n_esc = max(int(round(s.escalate * self.rate)), 1)
        self._n_min = max(int(round(s.min_episode * self.rate)), 1)
        self._level, self._rate = math.nan, 0.0
        self._slow, self._slow_rate = math.nan, 0.0
        self._envelope = WindowMax(int(round(s.envelope * self.rate)))
        self._force = math.nan
        self._peak = self._hold = 0.0
        self._sign = 1.0
        self._cmd = self._fn_start = math.nan
        self._floor = 0.0
        self._age = self._short = 0
        self._mu_before, self._readings = self.mu_hat, []
        self._ft_win: deque[float] = deque(maxlen=s.window)
        self._fn_win: deque[float] = deque(maxlen=s.window)

    # -- the pieces of one update

    def _observe(self, ft: float, fn: float, base: float) -> bool:
        """Run the detector and the tracker on one sample; whether the alarm just rose."""
        residual, _, alarm = self.detector.update(ft, fn, base)
        onset = bool(alarm) and not self.alarm
        self.residual, self.alarm = float(residual), bool(alarm)
        act = self.actuator
        if math.isnan(self._fn_start) and math.isfinite(fn):
            self._fn_start = min(max(fn, act.fn_min), act.fn_max)
        self._ft_win.append(ft)
        self._fn_win.append(fn)
        if math.isnan(self._level):
            if math.isfinite(ft):
                self._level = self._slow = abs(ft)
        else:
            self._level, self._rate = track(self._level, self._rate, abs(ft), self.dt, *self.gains)
            self._slow, self._slow_rate = track(self._slow, self._slow_rate, abs(ft), self.dt, *self.slow_gains)
        if not math.isnan(self._level):
            self._force = self._envelope.push(abs(self._level))
            self._peak = peak_hold(self._peak, self._force, self.settings.hold_decay, self.dt)
        return onset

    def _open(self, ft: float, fn: float) -> None:
        """A slip announced: remember the load, raise the grip at once."""
        s = self.settings
        if not self.episode:
            self.episode, self._age, self._short = True, 0, 0
            self._mu_before, self._readings = self.mu_hat, []
            self._hold = max(self._hold, self._peak)
            if math.isfinite(ft) and ft != 0:
                self._sign = math.copysign(1.0, ft)
        if math.isfinite(fn):
            self._floor = max(self._floor, min((1.0 + s.boost) * fn, self.actuator.fn_max))

    def _during(self, ft: float, fn: float) -> None:
        """One sample of a slip episode: learn mu from sliding, escalate a lasting deficit, close."""
        s = self.settings
        self._age += 1
        short = math.isfinite(ft) and ft * self._sign > 0 and abs(ft) < (1.0 - s.deficit) * self._hold
        if short:
            ratio = sliding_ratio(self._ft_win, self._fn_win, s.steady, s.excite)
            if math.isfinite(ratio):
                self._readings.append(ratio)
                self.mu_hat = mu_on_slip(self._mu_before, median(self._readings), s.tol, s.mu_floor)
            self._short += 1
            if self._short >= self._n_esc and math.isfinite(fn):
                self._floor = max(self._floor, min((1.0 + s.boost) * fn, self.actuator.fn_max))
                self._short = 0
        else:
            self._short = 0
        stuck = is_stuck(self._ft_win, self._fn_win, s.steady, s.excite)
        if stuck and short:
            self._hold = abs(self._level)  # the load itself fell: the contact holds what it carries now
        if not self.alarm and self._age >= self._n_min and (not short or stuck):
            self.episode, self._floor, self._hold = False, 0.0, 0.0  # stuck again: |ft| is the load

    def _target(self) -> float:
        """The grip the law asks for now, N."""
        s, act = self.settings, self.actuator
        force = self._force
        if not self.episode:
            self._hold = max(self._hold - s.hold_decay * self.dt, 0.0)
        need = max(demand(force, self._slow_rate, self.residual, self.lead, s.k_r), self._hold)
        target = grip_target(need, self.mu_hat, s.delta, act.fn_min, act.fn_max)
        if math.isnan(self.residual) and math.isfinite(self._fn_start):
            target = max(target, self._fn_start)  # the detector is still learning the noise: hold the grasp
        return max(target, self._floor)

    def update(self, ft: float, fn: float, base: float = 0.0) -> float:
        """One sample: the normal force command, N.

        Parameters
        ----------
        ft, fn : float
            Measured tangential and normal force, N (NaN: a lost sample).
        base : float
            Base position, m.
        """
        onset = self._observe(ft, fn, base)
        if math.isnan(self._level):
            self._cmd = self._fn_start if math.isfinite(self._fn_start) else self.actuator.fn_max
            return self._cmd
        if onset:
            self._open(ft, fn)
        if self.episode:
            self._during(ft, fn)
        target = self._target()
        if math.isnan(self._cmd):
            self._cmd = target
        elif self.episode:
            self._cmd = max(target, self._cmd)
            return speed_up_command(self._cmd, fn, self.settings.speed_up, self.actuator.fn_max)
        else:
            self._cmd = release_limit(self._cmd, target, self.settings.release_rate, self.dt)
        return self._cmd
