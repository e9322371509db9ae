"""The Kalman-filter slip detector: streaming (:class:`SlipDetector`) and batch (:func:`detect`).

The detector runs two Kalman filters on the linear stick model of the contact
(:mod:`slipguard.estimation.stick_model`), one that lets the unknown load move
as fast as a grasp's load events (its residual is what a stuck contact cannot
produce at all) and one that holds the load to a slow trend (its residual is
any departure from steady loading, trusted only near the friction limit
``mu_hat * fn``).  Each residual, normalised by its predicted standard
deviation, feeds a two-sided CUSUM whose threshold comes from a chosen
false-alarm rate; the alarm latches with hysteresis.  A third, non-latching
term, the predictive cone, raises the alarm on an object the robot shakes
when the slow filter predicts ``|ft|`` to reach ``near * mu_hat * fn`` within
``predict_horizon`` (only while the base's acceleration times the object's
mass exceeds ``accel_gate * mu_hat * fn``).  The derivation, and how every
constant is chosen, is docs/detection.md.

Inputs, as a robot has them: the measured ``ft`` and ``fn`` at the sensor
rate, the base position when the robot knows its own motion (0 otherwise),
the contact's model parameters and, optionally, a friction estimate
``mu_hat``.  Never the ground truth.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Sequence
from functools import lru_cache
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray
from scipy.linalg import expm

from slipguard.errors import EstimationError
from slipguard.estimation import _kernel
from slipguard.estimation.kalman import steady_state
from slipguard.estimation.stick_model import DiscreteModel, StickModel, discretise, reduce_fast, stick_model
from slipguard.io.subsample import blocks_of
from slipguard.scenario.schema import Contact

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

__all__ = ["DetectorSettings", "SlipDetector", "DetectionResult", "detect", "estimate_noise", "estimate_noise_blocks",
           "cusum_threshold", "METHODS"]  # fmt: skip

#: the detection methods: the Kalman-filter detector and the three baselines
METHODS = ("kf", "cone", "highpass", "innovation")


@dataclass(frozen=True)
class DetectorSettings:
    """Tuning constants of the Kalman-filter detector (docs/detection.md, section 4).

    Parameters
    ----------
    q_fast : (float, float)
        Spectral densities of the fast-load filter's load noise, N^2/s, and
        load-rate noise, N^2/s^3.
    q_slow : (float, float)
        The same for the slow-load filter.
    slide : float
        Load variance added per second while the alarm is on, N^2/s: a
        sliding contact's load is unknown, so both filters re-anchor on the
        force once it sticks again.
    slide_speed : float
        On a fixed object the unknown force on the pad holds ``sigma0`` times
        the point where the pad stuck; while alarmed that point may move as
        fast as this, m/s, for ``slide_time``.
    slide_time : float
        See ``slide_speed``, s.
    kappa : float
        CUSUM drift, in standard deviations of the normalised residual (half
        the smallest shift to be detected quickly).
    false_alarm_rate : float
        Design false-alarm rate of each CUSUM on white residuals, per minute;
        sets the thresholds (:func:`cusum_threshold`).
    near : float
        Utilisation ``|ft| / (mu_hat fn)`` from which the slow filter's CUSUM
        may raise the alarm.
    release : float
        Utilisation below which a latched alarm may release.
    off : float
        Fraction of the fast threshold below which its CUSUM releases.
    noise_floor : float
        Smallest noise standard deviation used, N (a noise-free log).
    init_load : float
        Standard deviation of the initial load, N.
    init_rate : float
        Standard deviation of the initial load rate, N/s.
    init_velocity : float
        Standard deviation of the initial pad and object velocities, m/s.
    tv_tol : float
        Relative distance of the covariance to its steady state at which the
        time-varying filter hands back to the steady-state gain.
    predict_horizon : float
        T_pred of the predictive cone (docs/detection.md, section 5.1), s:
        with ``mu_hat``, the alarm also rises when ``|ft|`` now or the slow
        filter's prediction of it at ``T_pred / 4, T_pred / 2, 3 T_pred / 4,
        T_pred`` reaches ``near mu_hat fn``, while the acceleration gate is
        open.  0 turns the term off.
    accel_gate : float
        The gate: the object's inertial force from the base's acceleration,
        ``M |a_base|``, must reach this fraction of ``mu_hat fn``.  Never
        open on a fixed object.
    """

    q_fast: tuple[float, float] = (10.0, 10.0)
    q_slow: tuple[float, float] = (1.0e-5, 1.0e-2)
    slide: float = 100.0
    slide_speed: float = 0.1
    slide_time: float = 0.01
    kappa: float = 1.0
    false_alarm_rate: float = 1.0e-3
    near: float = 0.95
    release: float = 0.9
    off: float = 0.5
    noise_floor: float = 1.0e-3
    init_load: float = 1.0
    init_rate: float = 1.0
    init_velocity: float = 0.05
    tv_tol: float = 1.0e-6
    predict_horizon: float = 0.005
    accel_gate: float = 0.05


def cusum_threshold(false_alarm_rate: float, rate: float, kappa: float) -> float:
    """Threshold of a two-sided CUSUM on unit white Gaussian residuals.

    Siegmund's approximation of the one-sided average run length,
    ``ARL(h) = (exp(2 kappa b) - 2 kappa b - 1) / (2 kappa^2)`` with
    ``b = h + 1.166``, solved for the ``h`` whose two-sided run length is one
    false alarm per ``1 / false_alarm_rate`` minutes.

    Parameters
    ----------
    false_alarm_rate : float
        False alarms per minute, > 0.
    rate : float
        Samples per second.
    kappa : float
        Drift, standard deviations, > 0.

    Returns
    -------
    float
        The threshold h, standard deviations.
    """
    if not (false_alarm_rate > 0 and rate > 0 and kappa > 0):
        msg = "the false-alarm rate, the sample rate and the drift must be > 0"
        raise EstimationError(msg)
    arl = 2.0 * 60.0 * rate / false_alarm_rate  # one side: half the alarms
    lo, hi = 0.0, 200.0
    for _ in range(200):
        b = 0.5 * (lo + hi)
        x = 2.0 * kappa * b
        value = (math.expm1(x) - x) / (2.0 * kappa**2) if x < 700 else math.inf
        lo, hi = (b, hi) if value < arl else (lo, b)
    return max(0.5 * (lo + hi) - 1.166, kappa)


def estimate_noise(ft: ArrayLike, floor: float = 1.0e-3) -> float:
    """Standard deviation of the white noise on a force, N, from the data.

    The median absolute second difference, which a smooth force barely moves:
    for white noise of standard deviation s it is ``0.6745 * sqrt(6) * s``.
    A log longer than :data:`slipguard.io.subsample.MAX_SAMPLES` (200 000)
    samples is estimated on its bounded subsample: evenly spaced blocks of
    10 000 samples (:func:`slipguard.io.subsample.block_ranges`), which cost
    a fixed time however long the log; on a stationary noise it agrees with
    the whole-log figure to well under 1 % (tests/estimation/test_noise_subsample.py).

    Parameters
    ----------
    ft : array_like
        The measured force, N (lost samples NaN).
    floor : float
        Smallest value returned, N.

    Returns
    -------
    float
        The noise standard deviation, N, at least ``floor``.
    """
    return estimate_noise_blocks(blocks_of(ft), floor)


def estimate_noise_blocks(blocks: Sequence[ArrayLike], floor: float = 1.0e-3) -> float:
    """:func:`estimate_noise` from the blocks of a subsample (a log read in chunks).

    Parameters
    ----------
    blocks : sequence of array_like
        Runs of consecutive samples of the force, N (lost samples NaN), e.g.
        :meth:`slipguard.io.subsample.BlockSampler.blocks`; second differences
        are taken within each block.
    floor : float
        Smallest value returned, N.

    Returns
    -------
    float
        The noise standard deviation, N, at least ``floor``.
    """
    d2 = []
    for block in blocks:
        x = np.asarray(block, dtype=float)
        x = x[np.isfinite(x)]
        if x.size >= 3:
            d2.append(np.diff(x, 2))
    if not d2:
        return floor
    steps = np.concatenate(d2)
    return max(float(np.median(np.abs(steps))) / (0.6744897501960817 * math.sqrt(6.0)), floor)


class _Design:
    """The packed matrices of both filters for one contact, rate and noise."""

    def __init__(self, contact: Contact, rate: float, noise: float, mu: float | None,
                 settings: DetectorSettings) -> None:  # fmt: skip
        if not rate > 0:
            msg = f"the sample rate must be > 0 Hz, got {rate!r}"
            raise EstimationError(msg)
        if mu is not None and not mu > 0:
            msg = f"the friction estimate mu must be > 0, got {mu!r}"
            raise EstimationError(msg)
        self.contact = contact
        self.rate = float(rate)
        self.dt = 1.0 / self.rate
        #: the stick model, with the modes faster than the sampling resolves made quasi-static
        self.model: StickModel = reduce_fast(stick_model(contact), self.dt)
        self.noise = max(float(noise), settings.noise_floor)
        self.settings = settings
        self.qs = (settings.q_fast, settings.q_slow)
        m = self.model.n
        n = self.n = _kernel.NMAX  # the model's states, then zeros
        self.cst = np.zeros((2, _kernel.N_CST, n))
        R = self.noise**2
        self._cache: dict[tuple[float, int], DiscreteModel] = {}
        for f in range(2):
            dm = self._sampled(self.dt, f)
            P, K, S = steady_state(dm.F, dm.C, dm.Q, R)
            post = P - np.outer(K, K) * S
            c = self.cst[f]
            c[:m, :m], c[n : n + m, :m] = P, 0.5 * (post + post.T)
            c[2 * n, :m], c[2 * n + 1, :m] = dm.C, K
            c[2 * n + 2, :4] = [dm.D[0], dm.D[1], S, R]
            c[2 * n + 3, :m] = self.model.equilibrium(1.0, 0.0)
            c[2 * n + 4, :m] = self.model.equilibrium(0.0, 1.0)
            c[2 * n + 5, :m] = self._startup_variance(settings)
            self._recursion(c, dm.F, dm.B, dm.C, dm.D, K)
        self.par = np.zeros(_kernel.N_PAR)
        s = settings
        self.par[:16] = [s.kappa, cusum_threshold(s.false_alarm_rate, rate, s.kappa),
                         cusum_threshold(s.false_alarm_rate, rate, s.kappa), 0.0 if mu is None else float(mu),
                         s.near, s.release, s.slide, s.tv_tol, s.off, s.init_load**2,
                         s.init_rate**2, float(self.model.load_index), 0.0, 0.0, 0.0, 0.0]  # fmt: skip
        self.par[12:14] = 1.0 / self.par[1:3]
        self.par[14:16] = 1.0 / np.sqrt(self.cst[:, 2 * n + 2, 2])
        # the predictive cone (section 5.1): off without mu_hat, on a fixed object, or with no horizon
        on = mu is not None and not contact.fixed_object and s.predict_horizon > 0
        self.par[16:18] = [contact.object_mass * self.rate**2 if on else 0.0, s.accel_gate * (mu or 0.0)]
        if on:
            px, pb = self.prediction_rows(s.predict_horizon)
            self.cst[1, _kernel.ROW_PX : _kernel.ROW_PX + m, : _kernel.NPRED] = px.T
            self.cst[1, _kernel.ROW_PB : _kernel.ROW_PB + 4, : _kernel.NPRED] = pb.T

    def prediction_rows(self, horizon: float) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The stuck contact's ft at ``horizon * (1..NPRED) / NPRED`` ahead, as rows.

        The base is extrapolated at constant jerk: the cubic through its last
        four samples ``b = (xb[i], xb[i-1], xb[i-2], xb[i-3])``.  The model,
        augmented with the base's position, velocity, acceleration and jerk as
        states, is sampled exactly over each horizon, so
        ``ft(t_i + h) = px[h] . x[i] + pb[h] . b``.

        Parameters
        ----------
        horizon : float
            T_pred, s.

        Returns
        -------
        px : ndarray, shape (NPRED, n)
            Coefficients of the state (the model's n states).
        pb : ndarray, shape (NPRED, 4)
            Coefficients of the four base samples, N/m.
        """
        model, dt = self.model, self.dt
        m = model.n
        big = np.zeros((m + 4, m + 4))
        big[:m, :m] = model.A
        big[:m, m : m + 2] = model.B
        big[m, m + 1] = big[m + 1, m + 2] = big[m + 2, m + 3] = 1.0  # xb' = vb, vb' = ab, ab' = jb
        out = np.concatenate([model.C, model.D, [0.0, 0.0]])
        # (xb, vb, ab, jb) at sample i of the cubic through the last four samples (backward differences)
        w = np.array([[1.0, 0.0, 0.0, 0.0],
                      [11.0 / 6.0 / dt, -3.0 / dt, 1.5 / dt, -1.0 / 3.0 / dt],
                      [2.0 / dt**2, -5.0 / dt**2, 4.0 / dt**2, -1.0 / dt**2],
                      [1.0 / dt**3, -3.0 / dt**3, 3.0 / dt**3, -1.0 / dt**3]])  # fmt: skip
        px, pb = np.zeros((_kernel.NPRED, m)), np.zeros((_kernel.NPRED, 4))
        for h in range(_kernel.NPRED):
            row = out @ expm(big * (horizon * (h + 1) / _kernel.NPRED))
            px[h], pb[h] = row[:m], row[m:] @ w
        return px, pb

    def _slide_noise(self) -> float:
        """Spectral density of the load's noise while alarmed, N^2/s."""
        s = self.settings
        if self.contact.fixed_object:
            # the stick point moves: a ramp of sigma0 * speed over slide_time
            return max(s.slide, (self.contact.sigma0 * s.slide_speed) ** 2 * s.slide_time)
        return s.slide

    def _sampled(self, dt: float, f: int) -> DiscreteModel:
        """Filter f's model sampled at ``dt`` (s), memoised."""
        key = (dt, f)
        if key not in self._cache:
            if len(self._cache) > 64:
                self._cache.clear()
            self._cache[key] = discretise(self.model, dt, np.asarray(self.qs[f]))
        return self._cache[key]

    def _recursion(self, c: NDArray[np.float64], F: NDArray[np.float64], B: NDArray[np.float64],
                   C: NDArray[np.float64], D: NDArray[np.float64], K: NDArray[np.float64]) -> None:  # fmt: skip
        """The steady-state filter as one recursion of the posterior state (see ``_kernel``)."""
        m = len(K)
        IKC = np.eye(m) - np.outer(K, C)
        c[_kernel.ROW_PHI : _kernel.ROW_PHI + m, :m] = (IKC @ F).T
        c[_kernel.ROW_G0, :m] = IKC @ B[:, 0]
        c[_kernel.ROW_G1, :m] = IKC @ B[:, 1] - K * D[1]
        c[_kernel.ROW_GX, :m] = -K * D[0]
        c[_kernel.ROW_H, :m] = C @ F
        c[_kernel.ROW_HB, :2] = C @ B

    def _startup_variance(self, settings: DetectorSettings) -> NDArray[np.float64]:
        """Variance added at start to the velocity states, (m/s)^2, and the load rate, (N/s)^2.

        The load rate's is ``init_rate`` in newtons per second *of ft*: a
        load that reaches the sensor attenuated (a force on the pad of a
        fixed object, mostly carried by the bristles) gets a wider one.
        """
        to_load = self.model.equilibrium(1.0, 0.0)[self.model.load_index]  # load per newton of ft
        v = np.zeros(self.model.n)
        for i, name in enumerate(self.model.states):
            if name in ("x2", "x4"):
                v[i] = settings.init_velocity**2
            elif name == "load_rate":
                v[i] = (settings.init_rate * to_load) ** 2
        return v

    @property
    def thresholds(self) -> tuple[float, float]:
        """The CUSUM thresholds of the fast and slow filters, standard deviations."""
        return float(self.par[1]), float(self.par[2])

    def mats(self, dts: NDArray[np.float64]) -> NDArray[np.float64]:
        """``F | Q | B`` of both filters for each interval in ``dts``, s."""
        n, m = self.n, self.model.n
        out = np.zeros((2, len(dts), 3 * n + 2, n))
        for k, dt in enumerate(dts):
            slide = discretise(self.model, float(dt), np.array([self._slide_noise(), 0.0])).Q
            for f in range(2):
                dm = self._sampled(float(dt), f)
                o = out[f, k]
                o[:m, :m], o[n : n + m, :m] = dm.F.T, dm.Q
                o[2 * n, :m], o[2 * n + 1, :m] = dm.B[:, 0], dm.B[:, 1]
                o[2 * n + 2 : 2 * n + 2 + m, :m] = slide
        return out

    def fresh_state(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """Zeroed filter states and scalars (the first sample starts them)."""
        return np.zeros((2, self.n + 2, self.n)), np.zeros(_kernel.N_SC)


@lru_cache(maxsize=32)
def _design(contact: Contact, rate: float, noise: float, mu: float | None, settings: DetectorSettings) -> _Design:
    """A memoised :class:`_Design` (building one solves Riccati equations)."""
    return _Design(contact, rate, noise, mu, settings)


class _KFEngine:
    """The streaming Kalman-filter detector's state."""

    def __init__(self, design: _Design) -> None:
        self.design = design
        self.mats = design.mats(np.array([design.dt, design.dt]))
        self.st, self.sc = design.fresh_state()
        self.t_prev = math.nan
        self.dt_slot = math.nan
        cst, par, st, sc, mats, step = design.cst, design.par, self.st, self.sc, self.mats, _kernel.step
        dt = design.dt

        def update(ft: float, fn: float, base: float = 0.0, t: float | None = None) -> tuple[float, float, bool]:
            if t is None:
                return step(mats, cst, par, st, sc, ft, fn, base, 0, dt)
            return self._timed(ft, fn, base, float(t))

        self.update = update

    def block(self, ft: NDArray[np.float64], fn: NDArray[np.float64], xb: NDArray[np.float64],
              t: NDArray[np.float64] | None) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:  # fmt: skip
        """:func:`_kernel.run` over a block, carrying this engine's state (as ``update`` per sample)."""
        d = self.design
        n = len(ft)
        if t is None:
            kidx, table = np.zeros(n, dtype=np.int32), np.array([d.dt])
        else:
            first = math.isnan(self.t_prev)
            steps = np.diff(t) if first else np.diff(t, prepend=self.t_prev)
            bad = ~(steps > 0)
            if bad.any():
                i = int(np.argmax(bad)) + (1 if first else 0)
                before = t[i - 1] if i > 0 else self.t_prev
                msg = f"sample times must increase: got t = {float(t[i])!r} after {float(before)!r}"
                raise EstimationError(msg)
            kidx, table = _intervals(steps, d.dt)
            if not first:
                kidx = np.ascontiguousarray(kidx[1:])
            self.t_prev = float(t[-1])
        mats = self.mats[:, :1] if table.size == 1 else np.concatenate([self.mats[:, :1], d.mats(table[1:])], axis=1)
        residual, statistic = np.empty(n), np.empty(n)
        alarm = np.zeros(n, dtype=np.bool_)
        _kernel.run(np.ascontiguousarray(mats), d.cst, d.par, self.st, self.sc, ft, fn, xb, kidx, table,
                    residual, statistic, alarm)  # fmt: skip
        return residual, statistic, alarm

    def _timed(self, ft: float, fn: float, base: float, t: float) -> tuple[float, float, bool]:
        d = self.design
        prev, self.t_prev = self.t_prev, t
        if math.isnan(prev):
            return _kernel.step(self.mats, d.cst, d.par, self.st, self.sc, ft, fn, base, 0, d.dt)
        dt = t - prev
        if not dt > 0:
            self.t_prev = prev
            msg = f"sample times must increase: got t = {t!r} after {prev!r}"
            raise EstimationError(msg)
        if abs(dt - d.dt) <= 1e-6 * d.dt:
            return _kernel.step(self.mats, d.cst, d.par, self.st, self.sc, ft, fn, base, 0, d.dt)
        if dt != self.dt_slot:
            self.mats[:, 1] = d.mats(np.array([dt]))[:, 0]
            self.dt_slot = dt
        return _kernel.step(self.mats, d.cst, d.par, self.st, self.sc, ft, fn, base, 1, dt)


class SlipDetector:
    """A streaming slip detector for a control loop: one :meth:`update` per sample.

    Parameters
    ----------
    contact : Contact
        The contact's model parameters (a scenario's ``[contact]``), as
        identified: they may be off by tens of percent.
    rate : float
        Sensor rate, Hz.
    method : {"kf", "cone", "highpass", "innovation"}
        The Kalman-filter detector or one of the baselines
        (:mod:`slipguard.estimation.baselines`).
    mu : float, optional
        Friction estimate mu_hat (from exploration).  ``cone`` needs it.
    noise : float, optional
        Standard deviation of the noise on ft, N.  Without it the detector
        estimates it from its first 0.25 s of samples (:func:`estimate_noise`),
        raising no alarm meanwhile, and then replays them.
    settings : DetectorSettings, optional
        Tuning constants of ``kf``.

    Notes
    -----
    ``update(ft, fn, base=0.0, t=None)`` takes the measured forces (N) and the
    base position (m) of one sample and returns ``(residual, statistic,
    alarm)``: the residual in newtons, the detection statistic (the alarm
    rises at 1) and the alarm.  Without ``t`` the samples are taken as
    ``1 / rate`` apart (the steady-state path); with ``t`` (s) an irregular
    interval runs the time-varying filter.  A NaN sample is lost: the filters
    predict and do not update, it raises no alarm and the detector goes on.
    """

    def __init__(self, contact: Contact, rate: float, method: str = "kf", mu: float | None = None,
                 noise: float | None = None, settings: DetectorSettings | None = None) -> None:  # fmt: skip
        if method not in METHODS:
            msg = f"unknown detection method {method!r}; expected one of {', '.join(METHODS)}"
            raise EstimationError(msg)
        self.contact, self.rate, self.method, self.mu = contact, float(rate), method, mu
        self.settings = settings or DetectorSettings()
        self._buffer: list[tuple[float, float, float, float | None]] | None = None
        if noise is None:
            self._buffer = []
            self._warmup = max(int(round(0.25 * rate)), 8)
            self.update = self._buffered  # type: ignore[method-assign]
        else:
            self._build(float(noise))

    def _build(self, noise: float) -> None:
        self.noise = noise
        if self.method == "kf":
            self.engine: Any = _KFEngine(_design(self.contact, self.rate, noise, self.mu, self.settings))
        else:
            from slipguard.estimation.baselines import streaming_baseline

            self.engine = streaming_baseline(self.method, self.contact, self.rate, self.mu, noise)
        self.update = self.engine.update  # type: ignore[method-assign]

    def _buffered(self, ft: float, fn: float, base: float = 0.0, t: float | None = None) -> tuple[float, float, bool]:
        assert self._buffer is not None  # noqa: S101 - internal state, not validation
        self._buffer.append((ft, fn, base, t))
        if len(self._buffer) < self._warmup:
            return math.nan, 0.0, False
        samples, self._buffer = self._buffer, None
        self._build(estimate_noise([s[0] for s in samples], self.settings.noise_floor))
        out: tuple[float, float, bool] = (math.nan, 0.0, False)
        for s in samples:
            out = self.update(*s)
        return out

    def update(self, ft: float, fn: float, base: float = 0.0, t: float | None = None) -> tuple[float, float, bool]:
        """Process one sample (see the class notes).

        Parameters
        ----------
        ft, fn : float
            Measured tangential and normal force, N (NaN: a lost sample).
        base : float
            Base position, m (0 when the robot does not know its motion).
        t : float, optional
            Sample time, s; without it samples are ``1 / rate`` apart.

        Returns
        -------
        residual : float
            The residual, N (NaN for a lost sample).
        statistic : float
            The detection statistic; the alarm rises at 1.
        alarm : bool
            The alarm.
        """
        raise NotImplementedError  # replaced per instance in __init__  # pragma: no cover

    def update_many(self, ft: ArrayLike, fn: ArrayLike, base: ArrayLike | None = None,
                    t: ArrayLike | None = None) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:  # fmt: skip
        """Process a block of consecutive samples, carrying the state to the next call.

        The outputs equal calling :meth:`update` on each sample in turn, so a
        log fed block by block (a file read in chunks) gives the same residuals
        and alarms as the whole log at once; ``kf`` runs the whole block in
        the compiled kernel, the baselines sample by sample.

        Parameters
        ----------
        ft, fn : array_like, shape (n,)
            Measured tangential and normal force, N (NaN: a lost sample).
        base : array_like, shape (n,), optional
            Base position, m (default zeros).
        t : array_like, shape (n,), optional
            Sample times, s, increasing across calls too; without them the
            samples are ``1 / rate`` apart.  Use one convention for a whole log.

        Returns
        -------
        residual : ndarray, shape (n,)
            The residuals, N (NaN at lost samples).
        statistic : ndarray, shape (n,)
            The detection statistic; the alarm rises at 1.
        alarm : ndarray of bool, shape (n,)
            The alarm.

        Raises
        ------
        EstimationError
            When the columns differ in length or the times do not increase.
        """
        cols = [np.require(np.asarray(v, dtype=float), requirements="C") for v in (ft, fn)]
        n = cols[0].size
        xb = np.zeros(n) if base is None else np.require(np.asarray(base, dtype=float), requirements="C")
        tt = None if t is None else np.require(np.asarray(t, dtype=float), requirements="C")
        if any(v.ndim != 1 or v.size != n for v in (*cols, xb, *(() if tt is None else (tt,)))):
            msg = "update_many: ft, fn, base and t must be 1-D arrays of one length"
            raise EstimationError(msg)
        residual, statistic = np.empty(n), np.empty(n)
        alarm = np.zeros(n, dtype=np.bool_)
        i = 0
        while i < n and (self._buffer is not None or self.method != "kf"):
            residual[i], statistic[i], alarm[i] = self.update(cols[0][i], cols[1][i], xb[i],
                                                              None if tt is None else tt[i])  # fmt: skip
            i += 1
        if i < n:
            rest = self.engine.block(cols[0][i:], cols[1][i:], xb[i:], None if tt is None else tt[i:])
            residual[i:], statistic[i:], alarm[i:] = rest
        return residual, statistic, alarm

    @property
    def threshold(self) -> float:
        """The statistic at which the alarm rises (1 for every method)."""
        return 1.0


@dataclass(frozen=True, eq=False)
class DetectionResult:
    """What a detector says about a whole log.

    It unpacks as ``residual, statistic, alarm = result``.

    Parameters
    ----------
    t : ndarray
        Sample times, s.
    residual : ndarray
        The residual, N (NaN at lost samples).
    statistic : ndarray
        The detection statistic; the alarm rises where it reaches ``threshold``.
    alarm : ndarray of bool
        The alarm per sample.
    method : str
        The method that produced it.
    threshold : float
        The statistic's alarm level.
    ft, fn : ndarray
        The measured forces it was computed from, N (for the figure).
    noise : float
        The noise standard deviation used, N.
    """

    t: NDArray[np.float64]
    residual: NDArray[np.float64]
    statistic: NDArray[np.float64]
    alarm: NDArray[np.bool_]
    method: str = "kf"
    threshold: float = 1.0
    ft: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    fn: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    noise: float = 0.0

    def __iter__(self) -> Iterator[NDArray[Any]]:
        return iter((self.residual, self.statistic, self.alarm))

    def __len__(self) -> int:
        return len(self.t)

    def plot(self, path: str | Path | None = None) -> Figure:
        """Forces; residual; statistic with its threshold; alarms shaded."""
        from slipguard.estimation.plot import plot_detection

        return plot_detection(self, path)


def _column(log: Any, name: str) -> NDArray[np.float64] | None:
    if isinstance(log, dict):
        value = log.get(name)
    else:
        value = getattr(log, name, None)
        if value is None and hasattr(log, "data"):
            value = log.data.get(name)
    return None if value is None else np.asarray(value, dtype=float)


def _arrays(log: Any) -> tuple[NDArray[np.float64], ...]:
    cols = {name: _column(log, name) for name in ("t", "ft", "fn")}
    for name, value in cols.items():
        if value is None:
            msg = f"the log has no column {name!r}"
            raise EstimationError(msg)
    t, ft, fn = cols["t"], cols["ft"], cols["fn"]
    assert t is not None and ft is not None and fn is not None  # noqa: S101 - narrowing for typing
    base = _column(log, "base")
    base = np.zeros_like(t) if base is None else base
    if not (t.ndim == ft.ndim == fn.ndim == base.ndim == 1 and len(t) == len(ft) == len(fn) == len(base)):
        msg = "the log's columns t, ft, fn, base must be 1-D and of one length"
        raise EstimationError(msg)
    if len(t) == 0:
        msg = "the log is empty"
        raise EstimationError(msg)
    dt = np.diff(t)
    if not (np.isfinite(t[0]) and np.isfinite(t[-1]) and dt.min(initial=1.0) > 0):
        msg = "the log's times t must be finite and strictly increasing"
        raise EstimationError(msg)
    return t, ft, fn, base, dt


def _intervals(dt: NDArray[np.float64], dt0: float) -> tuple[NDArray[np.int32], NDArray[np.float64]]:
    """Per sample, an index into a table of intervals (0: the nominal one).

    ``dt`` holds the intervals before samples 1, 2, ... (sample 0 has none).
    """
    kidx = np.zeros(len(dt) + 1, dtype=np.int32)
    if len(dt) == 0 or (dt.max() - dt0 <= 1e-6 * dt0 and dt0 - dt.min() <= 1e-6 * dt0):
        return kidx, np.array([dt0])
    regular = np.abs(dt - dt0) <= 1e-6 * dt0
    odd = np.unique(dt[~regular])
    kidx[1:][~regular] = np.searchsorted(odd, dt[~regular]) + 1
    return kidx, np.concatenate(([dt0], odd))


def nominal_rate(dt: NDArray[np.float64]) -> float:
    """The sample rate of a log, Hz: one over the median of its intervals ``dt`` (s)."""
    if len(dt) == 0:
        return 1.0
    return 1.0 / float(np.median(dt[: 100_000]))


def detect(log: Any, contact: Contact, method: str = "kf", mu: float | None = None, *,
           noise: float | None = None, rate: float | None = None,
           settings: DetectorSettings | None = None) -> DetectionResult:  # fmt: skip
    """Run a slip detector over a whole log.

    Parameters
    ----------
    log : Log, Run or mapping
        Anything with columns ``t`` (s), ``ft``, ``fn`` (N) and optionally
        ``base`` (m; 0 when absent).  Other columns are ignored.
    contact : Contact
        The contact's model parameters.
    method : {"kf", "cone", "highpass", "innovation"}
        The detector.
    mu : float, optional
        Friction estimate mu_hat.
    noise : float, optional
        Noise standard deviation on ft, N (default: estimated from the whole
        log with :func:`estimate_noise`).
    rate : float, optional
        Nominal sample rate, Hz (default: from the median interval of t).
    settings : DetectorSettings, optional
        Tuning constants of ``kf``.

    Returns
    -------
    DetectionResult
        The same residuals (to 1e-9 N) and alarms as feeding a
        :class:`SlipDetector` built with the same noise sample by sample
        (with ``t``).
    """
    t, ft, fn, base, dt = _arrays(log)
    if method not in METHODS:
        msg = f"unknown detection method {method!r}; expected one of {', '.join(METHODS)}"
        raise EstimationError(msg)
    settings = settings or DetectorSettings()
    rate = nominal_rate(dt) if rate is None else float(rate)
    sigma = estimate_noise(ft, settings.noise_floor) if noise is None else max(float(noise), settings.noise_floor)
    if method != "kf":
        from slipguard.estimation.baselines import batch_baseline

        res, stat, alarm = batch_baseline(method, t, ft, fn, contact, rate, mu, sigma)
        return DetectionResult(t, res, stat, alarm, method, 1.0, ft, fn, sigma)
    design = _design(contact, rate, sigma, mu, settings)
    kidx, table = _intervals(dt, design.dt)
    mats = design.mats(table)
    st, sc = design.fresh_state()
    residual, statistic = np.empty(len(t)), np.empty(len(t))
    alarm = np.zeros(len(t), dtype=np.bool_)
    _kernel.run(mats, design.cst, design.par, st, sc, ft, fn, base, kidx, table, residual, statistic, alarm)
    return DetectionResult(t, residual, statistic, alarm, method, 1.0, ft, fn, design.noise)
