"""The slip detector: streaming equals batch, lost samples, irregular time, thresholds, scores."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slipguard.errors import EstimationError
from slipguard.estimation._layout import PAR_GATE_MASS
from slipguard.estimation.detector import (
    DetectorSettings,
    SlipDetector,
    cusum_threshold,
    detect,
    estimate_noise,
)
from slipguard.scenario import load_scenario
from slipguard.sim import simulate


@pytest.fixture(scope="module")
def shaken():
    """A run with base motion, slip events, 2 % lost samples."""
    sc = load_scenario("hold-shake-slip")
    sc = sc.replace(sensor=sc.sensor.__class__(rate=1000.0, noise_t=0.004, noise_n=0.004, seed=5, dropout=0.02))
    return simulate(sc)


def _stream(run, mu, noise, times=False, method="kf"):
    det = SlipDetector(run.scenario.contact, rate=run.scenario.sensor.rate, method=method, mu=mu, noise=noise)
    out = [
        det.update(f, n, b, t) if times else det.update(f, n, b)
        for f, n, b, t in zip(run.ft.tolist(), run.fn.tolist(), run.base.tolist(), run.t.tolist(), strict=True)
    ]
    r, s, a = (np.array(x) for x in zip(*out, strict=True))
    return r, s, a.astype(bool)


@pytest.mark.parametrize("method", ["kf", "cone", "highpass", "innovation"])
def test_streaming_equals_batch(shaken, method: str) -> None:
    mu = 0.588
    result = detect(shaken, shaken.scenario.contact, mu=mu, method=method, noise=0.004)
    r, s, a = _stream(shaken, mu, 0.004, method=method)
    np.testing.assert_allclose(r, result.residual, rtol=0, atol=1e-9, equal_nan=True)
    np.testing.assert_array_equal(a, result.alarm)
    assert a.any() and not a.all()


def test_batch_unpacks_and_ignores_ground_truth(shaken) -> None:
    log = {"t": shaken.t, "ft": shaken.ft, "fn": shaken.fn, "base": shaken.base}
    residual, statistic, alarm = detect(log, shaken.scenario.contact, mu=0.588, noise=0.004)
    full = detect(shaken, shaken.scenario.contact, mu=0.588, noise=0.004)
    np.testing.assert_array_equal(alarm, full.alarm)
    np.testing.assert_array_equal(residual, full.residual)


def test_lost_sample_predicts_and_raises_no_alarm(shaken) -> None:
    result = detect(shaken, shaken.scenario.contact, mu=0.588, noise=0.004)
    lost = np.isnan(shaken.ft)
    assert lost.sum() > 20
    assert np.isnan(result.residual[lost]).all()
    assert np.isfinite(result.residual[~lost]).all()
    # a lost sample never turns the alarm on
    rises = np.flatnonzero(result.alarm[1:] & ~result.alarm[:-1]) + 1
    assert not lost[rises].any()


def test_a_dropped_sample_is_the_same_as_a_lost_one() -> None:
    # without base motion, skipping a sample (irregular t) and marking it NaN
    # give the same filter: exact sampling composes
    run = simulate("ramp-to-slip")
    keep = np.ones(len(run), dtype=bool)
    keep[[300, 301, 1000, 1500, 1501, 1502]] = False
    gaps = {"t": run.t[keep], "ft": run.ft[keep], "fn": run.fn[keep]}
    nans = {"t": run.t, "ft": np.where(keep, run.ft, np.nan), "fn": np.where(keep, run.fn, np.nan)}
    a = detect(gaps, run.scenario.contact, mu=0.588, noise=0.004, rate=1000.0)
    b = detect(nans, run.scenario.contact, mu=0.588, noise=0.004, rate=1000.0)
    np.testing.assert_allclose(a.residual, b.residual[keep], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(a.alarm, b.alarm[keep])


def test_streaming_with_irregular_times_equals_batch() -> None:
    run = simulate("payload-bump")
    rng = np.random.default_rng(2)
    t = run.t + rng.uniform(-2e-4, 2e-4, len(run)) * (rng.random(len(run)) < 0.1)
    log = {"t": t, "ft": run.ft, "fn": run.fn, "base": run.base}
    batch = detect(log, run.scenario.contact, mu=0.588, noise=0.004, rate=1000.0, timing="stamps")
    assert batch.clock == "irregular"
    det = SlipDetector(run.scenario.contact, rate=1000.0, mu=0.588, noise=0.004, timing="stamps")
    out = [det.update(f, n, 0.0, tt) for f, n, tt in zip(run.ft.tolist(), run.fn.tolist(), t.tolist(), strict=True)]
    np.testing.assert_allclose([o[0] for o in out], batch.residual, rtol=0, atol=1e-9)
    np.testing.assert_array_equal([o[2] for o in out], batch.alarm)


def test_time_going_backwards_is_refused() -> None:
    det = SlipDetector(load_scenario("ramp-to-slip").contact, rate=1000.0, noise=0.004)
    det.update(0.1, 2.0, 0.0, 0.0)
    det.update(0.1, 2.0, 0.0, 0.001)
    with pytest.raises(EstimationError, match="increase"):
        det.update(0.1, 2.0, 0.0, 0.001)


def test_streaming_without_noise_estimates_it_then_replays() -> None:
    run = simulate("ramp-to-slip")
    det = SlipDetector(run.scenario.contact, rate=1000.0, mu=0.588)
    out = [det.update(f, n) for f, n in zip(run.ft.tolist(), run.fn.tolist(), strict=True)]
    assert math.isnan(out[0][0])
    assert det.noise == pytest.approx(0.004, rel=0.2)
    assert any(o[2] for o in out)


def test_noise_estimate_ignores_smooth_signals() -> None:
    rng = np.random.default_rng(0)
    t = np.arange(20000) / 1000.0
    x = 0.8 * np.sin(2 * np.pi * 2 * t) + 0.5 * (t > 7) + 0.003 * rng.standard_normal(t.size)
    # on 20 000 samples of pure noise the estimate spreads by 0.93 % (std over 200 seeds): 3 of it; measured 0.15 %
    assert estimate_noise(x) == pytest.approx(0.003, rel=0.028)
    assert estimate_noise(np.zeros(100)) == DetectorSettings().noise_floor


def test_cusum_threshold_gives_the_false_alarm_rate() -> None:
    # Monte-Carlo run length of the two-sided CUSUM on white noise
    rate, kappa, per_minute = 1000.0, 0.5, 60.0 * 1000.0 / 400.0  # one alarm per 400 samples
    h = cusum_threshold(per_minute, rate, kappa)
    rng = np.random.default_rng(1)
    z = rng.standard_normal(400_000)
    gp = gm = 0.0
    alarms = 0
    for v in z.tolist():
        gp, gm = max(0.0, gp + v - kappa), max(0.0, gm - v - kappa)
        if gp >= h or gm >= h:
            alarms += 1
            gp = gm = 0.0
    assert len(z) / alarms == pytest.approx(400.0, rel=0.25)


def test_unknown_method_and_bad_mu_are_refused() -> None:
    contact = load_scenario("ramp-to-slip").contact
    with pytest.raises(EstimationError, match="unknown detection method"):
        SlipDetector(contact, rate=1000.0, method="magic", noise=0.004)
    with pytest.raises(EstimationError, match="mu"):
        SlipDetector(contact, rate=1000.0, mu=-1.0, noise=0.004)


@pytest.mark.parametrize(
    "bad",
    [
        {"t": [0.0, 0.002, 0.001], "ft": [0, 0, 0], "fn": [1, 1, 1]},
        {"t": [0.0, 0.001, 0.001], "ft": [0, 0, 0], "fn": [1, 1, 1]},
        {"t": [], "ft": [], "fn": []},
        {"t": [0.0, 0.001], "ft": [0, 0]},
    ],
)
def test_bad_logs_are_refused(bad) -> None:
    with pytest.raises(EstimationError):
        detect(bad, load_scenario("ramp-to-slip").contact)


def test_predictive_cone_rows_extrapolate_the_stuck_model_at_constant_jerk() -> None:
    # the rows equal integrating the stick model with the base on the cubic
    # through its last four samples (section 5.1)
    from scipy.integrate import solve_ivp

    from slipguard.estimation.detector import _design

    contact = load_scenario("hold-shake-slip").contact
    design = _design(contact, 1000.0, 0.004, 0.588, DetectorSettings())
    model, dt = design.model, design.dt
    px, pb = design.prediction_rows(0.01)
    rng = np.random.default_rng(3)
    x0 = model.equilibrium(0.7, 0.001) + 1e-4 * rng.standard_normal(model.n)
    c = np.array([0.001, 0.05, -3.0, 40.0])  # xb(s) = c0 + c1 s + c2 s^2 + c3 s^3, s from sample i
    xb = lambda s: c[0] + c[1] * s + c[2] * s**2 + c[3] * s**3  # noqa: E731
    vb = lambda s: c[1] + 2 * c[2] * s + 3 * c[3] * s**2  # noqa: E731
    b = np.array([xb(-j * dt) for j in range(4)])
    for h, T in enumerate(0.01 * np.arange(1, 5) / 4):
        sol = solve_ivp(
            lambda s, x: model.A @ x + model.B @ np.array([xb(s), vb(s)]), (0.0, T), x0, rtol=1e-11, atol=1e-13
        )
        ft = model.C @ sol.y[:, -1] + model.D @ np.array([xb(T), vb(T)])
        assert px[h] @ x0 + pb[h] @ b == pytest.approx(ft, abs=1e-6)


def test_predictive_cone_is_off_for_a_fixed_object_and_without_mu() -> None:
    from slipguard.estimation.detector import _design

    fixed = load_scenario("canon-stick-slip").contact
    assert fixed.fixed_object
    assert _design(fixed, 1000.0, 0.004, 0.588, DetectorSettings()).par[PAR_GATE_MASS] == 0.0
    free = load_scenario("hold-shake-slip").contact
    assert _design(free, 1000.0, 0.004, None, DetectorSettings()).par[PAR_GATE_MASS] == 0.0
    assert _design(free, 1000.0, 0.004, 0.588, DetectorSettings()).par[PAR_GATE_MASS] > 0.0


def test_predictive_cone_announces_the_shaken_slips_earlier() -> None:
    run = simulate("hold-shake-slip")
    on = detect(run, run.scenario.contact, mu=0.588).alarm
    off = detect(run, run.scenario.contact, mu=0.588, settings=DetectorSettings(predict_horizon=0.0)).alarm

    def first(a: np.ndarray) -> list[float]:
        return [float(run.t[np.flatnonzero(a & (run.t >= e.onset - 0.05))[0]] - e.onset) for e in run.events()]

    assert np.median(first(on)) < np.median(first(off)) - 0.01
