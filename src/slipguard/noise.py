"""The one estimator of a signal's white-noise standard deviation, from the signal itself.

Every part of slipguard that needs the noise of a measured force (the
detector's filter, the exploration's plateau test, the identification's
misfit verdicts, the log reader's negative-fn tolerance) takes it from here.

Formula.  For samples ``x_i = s_i + e_i`` of a smooth signal ``s`` plus white
Gaussian noise ``e`` of standard deviation ``sigma``, the second difference
``d_i = x_{i+2} - 2 x_{i+1} + x_i`` is, wherever ``s`` is locally linear,
``e_{i+2} - 2 e_{i+1} + e_i ~ N(0, 6 sigma^2)``.  The median of ``|N(0, v)|``
is ``z sqrt(v)`` with ``z = Phi^-1(3/4) = 0.6744897501960817``, so

    sigma_hat = median(|d|) / (z sqrt 6).

A linear trend leaves ``d`` unchanged and a step or a slip moves only two
values of ``d``, so the median ignores them; lost samples (NaN, inf) are left
out before differencing.  A log longer than
:data:`slipguard.io.subsample.MAX_SAMPLES` samples is estimated on its
bounded subsample (blocks of consecutive samples, differences within each
block), which costs a fixed time whatever the length.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
from numpy.typing import ArrayLike

from slipguard.io.subsample import blocks_of

__all__ = ["MEDIAN_ABS_NORMAL", "white_noise_std", "white_noise_std_blocks"]

#: median of |Z| for a standard normal Z: Phi^-1(3/4)
MEDIAN_ABS_NORMAL = 0.6744897501960817


def white_noise_std(x: ArrayLike, floor: float = 0.0) -> float:
    """White-noise standard deviation of a signal, from its second differences (see the module docstring).

    Parameters
    ----------
    x : array_like
        Samples of the signal, in its unit (lost samples NaN), in time order.
    floor : float
        Smallest value returned, in the signal's unit.

    Returns
    -------
    float
        ``max(median(|second difference|) / (0.6745 sqrt 6), floor)``, in
        the signal's unit; ``floor`` when fewer than 3 finite samples.
    """
    return white_noise_std_blocks(blocks_of(x), floor)


def white_noise_std_blocks(blocks: Sequence[ArrayLike], floor: float = 0.0) -> float:
    """:func:`white_noise_std` from runs of consecutive samples (a subsample, or a log read in chunks).

    Parameters
    ----------
    blocks : sequence of array_like
        Runs of consecutive samples of the signal, in its unit (lost samples
        NaN); second differences are taken within each block, never across two.
    floor : float
        Smallest value returned, in the signal's unit.

    Returns
    -------
    float
        The noise standard deviation, in the signal's unit, at least ``floor``.
    """
    d2 = []
    for block in blocks:
        values = np.asarray(block, dtype=float)
        values = values[np.isfinite(values)]
        if values.size >= 3:
            d2.append(np.diff(values, 2))
    if not d2:
        return floor
    steps = np.concatenate(d2)
    return max(float(np.median(np.abs(steps))) / (MEDIAN_ABS_NORMAL * math.sqrt(6.0)), floor)
