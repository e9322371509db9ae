"""Detection scores of docs/format.md ("Slip events and scores").

An event is *detected* when an alarm sample falls in ``[onset - 0.05 s, end]``;
its *delay* is the first such alarm's time minus the onset (negative: the slip
was announced before it became gross).  A *false alarm* is an alarm's rising
edge outside every ``[onset - 0.05 s, end + 0.1 s]``, reported per minute.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from slipguard.errors import EstimationError
from slipguard.sim.truth import SlipEvent

__all__ = ["DetectionScore", "score_detection", "rising_edges", "EARLY", "LATE"]

#: how long before an event's onset an alarm still counts as its detection, s
EARLY = 0.05
#: how long after an event's end an alarm's rising edge is not a false alarm, s
LATE = 0.1


@dataclass(frozen=True)
class DetectionScore:
    """How a detector did on one run.

    Parameters
    ----------
    events : int
        Ground-truth slip events.
    detected : int
        Events detected.
    delays : list of float
        Delay of each detected event, s (negative: announced early).
    false_alarms : int
        Rising edges of the alarm outside every event's window.
    minutes : float
        Length of the run, min.
    """

    events: int
    detected: int
    delays: list[float] = field(default_factory=list)
    false_alarms: int = 0
    minutes: float = 0.0

    @property
    def false_alarm_rate(self) -> float:
        """False alarms per minute (0 for an empty run)."""
        return self.false_alarms / self.minutes if self.minutes > 0 else 0.0

    def as_dict(self) -> dict[str, object]:
        """The fields, delays in seconds, as plain Python values."""
        return {"events": self.events, "detected": self.detected, "delays": list(self.delays),
                "false_alarms": self.false_alarms, "minutes": self.minutes}  # fmt: skip


def rising_edges(alarm: ArrayLike) -> NDArray[np.intp]:
    """Indices where the alarm turns on (a first sample that is on counts)."""
    a = np.asarray(alarm).astype(bool)
    prev = np.concatenate(([False], a[:-1]))
    return np.flatnonzero(a & ~prev)


def _check(t: NDArray[np.float64], alarm: NDArray[np.bool_]) -> None:
    if t.ndim != 1 or alarm.shape != t.shape:
        msg = f"t and alarm must be 1-D arrays of one length, got shapes {t.shape} and {alarm.shape}"
        raise EstimationError(msg)


def score_detection(t: ArrayLike, alarm: ArrayLike, events: Sequence[SlipEvent]) -> DetectionScore:
    """Score an alarm sequence against ground-truth slip events.

    Parameters
    ----------
    t : array_like
        Sample times, s, increasing.
    alarm : array_like
        The alarm per sample (0/1 or bool).
    events : sequence of SlipEvent
        The ground-truth events (:func:`slipguard.sim.truth.slip_events`).

    Returns
    -------
    DetectionScore
    """
    t = np.asarray(t, dtype=float)
    on = np.asarray(alarm).astype(bool)
    _check(t, on)
    delays: list[float] = []
    for ev in events:
        hit = np.flatnonzero(on & (t >= ev.onset - EARLY - 1e-12) & (t <= ev.end + 1e-12))
        if hit.size:
            delays.append(float(t[hit[0]] - ev.onset))
    edges = t[rising_edges(on)]
    excused = np.zeros(edges.shape, dtype=bool)
    for ev in events:
        excused |= (edges >= ev.onset - EARLY - 1e-12) & (edges <= ev.end + LATE + 1e-12)
    minutes = float(t[-1] - t[0]) / 60.0 if t.size else 0.0
    return DetectionScore(len(events), len(delays), delays, int((~excused).sum()), minutes)
