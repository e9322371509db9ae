"""The baselines: cone level, high-pass band, random-walk filter."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slipguard.estimation.baselines import _highpass, _random_walk, band
from slipguard.estimation.detector import detect
from slipguard.scenario import Contact


def test_cone_alarms_at_95_percent_of_the_friction_limit() -> None:
    t = np.arange(2000) / 1000.0
    ft, fn = t * 1.0, np.full(t.size, 2.0)  # ramp 1 N/s at 2 N grip
    result = detect({"t": t, "ft": ft, "fn": fn}, Contact(), method="cone", mu=0.5, noise=0.001)
    first = t[np.argmax(result.alarm)]
    assert first == pytest.approx(0.95 * 0.5 * 2.0, abs=1.5e-3)
    assert result.alarm[t >= first].all()


def test_cone_without_mu_is_the_mu_d_oracle() -> None:
    t = np.arange(2000) / 1000.0
    log = {"t": t, "ft": t, "fn": np.full(t.size, 1.0)}
    first = t[np.argmax(detect(log, Contact(mu_d=0.4), method="cone", noise=0.001).alarm)]
    assert first == pytest.approx(0.95 * 0.4, abs=1.5e-3)


def test_highpass_noise_gain_matches_white_noise() -> None:
    a, gain = _highpass(1000.0)
    rng = np.random.default_rng(4)
    x = rng.standard_normal(400_000)
    y = np.empty_like(x)
    acc, prev = 0.0, x[0]
    for i, v in enumerate(x.tolist()):
        acc = a * (acc + v - prev)
        prev = v
        y[i] = acc
    assert y[1000:].std() == pytest.approx(gain, rel=0.01)


def test_random_walk_gain_is_the_riccati_limit() -> None:
    K, S = _random_walk(1000.0, 0.004)
    q, R, P = 1.0 / 1000.0, 0.004**2, 1.0
    for _ in range(10000):
        k = P / (P + R)
        P = (1 - k) * P + q
    assert K == pytest.approx(P / (P + R), rel=1e-9)
    assert S == pytest.approx(P + R, rel=1e-9)


def test_band_is_the_gaussian_tail_of_the_false_alarm_rate() -> None:
    h = band(1000.0, 0.1)
    assert math.erfc(h / math.sqrt(2.0)) == pytest.approx(0.1 / 60000.0, rel=1e-6)


def test_detectors_stay_quiet_on_white_noise() -> None:
    # two minutes of noise: the bands are set for 0.1 alarm per minute (0.2
    # expected; 4 or more has probability 6e-5), the detector for 0.001
    rng = np.random.default_rng(9)
    t = np.arange(120_000) / 1000.0
    log = {"t": t, "ft": 0.5 + 0.004 * rng.standard_normal(t.size), "fn": np.full(t.size, 2.0)}
    for method in ("highpass", "innovation"):
        assert detect(log, Contact(), method=method, mu=0.6, noise=0.004).alarm.sum() <= 3, method
    assert detect(log, Contact(), method="kf", mu=0.6, noise=0.004).alarm.sum() == 0
