"""A log fed to the detector in chunks gives the one-shot result: residuals to 1e-12 N, alarms exactly.

The truth is the one-shot batch run (:func:`slipguard.detect`) on the same
samples with the same noise; the chunked runs feed
:meth:`SlipDetector.update_many` block by block, with boundaries placed
inside a run of lost samples, on an irregular interval, and at every size
from one sample to the whole log.
"""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from slipguard.errors import EstimationError
from slipguard.estimation.detector import SlipDetector, detect, estimate_noise
from slipguard.sim import simulate

LOST = slice(1200, 1240)  # a run of 40 lost samples around the onset (1.264 s)


@pytest.fixture(scope="module")
def log() -> dict[str, np.ndarray]:
    run = simulate("ramp-to-slip")
    t = np.array(run.data["t"], dtype=float)
    ft = np.array(run.data["ft"], dtype=float)
    fn = np.array(run.data["fn"], dtype=float)
    ft[LOST] = np.nan
    fn[LOST] = np.nan
    ft[2500] = fn[2500] = np.nan  # a single lost sample
    t[3000:] += 0.0004  # one irregular interval (1.4 ms), then regular again
    return {"t": t, "ft": ft, "fn": fn, "base": np.zeros_like(t), "contact": run.scenario.contact}


def _chunked(log: dict, bounds: list[int], noise: float | None, timed: bool = True) -> tuple[np.ndarray, ...]:
    det = SlipDetector(log["contact"], rate=1000.0, mu=0.588, noise=noise)
    parts = []
    for a, b in itertools.pairwise(bounds):
        t = log["t"][a:b] if timed else None
        parts.append(det.update_many(log["ft"][a:b], log["fn"][a:b], log["base"][a:b], t))
    return tuple(np.concatenate([p[k] for p in parts]) for k in range(3))


def _assert_same(one, chunked) -> None:
    np.testing.assert_array_equal(np.isnan(one.residual), np.isnan(chunked[0]))
    np.testing.assert_allclose(chunked[0], one.residual, rtol=0, atol=1e-12, equal_nan=True)
    np.testing.assert_allclose(chunked[1], one.statistic, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(chunked[2], one.alarm)


SIZES = [1, 7, 250, 1000, 1215, 3501]


@pytest.mark.parametrize("size", SIZES)
def test_chunked_equals_one_shot(log: dict, size: int) -> None:
    n = log["t"].size
    noise = estimate_noise(log["ft"])
    # the detector's rate (1 kHz), not the median interval's 999.99999999999 Hz: one design for both
    one = detect(log, log["contact"], mu=0.588, method="kf", noise=noise, rate=1000.0)
    assert one.alarm.any() and np.isnan(one.residual[LOST]).all()
    bounds = sorted(set(range(0, n, size)) | {n})
    _assert_same(one, _chunked(log, bounds, noise))


def test_boundaries_inside_the_lost_run_and_at_the_gap(log: dict) -> None:
    n = log["t"].size
    noise = estimate_noise(log["ft"])
    one = detect(log, log["contact"], mu=0.588, method="kf", noise=noise, rate=1000.0)
    # boundaries on the run's first sample, inside it, on its last, just after it, and either side of the gap
    bounds = [0, 1, 1200, 1201, 1219, 1239, 1240, 1241, 2500, 2501, 2999, 3000, 3001, n]
    _assert_same(one, _chunked(log, bounds, noise))


def test_regular_samples_without_t(log: dict) -> None:
    regular = dict(log, t=np.arange(log["t"].size) / 1000.0)
    noise = estimate_noise(log["ft"])
    one = detect(regular, log["contact"], mu=0.588, method="kf", noise=noise, rate=1000.0)
    _assert_same(one, _chunked(regular, [0, 333, 1210, 1230, 2000, regular["t"].size], noise, timed=False))


def test_update_many_equals_update_per_sample_with_noise_warm_up(log: dict) -> None:
    """Without a noise the detector estimates it from its first 0.25 s: per sample or in blocks alike."""
    det = SlipDetector(log["contact"], rate=1000.0, mu=0.588)
    samples = zip(log["ft"], log["fn"], log["base"], log["t"], strict=True)
    ref = np.array([det.update(f, g, b, t) for f, g, b, t in samples])
    blocks = _chunked(log, [0, 100, 249, 250, 251, 1300, log["t"].size], None)
    np.testing.assert_allclose(blocks[0], ref[:, 0], rtol=0, atol=1e-9, equal_nan=True)
    np.testing.assert_array_equal(blocks[2], ref[:, 2].astype(bool))


def test_baseline_update_many_equals_update(log: dict) -> None:
    det = SlipDetector(log["contact"], rate=1000.0, method="highpass", noise=0.004)
    samples = zip(log["ft"], log["fn"], log["base"], log["t"], strict=True)
    ref = np.array([det.update(f, g, b, t) for f, g, b, t in samples])
    det = SlipDetector(log["contact"], rate=1000.0, method="highpass", noise=0.004)
    parts = [det.update_many(log["ft"][a:b], log["fn"][a:b], None, log["t"][a:b]) for a, b in ((0, 1000), (1000, 3501))]
    np.testing.assert_allclose(np.concatenate([p[1] for p in parts]), ref[:, 1], rtol=0, atol=0, equal_nan=True)


def test_update_many_refuses_times_going_back_across_blocks(log: dict) -> None:
    det = SlipDetector(log["contact"], rate=1000.0, mu=0.588, noise=0.004)
    det.update_many(log["ft"][:10], log["fn"][:10], None, log["t"][:10])
    with pytest.raises(EstimationError, match="must increase"):
        det.update_many(log["ft"][10:20], log["fn"][10:20], None, log["t"][5:15])
    with pytest.raises(EstimationError, match="one length"):
        det.update_many(log["ft"][:10], log["fn"][:9])
