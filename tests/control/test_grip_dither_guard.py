"""With a dither, a KF false alarm on a contact the settled lock-in reads stuck teaches no mu_hat (dither.md 5)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from scipy.special import erf

import slipguard as sg

RATE = 1000.0


class _ForcedAlarm:
    """The controller's detector, with its alarm forced up over samples ``[start, stop)`` (a false alarm)."""

    def __init__(self, inner: Any, start: int, stop: int) -> None:
        self.inner, self.start, self.stop, self.i = inner, start, stop, 0

    def update(self, ft: float, fn: float, base: float = 0.0, t: float | None = None) -> tuple[float, float, bool]:
        r, s, alarm = self.inner.update(ft, fn, base, t)
        i, self.i = self.i, self.i + 1
        return r, s, bool(alarm) or self.start <= i < self.stop

    def __getattr__(self, name: str) -> Any:
        return getattr(self.inner, name)


def _feed(force: bool, tellable_drop: bool = True) -> tuple[sg.GripController, int]:
    """A stuck contact: the grip's dither in fn; a load that falls 35 % (smoothly, or in 50 ms) and then, for 10
    samples, happens to move with fn (|ft|/fn steady, fn swinging 3 %): the window's sliding test passes."""
    contact = sg.load_scenario("ramp-to-slip").contact
    ctl = sg.GripController(contact, rate=RATE, mu=None, dither=True, noise=0.004)
    assert ctl.dither is not None
    f = ctl.dither.frequency
    rng = np.random.default_rng(2)
    n = 1400
    t = np.arange(n) / RATE
    sine = np.sin(2 * np.pi * f * t)
    fn = 2.0 + 0.06 * sine + 0.004 * rng.standard_normal(n)
    if tellable_drop:  # an erf step of 20 ms: nothing of it reaches the lock-in's side frequencies
        load = 1.0 - 0.35 * 0.5 * (1 + erf((t - 1.12) / (0.02 * np.sqrt(2))))
    else:  # a half-cosine of 50 ms: broadband force beside the dither, the lock-in cannot tell
        load = np.where(t < 1.12, 1.0, np.where(t < 1.17, 1.0 - 0.175 * (1 - np.cos(np.pi * (t - 1.12) / 0.05)), 0.65))
    ft = load + 0.004 * rng.standard_normal(n)
    k0 = 1190 + int(np.argmax([abs(sine[k] - sine[k - 4]) for k in range(1190, 1215)]))  # fn's steepest 5 samples
    window = slice(k0 - 4, k0 + 6)
    ft[window] = 0.65 / np.mean(fn[window]) * fn[window]
    if force:
        ctl.detector = _ForcedAlarm(ctl.detector, k0, k0 + 6)
    for i in range(n):
        ctl.update(float(ft[i]), float(fn[i]), 0.0)
        if i == k0:
            lk = ctl.lockin
            assert lk is not None and math.isfinite(lk.b) and not lk.sliding  # settled, and says stuck
            assert lk.tellable == tellable_drop
            assert ctl.alarm == force and ctl.episode == force
    return ctl, k0


def test_a_false_alarm_the_tellable_lockin_contradicts_teaches_nothing() -> None:
    # before the guard this taught mu_hat = 0.3211 (|ft|/fn of the 5 samples), on a contact that never slid
    ctl, _ = _feed(force=True)
    assert math.isnan(ctl.mu_hat)


def test_the_alarm_still_vouches_while_the_lockin_cannot_tell() -> None:
    # the lock-in lags a break-away (its window still full of stuck samples, the onset's broadband force beside
    # the dither): there the alarm's word is all there is, as for wet-surface's first reading
    ctl, _ = _feed(force=True, tellable_drop=False)
    assert 0.3 < ctl.mu_hat < 0.35  # (0.3211: the window's |ft|/fn)


def test_without_an_alarm_nothing_is_read() -> None:
    ctl, _ = _feed(force=False)
    assert math.isnan(ctl.mu_hat)
