"""The dither method on MuJoCo's contact, physics slipguard did not write (docs/foreign-contacts.md, section 9).

MuJoCo's Coulomb contact has no bristles: sliding, ft = mu fn exactly, so the
coupling the lock-in reads is MuJoCo's friction coefficient at any sliding
speed, and stuck it is 0.  Skipped when mujoco is not importable
(``pip install "slipguard[mujoco]"``).
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("mujoco", reason='the MuJoCo bench needs mujoco: pip install "slipguard[mujoco]"')

import slipguard as sg
from slipguard.evaluation.dither_scores import dithered
from slipguard.evaluation.scores import score_detection


def _run(name: str) -> sg.sim.Run:
    return sg.simulate(dithered(sg.load_scenario(name)), engine="mujoco")


@pytest.fixture(scope="module")
def ramp() -> sg.sim.Run:
    return _run("ramp-to-slip")


def _mu_errors(run: sg.sim.Run, res: sg.DetectionResult) -> np.ndarray:
    """|mu_hat / mu - 1| where the method says sliding and MuJoCo's contact truly slides."""
    truth = np.asarray(run["sliding"]).astype(bool)
    mu = run.scenario.contact.mu_d * run.scenario.mu_scale(run.t)  # the pair's coefficient (MujocoSettings.mu)
    both = res.sliding & truth
    # NaN where the complex coupling does not know mu to a 1/h part (the first few samples of a slide)
    known = both & np.isfinite(res.mu_hat)
    assert known.sum() >= 0.85 * both.sum()  # (measured 88-97 %)
    return np.abs(res.mu_hat[known] / mu[known] - 1.0)


def test_the_slip_is_found_and_mu_hat_reads_mujocos_friction_coefficient(ramp) -> None:
    res = sg.detect(ramp, ramp.scenario.contact, method="dither")
    score = score_detection(ramp.t, res.alarm, ramp.events())
    assert (score.events, score.detected, score.false_alarms) == (1, 1, 0)
    err = _mu_errors(ramp, res)
    # measured: 2265 samples, median 1.1 %, 95.7 % within 5 %
    assert err.size > 2000 and np.median(err) < 0.02 and np.mean(err <= 0.05) > 0.9
    # the sliding state against MuJoCo's: measured 98.4 % of the sliding samples covered, 99.0 % agree
    truth = np.asarray(ramp["sliding"]).astype(bool)
    assert (res.sliding & truth).sum() / truth.sum() > 0.95
    assert np.mean(res.sliding == truth) > 0.97
    assert np.isnan(res.mu_hat[~res.sliding]).all()


def test_a_friction_drop_is_measured_while_the_object_slides() -> None:
    # wet-surface: mu falls from 0.6 to 0.27 at 1.5 s and the object slides; mu_hat follows the new coefficient
    run = _run("wet-surface")
    res = sg.detect(run, run.scenario.contact, method="dither")
    score = score_detection(run.t, res.alarm, run.events())
    assert (score.detected, score.false_alarms) == (1, 0)
    err = _mu_errors(run, res)
    assert err.size > 1000 and np.median(err) < 0.03  # measured 1.7 %


def test_a_slow_coulomb_slide_is_seen_where_lugres_bristles_hide_it() -> None:
    # explore-fn3 slides at 3 mm/s: on LuGre the bristles turn the coupling into quadrature (read from the complex
    # coupling, docs/dither.md section 1); MuJoCo's contact has none, so the lock-in reads mu_d in phase
    run = _run("explore-fn3")
    res = sg.detect(run, run.scenario.contact, method="dither")
    score = score_detection(run.t, res.alarm, run.events())
    assert (score.detected, score.false_alarms) == (1, 0)
    err = _mu_errors(run, res)
    assert err.size > 500 and np.median(err) < 0.02  # measured 0.65 %


@pytest.mark.parametrize("name", ["hold-shake-noslip", "load-steps-noslip"])
def test_a_stuck_mujoco_contact_is_never_read_as_sliding(name: str) -> None:
    run = _run(name)
    assert not run.events()
    res = sg.detect(run, run.scenario.contact, method="dither")
    assert not res.sliding.any() and not res.alarm.any()


def test_the_kf_sliding_estimate_follows_mujocos_slide(ramp) -> None:
    # the observer behind the kf alarm against MuJoCo's own v_rel and gross slip (measured: 99.8 % of the
    # sliding samples covered, median velocity error 0.3 %, 20.33 m for 20.28 m)
    res = sg.detect(ramp, ramp.scenario.contact, mu=0.98 * 0.6, sliding=True)
    truth = np.asarray(ramp["sliding"]).astype(bool)
    v_rel = np.asarray(ramp["v_rel"], dtype=float)
    assert (res.sliding & truth).sum() / truth.sum() > 0.99
    err = np.abs(res.slip_velocity[truth] - v_rel[truth]) / np.abs(v_rel[truth])
    assert np.median(err) < 0.01
    gross = float(ramp["gross_slip"][-1])
    assert gross > 10.0 and abs(float(res.slip_displacement[-1]) / gross - 1.0) < 0.02


def test_the_dithered_grip_law_learns_no_mu_hat_on_a_stuck_mujoco_contact() -> None:
    # hold-shake-slip on MuJoCo slides only in the first jolt (4-13 ms); the KF raises false alarms at the shake's
    # peaks, where MuJoCo holds at 96 % of mu fn.  The boost's |ft|/fn read on such an alarm, before the lock-in
    # had settled, set mu_hat 0.4664 at 0.316 s (mean grip 2.234 N); with a dither the alarm vouches for a
    # reading only once the lock-in has a coupling
    from slipguard.control import GripController

    sc = sg.load_scenario("hold-shake-slip")
    ctl = GripController(sc.contact, rate=sc.sensor.rate, mu=0.6, actuator=sc.actuator, dither=True)
    run = sg.simulate(sc, engine="mujoco", controller=ctl)
    sliding = np.asarray(run["sliding"]).astype(bool)
    assert not sliding[run.t > 0.05].any()  # the truth: stuck after the jolt
    assert np.all(np.asarray(run["mu_hat"]) == sc.contact.mu_d)  # MuJoCo's coefficient, 0.6, kept
    assert float(np.mean(run["fn"])) < 1.9  # measured 1.837 N (1.832 without the dither)
