"""Tests of slipguard.noise: the one white-noise estimator, against the closed form.

For white Gaussian noise of standard deviation sigma, the second difference
is N(0, 6 sigma^2) and the median of its absolute value is
Phi^-1(3/4) sqrt(6) sigma, so the estimator returns sigma up to its sampling
error.  That error, for n samples, is about 1.2 / sqrt(n) relative for an
i.i.d. median (the density of |N(0, 1)| at its median is 2 phi(0.6745) =
0.6356, so sd(median) = 1 / (2 * 0.6356 sqrt n) = 0.787 / sqrt n, relative
to 0.6745: 1.166 / sqrt n), a little more for the correlated second
differences; measured over 200 seeds at n = 10 000: 1.38 % (1.18 times the
i.i.d. figure), i.e. 0.31 % at n = 200 000, where the tolerance below is 1 %
(about 3 standard errors).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from slipguard.estimation.detector import estimate_noise, estimate_noise_blocks
from slipguard.io.subsample import blocks_of
from slipguard.noise import MEDIAN_ABS_NORMAL, white_noise_std, white_noise_std_blocks


def test_the_constant_is_the_median_of_a_folded_standard_normal() -> None:
    from scipy.stats import norm

    assert MEDIAN_ABS_NORMAL == pytest.approx(float(norm.ppf(0.75)), rel=1e-15)


@pytest.mark.parametrize("sigma", [1e-3, 0.02, 5.0])
def test_white_gaussian_noise_of_known_sigma(sigma: float) -> None:
    rng = np.random.default_rng(13)
    n = 200_000
    x = sigma * rng.standard_normal(n)
    # relative standard error 1.38 / sqrt(n) = 0.31 %; 1 % is about 3 of them
    assert white_noise_std(x) == pytest.approx(sigma, rel=0.01)


def test_the_sampling_error_is_what_the_closed_form_says() -> None:
    """Over many seeds: mean within 1 % of sigma, spread 1-2x the i.i.d. median's 1.166 / sqrt(n)."""
    n, sigma = 10_000, 0.01
    est = np.array([white_noise_std(sigma * np.random.default_rng(seed).standard_normal(n)) for seed in range(200)])
    assert float(est.mean()) == pytest.approx(sigma, rel=0.01)
    iid = 1.166 / math.sqrt(n)
    assert iid < float(est.std(ddof=1)) / sigma < 2.0 * iid


def test_a_smooth_trend_and_steps_leave_the_estimate_unchanged() -> None:
    rng = np.random.default_rng(5)
    n, sigma = 100_000, 0.01
    e = sigma * rng.standard_normal(n)
    t = np.arange(n) / 1000.0
    ramp = 3.0 + 0.5 * t  # a linear trend: its second difference is zero
    steps = np.where(t > 30.0, 1.0, 0.0) + np.where(t > 70.0, -2.0, 0.0)  # two slips: four outlying differences
    clean = white_noise_std(e)
    assert white_noise_std(e + ramp) == pytest.approx(clean, rel=1e-9)
    assert white_noise_std(e + ramp + steps) == pytest.approx(clean, rel=2e-3)


def test_lost_samples_are_left_out_and_the_floor_holds() -> None:
    rng = np.random.default_rng(7)
    x = 0.05 * rng.standard_normal(50_000)
    holed = x.copy()
    holed[::97] = np.nan
    assert white_noise_std(holed) == pytest.approx(0.05, rel=0.03)
    assert white_noise_std(np.zeros(100)) == 0.0
    assert white_noise_std(np.zeros(100), floor=1e-3) == 1e-3
    assert white_noise_std([1.0, np.nan]) == 0.0


def test_blocks_never_difference_across_a_boundary() -> None:
    rng = np.random.default_rng(11)
    a = 0.01 * rng.standard_normal(5_000)
    b = 100.0 + 0.01 * rng.standard_normal(5_000)  # a jump of 100 between the blocks
    both = white_noise_std_blocks([a, b])
    d2 = np.concatenate([np.diff(a, 2), np.diff(b, 2)])
    assert both == pytest.approx(float(np.median(np.abs(d2))) / (MEDIAN_ABS_NORMAL * math.sqrt(6.0)), rel=1e-12)


def test_the_detector_uses_the_one_estimator_with_its_floor() -> None:
    rng = np.random.default_rng(3)
    x = 0.004 * rng.standard_normal(300_000)  # longer than the subsample bound: estimated on its blocks
    assert estimate_noise(x) == white_noise_std(x, 1e-3)
    assert estimate_noise_blocks(blocks_of(x)) == white_noise_std(x, 1e-3)
    assert estimate_noise(np.zeros(10)) == 1e-3
