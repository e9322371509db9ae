"""The dither method on a grip that varies without a period (estimation/coupling.py, docs/dither.md section 8)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import slipguard as sg
from slipguard.cli.main import main
from slipguard.errors import EstimationError
from slipguard.estimation.coupling import CouplingSettings, least_excitation, window_coupling
from slipguard.evaluation.scores import score_detection
from slipguard.scenario.signals import Component, Signal

RATE = 1000.0
MU_D = 0.6


def _signal(*parts: tuple[str, dict[str, float]]) -> Signal:
    return Signal(tuple(Component(kind, params) for kind, params in parts), 0.0)


def _trapezoid(f0: float, rise: float, t0: float, t1: float, t2: float, t3: float) -> Signal:
    """f0, up by ``rise`` from t0 to t1, held, back down from t2 to t3 (N, s)."""
    return _signal(
        ("constant", {"value": f0}),
        ("ramp", {"rate": rise / (t1 - t0), "start": t0, "stop": t1}),
        ("ramp", {"rate": -rise / (t3 - t2), "start": t2, "stop": t3}),
    )


def _sliding_grasp(rise: float = 1.0, speed: float = 0.02) -> sg.sim.Run:
    """A finger slid over a fixed surface at ``speed`` (m/s) while its grip tightens by ``rise`` N and loosens again."""
    sc = sg.load_scenario("explore-fn3")
    return sg.simulate(
        sc.replace(
            duration=2.5, grip=_trapezoid(2.0, rise, 0.5, 1.0, 1.5, 2.0), base=_signal(("ramp", {"rate": speed}))
        )
    )


def _stuck_grasp() -> sg.sim.Run:
    """A held object under a constant 0.5 N load (its ring settled by 1 s) whose grip tightens 2 -> 3 N and back."""
    sc = sg.load_scenario("ramp-to-slip")
    return sg.simulate(
        sc.replace(
            duration=3.0, grip=_trapezoid(2.0, 1.0, 1.0, 1.5, 2.0, 2.5), load=_signal(("constant", {"value": 0.5}))
        )
    )


def test_a_known_coupling_is_read_back_with_the_uncertainty_it_claims() -> None:
    # ft = a0 + a1 t + b fn_true + noise, fn measured with its own noise: b read back unbiased (fn's noise removed
    # from the excitation), the scatter of (b - truth) / sigma about 1, on tellable windows
    rng = np.random.default_rng(11)
    n = 40_000
    t = np.arange(n) / RATE
    # a grip that wanders without a period: straight between knots every 0.1 s at random levels (+-100 mN)
    knots = np.arange(0.0, t[-1] + 0.2, 0.1)
    fn_true = np.interp(t, knots, 2.0 + rng.uniform(-0.1, 0.1, knots.size))
    fn = fn_true + 0.004 * rng.standard_normal(n)
    for b in (0.0, 0.6):
        ft = 0.4 + 0.05 * t + b * fn_true + 0.004 * rng.standard_normal(n)
        for lag in (0.0, 0.02):  # (the lag regressor, 0 here, costs excitation, not accuracy)
            r = window_coupling(ft, fn, RATE, 0.004, 0.004, CouplingSettings(lag=lag))
            ok = r.tellable
            assert ok.mean() > 0.5
            z = (r.b[ok] - b) / r.sigma[ok]
            assert abs(float(np.mean(r.b[ok])) - b) < 0.003
            assert float(np.std(z)) == pytest.approx(1.0, rel=0.2)
            # (b_on = 0.1 is at least 4 sigma where tellable: a stuck window reads sliding once in ~3e4)
            assert r.sliding[ok].mean() > 0.999 if b else r.sliding[ok].mean() < 1e-3
    # without removing fn's noise from the excitation b reads 4 % low (0.575): the correction is what holds it
    naive = window_coupling(ft, fn, RATE, 0.004, 0.0, CouplingSettings(lag=0.0))
    assert np.mean(naive.b[naive.tellable]) < 0.6 - 0.015


def test_the_least_excitation_is_where_tellable_begins() -> None:
    # fn a sine of slowly growing amplitude (far slower than the window: the drift fit leaves it whole), ft pure
    # noise: tellable exactly where fn's rms over the window reaches h sigma_t / (b_on sqrt(n))
    rng = np.random.default_rng(5)
    n = 20_000
    t = np.arange(n) / RATE
    amp = 0.03 * t / t[-1]
    fn = 2.0 + amp * np.sin(2 * np.pi * 8.0 * t)
    ft = 0.3 + 0.004 * rng.standard_normal(n)
    s = CouplingSettings(lag=0.0)
    r = window_coupling(ft, fn, RATE, 0.004, 0.0, s)
    need = least_excitation(0.004, r.samples, s)
    assert need == pytest.approx(4 * 0.004 / (0.1 * math.sqrt(250)))
    first = int(np.flatnonzero(r.tellable)[0])
    assert r.fn_amplitude[first] == pytest.approx(need, rel=0.1)  # (the residual's own scatter moves the edge)
    assert not r.sliding.any()


def test_a_sliding_finger_whose_grasp_tightens_reads_mu() -> None:
    # no periodic component in fn: method dither fits the coupling to the grasp's own variation; where it can tell,
    # the finger (sliding at 20 mm/s throughout) reads sliding with mu_hat = mu_d
    run = _sliding_grasp()
    res = sg.detect(run, run.scenario.contact, method="dither")
    assert math.isnan(res.dither_frequency)
    truth = np.asarray(run["sliding"]).astype(bool)
    assert truth[600:].all()
    told = res.tellable
    assert 0.15 < told.mean() < 0.5  # around the grasp's four kinks; a steady grip or a straight ramp cannot tell
    assert res.sliding[told].all() and not (res.sliding & ~truth).any()
    mu = res.mu_hat[told]
    assert float(np.median(mu)) == pytest.approx(MU_D, rel=0.02)
    assert np.mean(np.abs(mu / MU_D - 1) < 0.05) > 0.9
    assert np.all(np.isnan(res.mu_hat[~(res.sliding & told)]))  # NaN where it cannot tell
    assert score_detection(run.t, res.alarm, run.events()).false_alarms == 0


def test_the_slide_lag_regressor_keeps_a_slow_slide_right() -> None:
    # the friction follows fn with the bristle's lag s fn / (sigma0 v): 7.5 ms at 20 mm/s; without fn's change as a
    # regressor the kinks read b low before their middle and high after it
    run = _sliding_grasp()
    ft, fn = np.asarray(run.ft), np.asarray(run.fn)
    with_lag = window_coupling(ft, fn, RATE, 0.004, 0.004, CouplingSettings())
    without = window_coupling(ft, fn, RATE, 0.004, 0.004, CouplingSettings(lag=0.0))
    spread = [np.percentile(r.b[r.tellable], 95) - np.percentile(r.b[r.tellable], 5) for r in (with_lag, without)]
    assert spread[0] < 0.06 < 0.15 < spread[1]


def test_a_held_object_whose_grasp_tightens_stays_stuck() -> None:
    run = _stuck_grasp()
    res = sg.detect(run, run.scenario.contact, method="dither")
    assert not np.asarray(run["sliding"]).any()
    assert res.tellable.mean() > 0.15
    assert not res.sliding.any() and not res.alarm.any()
    b = window_coupling(np.asarray(run.ft), np.asarray(run.fn), RATE, 0.004, 0.004).b
    assert abs(float(np.median(b[res.tellable]))) < 0.01
    assert np.all(np.isnan(res.mu_hat))


def test_a_load_that_ramps_with_the_grip_is_not_coupling() -> None:
    # a held object lifted (load ramping 0.4 N/s) while the grasp tightens and loosens: ft rises with the load,
    # fn with the grip; the drift polynomial takes the load, and nothing reads as sliding
    sc = sg.load_scenario("ramp-to-slip")
    run = sg.simulate(
        sc.replace(
            duration=2.7,
            grip=_trapezoid(2.5, 1.0, 1.0, 1.5, 2.0, 2.5),
            load=_signal(("constant", {"value": 0.1}), ("ramp", {"rate": 0.4})),
        )
    )
    res = sg.detect(run, run.scenario.contact, method="dither")
    assert not np.asarray(run["sliding"]).any() and res.tellable.any() and not res.sliding.any()
    # a constant-load model (drift 0) reads the same ramps as a coupling of 0.4 / 2 = 0.2: what drift 1 is for
    r0 = window_coupling(np.asarray(run.ft), np.asarray(run.fn), RATE, 0.004, 0.004, CouplingSettings(drift=0))
    assert r0.sliding.any()


def test_a_load_bend_beside_the_grip_bend_raises_no_alarm() -> None:
    # built-in grip-release without a dither: its load ramp ends at 0.4 s, its grip ramp starts at 0.5 s; a window
    # holding both read b = 0.4 +- 0.075 on the stuck object (2 false alarms) until only tellable windows may slide
    run = sg.simulate("grip-release")
    res = sg.detect(run, run.scenario.contact, method="dither")
    truth = np.asarray(run["sliding"]).astype(bool)
    assert not (res.sliding & ~truth).any()
    assert score_detection(run.t, res.alarm, run.events()).false_alarms == 0
    assert np.all(res.sliding <= res.tellable)
    assert np.all(np.isnan(res.statistic[~res.tellable]))


def test_a_grasp_too_steady_to_tell_is_flagged_and_refused() -> None:
    # a 5 mN grip change: nowhere tellable; no coupling is claimed, and detect refuses with the figures
    run = _sliding_grasp(rise=0.005)
    r = window_coupling(np.asarray(run.ft), np.asarray(run.fn), RATE, 0.004, 0.004)
    assert not r.tellable.any() and not r.sliding.any()
    with pytest.raises(EstimationError, match=r"too small to tell sliding from stuck anywhere.*needs at least 10"):
        sg.detect(run, run.scenario.contact, method="dither")


def test_the_fit_can_be_asked_for_and_checks_its_settings() -> None:
    run = _stuck_grasp()
    res = sg.detect(run, run.scenario.contact, method="dither", settings=CouplingSettings(window=0.3))
    assert math.isnan(res.dither_frequency) and not res.sliding.any()
    for bad in (CouplingSettings(window=0.0), CouplingSettings(drift=4), CouplingSettings(lag=0.3)):
        with pytest.raises(EstimationError, match="CouplingSettings"):
            sg.detect(run, run.scenario.contact, method="dither", settings=bad)
    with pytest.raises(EstimationError, match="dither_frequency goes with"):
        sg.detect(run, run.scenario.contact, method="dither", settings=CouplingSettings(), dither_frequency=40.0)


def test_lost_samples_and_a_spike_are_left_out() -> None:
    run = _sliding_grasp()
    ft, fn = np.array(run.ft, dtype=float), np.array(run.fn, dtype=float)
    clean = window_coupling(ft, fn, RATE, 0.004, 0.004)
    ft[700] += 1000.0
    ft[1100:1110] = np.nan
    r = window_coupling(ft, fn, RATE, 0.004, 0.004)
    assert np.flatnonzero(r.outlier).tolist() == [700]
    told = r.tellable & clean.tellable
    assert np.max(np.abs(r.b[told] - clean.b[told])) < 3 * np.median(r.sigma[told])


def test_slipguard_detect_says_it_read_the_aperiodic_variation(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    run = _sliding_grasp()
    log, out = tmp_path / "grasp.csv", tmp_path / "out.csv"
    np.savetxt(
        log,
        np.column_stack([np.asarray(run[c], dtype=float) for c in ("t", "ft", "fn", "base")]),
        delimiter=",",
        header="t,ft,fn,base",
        comments="",
    )
    assert main(["detect", str(log), "--contact", "explore-fn3", "--method", "dither", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "no dither in fn; its aperiodic variation" in text and "mu_hat 0.6" in text
