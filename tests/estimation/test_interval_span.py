"""The log's interval span in one compiled pass, and detect without the intervals of a regular log.

``_kernel.interval_span`` must give the numbers of ``np.diff(t).min()`` and
``.max()`` (NaN where an interval is NaN); ``detect`` then skips computing
the intervals of a log they show regular, and must give the numbers it
gives with them (the interpreted path, which computes them with numpy).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import slipguard.estimation._kernel as _kernel
from slipguard.estimation import detector
from slipguard.estimation.detector import detect
from slipguard.scenario import load_scenario
from slipguard.sim import simulate


@pytest.mark.parametrize(
    "t",
    [
        np.zeros(0),
        np.array([3.0]),
        np.array([0.0, 0.001]),
        np.arange(1000) / 1000.0,
        np.cumsum(np.random.default_rng(1).uniform(0.5e-3, 1.5e-3, 500)),
        np.array([0.0, 0.001, np.nan, 0.003]),
        np.array([0.0, 0.002, 0.001]),
        np.array([0.0, np.inf, np.inf]),
    ],
)
def test_interval_span_is_numpys_min_and_max(t: np.ndarray) -> None:
    lo, hi = _kernel.interval_span(t)
    with np.errstate(invalid="ignore"):
        dt = np.diff(t)
    want = (1.0, 1.0) if len(dt) == 0 else (float(dt.min()), float(dt.max()))
    assert (lo, hi) == want or (math.isnan(lo) and math.isnan(hi) and math.isnan(want[0]) and math.isnan(want[1]))


@pytest.fixture(scope="module")
def shaken():
    return simulate(load_scenario("hold-shake-slip"))


@pytest.mark.parametrize(
    "kwargs",
    [
        {"mu": 0.588},
        {"mu": 0.588, "rate": 999.0},  # a rate other than the log's: every interval is its own
        {"mu": 0.588, "sliding": True},
        {"method": "cone", "mu": 0.588},
    ],
)
def test_detect_without_the_intervals_gives_the_numbers_with_them(shaken, monkeypatch, kwargs) -> None:
    compiled = detect(shaken, shaken.scenario.contact, **kwargs)
    assert hasattr(_kernel.interval_span, "py_func")  # the path that leaves a regular log's intervals out
    calls = []

    def numpy_span(dt: np.ndarray) -> tuple[float, float]:
        calls.append(len(dt))
        return (1.0, 1.0) if len(dt) == 0 else (float(dt.min()), float(dt.max()))

    # the interpreted path: the intervals computed with numpy, then their span
    monkeypatch.setattr(_kernel, "interval_span", _kernel.interval_span.py_func)
    monkeypatch.setattr(detector, "_span", numpy_span)
    with_dt = detect(shaken, shaken.scenario.contact, **kwargs)
    assert calls  # it took that path
    for name in ("residual", "statistic", "alarm", "status", "sliding", "slip_velocity"):
        a, b = getattr(compiled, name, None), getattr(with_dt, name, None)
        if a is not None:
            np.testing.assert_array_equal(a, b, err_msg=name)
    assert (compiled.clock, compiled.rate) == (with_dt.clock, with_dt.rate)
