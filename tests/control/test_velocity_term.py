"""The grip law's term on the sliding observer's velocity (GripSettings.velocity_term, controller kf-velocity)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import slipguard as sg
from slipguard.control import CONTROLLERS, GripController, GripSettings, resolve_controller
from slipguard.control.grip import VelocityGripController, velocity_grip
from slipguard.sim.closed_loop import SensorFaults, simulate_closed_loop

MU = 0.6


class _Recording:
    """A controller that records what it commands, the velocity term's grip and the observer's estimate."""

    def __init__(self, inner: GripController) -> None:
        self.inner, self.commands, self.boosts, self.velocities = inner, [], [], []

    def update(self, ft: float, fn: float, base: float = 0.0) -> float:
        out = self.inner.update(ft, fn, base)
        self.commands.append(out)
        self.boosts.append(self.inner.velocity_boost)
        self.velocities.append(self.inner.slip_velocity)
        return out


def _run(name: str, settings: GripSettings | None = None, faults: SensorFaults | None = None) -> tuple:
    sc = sg.load_scenario(name)
    ctl = GripController(sc.contact, rate=sc.sensor.rate, mu=MU, actuator=sc.actuator, settings=settings)
    rec = _Recording(ctl)
    run = simulate_closed_loop(sc, rec, faults=faults)
    return sc, rec, run


def test_the_extra_grip_is_the_closed_form() -> None:
    # M |v| / T of force margin, (1 + delta) / mu of grip per newton of it
    v, m, t, mu, delta = 0.04, 0.1, 0.021, 0.27, 0.2
    assert velocity_grip(v, m, t, mu, delta, cap=10.0) == pytest.approx(1.2 * 0.1 * 0.04 / 0.021 / 0.27, rel=1e-15)
    assert velocity_grip(-v, m, t, mu, delta, 10.0) == velocity_grip(v, m, t, mu, delta, 10.0)  # either direction
    assert velocity_grip(2 * v, m, t, mu, delta, 10.0) == pytest.approx(2 * velocity_grip(v, m, t, mu, delta, 10.0))
    # the force margin never exceeds the cap (the load held before the slip)
    assert velocity_grip(50.0, m, t, mu, delta, cap=0.8) == pytest.approx(1.2 * 0.8 / 0.27)
    # nothing to act on: exactly 0.0
    for args in (
        (0.0, m, t, mu, delta, 1.0),
        (math.nan, m, t, mu, delta, 1.0),
        (v, math.inf, t, mu, delta, 1.0),  # a fixed object
        (v, 0.0, t, mu, delta, 1.0),
        (v, m, 0.0, mu, delta, 1.0),
        (v, m, math.inf, mu, delta, 1.0),
        (v, m, t, math.nan, delta, 1.0),
        (v, m, t, mu, delta, 0.0),
    ):
        assert velocity_grip(*args) == 0.0


def test_off_by_default_and_the_named_controller_has_it_on() -> None:
    sc = sg.load_scenario("wet-surface")
    assert GripSettings().velocity_term is False
    plain = GripController(sc.contact, rate=sc.sensor.rate, mu=MU, actuator=sc.actuator)
    assert plain.detector._observer is None  # no observer, no cost
    ctl = resolve_controller(
        "kf-velocity", dataclasses.replace(sc, sensor=dataclasses.replace(sc.sensor, delay=2)), mu=MU
    )
    assert isinstance(ctl, VelocityGripController) and isinstance(ctl, CONTROLLERS["kf-velocity"])
    assert ctl.settings.velocity_term and ctl.delay == 2  # told the sensor's delay as the kf law is
    assert ctl.detector._observer is not None
    # the settings given are kept, with the term on
    ctl = VelocityGripController(sc.contact, rate=1000.0, mu=MU, settings=GripSettings(delta=0.3, stop_time=0.05))
    assert (ctl.settings.delta, ctl.settings.stop_time, ctl.settings.velocity_term) == (0.3, 0.05, True)


def test_the_term_lowers_the_slip_of_a_slip_that_started() -> None:
    # wet-surface: the friction falls by 55 % under a held load; the observer follows the slide from the alarm
    _, plain, run0 = _run("wet-surface")
    _, term, run1 = _run("wet-surface", GripSettings(velocity_term=True))
    assert not any(plain.boosts)
    assert max(term.boosts) > 0.5  # it acted, by a fraction of a newton or more
    slip0, slip1 = run0.data["gross_slip"][-1], run1.data["gross_slip"][-1]
    creep0, creep1 = run0.data["slip_disp"][-1], run1.data["slip_disp"][-1]
    assert slip1 < slip0 and creep1 < creep0
    assert slip0 - slip1 > 0.02e-3  # by more than 20 um (measured: 0.278 -> 0.245 mm)


def test_a_zero_term_is_todays_law_bit_for_bit() -> None:
    # stop_time = inf makes the term exactly 0 while everything else of the option runs (the observer, its gating):
    # the commands are today's to the last bit, on the run where the term acts otherwise
    _, plain, run0 = _run("wet-surface")
    _, zero, run1 = _run("wet-surface", GripSettings(velocity_term=True, stop_time=math.inf))
    assert zero.velocities and max(abs(v) for v in zero.velocities) > 0.01  # the observer did see the slide
    assert plain.commands == zero.commands
    np.testing.assert_array_equal(run0.data["fn_true"], run1.data["fn_true"])
    # and where the observer never announces this slip's sliding in an episode, the term is 0 there too
    _, plain, _ = _run("payload-bump")
    _, term, _ = _run("payload-bump", GripSettings(velocity_term=True))
    assert not any(term.boosts) and plain.commands == term.commands


def test_the_actuator_bounds_hold_even_for_a_slide_stopped_at_once() -> None:
    # a stop time of a microsecond asks for the cap's grip at every sliding sample: the command stays within bounds
    sc, rec, _ = _run("wet-surface", GripSettings(velocity_term=True, stop_time=1e-6))
    cmds = np.asarray(rec.commands)
    assert np.all(np.isfinite(cmds))
    assert cmds.max() <= sc.actuator.fn_max and cmds.min() >= sc.actuator.fn_min
    assert max(rec.boosts) > 0
    # the cap: at most (1 + delta) times the held load over the friction floor's coefficient
    s = GripSettings()
    assert max(rec.boosts) <= (1 + s.delta) * 0.8 * 2 / s.mu_floor


def test_lost_samples_leave_the_term_finite_and_bounded() -> None:
    # NaN samples are not given to the detector nor its observer; the term acts on the usable ones, finite and within
    # the actuator's bounds (whether the object is held under lost samples depends on mu_hat's relearning, which lost
    # samples may void: docs/control.md)
    faults = SensorFaults(dropout=0.05, seed=0)
    sc, rec, run = _run("wet-surface", GripSettings(velocity_term=True), faults=faults)
    assert run.stats["lost"] > 100
    cmds = np.asarray(rec.commands)
    assert np.all(np.isfinite(cmds)) and cmds.max() <= sc.actuator.fn_max and cmds.min() >= sc.actuator.fn_min
    assert np.all(np.isfinite(rec.boosts)) and max(rec.boosts) > 0
    ctl = rec.inner
    lost, boost = ctl.faults["lost"], ctl.velocity_boost
    out = ctl.update(math.nan, math.nan, 0.0)
    assert math.isfinite(out) and ctl.faults["lost"] == lost + 1
    assert ctl.velocity_boost == boost  # a lost sample changes nothing of the term


def test_the_bench_times_both_controllers() -> None:
    from slipguard.bench.control import run

    (row,) = run(quick=True)
    assert row.value > 0 and row.floor is not None and row.floor > 0
    assert row.vs_floor == pytest.approx(row.value / row.floor)


def test_a_slide_that_contradicts_mu_hat_lowers_it_to_a_safe_bound() -> None:
    # wet-surface with 5 % of samples lost (seed 3): no |ft|/fn window reads the new surface in the episode. The grip
    # held the load by mu_hat at the onset and yet the slide outlasted the boost: at the episode's close mu_hat drops to
    # F_hold / fn_stop, a lower bound of the true coefficient (0.6 * 0.45), so the release does not let the object go
    sc, rec, run = _run("wet-surface", GripSettings(velocity_term=True), faults=SensorFaults(dropout=0.05, seed=3))
    mu_true = sc.contact.mu_d * float(sc.mu_scale(np.asarray([3.0]))[0])
    ctl = rec.inner
    assert ctl.mu_hat < 0.6 and ctl.mu_hat <= mu_true
    assert run.data["gross_slip"][-1] < 1e-3  # held (lost without the bound: 3.2 m)
    # where the slip is what mu_hat expects of the grip, or the slide ended within the boost, mu_hat stays
    for name in ("hold-shake-slip", "lift-and-shake"):
        _, rec, run = _run(name, GripSettings(velocity_term=True))
        assert max(rec.boosts) > 0  # the term acted there
        assert rec.inner.mu_hat == MU
