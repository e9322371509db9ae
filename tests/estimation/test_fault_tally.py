"""FaultTally over blocks finds the gaps and counts of DetectionResult over the whole log, at any block boundaries.

The truth is :class:`DetectionResult` built on the same times and statuses
(its ``gaps``, ``faults()``): the tally must agree with it however the log
is cut, including cuts inside a run of lost samples, logs that open or end
in lost samples, and a log with nothing but lost samples.
"""

from __future__ import annotations

import numpy as np
import pytest

from slipguard.estimation._layout import STATUS_LOST, STATUS_OUTLIER, STATUS_START
from slipguard.estimation.detector import DetectionResult
from slipguard.estimation.faults import FaultTally

RATE = 1000.0


def _log(rng: np.random.Generator, n: int) -> tuple[np.ndarray, np.ndarray]:
    """Times with missing rows and jitter, and statuses with runs of lost samples, outliers and restarts."""
    steps = np.ones(n - 1)
    holes = rng.choice(n - 1, size=min(int(rng.integers(0, 6)), n - 1), replace=False)
    steps[holes] += rng.integers(1, 80, size=holes.size)  # missing rows
    t = np.concatenate(([rng.uniform(-1.0, 1.0)], np.cumsum(steps) / RATE))
    t[1:] += t[0] + rng.uniform(-0.2, 0.2, n - 1) / RATE  # jitter
    status = np.zeros(n, dtype=np.int8)
    for _ in range(rng.integers(0, 8)):
        a = int(rng.integers(0, n))
        status[a : a + int(rng.integers(1, 30))] = STATUS_LOST
    status[rng.choice(n, size=3)] = STATUS_OUTLIER
    status[rng.choice(n, size=rng.integers(0, 3))] = STATUS_START
    if rng.random() < 0.3:
        status[: int(rng.integers(1, 20))] = STATUS_LOST  # the log opens in lost samples
    if rng.random() < 0.3:
        status[-int(rng.integers(1, 20)) :] = STATUS_LOST  # and ends in them
    return t, status


def _tally(t: np.ndarray, status: np.ndarray, bounds: list[int], keep: int = 5) -> FaultTally:
    tally = FaultTally(RATE, keep=keep)
    for a, b in zip(bounds[:-1], bounds[1:], strict=True):
        tally.add(t[a:b], status[a:b])
    return tally


@pytest.mark.parametrize("seed", range(40))
def test_any_blocks_give_the_whole_logs_gaps_and_line(seed: int) -> None:
    rng = np.random.default_rng(seed)
    n = int(rng.integers(2, 400))
    t, status = _log(rng, n)
    whole = DetectionResult(t, np.zeros(n), np.zeros(n), np.zeros(n, dtype=bool), status=status, rate=RATE)
    cuts = sorted(set(rng.integers(0, n, size=rng.integers(0, 12)).tolist()) | {0, n})
    for bounds in ([0, n], cuts, list(range(n + 1))):  # whole, random blocks, one sample a block
        tally = _tally(t, status, bounds, keep=10_000)
        np.testing.assert_array_equal(tally.gaps, whole.gaps)
        assert tally.total_gaps == len(whole.gaps)
        assert tally.summary() == whole.faults()
        assert (tally.lost, tally.outliers, tally.restarts) == (whole.lost, len(whole.outliers), len(whole.restarts))
        few = _tally(t, status, bounds)  # the report keeps only the first five, and the count and longest
        np.testing.assert_array_equal(few.gaps, whole.gaps[:5])
        assert few.summary() == whole.faults()


def test_nothing_but_lost_samples_is_one_gap_over_the_log() -> None:
    t = np.arange(10) / RATE
    status = np.full(10, STATUS_LOST, dtype=np.int8)
    tally = _tally(t, status, [0, 3, 3, 7, 10])
    np.testing.assert_allclose(tally.gaps, [[0.0, 0.009]])
    assert tally.summary() == "10 lost sample(s), 0 outlier(s), 1 gap(s) (longest 9.0 ms at t = 0.000 s)"


def test_a_gap_across_a_block_boundary_is_one_gap() -> None:
    t = np.concatenate((np.arange(100), np.arange(150, 200))) / RATE  # 50 rows missing after t = 0.099 s
    status = np.zeros(t.size, dtype=np.int8)
    status[95:100] = STATUS_LOST  # and the five before them lost: one stretch from 0.094 to 0.150 s
    tally = _tally(t, status, [0, 97, 100, 101, t.size])
    np.testing.assert_allclose(tally.gaps, [[0.094, 0.056]], rtol=0, atol=1e-12)
    assert tally.total_gaps == 1


def test_a_bad_rate_or_block_is_refused() -> None:
    with pytest.raises(ValueError, match="rate"):
        FaultTally(0.0)
    with pytest.raises(ValueError, match="one length"):
        FaultTally(RATE).add(np.zeros(3), np.zeros(2, dtype=np.int8))
