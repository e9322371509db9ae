"""Sensor effects of format v1: delay, noise, quantisation, dropout (in that order)."""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from slipguard.scenario.schema import Sensor

__all__ = ["apply_sensor"]


def _delayed(x: NDArray[np.float64], delay: int) -> NDArray[np.float64]:
    if delay == 0:
        return x.copy()
    out = np.empty_like(x)
    out[:delay] = x[0]
    out[delay:] = x[: len(x) - delay] if delay < len(x) else x[0]
    return out


def apply_sensor(
    ft_true: NDArray[np.float64], fn_true: NDArray[np.float64], sensor: Sensor
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """The measured forces from the true ones.

    The sample at t_i reports the force at t_(i - delay) (the first ``delay``
    samples the force at t = 0), then white noise is added (``noise_t`` on ft,
    ``noise_n`` on fn), then both are rounded to the nearest multiple of
    ``resolution``, then a sample is lost (NaN in both) with probability
    ``dropout``.  One generator, ``numpy.random.default_rng(seed)``, draws the
    ft noise, the fn noise and the dropouts, in that order.

    Parameters
    ----------
    ft_true, fn_true : ndarray
        True tangential and normal force, N.
    sensor : Sensor
        The sensor's parameters.

    Returns
    -------
    ft, fn : ndarray
        The measured forces, N.
    """
    rng = np.random.default_rng(sensor.seed)
    n = len(ft_true)
    ft = _delayed(ft_true, sensor.delay)
    fn = _delayed(fn_true, sensor.delay)
    if sensor.noise_t > 0:
        ft += sensor.noise_t * rng.standard_normal(n)
    if sensor.noise_n > 0:
        fn += sensor.noise_n * rng.standard_normal(n)
    if sensor.resolution > 0:
        ft = np.round(ft / sensor.resolution) * sensor.resolution
        fn = np.round(fn / sensor.resolution) * sensor.resolution
    if sensor.dropout > 0:
        lost = rng.random(n) < sensor.dropout
        ft[lost] = np.nan
        fn[lost] = np.nan
    return ft, fn
