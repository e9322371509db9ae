"""The exceptions slipguard raises.

Every error a user can cause (a malformed scenario, a bad log, an impossible
request) is a :class:`SlipguardError`; the command line turns it into one
message on standard error and exit status 2.
"""

from __future__ import annotations

__all__ = ["SlipguardError", "ScenarioError", "LogError", "EstimationError"]


class SlipguardError(Exception):
    """Base class of every error slipguard raises on bad input."""


class ScenarioError(SlipguardError, ValueError):
    """A scenario file or object breaks a rule of the format."""


class LogError(SlipguardError, ValueError):
    """A recorded log cannot be read or holds values it must not."""


class EstimationError(SlipguardError, ValueError):
    """An estimator was given data it cannot estimate from."""
