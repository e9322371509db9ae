"""The grip controller under sensor faults: lost samples, gaps, spikes, delay (docs/control.md, "Sensor faults")."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest

import slipguard as sg
from slipguard.cli.main import main
from slipguard.control import GripController, IncreaseOnlyGrip
from slipguard.control.grip import (
    blind_command,
    fn_plausible,
    ft_plausible,
    grip_target,
    isolated_jump,
    resume_tracker,
    sliding_ratio,
    track,
    tracker_gains,
)
from slipguard.errors import SlipguardError
from slipguard.evaluation.control_scores import closed_loop_run, control_score
from slipguard.sim.closed_loop import SensorFaults, fault_masks

#: mu_hat of the public exploration (tests/estimation/test_exploration.py checks it)
MU = 0.601

# --------------------------------------------------------------------------- pure pieces


def test_blind_command_holds_for_the_bridge_then_goes_to_the_safe_grip() -> None:
    # within the bridge (21 ms) the last command stays, whatever the safe grip
    assert blind_command(3.0, 1.0, 0.021, 0.021, 60.0, 1e-3) == 3.0
    assert blind_command(3.0, 9.0, 0.001, 0.021, 60.0, 1e-3) == 3.0
    # beyond it: down at the release rate (60 N/s * 1 ms), up to the safe grip at once, never past it
    assert blind_command(3.0, 1.0, 0.022, 0.021, 60.0, 1e-3) == pytest.approx(2.94, rel=1e-12)
    assert blind_command(3.0, 2.99, 0.022, 0.021, 60.0, 1e-3) == pytest.approx(2.99, rel=1e-12)
    assert blind_command(3.0, 4.0, 0.5, 0.021, 60.0, 1e-3) == 4.0


def test_resume_tracker_predicts_across_a_short_gap_and_restarts_after_a_long_one() -> None:
    # a ramp of 10 N/s tracked exactly: 5 ms later it is at 1.05 N; a correct prediction leaves no error
    level, rate = resume_tracker(1.0, 10.0, 1.05, 0.005, 30.0, 0.021)
    assert level == pytest.approx(1.05, rel=1e-12) and rate == pytest.approx(10.0, rel=1e-12)
    # otherwise it is one alpha-beta step with the gains of the 5 ms interval
    a, b = tracker_gains(30.0, 0.005)
    assert resume_tracker(1.0, 10.0, 1.2, 0.005, 30.0, 0.021) == track(1.0, 10.0, 1.2, 0.005, a, b)
    assert a == pytest.approx(1.0 - math.exp(-4.0 * math.pi * 30.0 * 0.005), rel=1e-12)
    # beyond the bridge the rate is not extrapolated: restart at the sample
    assert resume_tracker(1.0, 10.0, -0.7, 0.05, 30.0, 0.021) == (0.7, 0.0)


def test_plausibility_bounds() -> None:
    # the actuator's force lies between its last value (2 N) and the commands since (3 N), +-(25 % of 3 + 0.5) N
    assert fn_plausible(2.5, 2.0, 3.0, 0.25, 0.5) and fn_plausible(0.76, 2.0, 3.0, 0.25, 0.5)
    assert not fn_plausible(4.26, 2.0, 3.0, 0.25, 0.5) and not fn_plausible(0.74, 2.0, 3.0, 0.25, 0.5)
    # a contact gripped at 2 N with mu 0.6 transmits at most 3 * 0.6 * 2 + 0.5 = 4.1 N
    assert ft_plausible(-4.09, 2.0, 0.6, 3.0, 0.5) and not ft_plausible(4.11, 2.0, 0.6, 3.0, 0.5)


def test_isolated_jump_tells_a_spike_from_a_step_and_a_ramp() -> None:
    # trend 1.0 N rising 10 N/s: predictions 1.01 N and 1.02 N one and two samples on
    assert isolated_jump(1.0, 10.0, 2.01, 1.02, 1e-3, 0.25)  # +1 N for one sample, then back
    assert isolated_jump(1.0, 10.0, 0.5, 1.1, 1e-3, 0.25)  # -0.51 N, back within 0.125 N
    assert not isolated_jump(1.0, 10.0, 2.01, 2.02, 1e-3, 0.25)  # a step: it stays
    assert not isolated_jump(1.0, 10.0, 1.2, 1.02, 1e-3, 0.25)  # 0.19 N off: not a jump
    assert not isolated_jump(1.0, 10.0, 2.01, 1.2, 1e-3, 0.25)  # not back on the trend
    assert not isolated_jump(math.nan, 10.0, 2.01, 1.02, 1e-3, 0.25)


def test_sliding_ratio_is_not_fooled_by_a_stuck_contact_under_a_slowly_falling_grip() -> None:
    # stuck: |ft| is the load (0.70 N) while fn falls by 3 %; the ratio then spreads by 3 %, inside +-3 %
    fn = [1.76, 1.75, 1.74, 1.73, 1.71]
    stuck = [0.70, 0.701, 0.699, 0.70, 0.70]
    assert math.isnan(sliding_ratio(stuck, fn, 0.03, 0.02))
    sliding = [0.4 * f for f in fn]
    assert sliding_ratio(sliding, fn, 0.03, 0.02) == pytest.approx(0.4, rel=1e-12)


def test_fault_masks_are_seeded_and_shaped() -> None:
    f = SensorFaults(dropout=0.05, gap_rate=2.0, gap_length=0.01, spike_rate=0.01, spike_size=7.0, seed=3)
    lost, st, sn = fault_masks(f, 20000, 1000.0)
    lost2, st2, _ = fault_masks(f, 20000, 1000.0)
    assert np.array_equal(lost, lost2) and np.array_equal(st, st2)
    # 5 % single losses plus ~40 gaps of 10 samples: about 5 % + 2 % of the samples
    assert 0.06 < lost.mean() < 0.08
    assert set(np.unique(np.abs(st))) == {0.0, 7.0} and not np.any(st[lost])
    assert np.count_nonzero(sn) == np.count_nonzero(st)
    assert not fault_masks(SensorFaults(), 100, 1000.0)[0].any()
    with pytest.raises(SlipguardError, match="dropout must be a probability"):
        SensorFaults(dropout=1.5)


# --------------------------------------------------------------------------- the controller fed by hand


def _steady(ctl: GripController, n: int, ft: float = 0.8, fn: float = 1.6) -> float:
    rng = np.random.default_rng(0)
    cmd = math.nan
    for _ in range(n):
        cmd = ctl.update(ft + 0.004 * rng.standard_normal(), fn + 0.004 * rng.standard_normal())
    return cmd


def test_a_gap_holds_the_command_then_the_safe_grip_never_fn_max() -> None:
    sc = sg.load_scenario("lift-and-shake")
    ctl = GripController(sc.contact, rate=1000.0, mu=MU, actuator=sc.actuator, noise=0.004)
    before = _steady(ctl, 600)
    bridge = int(round(ctl.bridge * 1000.0))
    cmds = [ctl.update(math.nan, math.nan) for _ in range(400)]
    assert cmds[:bridge] == [before] * bridge  # held exactly for the bridge
    safe = grip_target(ctl._recent, MU, 0.2, sc.actuator.fn_min, sc.actuator.fn_max)
    assert cmds[-1] == pytest.approx(safe, rel=1e-12) and max(cmds) <= max(before, safe) < sc.actuator.fn_max
    assert ctl.faults["lost"] == 400 and ctl.faults["gaps"] == 1
    after = _steady(ctl, 200)  # data resume: the detector restarts from them, no slip is announced
    assert ctl.faults["restarts"] == 1 and not ctl.episode
    assert after == pytest.approx(before, rel=0.05)


def test_a_spike_is_taken_as_lost_and_a_lasting_step_as_data() -> None:
    sc = sg.load_scenario("lift-and-shake")
    ctl = GripController(sc.contact, rate=1000.0, mu=MU, actuator=sc.actuator, noise=0.004)
    before = _steady(ctl, 600)
    assert ctl.update(1000.0, 1.6) == before and ctl.update(0.8, -500.0) == before
    assert ctl.faults["outliers"] == 2 and not ctl.alarm
    assert _steady(ctl, 50) == pytest.approx(before, rel=0.02)
    # four implausible samples in a row: the fourth is data (spike_max = 3)
    for _ in range(3):
        assert ctl.update(6.0, 1.6) == pytest.approx(before, rel=0.02)
    assert ctl.update(6.0, 1.6) > before


def test_a_late_sample_changes_nothing() -> None:
    sc = sg.load_scenario("lift-and-shake")
    ctl = GripController(sc.contact, rate=1000.0, mu=MU, actuator=sc.actuator, noise=0.004)
    rng = np.random.default_rng(1)
    cmd = math.nan
    for i in range(400):
        cmd = ctl.update(0.8 + 0.004 * rng.standard_normal(), 1.6, t=i / 1000.0)
    # a sample stamped before the latest one (overtaken by it), or with no time: ignored, counted
    assert ctl.update(5.0, 1.6, t=0.398) == cmd and ctl.update(5.0, 1.6, t=math.nan) == cmd
    assert ctl.faults["late"] == 2 and ctl.faults["outliers"] == 0
    # the next one, 2 ms on (one step missed), is data again
    assert ctl.update(0.8, 1.6, t=0.401) == pytest.approx(cmd, rel=0.02) and not ctl.alarm


def test_a_plausible_spike_that_opens_an_episode_is_undone_at_the_next_sample() -> None:
    sc = sg.load_scenario("lift-and-shake")
    ctl = GripController(sc.contact, rate=1000.0, mu=MU, actuator=sc.actuator, noise=0.004)
    before = _steady(ctl, 600)
    ctl.update(1.8, 1.6)  # +1 N: within what 1.6 N of grip can transmit, so not refused outright
    assert ctl.episode and ctl.faults["outliers"] == 0  # the detector took it for a slip
    after = ctl.update(0.8, 1.6)
    assert not ctl.episode and ctl.faults["outliers"] == 1 and ctl.mu_hat == MU
    # the command near the one before the spike (plus the detector's residual after it), where an
    # episode would hold at least (1 + boost) fn = 2.4 N for 50 ms
    assert after == pytest.approx(before, rel=0.05)
    assert max(ctl.update(0.8, 1.6) for _ in range(50)) < 1.1 * before


def test_update_rejects_non_numbers_and_keeps_its_state() -> None:
    sc = sg.load_scenario("lift-and-shake")
    ctl = GripController(sc.contact, rate=1000.0, mu=MU, actuator=sc.actuator, noise=0.004)
    before = _steady(ctl, 300)
    for bad in (None, "1.0"):
        with pytest.raises(TypeError, match="ft must be a number"):
            ctl.update(bad, 1.6)  # type: ignore[arg-type]
    assert ctl.update(0.8, 1.6) == pytest.approx(before, rel=0.02) and ctl.faults["lost"] == 0


# --------------------------------------------------------------------------- closed loop with injected faults


@pytest.fixture(scope="module")
def clean() -> dict[str, float]:
    return control_score(closed_loop_run("lift-and-shake", "kf", MU), "kf")


@pytest.mark.parametrize("dropout", [0.01, 0.05])
def test_lost_samples_do_not_make_the_controller_crush(clean: dict[str, float], dropout: float) -> None:
    """Before the fix 1 % loss took the mean grip from 1.48x to 5.4x the least grip and to fn_max."""
    run = closed_loop_run("lift-and-shake", "kf", MU, faults=SensorFaults(dropout=dropout, seed=1))
    score = control_score(run, "kf")
    assert run.stats["lost"] > 0.5 * dropout * len(run.t)
    assert not score["lost"] and score["slip_mm"] < 0.5
    assert score["fn_mean"] == pytest.approx(clean["fn_mean"], rel=0.1)
    assert score["fn_peak"] <= clean["fn_peak"] + 0.5 < run.scenario.actuator.fn_max
    assert np.all(run.mu_hat == MU)  # no false reading of the surface


def test_lost_samples_on_the_shaken_object_that_slips_at_the_peaks() -> None:
    clean = control_score(closed_loop_run("hold-shake-slip", "kf", MU), "kf")
    run = closed_loop_run("hold-shake-slip", "kf", MU, faults=SensorFaults(dropout=0.05, seed=3))
    score = control_score(run, "kf")
    assert not score["lost"] and score["slip_mm"] < 0.5
    assert score["fn_mean"] == pytest.approx(clean["fn_mean"], rel=0.1)
    assert score["fn_peak"] < clean["fn_peak"] + 0.5


def test_gaps_spikes_and_delay_keep_the_grip_bounded(clean: dict[str, float]) -> None:
    faults = SensorFaults(dropout=0.01, gap_rate=2.0, gap_length=0.05, spike_rate=0.002, seed=2)
    run = closed_loop_run("lift-and-shake", "kf", MU, faults=faults, delay=2)
    score = control_score(run, "kf")
    assert run.stats["spikes"] > 0 and run.scenario.sensor.delay == 2
    assert not score["lost"] and score["slip_mm"] < 0.5
    assert score["fn_mean"] < 1.25 * clean["fn_mean"] and score["fn_peak"] < run.scenario.actuator.fn_max


def test_increase_only_ignores_lost_samples() -> None:
    sc = sg.load_scenario("payload-bump")
    ctl = IncreaseOnlyGrip(sc.contact, rate=sc.sensor.rate, mu=MU, actuator=sc.actuator)
    assert ctl.update(math.nan, math.nan) == sc.actuator.fn_max  # nothing known yet
    first = ctl.update(0.5, 2.0)
    assert ctl.update(math.nan, math.nan) == first == 2.0


def test_evaluate_control_with_faults(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "c.json"
    assert (
        main(
            [
                "evaluate",
                "--control",
                "grip-release",
                "--controllers",
                "kf",
                "--mu",
                str(MU),
                "--dropout",
                "0.05",
                "--spikes",
                "0.001",
                "--delay",
                "1",
                "--seed",
                "4",
                "--json",
                str(out),
            ]
        )
        == 0
    )
    text = capsys.readouterr().out
    assert "sensor faults (seed 4): dropout 5 %" in text
    (row,) = json.loads(out.read_text())
    assert row["delay"] == 1 and row["lost_samples"] > 0 and row["faults"]["dropout"] == 0.05 and not row["lost"]
    assert main(["evaluate", "--control", "grip-release", "--mu", "0.6", "--dropout", "1.5"]) == 2
    assert "dropout must be a probability in [0, 1)" in capsys.readouterr().err
    assert main(["evaluate", "--control", "grip-release", "--mu", "0.6", "--delay", "-1"]) == 2
    assert "delay must be a whole number" in capsys.readouterr().err
