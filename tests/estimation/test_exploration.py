"""Exploration estimates against the ground truth of simulated runs."""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

import slipguard as sg
from slipguard.errors import EstimationError
from slipguard.estimation.exploration import explore, moving_mean, slope_through_origin
from slipguard.scenario.loader import parse_scenario, resolve

PUBLIC = ("explore-fn1.5", "explore-fn3", "explore-fn4.5")


def _truth(run: sg.Run) -> tuple[float, float]:
    """Largest |ft_true|/fn_true over the first slip event; the mean over its last half."""
    ratio = np.abs(run.ft_true) / run.fn_true
    ev = run.events()[0]
    idx = np.flatnonzero((run.t >= ev.onset) & (run.t <= ev.end))
    return float(ratio[idx].max()), float(ratio[idx[len(idx) // 2 :]].mean())


@pytest.fixture(scope="module")
def public_runs() -> list[sg.Run]:
    return [sg.simulate(n) for n in PUBLIC]


def test_public_exploration_within_3_percent(public_runs: list[sg.Run]) -> None:
    est = explore(public_runs)
    truths = [_truth(r) for r in public_runs]
    mu_true = float(np.mean([t[0] for t in truths]))
    mud_true = float(np.mean([t[1] for t in truths]))
    assert est.mu == pytest.approx(mu_true, rel=0.03)
    assert est.mu_d == pytest.approx(mud_true, rel=0.03)
    for p, (m, _) in zip(est.points, truths, strict=True):
        assert p.ratio == pytest.approx(m, rel=0.03)
    assert len(est.points) == 3 and est.mu_std >= 0 and math.isfinite(est.mu_std)


def test_break_away_is_followed_through_not_read_at_the_alarm(public_runs: list[sg.Run]) -> None:
    est = explore(public_runs)
    for p in est.points:
        assert p.t > p.t_alarm
        assert p.ratio_alarm < 0.99 * p.ratio  # the force was still climbing when the slip was announced


def _slid_at(speed: float, duration: float, fn: float) -> sg.Scenario:
    doc = tomllib.loads(resolve("explore-fn3")[0])
    doc["base"][0]["rate"], doc["duration"], doc["grip"][0]["value"] = speed, duration, fn
    return parse_scenario(doc, f"<slid at {speed} m/s, fn {fn}>")


@pytest.mark.slow
def test_slow_exploration_reads_the_stribeck_peak() -> None:
    """At 1 mm/s the default contact stick-slips: a break-away peak above mu_d."""
    runs = [sg.simulate(_slid_at(0.001, 2.0, fn)) for fn in (1.5, 3.0)]
    est = explore(runs)
    for p, run in zip(est.points, runs, strict=True):
        mu_true, mud_true = _truth(run)
        assert mu_true > 0.65  # a Stribeck peak
        assert p.ratio == pytest.approx(mu_true, rel=0.03)
        assert p.ratio_d == pytest.approx(mud_true, rel=0.03)


def test_slope_through_origin_by_hand() -> None:
    # b = (1*0.6 + 2*1.3 + 3*1.8) / (1 + 4 + 9) = 8.6 / 14
    b, se = slope_through_origin([1.0, 2.0, 3.0], [0.6, 1.3, 1.8])
    assert b == pytest.approx(8.6 / 14, rel=1e-12)
    res = np.array([0.6, 1.3, 1.8]) - b * np.array([1.0, 2.0, 3.0])
    assert se == pytest.approx(math.sqrt(float(res @ res) / 2 / 14), rel=1e-12)
    b1, se1 = slope_through_origin([2.0], [1.2])
    assert b1 == pytest.approx(0.6, rel=1e-12) and math.isnan(se1)


def test_moving_mean_skips_nan() -> None:
    out = moving_mean(np.array([1.0, np.nan, 3.0, 5.0]), 3)
    assert out == pytest.approx([1.0, 2.0, 4.0, 4.0], abs=1e-12)


def test_no_points_is_an_error() -> None:
    with pytest.raises(EstimationError, match="no exploration runs"):
        explore([])
    with pytest.raises(EstimationError, match="no exploration points"):
        slope_through_origin([], [])


def test_log_without_break_away_is_an_error() -> None:
    t = np.arange(1000) / 1000.0
    rng = np.random.default_rng(3)
    log = {"t": t, "ft": 0.5 * t + 0.004 * rng.standard_normal(t.size), "fn": np.full(t.size, 2.0)}
    with pytest.raises(EstimationError, match="no break-away"):
        explore([log], sg.load_scenario("explore-fn3").contact)


def test_log_missing_columns_is_an_error() -> None:
    with pytest.raises(EstimationError, match="no column 'fn'"):
        explore([{"t": np.arange(10.0), "ft": np.zeros(10)}])
