"""The grip actuator's law: a first-order lag with a rate limit, between bounds (docs/model.md, "Actuator").

:func:`actuator_force` is the numpy-side twin of the compiled one the
integrator evaluates inside a step (``slipguard.sim.integrator``, input code
``CODE_ACTUATOR`` of ``slipguard._slots``); a test holds the two equal.
:func:`clip_command` is what the actuator makes of a controller's command.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from slipguard.errors import SlipguardError

if TYPE_CHECKING:  # pragma: no cover
    from slipguard.scenario.schema import Actuator

__all__ = ["actuator_force", "clip_command"]


def actuator_force(fn0: float, command: float, dt: float, actuator: Actuator) -> float:
    """The normal force ``dt`` seconds after the command changed, N.

    Parameters
    ----------
    fn0 : float
        Normal force when the command was given, N.
    command : float
        The held command, N (already clipped to the actuator's bounds).
    dt : float
        Time since the command was given, s.
    actuator : Actuator
        Lag, rate limit and bounds.
    """
    e0 = command - fn0
    sg = 1.0 if e0 > 0 else -1.0
    rate, tau = actuator.rate_limit, actuator.tau
    if tau <= 0:
        return command if rate * dt >= abs(e0) else fn0 + sg * rate * dt
    t_sat = (abs(e0) - rate * tau) / rate if math.isfinite(rate) else -1.0
    if dt < t_sat:
        return fn0 + sg * rate * dt
    e = e0 if t_sat <= 0 else sg * rate * tau
    return command - e * math.exp(-(dt - max(t_sat, 0.0)) / tau)


def clip_command(value: float, i: int, actuator: Actuator) -> float:
    """A controller's command as the actuator takes it: refused unless finite, then kept in its bounds, N.

    Parameters
    ----------
    value : float
        The command, N.
    i : int
        The sample it was given at (for the message).
    actuator : Actuator
        Its bounds ``fn_min`` and ``fn_max``.
    """
    if not math.isfinite(value):
        msg = f"the controller returned a normal force command of {value!r} at sample {i}; expected a finite number"
        raise SlipguardError(msg)
    return min(max(value, actuator.fn_min), actuator.fn_max)
