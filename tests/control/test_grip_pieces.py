"""The grip law's pieces against hand computations."""

from __future__ import annotations

import math

import pytest

from slipguard.control.grip import (
    WindowMax,
    check_mu,
    demand,
    grip_target,
    is_stuck,
    lead_time,
    mu_on_slip,
    peak_hold,
    release_limit,
    sliding_ratio,
    speed_up_command,
    track,
    tracker_gains,
)
from slipguard.errors import EstimationError
from slipguard.scenario import Actuator


def test_lead_time_is_lag_plus_hold_plus_delay() -> None:
    # 20 ms lag, one 1 ms sample held, 2 samples of sensor delay: 0.02 + 3e-3
    assert lead_time(Actuator(tau=0.02), 1000.0, delay=2) == pytest.approx(0.023, abs=1e-15)
    assert lead_time(Actuator(), 500.0) == pytest.approx(0.002, abs=1e-15)


def test_grip_target_clips_to_the_bounds() -> None:
    # (1 + 0.2) * 0.9 / 0.6 = 1.8 N
    assert grip_target(0.9, 0.6, 0.2, 0.2, 15.0) == pytest.approx(1.8, rel=1e-12)
    assert grip_target(0.0, 0.6, 0.2, 0.2, 15.0) == 0.2
    assert grip_target(100.0, 0.6, 0.2, 0.2, 15.0) == 15.0


def test_demand_adds_lead_and_residual() -> None:
    # 0.8 + 0.021 * 10 + 0.5 * |-0.1| = 1.06 N; a falling load gets no lead; a NaN residual counts 0
    assert demand(-0.8, 10.0, -0.1, 0.021, 0.5) == pytest.approx(1.06, rel=1e-12)
    assert demand(0.8, -10.0, 0.0, 0.021, 0.5) == pytest.approx(0.8, rel=1e-12)
    assert demand(0.8, 0.0, math.nan, 0.021, 0.5) == pytest.approx(0.8, rel=1e-12)


def test_release_limit_caps_the_fall_only() -> None:
    # 60 N/s over 1 ms: at most 0.06 N down per sample; up at once
    assert release_limit(3.0, 1.0, 60.0, 1e-3) == pytest.approx(2.94, rel=1e-12)
    assert release_limit(3.0, 2.99, 60.0, 1e-3) == pytest.approx(2.99, rel=1e-12)
    assert release_limit(1.0, 5.0, 60.0, 1e-3) == 5.0


def test_mu_on_slip_replaces_only_a_clearly_lower_ratio() -> None:
    assert mu_on_slip(0.6, 0.27, 0.1, 0.02) == pytest.approx(0.27, rel=1e-12)
    assert mu_on_slip(0.6, 0.55, 0.1, 0.02) == 0.6  # within 10 %: the same surface
    assert mu_on_slip(0.6, 0.001, 0.1, 0.02) == 0.02  # floor
    assert mu_on_slip(0.6, math.nan, 0.1, 0.02) == 0.6


def test_sliding_ratio_tells_sliding_from_stuck() -> None:
    fn = [2.0, 2.1, 2.2, 2.3, 2.4]
    sliding = [0.27 * f for f in fn]  # |ft| = mu fn while sliding
    stuck = [0.8] * 5  # |ft| = the load, whatever fn does
    assert sliding_ratio(sliding, fn, 0.03, 0.02) == pytest.approx(0.27, rel=1e-12)
    assert math.isnan(sliding_ratio(stuck, fn, 0.03, 0.02))
    assert math.isnan(sliding_ratio(sliding[:3] + [-0.5, 0.6], fn, 0.03, 0.02))  # sign change: dynamics
    assert math.isnan(sliding_ratio([0.54] * 5, [2.0] * 5, 0.03, 0.02))  # fn still: cannot tell
    assert is_stuck(stuck, fn, 0.03, 0.02) and not is_stuck(sliding, fn, 0.03, 0.02)


def test_speed_up_command_shortens_the_lag() -> None:
    # c = 3 + 3 * (3 - 2) = 6 N, capped at fn_max; falling targets are passed through
    assert speed_up_command(3.0, 2.0, 3.0, 15.0) == pytest.approx(6.0, rel=1e-12)
    assert speed_up_command(3.0, 2.0, 3.0, 5.0) == 5.0
    assert speed_up_command(1.0, 2.0, 3.0, 15.0) == 1.0


def test_tracker_follows_a_ramp_without_lag() -> None:
    alpha, beta = tracker_gains(5.0, 1e-3)
    w = 2 * math.pi * 5.0
    assert alpha == pytest.approx(1 - math.exp(-2 * w * 1e-3), rel=1e-12)
    assert beta == pytest.approx((w * 1e-3) ** 2, rel=1e-12)
    level, rate = 0.0, 0.0
    for i in range(1, 3001):
        level, rate = track(level, rate, 2.0 * i * 1e-3, 1e-3, alpha, beta)
    assert level == pytest.approx(6.0, abs=1e-6)
    assert rate == pytest.approx(2.0, abs=1e-6)
    assert track(1.0, 2.0, math.nan, 1e-3, alpha, beta) == pytest.approx((1.002, 2.0), abs=1e-15)


def test_window_max_and_peak_hold() -> None:
    wm = WindowMax(3)
    assert [wm.push(v) for v in (1.0, 3.0, 2.0, 1.0, 0.5, math.nan)] == [1.0, 3.0, 3.0, 3.0, 2.0, 1.0]
    assert peak_hold(1.0, 0.5, 2.0, 1e-3) == pytest.approx(0.998, rel=1e-12)
    assert peak_hold(1.0, 1.5, 2.0, 1e-3) == 1.5


@pytest.mark.parametrize("bad", [0.0, -0.3, math.nan, math.inf, "x"])
def test_mu_must_be_positive(bad: object) -> None:
    with pytest.raises(EstimationError, match="must be a finite number > 0"):
        check_mu(bad)  # type: ignore[arg-type]
