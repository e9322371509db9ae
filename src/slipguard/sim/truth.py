"""Ground truth of format v1: utilisation, gross sliding, slip events.

See docs/format.md ("Outputs", "Slip events and scores") and docs/model.md.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from slipguard.scenario.schema import Truth

__all__ = [
    "LOST_MM",
    "SlipEvent",
    "utilisation_and_sliding_velocity",
    "sliding_flags",
    "slip_events",
    "cumulative_trapezoid",
]

#: a held object is lost when its final gross slip exceeds this, mm (docs/format.md)
LOST_MM = 5.0


@dataclass(frozen=True)
class SlipEvent:
    """One slip event: the first and last sample of a (merged) sliding run.

    Parameters
    ----------
    onset, end : float
        Times of the event's first and last sample, s.
    """

    onset: float
    end: float

    @property
    def duration(self) -> float:
        """end - onset, s."""
        return self.end - self.onset


def utilisation_and_sliding_velocity(
    v: NDArray[np.float64], z: NDArray[np.float64], s: NDArray[np.float64], sigma0: float
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """rho = sigma0 |z| / s and w = sigma0 |v| z / s.

    Where there is no contact (s <= 0) nothing holds the object: rho = 1 and
    all of the relative velocity is sliding, w = v.
    """
    contact = s > 0
    safe = np.where(contact, s, 1.0)
    rho = np.where(contact, sigma0 * np.abs(z) / safe, 1.0)
    w = np.where(contact, sigma0 * np.abs(v) * z / safe, v)
    return rho, w


def sliding_flags(rho: NDArray[np.float64], w: NDArray[np.float64], truth: Truth) -> NDArray[np.int8]:
    """1 where rho >= utilisation and |w| >= min_sliding_velocity, else 0."""
    return ((rho >= truth.utilisation) & (np.abs(w) >= truth.min_sliding_velocity)).astype(np.int8)


def cumulative_trapezoid(y: NDArray[np.float64], t: NDArray[np.float64]) -> NDArray[np.float64]:
    """Cumulative trapezoid of y over t, 0 at the first sample."""
    out = np.zeros_like(y, dtype=float)
    if len(y) > 1:
        np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(t), out=out[1:])
    return out


def slip_events(t: NDArray[np.float64], sliding: NDArray[np.integer], truth: Truth) -> list[SlipEvent]:
    """The slip events of a run.

    Runs of ``sliding = 1``, joined where the gap between them is under
    ``merge_gap``, kept where they last at least ``min_event``.

    Parameters
    ----------
    t : ndarray
        Sample times, s.
    sliding : ndarray
        The 0/1 sliding flag per sample.
    truth : Truth
        The labelling parameters.
    """
    flags = np.asarray(sliding).astype(bool)
    if not flags.any():
        return []
    edges = np.diff(np.concatenate(([0], flags.astype(np.int8), [0])))
    starts = np.flatnonzero(edges == 1)
    ends = np.flatnonzero(edges == -1) - 1
    # ties (a gap or a duration of exactly merge_gap or min_event samples) must not
    # depend on the rounding of t = i / rate: compare with a tolerance
    tol = 1e-12 * max(1.0, float(np.max(np.abs(t))))
    merged: list[list[int]] = [[int(starts[0]), int(ends[0])]]
    for a, b in zip(starts[1:], ends[1:], strict=True):
        # gap: time from the last sliding sample to the next first one
        if t[a] - t[merged[-1][1]] < truth.merge_gap - tol:
            merged[-1][1] = int(b)
        else:
            merged.append([int(a), int(b)])
    events = [SlipEvent(float(t[a]), float(t[b])) for a, b in merged]
    return [e for e in events if e.duration >= truth.min_event - tol]
