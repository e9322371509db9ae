"""What each figure reads of the object it draws, as protocols.

The figures are drawn from what the library's results hold (a
:class:`~slipguard.sim.run.Run`, a
:class:`~slipguard.estimation.detector.DetectionResult`, a
:class:`~slipguard.estimation.exploration.FrictionEstimate`); each result's
``plot()`` calls into :mod:`slipguard.plot`.  The plotting layer names the
attributes it reads here instead of importing the results, so that it sits
below them and no import runs both ways.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, Protocol

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np
    from numpy.typing import NDArray

    from slipguard.scenario.schema import Scenario
    from slipguard.sim.truth import SlipEvent

__all__ = ["BreakAwayLike", "DetectionLike", "ExplorationLike", "FitLike", "RunLike"]


class RunLike(Protocol):
    """A run's table: its scenario, its columns of format v1, its ground-truth slip events."""

    scenario: Scenario
    data: Mapping[str, NDArray[Any]]

    def events(self) -> list[SlipEvent]:
        """The ground-truth slip events."""
        ...  # pragma: no cover


class DetectionLike(Protocol):
    """A detector's output over a log: the forces it read, residual, statistic, threshold and alarm."""

    t: NDArray[np.float64]
    ft: NDArray[np.float64]
    fn: NDArray[np.float64]
    residual: NDArray[np.float64]
    statistic: NDArray[np.float64]
    alarm: NDArray[np.bool_]
    threshold: float
    method: str
    noise: float
    mu: float | None
    near: float | None
    release: float | None


class BreakAwayLike(Protocol):
    """One exploration run's break-away and sliding plateau (forces N, times s)."""

    t: float
    ft: float
    fn: float
    t_alarm: float
    ratio_alarm: float
    ft_d: float
    fn_d: float
    t_end: float

    @property
    def ratio(self) -> float:
        """|ft| / fn at the break-away."""
        ...  # pragma: no cover

    @property
    def ratio_d(self) -> float:
        """|ft| / fn on the sliding plateau."""
        ...  # pragma: no cover


class ExplorationLike(Protocol):
    """A friction estimate by exploration: the coefficients, each run's break-away and its trace."""

    mu: float
    mu_std: float
    mu_d: float
    mu_d_std: float
    points: Sequence[BreakAwayLike]
    traces: Sequence[Mapping[str, Any]]


class FitLike(Protocol):
    """A fit of the model to a log: the measured and simulated ft, the fn input, the RMS residual (N, s)."""

    source: str
    free: Sequence[str]
    t: NDArray[np.float64]
    fn: NDArray[np.float64]
    measured: NDArray[np.float64]
    simulated: NDArray[np.float64]
    rms: float
