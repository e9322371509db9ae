"""Detector method ``dither`` (docs/dither.md) against closed forms, the simulator's truth and its own uncertainty."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import slipguard as sg
from slipguard.cli.main import main
from slipguard.control.dither import Dither, default_dither
from slipguard.errors import EstimationError
from slipguard.estimation.dither import DitherSettings, detect_dither, find_dither, lockin, pad_gain
from slipguard.evaluation.scores import score_detection
from slipguard.scenario import Contact
from slipguard.scenario.signals import Component, Signal

RATE = 1000.0


def _dithered(name: str, amplitude: float = 0.06) -> sg.sim.Run:
    sc = sg.load_scenario(name)
    d = default_dither(sc.contact, None, sc.sensor.rate, amplitude)
    sine = Component("sine", {"amplitude": d.amplitude, "frequency": d.frequency})
    return sg.simulate(sc.replace(grip=Signal((*sc.grip.components, sine), sc.grip.default)))


def test_the_lockin_of_a_sine_settles_at_its_closed_form() -> None:
    # x = A cos(w t + phi): Z -> (A / 2) e^(j phi) (1 - e^(-j w dt)), the first difference's phasor
    t = np.arange(4000) / RATE
    a, f, phi = 0.07, 37.0, 0.4
    x = a * np.cos(2 * np.pi * f * t + phi)
    z, _ = lockin(t, x, x, f, RATE, DitherSettings(bandwidth=5.0))
    expected = 0.5 * a * np.exp(1j * phi) * (1 - np.exp(-2j * np.pi * f / RATE))
    period = int(round(RATE / f * 10))  # the 2 w ripple averages out over whole periods of it
    settled = z[-period:]
    assert abs(settled.mean() - expected) < 2e-3 * abs(expected)
    assert np.max(np.abs(settled - expected)) < 0.02 * abs(expected)  # the ripple, attenuated by the low-pass


def test_a_coupling_is_read_back_with_the_uncertainty_it_claims() -> None:
    # ft = a(t) + b fn on a rigid pad (G_pad = 1): b read back; its scatter is the sigma it says
    c = Contact(pad="rigid")
    assert pad_gain(c, 30.0) == 1.0
    rng = np.random.default_rng(7)
    t = np.arange(20000) / RATE
    fn = 2.0 + 0.06 * np.sin(2 * np.pi * 30.0 * t) + 0.004 * rng.standard_normal(t.size)
    noise = 0.004
    for b in (0.0, 0.45):
        ft = 0.3 + 0.2 * t + b * (fn - 2.0) + 0.5 + noise * rng.standard_normal(t.size)
        r = detect_dither(t, ft, fn, c, RATE, noise, 30.0, DitherSettings(bandwidth=5.0))
        tail = slice(2000, None)
        assert np.mean(r.b[tail]) == pytest.approx(b, abs=0.01)
        # the lock-in's output is correlated over ~1/(2 pi fc): its spread still matches the sigma it claims
        assert np.std(r.b[tail]) == pytest.approx(np.median(r.sigma[tail]), rel=0.3)
        assert r.sliding[tail].mean() == (1.0 if b else 0.0)


def test_dithered_ramp_to_slip_finds_the_slip_and_reads_mu_d() -> None:
    run = _dithered("ramp-to-slip")
    res = sg.detect(run, run.scenario.contact, method="dither")
    assert res.dither_frequency == pytest.approx(default_dither(run.scenario.contact, None, RATE).frequency, abs=0.05)
    assert res.dither_amplitude == pytest.approx(0.06, rel=0.02)
    score = score_detection(run.t, res.alarm, run.events())
    assert (score.events, score.detected, score.false_alarms) == (1, 1, 0)
    truth = np.asarray(run["sliding"]).astype(bool)
    both = res.sliding & truth
    err = np.abs(res.mu_hat[both] / run.scenario.contact.mu_d - 1)
    assert both.sum() > 1500 and np.mean(err < 0.05) > 0.9
    assert np.all(np.isnan(res.mu_hat[~res.sliding]))


def test_a_stuck_contact_under_load_steps_does_not_slide() -> None:
    run = _dithered("load-steps-noslip")
    res = sg.detect(run, run.scenario.contact, method="dither")
    assert not res.sliding.any()
    assert not res.tellable.all()  # the steps' broadband force is flagged, not read as coupling


def test_streaming_equals_batch() -> None:
    run = _dithered("payload-bump")
    res = sg.detect(run, run.scenario.contact, method="dither", noise=0.004)
    det = sg.SlipDetector(run.scenario.contact, rate=RATE, method="dither", noise=0.004,
                          dither_frequency=res.dither_frequency)  # fmt: skip
    out = np.array([det.update(a, b, 0.0, t) for a, b, t in zip(run.ft, run.fn, run.t, strict=True)])
    np.testing.assert_allclose(out[:, 0], res.residual, atol=1e-9, equal_nan=True)
    np.testing.assert_allclose(out[:, 1], res.statistic, atol=1e-9, equal_nan=True)
    np.testing.assert_array_equal(out[:, 2].astype(bool), res.alarm)


def test_a_lower_bandwidth_is_quieter_and_later() -> None:
    run = _dithered("ramp-to-slip")
    onset = run.events()[0].onset
    out = {}
    for bw in (3.0, 12.0):
        r = sg.detect(run, run.scenario.contact, method="dither", settings=DitherSettings(bandwidth=bw))
        stuck = (run.t > 0.5) & (run.t < onset - 0.1)
        out[bw] = (float(np.median(r.mu_std[stuck])), float(run.t[np.flatnonzero(r.alarm)[0]] - onset))
    assert out[3.0][0] < out[12.0][0] and out[3.0][1] > out[12.0][1]
    # on white noise alone the uncertainty falls as the square root of the bandwidth
    rng = np.random.default_rng(5)
    t = np.arange(20000) / RATE
    fn = 2.0 + 0.06 * np.sin(2 * np.pi * 40.0 * t)
    ft = 0.5 + 0.004 * rng.standard_normal(t.size)
    s2, s6 = (float(np.median(detect_dither(t, ft, fn, Contact(pad="rigid"), RATE, 0.004, 40.0,
                                            DitherSettings(bandwidth=bw)).sigma[4000:])) for bw in (2.0, 6.0))
    assert s6 / s2 == pytest.approx(math.sqrt(6.0 / 2.0), rel=0.1)


def test_what_cannot_be_told_is_refused() -> None:
    run = sg.simulate("ramp-to-slip")
    with pytest.raises(EstimationError, match="no periodic component"):
        sg.detect(run, run.scenario.contact, method="dither")
    with pytest.raises(EstimationError, match="too small to tell.*times larger"):
        sg.detect(run, run.scenario.contact, method="dither", dither_frequency=40.0)
    # a 10 Hz dither on a shaken object: ft's noise alone would tell, the shake's force beside it does not
    sc = sg.load_scenario("hold-shake-slip")
    sine = Component("sine", {"amplitude": 0.06, "frequency": 10.0})
    shaken = sg.simulate(sc.replace(grip=Signal((*sc.grip.components, sine), sc.grip.default)))
    with pytest.raises(EstimationError, match="force ft shows beside that frequency.*does not remove"):
        sg.detect(shaken, sc.contact, method="dither")
    with pytest.raises(EstimationError, match="option of method 'dither'"):
        sg.detect(run, run.scenario.contact, dither_frequency=40.0)
    with pytest.raises(EstimationError, match="needs the dither's frequency"):
        sg.SlipDetector(run.scenario.contact, rate=RATE, method="dither")
    with pytest.raises(EstimationError, match="amplitude"):
        Dither(-1.0, 40.0)


def test_find_dither_reads_frequency_and_amplitude() -> None:
    rng = np.random.default_rng(11)
    t = np.arange(3000) / RATE
    fn = 2.0 + 0.5 * t + 0.03 * np.sin(2 * np.pi * 41.3 * t + 1.0) + 0.004 * rng.standard_normal(t.size)
    f, a = find_dither(t, fn, RATE)
    assert f == pytest.approx(41.3, abs=0.1)
    assert a == pytest.approx(0.03, rel=0.03)


def test_the_command_line(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    log, out = tmp_path / "log.csv", tmp_path / "out.csv"
    _dithered("ramp-to-slip").to_csv(str(log))
    png = tmp_path / "out.png"
    assert main(["detect", str(log), "--contact", "ramp-to-slip", "--method", "dither", "-o", str(out),
                 "--plot", str(png)]) == 0
    assert png.stat().st_size > 1000
    said = capsys.readouterr().out
    assert "slip displacement not estimated" in said
    assert "dither at 40.29 Hz, fn amplitude 59.9 mN" in said and "mu_hat 0.599" in said
    header = out.read_text().splitlines()[0].split(",")
    assert header == ["t", "residual", "statistic", "alarm", "sliding", "slip_velocity", "slip_displacement", "mu_hat",
                      "mu_std", "tellable"]
    bad = tmp_path / "bad.csv"
    assert main(["detect", str(log), "--contact", "ramp-to-slip", "--dither-frequency", "40", "-o", str(bad)]) == 2
    assert "option of method 'dither'" in capsys.readouterr().err
    assert not bad.exists()
