"""The baselines the Kalman-filter detector must beat (docs/method.md, section 2).

- ``cone``: alarm when ``|ft| >= 0.95 mu_hat fn``;
- ``highpass``: alarm when the high-passed tangential force leaves a band of a
  few noise standard deviations (the classic force-derivative detector);
- ``innovation``: a random-walk Kalman filter on ft alone, alarm on its
  normalised innovation.

Each has the same outputs as the detector: a residual (N), a statistic whose
alarm level is 1, and the alarm, with the same kind of hysteresis (the alarm
releases at half its level, or for ``cone`` three noise standard deviations
inside the cone).  The band of ``highpass`` and ``innovation`` comes from the
same false-alarm rate through the Gaussian tail (docs/detection.md, section 6).
"""

from __future__ import annotations

import math

import numpy as np
from numba import types as nt
from numpy.typing import NDArray
from scipy.special import ndtri

from slipguard import _jit
from slipguard._jit import njit
from slipguard.errors import EstimationError
from slipguard.scenario.schema import Contact

__all__ = [
    "CONE_FRACTION",
    "HIGHPASS_CUTOFF",
    "RANDOM_WALK_Q",
    "BASELINE_RATE",
    "band",
    "batch_baseline",
    "streaming_baseline",
]

#: the cone baseline alarms at this fraction of mu_hat fn
CONE_FRACTION = 0.95
#: corner frequency of the high-pass baseline, Hz
HIGHPASS_CUTOFF = 5.0
#: spectral density of the innovation baseline's random walk, N^2/s
RANDOM_WALK_Q = 1.0
#: design false-alarm rate of the band baselines, per minute
BASELINE_RATE = 0.1


def band(rate: float, false_alarm_rate: float = BASELINE_RATE) -> float:
    """The two-sided Gaussian band, standard deviations, for one false alarm per ``1/rate`` minutes."""
    alpha = false_alarm_rate / (60.0 * rate)
    return float(-ndtri(0.5 * alpha))


# one explicit signature each (compiled once, at import, or loaded from the cache)
_RVA = nt.Array(nt.float64, 1, "A", readonly=True)  # read only here (a writable array converts to it)


@njit((nt.float64[::1],) + (nt.float64,) * 4, cache=True)
def _cone_step(sc: NDArray[np.float64], ft: float, fn: float, mu: float, sigma: float) -> tuple[float, float, bool]:
    if math.isnan(ft) or math.isnan(fn):
        return math.nan, sc[1], sc[0] != 0.0
    limit = CONE_FRACTION * mu * max(fn, 0.0)
    stat = abs(ft) / limit if limit > 0 else math.inf
    on = sc[0] != 0.0
    if not on:
        on = stat >= 1.0
    else:
        on = abs(ft) >= limit - 3.0 * sigma
    sc[0] = 1.0 if on else 0.0
    sc[1] = stat
    return abs(ft) - limit, stat, on


@njit((nt.float64[::1],) + (nt.float64,) * 4, cache=True)
def _highpass_step(sc: NDArray[np.float64], ft: float, a: float, h: float, s_hp: float) -> tuple[float, float, bool]:
    # sc: alarm, statistic, y, previous ft, started
    if math.isnan(ft):
        return math.nan, sc[1], sc[0] != 0.0
    if sc[4] == 0.0:
        sc[3] = ft
        sc[4] = 1.0
    y = a * (sc[2] + ft - sc[3])
    sc[2] = y
    sc[3] = ft
    stat = abs(y) / (h * s_hp)
    on = sc[0] != 0.0
    on = stat >= 1.0 if not on else stat >= 0.5
    sc[0] = 1.0 if on else 0.0
    sc[1] = stat
    return y, stat, on


@njit((nt.float64[::1],) + (nt.float64,) * 4, cache=True)
def _innovation_step(sc: NDArray[np.float64], ft: float, K: float, S: float, h: float) -> tuple[float, float, bool]:
    # sc: alarm, statistic, estimate, started
    if math.isnan(ft):
        return math.nan, sc[1], sc[0] != 0.0
    if sc[3] == 0.0:
        sc[2] = ft
        sc[3] = 1.0
    e = ft - sc[2]
    sc[2] += K * e
    stat = abs(e) / (h * math.sqrt(S))
    on = sc[0] != 0.0
    on = stat >= 1.0 if not on else stat >= 0.5
    sc[0] = 1.0 if on else 0.0
    sc[1] = stat
    return e, stat, on


def _random_walk(rate: float, sigma: float) -> tuple[float, float]:
    """Steady gain and innovation variance of the scalar random-walk filter."""
    q, R = RANDOM_WALK_Q / rate, sigma**2
    P = 0.5 * (q + math.sqrt(q * q + 4.0 * q * R))  # prior: P^2 = q (P + R)
    return P / (P + R), P + R


def _highpass(rate: float) -> tuple[float, float]:
    """Pole ``a`` of the first-order high-pass and its white-noise gain (std ratio)."""
    tau = 1.0 / (2.0 * math.pi * HIGHPASS_CUTOFF)
    a = tau / (tau + 1.0 / rate)
    return a, math.sqrt(2.0 * a * a / (1.0 + a))


class _Baseline:
    """A streaming baseline: ``update(ft, fn, base=0.0, t=None) -> (residual, statistic, alarm)``."""

    def __init__(self, method: str, contact: Contact, rate: float, mu: float | None, sigma: float) -> None:
        self.sc = np.zeros(5)
        sc = self.sc
        if method == "cone":
            mu_hat = contact.mu_d if mu is None else float(mu)

            def update(ft: float, fn: float, base: float = 0.0, t: float | None = None) -> tuple[float, float, bool]:
                return _cone_step(sc, ft, fn, mu_hat, sigma)
        elif method == "highpass":
            a, gain = _highpass(rate)
            h = band(rate)

            def update(ft: float, fn: float, base: float = 0.0, t: float | None = None) -> tuple[float, float, bool]:
                return _highpass_step(sc, ft, a, h, gain * sigma)
        elif method == "innovation":
            K, S = _random_walk(rate, sigma)
            h = band(rate)

            def update(ft: float, fn: float, base: float = 0.0, t: float | None = None) -> tuple[float, float, bool]:
                return _innovation_step(sc, ft, K, S, h)
        else:
            msg = f"unknown baseline {method!r}"
            raise EstimationError(msg)
        self.update = update


def streaming_baseline(method: str, contact: Contact, rate: float, mu: float | None, sigma: float) -> _Baseline:
    """A streaming baseline detector (``cone`` without ``mu`` uses the contact's mu_d: an oracle)."""
    return _Baseline(method, contact, rate, mu, sigma)


@njit((_RVA, _RVA, nt.float64, nt.float64, nt.float64[:], nt.float64[:], nt.boolean[:]), cache=True)
def _run_cone(
    ft: NDArray[np.float64],
    fn: NDArray[np.float64],
    mu: float,
    sigma: float,
    res: NDArray[np.float64],
    stat: NDArray[np.float64],
    alarm: NDArray[np.bool_],
) -> None:
    sc = np.zeros(5)
    for i in range(ft.shape[0]):
        res[i], stat[i], alarm[i] = _cone_step(sc, ft[i], fn[i], mu, sigma)


@njit((_RVA, nt.float64, nt.float64, nt.float64, nt.float64[:], nt.float64[:], nt.boolean[:]), cache=True)
def _run_highpass(
    ft: NDArray[np.float64],
    a: float,
    h: float,
    s_hp: float,
    res: NDArray[np.float64],
    stat: NDArray[np.float64],
    alarm: NDArray[np.bool_],
) -> None:
    sc = np.zeros(5)
    for i in range(ft.shape[0]):
        res[i], stat[i], alarm[i] = _highpass_step(sc, ft[i], a, h, s_hp)


@njit((_RVA, nt.float64, nt.float64, nt.float64, nt.float64[:], nt.float64[:], nt.boolean[:]), cache=True)
def _run_innovation(
    ft: NDArray[np.float64],
    K: float,
    S: float,
    h: float,
    res: NDArray[np.float64],
    stat: NDArray[np.float64],
    alarm: NDArray[np.bool_],
) -> None:
    sc = np.zeros(5)
    for i in range(ft.shape[0]):
        res[i], stat[i], alarm[i] = _innovation_step(sc, ft[i], K, S, h)


def batch_baseline(
    method: str,
    t: NDArray[np.float64],
    ft: NDArray[np.float64],
    fn: NDArray[np.float64],
    contact: Contact,
    rate: float,
    mu: float | None,
    sigma: float,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.bool_]]:
    """A baseline over whole arrays: ``(residual, statistic, alarm)``."""
    _jit.for_size(len(t), f"the {method} baseline")
    res, stat = np.empty(len(t)), np.empty(len(t))
    alarm = np.zeros(len(t), dtype=np.bool_)
    if method == "cone":
        _run_cone(ft, fn, contact.mu_d if mu is None else float(mu), sigma, res, stat, alarm)
    elif method == "highpass":
        a, gain = _highpass(rate)
        _run_highpass(ft, a, band(rate), gain * sigma, res, stat, alarm)
    elif method == "innovation":
        K, S = _random_walk(rate, sigma)
        _run_innovation(ft, K, S, band(rate), res, stat, alarm)
    else:
        msg = f"unknown baseline {method!r}"
        raise EstimationError(msg)
    return res, stat, alarm
