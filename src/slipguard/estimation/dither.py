"""Detector method ``dither``: slip and friction from the grip's own variation (docs/dither.md).

A stuck contact transmits its load whatever the grip does; a sliding one
transmits ``mu fn``.  So the coupling ``b`` of ``ft = a + b fn`` is 0 stuck and
mu sliding.  At the dither frequency f (found in fn, or given) both forces
are demodulated, after a first difference that turns a ramp into a constant
(the ratio of the two is unchanged, both being filtered alike)::

    u_t = ft_k - ft_(k-1),  u_n = fn_k - fn_(k-1)
    Z_t = LP(u_t e^(-j w t)),  Z_n = LP(u_n e^(-j w t))     (LP: `order` first-order low-passes, corner fc)
    c   = Z_t conj(Z_n) / |Z_n|^2 / G_pad(j w)             (G_pad: ft measures the friction through the pad)
    b   = Re(c) sign(ft)                                    (the in-phase coupling: mu while sliding fast)

Its uncertainty ``sigma_b`` adds two parts: the sensor noise of ft through
the lock-in (``sigma_t |1 - e^(-j w dt)| sqrt(sum h^2 / 2) / |Z_n|``), and
what ft does at two side frequencies ``f -+ 2 fc`` that the coupling does
not explain (a load step or a ring: broadband force that is not friction).  The
contact slides while ``b >= max(b_on, h sigma_b)``, and until ``b`` falls
below ``b_off``.  Where ``h sigma_b > b_on`` the grip's variation is too
small to tell (flagged per sample; a log where it is everywhere is refused).

A sample whose ft no contact could carry (``|ft| > outlier_mu fn + outlier_z
sigma_t``) and that jumps from the last used ft by more than ``outlier_z``
standard deviations of a difference (``outlier_z sqrt(2) sigma_t``) is an
outlier: the lock-in skips it in both channels, as a lost sample, and it is
reported (docs/dither.md, section 3).
"""

from __future__ import annotations

import cmath
import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import NDArray
from scipy.signal import lfilter, welch

from slipguard.control.dither import lockin_bandwidth, pad_mode
from slipguard.errors import EstimationError
from slipguard.scenario.schema import Contact

__all__ = [
    "DitherSettings",
    "DitherResult",
    "find_dither",
    "pad_gain",
    "lockin",
    "detect_dither",
    "DitherEngine",
    "lockin_noise_gain",
]


@dataclass(frozen=True)
class DitherSettings:
    """Tuning of the ``dither`` method (docs/dither.md).

    Parameters
    ----------
    bandwidth : float, optional
        Corner of the lock-in's low-pass, Hz (default:
        :func:`~slipguard.control.dither.lockin_bandwidth` of the contact).
        The window: a lower corner is less noisy and later.
    order : int
        First-order low-passes in cascade.
    b_on : float
        The smallest coupling (friction coefficient) read as sliding.
    b_off : float
        Sliding ends when the coupling falls below this.
    h : float
        The coupling must also be ``h`` of its standard deviations.
    side : float
        The side frequencies are ``f -+ side * bandwidth`` (at most ``f / 2`` away), Hz.
    search_min : float
        Lowest frequency searched for a dither in fn, Hz.
    peak_ratio : float
        A dither is a spectral peak of fn's difference this many times the
        median of the band searched.
    outlier_mu : float
        No contact transmits more than this many times fn: a sample with
        ``|ft| > outlier_mu fn + outlier_z sigma_t`` (N) that also jumps from
        the last used ft by more than ``outlier_z sqrt(2) sigma_t`` (N) is an
        outlier, skipped by the lock-in (``inf``: no screening).
    outlier_z : float
        See ``outlier_mu``, in standard deviations of ft's noise.
    """

    bandwidth: float | None = None
    order: int = 2
    b_on: float = 0.1
    b_off: float = 0.05
    h: float = 4.0
    side: float = 2.0
    search_min: float = 5.0
    peak_ratio: float = 100.0
    outlier_mu: float = 3.0
    outlier_z: float = 10.0


def pad_gain(contact: Contact, frequency: float) -> complex:
    """``ft / F`` at ``frequency``: how the sensor sees the friction force through the sliding pad.

    ``(k + j w beta) / (k - m w^2 + j w beta)`` (1 for a rigid pad), from
    ``m x'' = -ft - F`` and ``ft = k x + beta x'``.

    Parameters
    ----------
    contact : Contact
        The contact's parameters.
    frequency : float
        Hz.
    """
    if contact.rigid_pad:
        return 1.0 + 0.0j
    w = 2.0 * math.pi * frequency
    num = complex(contact.k, w * contact.beta)
    return num / (num - contact.m * w * w)


def lockin_noise_gain(g: float, order: int) -> float:
    """``sum h_k^2`` of the impulse response of ``order`` cascaded low-passes ``y += g (x - y)``.

    Parameters
    ----------
    g : float
        The low-pass gain per sample, ``1 - exp(-2 pi fc dt)``.
    order : int
        How many in cascade.
    """
    n = int(min(max(40.0 * order / g, 64), 2_000_000))
    h = np.zeros(n)
    h[0] = 1.0
    for _ in range(order):
        h = lfilter([g], [1.0, -(1.0 - g)], h)
    return float(np.sum(h * h))


def find_dither(
    t: NDArray[np.float64], fn: NDArray[np.float64], rate: float, settings: DitherSettings | None = None
) -> tuple[float, float]:
    """The frequency and amplitude of the grip's periodic variation, found in fn.

    Welch's periodogram of fn's first difference (a ramp of the grasp is a
    constant there); the highest peak between ``search_min`` and 0.45 of
    the rate, if it stands ``peak_ratio`` above the band's median, refined
    by a parabola through the logarithms of its three bins.

    Parameters
    ----------
    t : ndarray
        Sample times, s.
    fn : ndarray
        Measured normal force, N.
    rate : float
        Sample rate, Hz.
    settings : DitherSettings, optional

    Returns
    -------
    frequency : float
        Hz.
    amplitude : float
        Amplitude of the sine in fn, N.

    Raises
    ------
    EstimationError
        When fn has no periodic component that stands out.
    """
    s = settings or DitherSettings()
    ok = np.isfinite(fn)
    u = np.diff(fn[ok])
    n = len(u)
    if n < 64:
        msg = f"the log is too short to find a dither in fn ({n + 1} usable samples, at least 65 needed)"
        raise EstimationError(msg)
    seg = int(min(n, 2 ** math.ceil(math.log2(2.0 * rate))))
    f, p = welch(u, fs=rate, nperseg=seg, detrend="constant")
    band = (f >= s.search_min) & (f <= 0.45 * rate)
    if band.sum() < 5:
        msg = f"no frequencies to search for a dither between {s.search_min:g} Hz and 0.45 of the rate {rate:g} Hz"
        raise EstimationError(msg)
    idx = np.flatnonzero(band)
    k = int(idx[np.argmax(p[idx])])
    ratio = float(p[k] / max(float(np.median(p[idx])), 1e-300))
    if ratio < s.peak_ratio:
        msg = (
            f"fn has no periodic component between {s.search_min:g} and {0.45 * rate:g} Hz that stands out "
            f"(the highest peak, at {f[k]:.3g} Hz, is {ratio:.3g} times the median power, {s.peak_ratio:g} needed): "
            "the grip does not vary in a way the dither method can read; give dither_frequency if it does"
        )
        raise EstimationError(msg)
    df = float(f[1] - f[0])
    freq = float(f[k])
    if 0 < k < len(p) - 1 and min(p[k - 1], p[k + 1]) > 0:
        a, b, c = np.log(p[k - 1]), np.log(p[k]), np.log(p[k + 1])
        den = a - 2 * b + c
        if den < 0:
            freq += df * float(0.5 * (a - c) / den)
    _, zn = lockin(t[ok], fn[ok], fn[ok], freq, rate, DitherSettings(bandwidth=max(freq / 20.0, 0.5)))
    amp = 2.0 * float(np.median(np.abs(zn[len(zn) // 4 :]))) / abs(1.0 - cmath.exp(-2j * math.pi * freq / rate))
    return freq, amp


def _cascade(x: NDArray[np.complex128], g: float, order: int) -> NDArray[np.complex128]:
    y = x
    for _ in range(order):
        y = lfilter([g], [1.0, -(1.0 - g)], y)
    return np.asarray(y, dtype=np.complex128)


def _differences(x: NDArray[np.float64]) -> NDArray[np.float64]:
    """First differences across lost samples: 0 at a lost sample, the jump since the last usable one after it."""
    out = np.zeros(len(x))
    last = math.nan
    for i, v in enumerate(x):  # (a loop: lost samples are rare, and the rule is the streaming one)
        if math.isfinite(v):
            out[i] = 0.0 if math.isnan(last) else v - last
            last = v
    return out


def lockin(
    t: NDArray[np.float64],
    ft: NDArray[np.float64],
    fn: NDArray[np.float64],
    frequency: float,
    rate: float,
    settings: DitherSettings,
) -> tuple[NDArray[np.complex128], NDArray[np.complex128]]:
    """The demodulated differences of ft and fn at ``frequency``: ``(Z_t, Z_n)`` (N, complex).

    For ``x = A cos(w t + phi)`` the settled ``Z`` is ``(A / 2) e^(j phi)
    (1 - e^(-j w dt))`` (plus a ripple at 2 w that the low-pass attenuates).

    Parameters
    ----------
    t : ndarray
        Sample times, s.
    ft, fn : ndarray
        Measured forces, N.
    frequency : float
        The dither frequency, Hz.
    rate : float
        Sample rate, Hz.
    settings : DitherSettings
        Its ``bandwidth`` (Hz, required here) and ``order``.
    """
    if settings.bandwidth is None:
        msg = "lockin needs the low-pass corner: settings.bandwidth"
        raise EstimationError(msg)
    g = 1.0 - math.exp(-2.0 * math.pi * settings.bandwidth / rate)
    e = np.exp(-2j * math.pi * frequency * t)
    return _cascade(_differences(ft) * e, g, settings.order), _cascade(_differences(fn) * e, g, settings.order)


@dataclass(frozen=True)
class DitherResult:
    """What the lock-in says per sample (:func:`detect_dither`).

    Parameters
    ----------
    b : ndarray
        The in-phase coupling of ft to fn at the dither frequency (0 stuck, mu sliding fast).
    sigma : ndarray
        Its standard deviation (noise and unexplained force at the side frequency).
    sliding : ndarray of bool
        Whether the contact slides.
    tellable : ndarray of bool
        Whether the grip's variation resolves ``b_on`` (``h sigma <= b_on``).
    statistic : ndarray
        ``b / max(b_on, h sigma)``: sliding starts at 1.
    amplitude : ndarray
        The ft amplitude at the dither frequency that follows fn, N (``b`` times fn's amplitude).
    fn_amplitude : ndarray
        fn's amplitude at the dither frequency, N.
    frequency : float
        The dither frequency, Hz.
    bandwidth : float
        The lock-in's corner, Hz.
    outlier : ndarray of bool
        The samples skipped as outliers (ft beyond what fn allows and far from the last used ft).
    """

    b: NDArray[np.float64]
    sigma: NDArray[np.float64]
    sliding: NDArray[np.bool_]
    tellable: NDArray[np.bool_]
    statistic: NDArray[np.float64]
    amplitude: NDArray[np.float64]
    fn_amplitude: NDArray[np.float64]
    frequency: float
    bandwidth: float
    outlier: NDArray[np.bool_] = field(default_factory=lambda: np.zeros(0, dtype=np.bool_))


class _Constants:
    """What one design of the lock-in fixes: gains, pad correction, noise factor, settling samples."""

    def __init__(self, contact: Contact, rate: float, noise: float, frequency: float, settings: DitherSettings) -> None:
        if not (math.isfinite(frequency) and 0 < frequency < 0.5 * rate):
            msg = f"the dither frequency must be between 0 and half the rate {rate:g} Hz, got {frequency!r}"
            raise EstimationError(msg)
        if frequency >= 0.5 * pad_mode(contact):
            msg = (
                f"a dither at {frequency:.3g} Hz is beyond half the sliding pad's mode "
                f"({pad_mode(contact):.3g} Hz): "
                "ft does not measure the friction force there"
            )
            raise EstimationError(msg)
        s = settings
        if not (s.outlier_mu > 0 and s.outlier_z > 0):
            msg = f"outlier_mu and outlier_z must be > 0, got {s.outlier_mu!r} and {s.outlier_z!r}"
            raise EstimationError(msg)
        self.settings = s
        # the screen: ft beyond outlier_mu fn + margin, and a jump from the last used ft beyond `jump` (N)
        self.margin = s.outlier_z * noise
        self.jump = s.outlier_z * math.sqrt(2.0) * noise
        self.bandwidth = lockin_bandwidth(contact, frequency) if s.bandwidth is None else float(s.bandwidth)
        self.frequency, self.rate = float(frequency), float(rate)
        self.w, dt = 2.0 * math.pi * frequency, 1.0 / rate
        self.g = 1.0 - math.exp(-2.0 * math.pi * self.bandwidth * dt)
        offset = min(s.side * self.bandwidth, 0.5 * frequency)  # (not nearer DC than half the dither)
        self.sides = (frequency - offset, frequency + offset)
        self.pad = pad_gain(contact, frequency)
        self.pad_sides = tuple(pad_gain(contact, f) / self.pad for f in self.sides)
        self.diff_gain = abs(1.0 - cmath.exp(-1j * self.w * dt))
        # the difference's gain at the sides against the dither's: white noise there reads as at the dither
        self.side_scale = tuple(self.diff_gain / abs(1.0 - cmath.exp(-2j * math.pi * f * dt)) for f in self.sides)
        self.noise_z = noise * self.diff_gain * math.sqrt(0.5 * lockin_noise_gain(self.g, s.order))
        self.settle = int(math.ceil(3.0 * s.order / (2.0 * math.pi * self.bandwidth * dt)))
        self.ws = tuple(2.0 * math.pi * f for f in self.sides)
        self.gdc = 1.0 - math.exp(-2.0 * math.pi * self.bandwidth * dt)


def _is_outlier(k: _Constants, ft: float, fn: float, last: float) -> bool:
    """Whether a sample (N, N) is an outlier, given the last used ft (N; NaN: none yet, the bound alone decides)."""
    s = k.settings
    if not (math.isfinite(ft) and math.isfinite(fn) and fn > 0.0):  # (the bound needs the measured fn)
        return False
    return abs(ft) > s.outlier_mu * fn + k.margin and not abs(ft - last) <= k.jump


def _screen(k: _Constants, ft: NDArray[np.float64], fn: NDArray[np.float64]) -> NDArray[np.bool_]:
    """The outliers of a whole log, sample by sample as :class:`DitherEngine` finds them."""
    out = np.zeros(len(ft), dtype=np.bool_)
    s = k.settings
    bound = s.outlier_mu * np.where(np.isfinite(fn) & (fn > 0.0), fn, np.inf) + k.margin
    suspect = np.flatnonzero(np.isfinite(ft) & (np.abs(ft) > bound))  # (rare: the rest need no loop)
    if not suspect.size:
        return out
    # the last used sample before each: the last finite non-suspect one, or a suspect kept since
    plain = np.isfinite(ft)
    plain[suspect] = False
    idx = np.where(plain, np.arange(len(ft)), -1)
    prev = np.concatenate(([-1], np.maximum.accumulate(idx)[:-1]))
    kept = -1
    for i in suspect:
        j = max(int(prev[i]), kept)
        if _is_outlier(k, float(ft[i]), float(fn[i]), float(ft[j]) if j >= 0 else math.nan):
            out[i] = True
        else:
            kept = int(i)
    return out


def _held_level(ft: NDArray[np.float64], g: float) -> NDArray[np.float64]:
    """ft's level (a first-order low-pass of gain ``g``) over usable samples, held across lost ones (0 before any)."""
    ok = np.isfinite(ft)
    if ok.all():
        return np.asarray(lfilter([g], [1.0, -(1.0 - g)], ft), dtype=np.float64)
    used = lfilter([g], [1.0, -(1.0 - g)], ft[ok]) if ok.any() else np.zeros(0)
    last = np.cumsum(ok) - 1  # the index among the usable samples of the last one up to each sample
    return np.where(last >= 0, np.concatenate((used, [0.0]))[last], 0.0)


def _decide(
    k: _Constants,
    zt: complex,
    zn: complex,
    sides: tuple[complex, complex, complex, complex],
    level: float,
    was: bool,
    i: int,
) -> tuple[float, float, bool, bool, float, float]:
    """One sample's coupling, sigma, sliding, tellable, statistic and amplitude from the lock-in's outputs."""
    s = k.settings
    mag2 = zn.real * zn.real + zn.imag * zn.imag
    if mag2 <= 0.0 or i < k.settle:
        return math.nan, math.inf, False, False, math.nan, math.nan
    c = zt * zn.conjugate() / mag2
    sign = -1.0 if level < 0 else 1.0
    b = (c / k.pad).real * sign
    mag = math.sqrt(mag2)
    # what ft does beside the dither that the coupling does not explain (rms of the two sides)
    lo = abs(sides[0] - c * k.pad_sides[0] * sides[1]) * k.side_scale[0]
    hi = abs(sides[2] - c * k.pad_sides[1] * sides[3]) * k.side_scale[1]
    unexplained = math.sqrt(0.5 * (lo * lo + hi * hi))
    sigma = math.hypot(k.noise_z, unexplained / math.sqrt(2.0)) / (mag * abs(k.pad))
    bar = max(s.b_on, s.h * sigma)
    tellable = s.h * sigma <= s.b_on
    sliding = b >= bar or (was and b >= s.b_off and tellable)
    amp_n = 2.0 * mag / k.diff_gain
    return b, sigma, sliding, tellable, b / bar, b * amp_n


def detect_dither(
    t: NDArray[np.float64],
    ft: NDArray[np.float64],
    fn: NDArray[np.float64],
    contact: Contact,
    rate: float,
    noise: float,
    frequency: float,
    settings: DitherSettings | None = None,
) -> DitherResult:
    """The ``dither`` method over whole arrays (the same numbers as :class:`DitherEngine` sample by sample).

    Parameters
    ----------
    t : ndarray
        Sample times, s.
    ft, fn : ndarray
        Measured forces, N (NaN: lost).
    contact : Contact
        The contact's parameters (its pad, for ``G_pad``; its modes, for the corner).
    rate : float
        Sample rate, Hz.
    noise : float
        Noise standard deviation of ft, N.
    frequency : float
        The dither frequency, Hz.
    settings : DitherSettings, optional

    Returns
    -------
    DitherResult
    """
    k = _Constants(contact, rate, noise, frequency, settings or DitherSettings())
    s = k.settings
    outlier = _screen(k, ft, fn)
    if outlier.any():  # skipped in both channels: the difference across it keeps ft's and fn's ratio
        ft, fn = np.where(outlier, np.nan, ft), np.where(outlier, np.nan, fn)
    ut, un = _differences(ft), _differences(fn)
    e = np.exp(-1j * k.w * t)
    zt, zn = _cascade(ut * e, k.g, s.order), _cascade(un * e, k.g, s.order)
    side = []
    for w in k.ws:
        es = np.exp(-1j * w * t)
        side += [_cascade(ut * es, k.g, s.order), _cascade(un * es, k.g, s.order)]
    level = _held_level(ft, k.gdc)
    n = len(t)
    out_b, out_s, out_stat, out_amp = np.empty(n), np.empty(n), np.empty(n), np.empty(n)
    sliding, tellable = np.zeros(n, dtype=np.bool_), np.zeros(n, dtype=np.bool_)
    was = False
    for i in range(n):
        four = (complex(side[0][i]), complex(side[1][i]), complex(side[2][i]), complex(side[3][i]))
        b, sig, was, tell, stat, amp = _decide(k, complex(zt[i]), complex(zn[i]), four, float(level[i]), was, i)
        out_b[i], out_s[i], sliding[i], tellable[i], out_stat[i], out_amp[i] = b, sig, was, tell, stat, amp
    amp_n = 2.0 * np.abs(zn) / k.diff_gain
    return DitherResult(out_b, out_s, sliding, tellable, out_stat, out_amp, amp_n, k.frequency, k.bandwidth, outlier)


class DitherEngine:
    """The ``dither`` method one sample at a time: ``update(ft, fn, base=0.0, t=None) -> (residual, statistic, alarm)``.

    Parameters
    ----------
    contact : Contact
        The contact's parameters.
    rate : float
        Sample rate, Hz.
    noise : float
        Noise standard deviation of ft, N.
    frequency : float
        The dither frequency, Hz.
    settings : DitherSettings, optional

    Attributes
    ----------
    b, sigma : float
        The last coupling and its standard deviation.
    sliding, tellable : bool
        The last sample's state (module docstring).
    mu_hat : float
        ``b`` while sliding, NaN otherwise.
    outliers : int
        Samples skipped so far as outliers (module docstring).
    outlier : bool
        Whether the last sample was one.
    """

    def __init__(
        self, contact: Contact, rate: float, noise: float, frequency: float, settings: DitherSettings | None = None
    ) -> None:
        self.k = _Constants(contact, rate, noise, frequency, settings or DitherSettings())
        order = self.k.settings.order
        self._z = [[0j] * order for _ in range(6)]
        self._last_t, self._last_n = math.nan, math.nan
        self._level = 0.0
        self._i = 0
        self.b, self.sigma, self.sliding, self.tellable, self.mu_hat = math.nan, math.inf, False, False, math.nan
        self.clock = "regular"
        self.outliers, self.outlier = 0, False

    def update(self, ft: float, fn: float, base: float = 0.0, t: float | None = None) -> tuple[float, float, bool]:
        """One sample (N, N, m, s): ``(residual, statistic, alarm)``; the residual is the ft amplitude that follows fn.

        Parameters
        ----------
        ft, fn : float
            Measured forces, N (NaN: lost).
        base : float
            Base position, m (unused).
        t : float, optional
            Sample time, s (default: ``i / rate``).
        """
        k = self.k
        now = self._i / k.rate if t is None else float(t)
        self.outlier = _is_outlier(k, ft, fn, self._last_t)
        if self.outlier:  # skipped in both channels, as a lost sample
            ft = fn = math.nan
            self.outliers += 1
        ut = 0.0
        if math.isfinite(ft):
            ut = 0.0 if math.isnan(self._last_t) else ft - self._last_t
            self._last_t = ft
        un = 0.0
        if math.isfinite(fn):
            un = 0.0 if math.isnan(self._last_n) else fn - self._last_n
            self._last_n = fn
        e, e0, e1 = (cmath.exp(-1j * w * now) for w in (k.w, *k.ws))
        outs = []
        g = k.g
        for chain, x in zip(self._z, (ut * e, un * e, ut * e0, un * e0, ut * e1, un * e1), strict=True):
            for j in range(len(chain)):
                chain[j] = chain[j] + g * (x - chain[j])
                x = chain[j]
            outs.append(x)
        if math.isfinite(ft):  # (a lost sample or an outlier brings no level: held, not pulled to 0)
            self._level += k.gdc * (ft - self._level)
        sides = (outs[2], outs[3], outs[4], outs[5])
        b, sig, self.sliding, self.tellable, stat, amp = _decide(
            k, outs[0], outs[1], sides, self._level, self.sliding, self._i
        )
        self._i += 1
        self.b, self.sigma = b, sig
        self.mu_hat = b if self.sliding else math.nan
        return amp, stat, self.sliding

    @property
    def frequency(self) -> float:
        """The dither frequency, Hz."""
        return self.k.frequency

    @property
    def fn_amplitude(self) -> float:
        """fn's amplitude at the dither frequency after the last sample, N (``DitherResult.fn_amplitude``)."""
        return 2.0 * abs(self._z[1][-1]) / self.k.diff_gain
