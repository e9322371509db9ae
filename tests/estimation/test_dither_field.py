"""The dither's lock-in under field faults: a lost sample holds ft's level; streaming reports the outliers."""

from __future__ import annotations

import math

import numpy as np

import slipguard as sg
from slipguard.control.dither import default_dither
from slipguard.estimation.dither import DitherEngine, detect_dither
from slipguard.scenario.signals import Component, Signal

RATE = 1000.0


def _dithered(name: str) -> sg.sim.Run:
    sc = sg.load_scenario(name)
    d = default_dither(sc.contact, None, sc.sensor.rate)
    sine = Component("sine", {"amplitude": d.amplitude, "frequency": d.frequency})
    return sg.simulate(sc.replace(grip=Signal((*sc.grip.components, sine), sc.grip.default)))


def test_a_lost_sample_holds_the_level_and_streaming_matches_batch() -> None:
    # a NaN sample is lost: ft's level (whose sign is b's) is held across it, not pulled towards 0 (before:
    # 300 lost samples took a 1.3 N level to 0.0017 N); the batch method holds it alike, to 1e-9
    run = _dithered("ramp-to-slip")
    contact = run.scenario.contact
    f = default_dither(contact, None, RATE).frequency
    t, ft, fn = (np.array(x, dtype=float) for x in (run.t, run.ft, run.fn))
    lost = slice(1300, 1600)
    ft[lost] = np.nan
    fn[1450] = np.nan  # (one lost in fn alone: the level is ft's, it moves on)
    eng = DitherEngine(contact, RATE, 0.004, f)
    levels, stats = [], []
    for a, b, s in zip(ft, fn, t, strict=True):
        stats.append(eng.update(float(a), float(b), 0.0, float(s))[1])
        levels.append(eng._level)
    before = levels[lost.start - 1]
    assert before > 1.0
    np.testing.assert_array_equal(levels[lost], before)
    assert levels[lost.stop] != before  # moves again with the first sample after the gap
    res = detect_dither(t, ft, fn, contact, RATE, 0.004, f)
    np.testing.assert_allclose(stats, res.statistic, atol=1e-9, equal_nan=True)


def test_a_negative_load_keeps_its_sign_through_a_gap() -> None:
    # b = Re(c) sign(level): with ft negative throughout, the couplings after a 1 s gap read +mu, in batch and
    # streaming alike (a first-order decay towards 0 never crossed it either: the old rule kept the sign too)
    c = sg.Contact(pad="rigid")
    rng = np.random.default_rng(3)
    t = np.arange(6000) / RATE
    fn = 2.0 + 0.06 * np.sin(2 * np.pi * 30.0 * t) + 0.004 * rng.standard_normal(t.size)
    ft = -0.02 - 0.5 * (fn - 2.0) + 0.004 * rng.standard_normal(t.size)  # sliding the other way, mu 0.5
    ft[2000:3000] = np.nan
    res = detect_dither(t, ft, fn, c, RATE, 0.004, 30.0)
    eng = DitherEngine(c, RATE, 0.004, 30.0)
    for a, b, s in zip(ft, fn, t, strict=True):
        eng.update(float(a), float(b), 0.0, float(s))
    assert eng._level < 0
    tail = slice(4000, None)
    assert np.all(np.abs(res.b[tail] - 0.5) < 0.05)
    assert math.isclose(eng.b, res.b[-1], abs_tol=1e-9)


def test_the_streaming_detector_reports_the_dither_outliers() -> None:
    # SlipDetector.outliers said 0 for method dither (kf only) while its lock-in screened the spikes
    run = _dithered("payload-bump")
    ft = np.array(run.ft, dtype=float)
    ft[[1500, 2500]] += 1000.0
    contact = run.scenario.contact
    res = sg.detect({"t": run.t, "ft": ft, "fn": run.fn, "base": run.base}, contact, method="dither", noise=0.004)
    assert len(res.outliers) == 2
    for noise in (0.004, None):  # built at once, or after the noise is estimated from the first samples
        det = sg.SlipDetector(contact, rate=RATE, method="dither", noise=noise, dither_frequency=res.dither_frequency)
        counts = []
        for a, b, s in zip(ft, run.fn, run.t, strict=True):
            det.update(float(a), float(b), 0.0, float(s))
            counts.append(det.outliers)
        assert det.outliers == 2 == det.engine.outliers
        assert counts[1499] == 0 and counts[1500] == 1 and counts[2500] == 2
