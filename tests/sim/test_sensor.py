"""Sensor effects of docs/format.md: delay, then noise, then quantisation, then dropout."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from slipguard.scenario.schema import Sensor
from slipguard.sim.sensor import apply_sensor

N = 200_000


def ramps(n: int = 50) -> tuple[np.ndarray, np.ndarray]:
    i = np.arange(n, dtype=float)
    return 0.1 * i - 1.0, 2.0 + 0.01 * i


def test_no_effects_is_identity_and_copies():
    ft_true, fn_true = ramps()
    ft, fn = apply_sensor(ft_true, fn_true, Sensor())
    assert_array_equal(ft, ft_true)
    assert_array_equal(fn, fn_true)
    ft[:] = 0.0
    assert ft_true[1] != 0.0  # the true forces are not modified in place


@pytest.mark.parametrize("delay", [1, 3, 10, 49])
def test_delay(delay):
    ft_true, fn_true = ramps()
    ft, fn = apply_sensor(ft_true, fn_true, Sensor(delay=delay))
    for measured, true in ((ft, ft_true), (fn, fn_true)):
        assert_array_equal(measured[:delay], np.full(delay, true[0]))  # the force at t = 0
        assert_array_equal(measured[delay:], true[: len(true) - delay])  # sample i reports t_(i - delay)


@pytest.mark.parametrize("delay", [50, 80])
def test_delay_longer_than_the_run(delay):
    ft_true, fn_true = ramps()
    ft, fn = apply_sensor(ft_true, fn_true, Sensor(delay=delay))
    assert_array_equal(ft, ft_true[0])
    assert_array_equal(fn, fn_true[0])


@pytest.mark.parametrize(("noise_t", "noise_n"), [(0.005, 0.0), (0.0, 0.02), (0.01, 0.03)])
def test_noise_std_and_mean(noise_t, noise_n):
    ft_true, fn_true = np.full(N, 1.0), np.full(N, 3.0)
    ft, fn = apply_sensor(ft_true, fn_true, Sensor(noise_t=noise_t, noise_n=noise_n, seed=11))
    for e, sd in ((ft - ft_true, noise_t), (fn - fn_true, noise_n)):
        if sd == 0:
            assert_array_equal(e, 0.0)
            continue
        # std of a sample std is sd / sqrt(2 N); of a sample mean, sd / sqrt(N): allow 5 of each
        assert abs(e.std() / sd - 1) < 5 / math.sqrt(2 * N)
        assert abs(e.mean()) < 5 * sd / math.sqrt(N)
    if noise_t and noise_n:
        assert abs(np.corrcoef(ft - ft_true, fn - fn_true)[0, 1]) < 5 / math.sqrt(N)  # independent
        e = ft - ft_true
        assert abs(np.corrcoef(e[1:], e[:-1])[0, 1]) < 5 / math.sqrt(N)  # white


def test_same_seed_same_noise_different_seed_different_noise():
    ft_true, fn_true = ramps(1000)
    a = apply_sensor(ft_true, fn_true, Sensor(noise_t=0.01, noise_n=0.01, dropout=0.1, seed=5))
    b = apply_sensor(ft_true, fn_true, Sensor(noise_t=0.01, noise_n=0.01, dropout=0.1, seed=5))
    c = apply_sensor(ft_true, fn_true, Sensor(noise_t=0.01, noise_n=0.01, dropout=0.1, seed=6))
    assert_array_equal(a[0], b[0])
    assert_array_equal(a[1], b[1])
    both = ~np.isnan(a[0]) & ~np.isnan(c[0])
    assert np.all(a[0][both] != c[0][both])
    assert not np.array_equal(np.isnan(a[0]), np.isnan(c[0]))


@pytest.mark.parametrize("resolution", [0.01, 0.25, 1e-3])
def test_quantisation_to_nearest_multiple(resolution):
    rng = np.random.default_rng(3)
    ft_true, fn_true = rng.normal(0, 2, 5000), rng.uniform(0, 10, 5000)
    ft, fn = apply_sensor(ft_true, fn_true, Sensor(resolution=resolution))
    for q, x in ((ft, ft_true), (fn, fn_true)):
        k = q / resolution
        assert_allclose(k, np.round(k), rtol=0, atol=1e-9)  # a multiple of the step
        assert np.all(np.abs(q - x) <= resolution / 2 * (1 + 1e-9))  # the nearest one


def test_quantisation_hand_values():
    ft, fn = apply_sensor(
        np.array([0.12, -0.12, 0.149, 0.151, 0.0]), np.array([1.0, 1.04, 1.06, 2.0, 0.0]), Sensor(resolution=0.1)
    )
    assert_allclose(ft, [0.1, -0.1, 0.1, 0.2, 0.0], rtol=0, atol=1e-15)
    assert_allclose(fn, [1.0, 1.0, 1.1, 2.0, 0.0], rtol=0, atol=1e-15)


@pytest.mark.parametrize("dropout", [0.01, 0.2, 0.6])
def test_dropout_rate_and_both_forces(dropout):
    ft_true, fn_true = np.full(N, 1.0), np.full(N, 3.0)
    ft, fn = apply_sensor(ft_true, fn_true, Sensor(dropout=dropout, seed=2))
    lost = np.isnan(ft)
    assert_array_equal(lost, np.isnan(fn))  # a lost sample is lost in both
    sd = math.sqrt(dropout * (1 - dropout) / N)
    assert abs(lost.mean() - dropout) < 5 * sd
    assert_array_equal(ft[~lost], 1.0)
    assert_array_equal(fn[~lost], 3.0)


def test_order_delay_then_noise():
    """Noise is added to the delayed force (not delayed with it)."""
    ft_true, fn_true = ramps(500)
    noisy = Sensor(noise_t=0.05, noise_n=0.02, seed=9)
    ft0, fn0 = apply_sensor(ft_true, fn_true, noisy)
    ftd, fnd = apply_sensor(ft_true, fn_true, Sensor(noise_t=0.05, noise_n=0.02, seed=9, delay=7))
    dft, dfn = apply_sensor(ft_true, fn_true, Sensor(delay=7))
    assert_allclose(ftd - dft, ft0 - ft_true, rtol=0, atol=1e-14)
    assert_allclose(fnd - dfn, fn0 - fn_true, rtol=0, atol=1e-14)


def test_order_noise_then_quantisation():
    ft_true, fn_true = ramps(500)
    ft0, fn0 = apply_sensor(ft_true, fn_true, Sensor(noise_t=0.05, noise_n=0.05, seed=4))
    ftq, fnq = apply_sensor(ft_true, fn_true, Sensor(noise_t=0.05, noise_n=0.05, seed=4, resolution=0.02))
    assert_allclose(ftq, np.round(ft0 / 0.02) * 0.02, rtol=0, atol=1e-14)
    assert_allclose(fnq, np.round(fn0 / 0.02) * 0.02, rtol=0, atol=1e-14)
    assert np.unique(ftq).size < np.unique(ft0).size  # quantisation does act on the noisy force


def test_order_dropout_last():
    """Dropout only removes samples of the delayed, noisy, quantised force."""
    ft_true, fn_true = ramps(2000)
    kw = {"noise_t": 0.05, "noise_n": 0.05, "seed": 4, "resolution": 0.02, "delay": 3}
    ft0, fn0 = apply_sensor(ft_true, fn_true, Sensor(**kw))
    ft, fn = apply_sensor(ft_true, fn_true, Sensor(dropout=0.3, **kw))
    kept = ~np.isnan(ft)
    assert 0.6 < kept.mean() < 0.8
    assert_array_equal(ft[kept], ft0[kept])
    assert_array_equal(fn[kept], fn0[kept])
    assert np.all(np.isnan(fn[~kept]))
