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

    @property
    def scenario(self) -> Scenario:
        """The simulated scenario."""

    @property
    def data(self) -> Mapping[str, NDArray[Any]]:
        """The columns of format v1, by name (SI units)."""

    def events(self) -> list[SlipEvent]:
        """The ground-truth slip events."""
        ...  # pragma: no cover


class DetectionLike(Protocol):
    """A detector's output over a log: the forces it read, residual, statistic, threshold and alarm."""

    @property
    def t(self) -> NDArray[np.float64]:
        """Sample times, s."""

    @property
    def ft(self) -> NDArray[np.float64]:
        """Tangential force read, N."""

    @property
    def fn(self) -> NDArray[np.float64]:
        """Normal force read, N."""

    @property
    def residual(self) -> NDArray[np.float64]:
        """Residual per sample, N."""

    @property
    def statistic(self) -> NDArray[np.float64]:
        """Detection statistic per sample (dimensionless)."""

    @property
    def alarm(self) -> NDArray[np.bool_]:
        """Alarm per sample."""

    @property
    def threshold(self) -> float:
        """The statistic's alarm level."""

    @property
    def method(self) -> str:
        """The method that produced it."""

    @property
    def noise(self) -> float:
        """The noise standard deviation used, N."""

    @property
    def mu(self) -> float | None:
        """The friction estimate mu_hat the detector was given (None: none)."""

    @property
    def near(self) -> float | None:
        """Utilisation |ft| / (mu fn) from which the slow filter may raise the alarm."""

    @property
    def release(self) -> float | None:
        """Utilisation below which a latched alarm may release."""

    @property
    def sliding(self) -> NDArray[np.bool_]:
        """Estimated sliding state per sample (empty: not estimated)."""

    @property
    def slip_velocity(self) -> NDArray[np.float64]:
        """Estimated relative sliding velocity per sample, m/s."""

    @property
    def slip_displacement(self) -> NDArray[np.float64]:
        """Estimated slip displacement since the first sample, m."""


class BreakAwayLike(Protocol):
    """One exploration run's break-away and sliding plateau (forces N, times s)."""

    @property
    def t(self) -> float:
        """Time of the break-away, s."""

    @property
    def ft(self) -> float:
        """|ft| there, N."""

    @property
    def fn(self) -> float:
        """fn there, N."""

    @property
    def t_alarm(self) -> float:
        """When the slip was announced, s."""

    @property
    def ratio_alarm(self) -> float:
        """|ft| / fn at the announcement."""

    @property
    def ft_d(self) -> float:
        """|ft| on the sliding plateau, N."""

    @property
    def fn_d(self) -> float:
        """fn on the sliding plateau, N."""

    @property
    def t_end(self) -> float:
        """End of the slip event, s."""

    @property
    def peak_resolved(self) -> bool:
        """Whether a static peak stands above the plateau beyond the noise (else ``t`` is the onset of sliding)."""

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

    @property
    def mu(self) -> float:
        """Break-away friction coefficient."""

    @property
    def mu_std(self) -> float:
        """Its standard error."""

    @property
    def mu_d(self) -> float:
        """Kinetic (sliding plateau) coefficient."""

    @property
    def mu_d_std(self) -> float:
        """Its standard error."""

    @property
    def points(self) -> Sequence[BreakAwayLike]:
        """One break-away per run."""

    @property
    def traces(self) -> Sequence[Mapping[str, Any]]:
        """Per run, ``t, ft, fn`` and the smoothed ratio."""


class FitLike(Protocol):
    """A fit of the model to a log: the measured and simulated ft, the fn input, the RMS residual (N, s)."""

    @property
    def source(self) -> str:
        """The log's source, for labels."""

    @property
    def free(self) -> Sequence[str]:
        """The free parameters, in order."""

    @property
    def t(self) -> NDArray[np.float64]:
        """Log times, s."""

    @property
    def fn(self) -> NDArray[np.float64]:
        """The normal force that drove the model, N."""

    @property
    def measured(self) -> NDArray[np.float64]:
        """Measured ft, N."""

    @property
    def simulated(self) -> NDArray[np.float64]:
        """Simulated ft at the solution, N."""

    @property
    def rms(self) -> float:
        """Root mean square of the residual, N."""
