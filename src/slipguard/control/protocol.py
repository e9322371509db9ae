"""What a closed loop needs of a grip controller: the :class:`Controller` protocol.

Any object with an ``update(ft, fn, base)`` method returning a normal force
command is a controller; the loops (``slipguard.sim.closed_loop``, the MuJoCo
engine) step it once per sensor sample and record the attributes
``residual``, ``alarm`` and ``mu_hat`` when it has them.  This module imports
nothing of slipguard, so every layer may name the protocol.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

__all__ = ["Controller"]


@runtime_checkable
class Controller(Protocol):
    """What the closed loop needs of a grip controller.

    ``update`` takes the measured tangential and normal force (N; NaN for a
    lost sample) and the base position (m) and returns the normal force
    command (N).  Attributes ``residual`` (N), ``alarm`` (bool) and ``mu_hat``
    are recorded after each update when the controller has them.
    """

    def update(self, ft: float, fn: float, base: float = 0.0) -> float:
        """The normal force command, N, for one sensor sample.

        Parameters
        ----------
        ft, fn : float
            Measured tangential and normal force, N (NaN for a lost sample).
        base : float
            Base position, m.
        """
        ...  # pragma: no cover
