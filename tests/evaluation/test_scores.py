"""Detection scores exactly as docs/format.md defines them, on hand-made alarms."""

from __future__ import annotations

import numpy as np
import pytest

from slipguard.errors import EstimationError
from slipguard.evaluation.scores import rising_edges, score_detection
from slipguard.sim.truth import SlipEvent

T = np.arange(0, 2.0001, 0.001)


def _alarm(*spans: tuple[float, float]) -> np.ndarray:
    a = np.zeros(T.size, dtype=bool)
    for lo, hi in spans:
        a |= (T >= lo - 1e-9) & (T <= hi + 1e-9)
    return a


EVENTS = [SlipEvent(0.5, 0.7), SlipEvent(1.2, 1.3)]


def test_detected_with_delays_early_and_late() -> None:
    s = score_detection(T, _alarm((0.46, 0.48), (1.21, 1.25)), EVENTS)
    assert (s.events, s.detected) == (2, 2)
    assert s.delays == pytest.approx([-0.04, 0.01])
    assert s.false_alarms == 0


def test_alarm_before_the_early_window_is_false_and_misses() -> None:
    # on from 0.40 to 0.44: before onset - 0.05, so neither detection nor excused
    s = score_detection(T, _alarm((0.40, 0.44)), EVENTS)
    assert s.detected == 0 and s.false_alarms == 1


def test_a_held_alarm_counts_once_from_its_first_sample_in_the_window() -> None:
    s = score_detection(T, _alarm((0.30, 0.60)), EVENTS)
    assert s.detected == 1 and s.delays == pytest.approx([-0.05])
    assert s.false_alarms == 1  # its rising edge, at 0.30, is outside every window


def test_rising_edges_after_the_late_window_are_false() -> None:
    s = score_detection(T, _alarm((0.75, 0.76), (0.81, 0.82), (1.9, 1.95)), EVENTS)
    # 0.75 is within end + 0.1 = 0.8; 0.81 and 1.9 are not
    assert s.false_alarms == 2
    assert s.minutes == pytest.approx(2.0 / 60.0)
    assert s.false_alarm_rate == pytest.approx(2 / (2.0 / 60.0))


def test_a_first_sample_alarm_is_a_rising_edge() -> None:
    assert rising_edges([1, 1, 0, 1]).tolist() == [0, 3]
    assert score_detection(T, _alarm((0.0, 0.01)), []).false_alarms == 1


def test_sliding_scores_count_what_they_say() -> None:
    from slipguard.evaluation.scores import pool_sliding, score_sliding

    truth = np.array([0, 1, 1, 1, 0, 0], dtype=np.int8)
    v_rel = np.array([0.0, -0.1, -0.2, -0.4, 0.0, 0.0])
    est = np.array([False, False, True, True, True, False])
    v = np.array([0.0, 0.0, -0.25, np.nan, -0.01, 0.0])  # 0 % is not estimated, 25 % off, NaN: lost
    disp = np.array([0.0, 0.0, 1e-3, 1e-3, 2e-3, 2e-3])
    s = score_sliding(est, v, disp, truth, v_rel, np.array([0.0, 0.0, 1e-3, 2e-3, 4e-3, 4e-3]))
    assert (s.samples, s.agree, s.sliding, s.covered) == (6, 4, 3, 2)
    assert s.agreement == pytest.approx(4 / 6) and s.coverage == pytest.approx(2 / 3)
    np.testing.assert_allclose(s.velocity_errors, [1.0, 0.25, 1.0])
    assert s.velocity_error == pytest.approx(1.0)
    assert s.displacement_error == pytest.approx(-2e-3)
    both = pool_sliding([s, s])
    assert (both.samples, both.covered, both.velocity_errors.size) == (12, 4, 6)
    assert both.true_displacement == pytest.approx(8e-3)
    with pytest.raises(EstimationError, match="one length"):
        score_sliding(est[:-1], v, disp, truth, v_rel, v_rel)
