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


def test_public_exploration_against_the_truth(public_runs: list[sg.Run]) -> None:
    """mu_hat and mu_hat_d against the runs' true |ft|/fn (no Stribeck peak at 3 mm/s: both near mu_d).

    Measured: mu_hat 0.15 % off, mu_hat_d 0.017 %, the points 0.11-0.52 %; tolerances 0.5 %, 0.05 %, 1.5 %
    (before: 3 % each).
    """
    est = explore(public_runs)
    truths = [_truth(r) for r in public_runs]
    mu_true = float(np.mean([t[0] for t in truths]))
    mud_true = float(np.mean([t[1] for t in truths]))
    assert est.mu == pytest.approx(mu_true, rel=5e-3)
    assert est.mu_d == pytest.approx(mud_true, rel=5e-4)
    for p, (m, _) in zip(est.points, truths, strict=True):
        assert p.ratio == pytest.approx(m, rel=0.015)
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
    with pytest.raises(EstimationError, match="no break-away|not an exploration"):
        explore([log], sg.load_scenario("explore-fn3").contact)


def test_log_missing_columns_is_an_error() -> None:
    with pytest.raises(EstimationError, match="no column 'fn'"):
        explore([{"t": np.arange(10.0), "ft": np.zeros(10)}])


# --------------------------------------------------------------------------- runs that are not explorations


def test_nothing_slid_is_refused() -> None:
    """hold-shake-noslip: a held object shaken, nothing slides; a steady-ish ratio of 0.23 is no friction."""
    with pytest.raises(EstimationError, match="not an exploration: nothing shows the contact sliding"):
        explore([sg.simulate("hold-shake-noslip")])


def test_shake_without_contact_is_refused() -> None:
    """The same log without its contact: the base moves back and forth, a shake, not a slide."""
    run = sg.simulate("hold-shake-noslip")
    log = {"t": run.t, "ft": run.ft, "fn": run.fn, "base": run.base}
    with pytest.raises(EstimationError, match="back and forth"):
        explore([log])


def test_load_ramp_to_gross_slip_is_refused() -> None:
    """ramp-to-slip: the object accelerates away, |ft|/fn keeps rising (1.3 at the end, mu_d is 0.6)."""
    with pytest.raises(EstimationError, match="never settles on a sliding plateau") as info:
        explore([sg.simulate("ramp-to-slip")])
    assert "free=('mu_d', 'sigma2')" in str(info.value)


def test_no_base_and_no_contact_is_refused(public_runs: list[sg.Run]) -> None:
    """A steady ratio without the base or a detector could be a held load."""
    r = public_runs[1]
    with pytest.raises(EstimationError, match="no base motion is recorded"):
        explore([{"t": r.t, "ft": r.ft, "fn": r.fn}])


def test_public_runs_without_contact_slide_by_the_log_stiffness(public_runs: list[sg.Run]) -> None:
    """Without a contact the stuck stiffness is read from the log's loading; the public runs still pass."""
    est = explore([{"t": r.t, "ft": r.ft, "fn": r.fn, "base": r.base} for r in public_runs])
    assert est.mu_d == pytest.approx(0.6, rel=0.01)
    assert all("the base travelled" in p.evidence for p in est.points)


def _stribeck(fn: float, seed: int) -> sg.Scenario:
    """A stiff mount (k 2e4 N/m, sigma0 1e5 N/m) slid at 0.3 mm/s for 1 s, then at 5 mm/s.

    At 0.3 mm/s the contact creeps on the Stribeck curve, s(v) = 0.78 fn; at
    5 mm/s it slides at mu_d: a clear peak above the plateau.
    """
    doc = tomllib.loads(resolve("explore-fn3")[0])
    doc["name"] = f"Stribeck peak, fn {fn}"
    doc["contact"].update(k=2.0e4, beta=5.0, sigma0=1.0e5)
    doc["duration"], doc["grip"][0]["value"], doc["sensor"]["seed"] = 1.7, fn, seed
    doc["base"] = [{"kind": "ramp", "rate": 3e-4}, {"kind": "ramp", "rate": 5e-3 - 3e-4, "start": 1.0}]
    return parse_scenario(doc, f"<Stribeck peak, fn {fn}>")


def test_a_real_stribeck_peak_is_read() -> None:
    """mu_hat against the truth: the slope through the origin of the true peak |ft| against fn.

    Measured: mu_hat 0.87 % below it (the 15 ms smoothing trims the top), mu_hat_d 0.011 % off;
    tolerances 3 % and 0.04 % (mu_hat_d's was 0.2 %).
    """
    runs = [sg.simulate(_stribeck(fn, seed)) for seed, fn in enumerate((1.5, 3.0, 4.5))]
    est = explore(runs)
    fn = np.array([1.5, 3.0, 4.5])
    peaks = np.array([float(np.max(np.abs(r.ft_true) / r.fn_true)) for r in runs])
    plateaus = np.array([float(np.mean(np.abs(r.ft_true[-300:]) / r.fn_true[-300:])) for r in runs])
    assert np.all(peaks > 0.75) and np.all(plateaus < 0.61)  # the peak is there
    assert est.mu == pytest.approx(float(np.sum(fn**2 * peaks) / np.sum(fn**2)), rel=0.03)
    assert est.mu_d == pytest.approx(float(np.mean(plateaus)), rel=4e-4)
    assert est.mu > 1.2 * est.mu_d


# --------------------------------------------------------------------------- contacts LuGre did not make


def test_coulomb_viscous_exploration() -> None:
    """A Coulomb + viscous contact (scipy): the plateau is mu + c v / fn, and there is no peak above it."""
    from foreign_logs import coulomb_exploration

    est = explore([coulomb_exploration(fn, seed=i)[0] for i, fn in enumerate((1.5, 3.0, 4.5))])
    truth = [0.5 + 0.5 * 0.003 / fn for fn in (1.5, 3.0, 4.5)]
    for p, tr in zip(est.points, truth, strict=True):
        assert p.ratio_d == pytest.approx(tr, rel=0.005)
        assert p.ratio == pytest.approx(tr, rel=0.01)


def test_mujoco_exploration_never_overstates_its_friction() -> None:
    """MuJoCo soft contact, mu = 0.7: mu_hat within 3 % below it, never above (measured 0.697)."""
    pytest.importorskip("mujoco")
    from foreign_logs import mujoco_exploration

    logs = [mujoco_exploration(fn, seed=i)[0] for i, fn in enumerate((1.5, 3.0, 4.5))]
    est = explore(logs, sg.load_scenario("explore-fn3").contact)
    assert 0.97 * 0.7 <= est.mu <= 1.005 * 0.7
    assert 0.95 * 0.7 <= est.mu_d <= est.mu


def test_mujoco_run_that_never_slides_is_refused() -> None:
    """MuJoCo, the base slid 0.5 mm only (the pad's mount takes it): nothing slid."""
    pytest.importorskip("mujoco")
    from foreign_logs import mujoco_exploration

    log, _ = mujoco_exploration(3.0, speed=0.001, duration=0.5)
    with pytest.raises(EstimationError, match="no break-away|not an exploration"):
        explore([log])


def test_mu_warning_outside_plausible_friction() -> None:
    from slipguard.estimation.exploration import mu_warning

    assert mu_warning(0.6) is None and mu_warning(None) is None
    assert "too high" in str(mu_warning(5.0, "--mu")) and "--mu = 5" in str(mu_warning(5.0, "--mu"))
    assert "too low" in str(mu_warning(0.01))
