"""The sensor's law of format v1: delay, noise, quantisation, dropout (in that order), for a run or a sample.

:func:`apply_sensor` measures a whole run at once; :class:`OnlineSensor`
measures one sample at a time (a closed loop, where the true force of a
sample exists only once the controller has acted on the one before) and
draws the same numbers from the same generator, so that both give the same
measurements (a test holds them equal).
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:  # pragma: no cover
    from slipguard.scenario.schema import Sensor

__all__ = ["OnlineSensor", "apply_sensor"]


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


class OnlineSensor:
    """:func:`apply_sensor` one sample at a time: the same law, the same draws.

    Parameters
    ----------
    sensor : Sensor
        The sensor's parameters.
    n : int
        Samples of the run (the draws are made for all of them at once, as
        :func:`apply_sensor` makes them).

    Attributes
    ----------
    lost : ndarray of bool
        The samples the sensor loses (a caller may add lost samples of its own).
    """

    def __init__(self, sensor: Sensor, n: int) -> None:
        rng = np.random.default_rng(sensor.seed)
        self.noise_t = sensor.noise_t * rng.standard_normal(n) if sensor.noise_t > 0 else np.zeros(n)
        self.noise_n = sensor.noise_n * rng.standard_normal(n) if sensor.noise_n > 0 else np.zeros(n)
        self.lost = rng.random(n) < sensor.dropout if sensor.dropout > 0 else np.zeros(n, dtype=bool)
        self.delay, self.resolution = sensor.delay, sensor.resolution

    def read(self, i: int, ft_true: NDArray[np.float64], fn_true: NDArray[np.float64]) -> tuple[float, float]:
        """The measured (ft, fn) of sample ``i`` from the true forces so far, N (NaN: lost).

        Parameters
        ----------
        i : int
            The sample.
        ft_true, fn_true : ndarray
            The true forces of samples 0..i (at least), N.
        """
        if self.lost[i]:
            return math.nan, math.nan
        j = max(i - self.delay, 0)
        ft = float(ft_true[j] + self.noise_t[i])
        fn = float(fn_true[j] + self.noise_n[i])
        if self.resolution > 0:
            ft = round(ft / self.resolution) * self.resolution
            fn = round(fn / self.resolution) * self.resolution
        return ft, fn
