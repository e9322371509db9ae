"""A slide the boost slowed but did not stop, under lost samples (docs/control.md, "Sensor faults").

On ``wet-surface`` with 5 % of the samples lost (fault seed 0) the KF law used to lose the object: the lost samples
voided the |ft|/fn windows while the alarm was up, the alarm fell while the contact still slid at a grip the boost
had settled at, the stuck test took the sliding window for a stuck one, the episode closed with mu_hat = 0.6 and the
release let the object slide off without another alarm.  The truth is read here only to score.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import slipguard as sg
from slipguard.control import GripController
from slipguard.control.grip import is_stuck, sliding_ratio
from slipguard.sim.closed_loop import SensorFaults, simulate_closed_loop
from slipguard.sim.truth import LOST_MM

MU = 0.6
STEADY, EXCITE = 0.03, 0.02

# the window of that run at 1.563-1.567 s: sliding at |ft|/fn = 0.27 (the truth: 0.6 * 0.45), fn up 2.3 %
SLIDING_FT = [0.624, 0.627, 0.638, 0.644, 0.646]
SLIDING_FN = [2.336, 2.344, 2.362, 2.375, 2.391]


class _Episodes:
    """A GripController that records the sample indices at which its slip episodes closed."""

    def __init__(self, inner: GripController) -> None:
        self.inner, self.closes, self.i = inner, [], 0

    def update(self, ft: float, fn: float, base: float = 0.0) -> float:
        was = self.inner.episode
        out = self.inner.update(ft, fn, base)
        if was and not self.inner.episode:
            self.closes.append(self.i)
        self.i += 1
        return out

    @property
    def mu_hat(self) -> float:
        return self.inner.mu_hat


def _run(name: str, faults: SensorFaults | None) -> tuple:
    sc = sg.load_scenario(name)
    rec = _Episodes(GripController(sc.contact, rate=sc.sensor.rate, mu=MU, actuator=sc.actuator, delay=sc.sensor.delay))
    return rec, simulate_closed_loop(sc, rec, faults=faults)


def test_the_sliding_window_of_the_lost_run_is_not_stuck() -> None:
    # both tests passed on it: |ft| changed by 3.4 % (< 2 steady) while fn changed by 2.3 % (> excite)
    assert sliding_ratio(SLIDING_FT, SLIDING_FN, STEADY, EXCITE) == pytest.approx(0.269, abs=1e-3)
    assert not is_stuck(SLIDING_FT, SLIDING_FN, STEADY, EXCITE)


def test_no_window_is_both_stuck_and_sliding() -> None:
    rng = np.random.default_rng(0)
    both = 0
    for _ in range(4000):
        fn = 2.0 * (1.0 + np.cumsum(rng.normal(0.0, 0.01, 5)))
        load = 0.7 + rng.normal(0.0, 0.01, 5).cumsum()
        slides = rng.random() < 0.5
        ft = 0.3 * fn * (1.0 + rng.normal(0.0, 0.005, 5)) if slides else load
        ft, fn = [float(x) for x in ft], [float(x) for x in fn]
        both += is_stuck(ft, fn, STEADY, EXCITE) and math.isfinite(sliding_ratio(ft, fn, STEADY, EXCITE))
    assert both == 0


def test_max_slope_refuses_a_load_that_outruns_the_grip() -> None:
    fn = [2.0, 2.0125, 2.025, 2.0375, 2.05]  # +2.5 %
    ft = [0.6 * (f / 2.0) ** 3 for f in fn]  # |ft| ~ fn^3: a rising load, its ratio climbing 5 % (< 2 steady)
    assert math.isfinite(sliding_ratio(ft, fn, STEADY, EXCITE))
    assert math.isnan(sliding_ratio(ft, fn, STEADY, EXCITE, max_slope=2.0))
    sliding = [0.27 * f for f in fn]
    assert sliding_ratio(sliding, fn, STEADY, EXCITE, max_slope=2.0) == pytest.approx(0.27, rel=1e-12)


def test_wet_surface_with_5_percent_lost_samples_seed_0_is_held() -> None:
    rec, run = _run("wet-surface", SensorFaults(dropout=0.05, seed=0))
    slip_mm = 1e3 * float(run.data["gross_slip"][-1])
    assert slip_mm < LOST_MM  # 3367.8 mm (lost) before the deficit reading
    assert slip_mm < 0.5
    # mu_hat was relearned from the slide: within 5 % of the wet surface's 0.27
    assert float(run.data["mu_hat"][-1]) == pytest.approx(0.27, rel=0.05)
    # and no episode closed on a contact the truth calls sliding (it closed at -94 mm/s before)
    assert rec.closes
    assert not any(run.data["sliding"][i] for i in rec.closes)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["wet-surface", "hold-shake-slip", "payload-bump"])
@pytest.mark.parametrize("seed", range(5))
def test_no_episode_closes_on_a_sliding_contact_under_lost_samples(name: str, seed: int) -> None:
    rec, run = _run(name, SensorFaults(dropout=0.05, seed=seed))
    assert 1e3 * float(run.data["gross_slip"][-1]) < 0.5
    assert not any(run.data["sliding"][i] for i in rec.closes)
