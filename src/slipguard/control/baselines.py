"""Baseline grip controllers (docs/method.md section 4).

They have the API of :class:`~slipguard.control.grip.GripController`.

- :class:`ConstantGrip`: always ``fn_max``; never slips where anything holds,
  and squeezes as hard as it can.
- :class:`IncreaseOnlyGrip`: starts at the grasp's initial force and raises
  the command by ``step`` on each rising edge of the detector's alarm, never
  lowers it (the classic approach the paper criticises).
- :class:`ConeGrip`: the static friction cone ``(1 + delta) |ft| / mu_hat``
  on the same tracked |ft| as the KF law, without the residual, the lead and
  the reaction to slip.

A lost sample (a non-finite force) leaves each baseline's command as it was;
like the KF law, :class:`IncreaseOnlyGrip` gives its detector only the
samples that arrived, with their times.
"""

from __future__ import annotations

import math

from slipguard._api import positional_deprecated
from slipguard.control.grip import GripSettings, check_mu, grip_target, release_limit, track, tracker_gains
from slipguard.errors import EstimationError
from slipguard.scenario.schema import Actuator, Contact

__all__ = ["ConstantGrip", "IncreaseOnlyGrip", "ConeGrip"]


def _check_rate(rate: float) -> float:
    if not (math.isfinite(rate) and rate > 0):
        msg = f"the control rate must be > 0 Hz, got {rate!r}"
        raise EstimationError(msg)
    return float(rate)


class ConstantGrip:
    """Constant grip at the actuator's ``fn_max``.

    Parameters
    ----------
    contact : Contact
        Unused (same signature as the other controllers).
    rate : float
        Control rate, Hz.
    mu : float
        Friction estimate, > 0 (checked, unused).
    method : str
        Unused.
    actuator : Actuator, optional
        Gives ``fn_max`` (default 20 N).
    """

    @positional_deprecated(2, ("rate", "mu", "method", "actuator"))
    def __init__(
        self,
        contact: Contact,
        *,
        rate: float,
        mu: float,
        method: str = "kf",
        actuator: Actuator | None = None,
        **_: object,
    ) -> None:
        self.rate = _check_rate(rate)
        self.mu_hat = check_mu(mu)
        self.actuator = actuator or Actuator()
        self.residual = math.nan
        self.alarm = False

    def update(self, ft: float, fn: float, base: float = 0.0) -> float:
        """The command, N: always ``fn_max``."""
        return float(self.actuator.fn_max)


class IncreaseOnlyGrip:
    """Raise the grip by ``step`` on every alarm of the detector, never lower it.

    Parameters
    ----------
    contact : Contact
        The contact (for the detector).
    rate : float
        Control rate, Hz.
    mu : float
        Friction estimate, > 0 (for the detector).
    method : str
        Detector method.
    actuator : Actuator, optional
        Bounds.
    step : float
        Increase per alarm, N.
    noise : float, optional
        Noise std on ft, N (default: estimated by the detector).
    """

    @positional_deprecated(2, ("rate", "mu", "method", "actuator", "step", "noise"))
    def __init__(
        self,
        contact: Contact,
        *,
        rate: float,
        mu: float,
        method: str = "kf",
        actuator: Actuator | None = None,
        step: float = 0.5,
        noise: float | None = None,
        **_: object,
    ) -> None:
        from slipguard.estimation.detector import SlipDetector

        self.rate = _check_rate(rate)
        self.mu_hat = check_mu(mu)
        if not (math.isfinite(step) and step > 0):
            msg = f"the increase-only step must be > 0 N, got {step!r}"
            raise EstimationError(msg)
        self.actuator, self.step = actuator or Actuator(), float(step)
        self.detector = SlipDetector(contact, rate=self.rate, mu=self.mu_hat, method=method, noise=noise)
        self.residual = math.nan
        self.alarm = False
        self._cmd = math.nan
        self._tick = 0

    def update(self, ft: float, fn: float, base: float = 0.0) -> float:
        """The command, N: the initial grip plus one step per alarm so far."""
        now, self._tick = self._tick / self.rate, self._tick + 1
        if not (math.isfinite(ft) and math.isfinite(fn) and math.isfinite(base)):
            self.residual = math.nan
            return float(self.actuator.fn_max) if math.isnan(self._cmd) else self._cmd
        residual, _, alarm = self.detector.update(ft, fn, base, now)
        onset = bool(alarm) and not self.alarm
        self.residual, self.alarm = float(residual), bool(alarm)
        if math.isnan(self._cmd):
            self._cmd = min(max(fn, self.actuator.fn_min), self.actuator.fn_max)
        if onset:
            self._cmd = min(self._cmd + self.step, self.actuator.fn_max)
        return self._cmd


class ConeGrip:
    """The static friction cone ``(1 + delta) |ft| / mu_hat``: no residual, no lead, no slip reaction.

    Parameters
    ----------
    contact : Contact
        Unused.
    rate : float
        Control rate, Hz.
    mu : float
        Friction estimate, > 0.
    method : str
        Unused.
    actuator : Actuator, optional
        Bounds.
    settings : GripSettings, optional
        ``delta``, ``bandwidth`` and ``release_rate`` as in the KF law.
    """

    @positional_deprecated(2, ("rate", "mu", "method", "actuator", "settings"))
    def __init__(
        self,
        contact: Contact,
        *,
        rate: float,
        mu: float,
        method: str = "kf",
        settings: GripSettings | None = None,
        actuator: Actuator | None = None,
        **_: object,
    ) -> None:
        self.rate = _check_rate(rate)
        self.mu_hat = check_mu(mu)
        self.actuator = actuator or Actuator()
        self.settings = settings or GripSettings()
        self.dt = 1.0 / self.rate
        self.gains = tracker_gains(self.settings.bandwidth, self.dt)
        self.residual = math.nan
        self.alarm = False
        self._level, self._rate, self._cmd = math.nan, 0.0, math.nan

    def update(self, ft: float, fn: float, base: float = 0.0) -> float:
        """The command, N."""
        act, s = self.actuator, self.settings
        if not (math.isfinite(ft) and math.isfinite(fn)):
            return float(act.fn_max) if math.isnan(self._cmd) else self._cmd  # lost: hold
        if math.isnan(self._level):
            self._level = abs(ft)
        else:
            self._level, self._rate = track(self._level, self._rate, abs(ft), self.dt, *self.gains)
        target = grip_target(abs(self._level), self.mu_hat, s.delta, act.fn_min, act.fn_max)
        self._cmd = target if math.isnan(self._cmd) else release_limit(self._cmd, target, s.release_rate, self.dt)
        return self._cmd
