"""Closed-loop runs: the KF controller holds the object; the baselines behave as their names say."""

from __future__ import annotations

import numpy as np
import pytest

import slipguard as sg
from slipguard.control import ConeGrip, ConstantGrip, GripController, IncreaseOnlyGrip, make_controller
from slipguard.errors import EstimationError
from slipguard.evaluation.control_scores import LOST_MM, closed_loop_run, control_score, least_grip, oracle_slip

#: mu_hat of the public exploration (tests/estimation/test_exploration.py checks it)
MU = 0.601


@pytest.mark.parametrize("name", ["grip-release", "payload-bump", "lift-and-shake"])
def test_kf_holds_where_friction_does_not_change(name: str) -> None:
    run = closed_loop_run(name, "kf", MU)
    score = control_score(run, "kf")
    assert score["slip_mm"] < 0.5
    assert score["efficiency"] <= 1.5
    assert not score["lost"]


def test_kf_raises_and_lowers_the_grip_with_the_load() -> None:
    run = closed_loop_run("lift-and-shake", "kf", MU)
    t, fn = run.t, run.fn_true
    shaking = (t > 1.5) & (t < 3.0)
    # the least grip swings with the 3 Hz inertial load; the grip follows it both ways
    assert np.ptp(fn[shaking]) > 0.5
    corr = np.corrcoef(fn[shaking], least_grip(run)[shaking])[0, 1]
    assert corr > 0.5


def test_kf_survives_the_friction_drop_and_lowers_mu() -> None:
    run = closed_loop_run("wet-surface", "kf", MU)
    score = control_score(run, "kf")
    assert not score["lost"] and score["slip_mm"] < 1.0
    # the surface's kinetic coefficient falls to 0.45 * 0.6 = 0.27; mu_hat follows within 20 %
    assert run.mu_hat[-1] == pytest.approx(0.27, rel=0.2)


def test_increase_only_never_lowers_and_constant_is_fn_max() -> None:
    sc = sg.load_scenario("payload-bump")
    inc = sg.simulate(sc, controller=IncreaseOnlyGrip(sc.contact, rate=sc.sensor.rate, mu=MU, actuator=sc.actuator))
    assert np.all(np.diff(inc.fn_cmd) >= 0)
    const = sg.simulate(sc, controller=ConstantGrip(sc.contact, rate=sc.sensor.rate, mu=MU, actuator=sc.actuator))
    assert np.all(const.fn_cmd == sc.actuator.fn_max)


def test_cone_follows_the_static_cone() -> None:
    sc = sg.load_scenario("grip-release")
    cone = ConeGrip(sc.contact, rate=1000.0, mu=MU, actuator=sc.actuator)
    for _ in range(2000):
        cmd = cone.update(0.9, 3.0)
    # (1 + 0.2) * 0.9 / 0.601
    assert cmd == pytest.approx(1.2 * 0.9 / MU, rel=1e-9)


def test_slip_episode_raises_the_grip_at_once_and_lowers_mu() -> None:
    """Fed by hand: held 0.8 N at fn 1.6 N, then the contact slides at |ft| = 0.27 fn."""
    sc = sg.load_scenario("wet-surface")
    ctl = GripController(sc.contact, rate=1000.0, mu=0.6, actuator=sc.actuator, noise=0.004)
    rng = np.random.default_rng(0)
    for _ in range(500):
        ctl.update(0.8 + 0.004 * rng.standard_normal(), 1.6 + 0.004 * rng.standard_normal())
    assert ctl.mu_hat == 0.6 and not ctl.episode
    fn, cmds = 1.6, []
    for _ in range(40):  # the grip rises along the command, the sliding force with it
        cmd = ctl.update(0.27 * fn, fn)
        cmds.append(cmd)
        fn = min(fn + 0.1, cmd)
    assert ctl.episode
    assert max(cmds) >= 1.5 * 1.6 - 1e-9  # the boost: (1 + 0.5) fn at once
    assert ctl.mu_hat == pytest.approx(0.27, rel=1e-6)


def test_unknown_controller_and_bad_mu() -> None:
    sc = sg.load_scenario("grip-release")
    with pytest.raises(EstimationError, match="unknown controller"):
        make_controller("pid", sc.contact, rate=1000.0, mu=MU)
    for bad in (0.0, -1.0):
        with pytest.raises(EstimationError, match="must be a finite number > 0"):
            GripController(sc.contact, rate=1000.0, mu=bad)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["grip-release", "hold-shake-slip", "lift-and-shake", "payload-bump", "wet-surface"])
def test_kf_against_baselines(name: str) -> None:
    rows = {c: control_score(closed_loop_run(name, c, MU), c) for c in ("kf", "increase-only", "cone")}
    kf = rows["kf"]
    assert not kf["lost"] and kf["slip_mm"] < LOST_MM
    assert kf["slip_mm"] <= rows["increase-only"]["slip_mm"] + 1e-9
    if name != "wet-surface":
        assert kf["slip_mm"] < 0.5
        assert kf["efficiency"] <= 1.5
    if name in ("hold-shake-slip", "lift-and-shake", "payload-bump"):
        assert kf["slip_mm"] < rows["cone"]["slip_mm"]


@pytest.mark.slow
def test_wet_surface_oracle_bounds_the_kf_slip() -> None:
    bound = oracle_slip("wet-surface", MU)
    assert 0.0 < bound["slip_mm"] <= bound["kf_slip_mm"]
    assert bound["kf_slip_mm"] < 2.0 * bound["slip_mm"]
