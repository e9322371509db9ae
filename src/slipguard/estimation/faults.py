"""The sensor faults a detector met, tallied over a log in blocks: lost samples, outliers, gaps, restarts.

:class:`FaultTally` takes the samples' times and statuses block by block (a
log read in chunks) and keeps only counts, the longest gap and the first few
gaps, so its memory does not grow with the log.  Fed a whole log at once or
in any blocks, it finds the gaps :attr:`DetectionResult.gaps
<slipguard.estimation.detector.DetectionResult.gaps>` finds, and its
:meth:`~FaultTally.summary` is :meth:`DetectionResult.faults
<slipguard.estimation.detector.DetectionResult.faults>`'s line
(docs/detection.md, section 10).
"""

from __future__ import annotations

import math

import numpy as np
from numpy.typing import NDArray

from slipguard.estimation._layout import STATUS_LOST, STATUS_OUTLIER, STATUS_START

__all__ = ["FaultTally", "fault_line", "GAP_FACTOR"]

#: a stretch without data longer than this many nominal intervals is a gap
GAP_FACTOR = 1.5


def fault_line(lost: int, outliers: int, gaps: int, longest: tuple[float, float] | None, restarts: int) -> str:
    """The one-line report of the sensor faults a detector met.

    Parameters
    ----------
    lost : int
        Samples lost (a non-finite ft, fn or base).
    outliers : int
        Samples rejected as outliers.
    gaps : int
        Stretches without data longer than :data:`GAP_FACTOR` nominal intervals.
    longest : tuple of float, or None
        The longest gap's start and length, s (None without gaps).
    restarts : int
        Times the filters started again after a gap.

    Returns
    -------
    str
        For example ``"3 lost sample(s), 1 outlier(s), 2 gap(s) (longest
        302.0 ms at t = 1.199 s), filters restarted 1 time(s)"``.
    """
    text = f"{lost} lost sample(s), {outliers} outlier(s), {gaps} gap(s)"
    if gaps and longest is not None:
        text += f" (longest {1e3 * longest[1]:.1f} ms at t = {longest[0]:.3f} s)"
    if restarts:
        text += f", filters restarted {restarts} time(s)"
    return text


class FaultTally:
    """Counts of the sensor faults over consecutive blocks of a log, and its gaps.

    Parameters
    ----------
    rate : float
        The log's nominal sample rate, Hz (a gap is longer than
        :data:`GAP_FACTOR` intervals ``1 / rate``).
    keep : int
        How many of the first gaps to keep (their start and length).

    Attributes
    ----------
    n : int
        Samples seen.
    lost, outliers : int
        Samples lost, and rejected as outliers.
    starts : int
        Samples on which the filters (re)started (status 3); the first start
        is not a restart.
    gap_count : int
        Gaps found so far (the last one is found at :meth:`summary` or
        :attr:`gaps` when the log ends in lost samples).
    """

    def __init__(self, rate: float, keep: int = 5) -> None:
        if not (math.isfinite(rate) and rate > 0):
            msg = f"the nominal rate must be a finite number > 0 Hz, got {rate!r}"
            raise ValueError(msg)
        self.dt0, self.keep = 1.0 / float(rate), int(keep)
        self.n = self.lost = self.outliers = self.starts = self.gap_count = 0
        self.t_first = self.t_last = self.last_present = math.nan
        self.last_is_present = True
        self._first: list[tuple[float, float]] = []
        self._longest: tuple[float, float] | None = None

    def add(self, t: NDArray[np.float64], status: NDArray[np.integer]) -> None:
        """Take the next block: its sample times (s) and each sample's status (0 used, 1 lost, 2 outlier, 3 start).

        Parameters
        ----------
        t : ndarray, shape (n,)
            Sample times, s, increasing, after those of the blocks before.
        status : ndarray of int, shape (n,)
            What the detector did with each sample (``DetectionResult.status``).
        """
        t = np.asarray(t, dtype=float)
        status = np.asarray(status)
        if t.shape != status.shape or t.ndim != 1:
            msg = "FaultTally.add: t and status must be 1-D arrays of one length"
            raise ValueError(msg)
        if t.size == 0:
            return
        present = status != STATUS_LOST
        self.lost += int(t.size - np.count_nonzero(present))
        self.outliers += int(np.count_nonzero(status == STATUS_OUTLIER))
        self.starts += int(np.count_nonzero(status == STATUS_START))
        idx = np.flatnonzero(present)
        if math.isnan(self.t_first):
            self.t_first = float(t[0])
        if idx.size:
            tu = t[idx]
            if not math.isnan(self.last_present):  # from the last sample that arrived before this block
                a, b = np.concatenate(([self.last_present], tu[:-1])), tu
            elif self.n or idx[0] > 0:  # lost samples open the log: from its first time
                a, b = np.concatenate(([self.t_first], tu[:-1])), tu
            else:
                a, b = tu[:-1], tu[1:]
            self._take(a, b)
            self.last_present = float(tu[-1])
        self.n += int(t.size)
        self.t_last = float(t[-1])
        self.last_is_present = bool(present[-1])

    def _take(self, a: NDArray[np.float64], b: NDArray[np.float64]) -> None:
        """Keep the stretches from ``a`` to ``b`` (s) longer than a gap."""
        long = np.flatnonzero(b - a > GAP_FACTOR * self.dt0)
        if not long.size:
            return
        lengths = b[long] - a[long]
        k = int(np.argmax(lengths))  # the first of the longest, as np.argmax over the whole log
        if self._longest is None or lengths[k] > self._longest[1]:
            self._longest = (float(a[long[k]]), float(lengths[k]))
        room = self.keep - len(self._first)
        self._first.extend((float(a[i]), float(b[i] - a[i])) for i in long[:room])
        self.gap_count += int(long.size)

    def _closing(self) -> tuple[float, float] | None:
        """The gap the log ends in (lost samples to its end), if any."""
        if self.n == 0 or self.last_is_present:
            return None
        if math.isnan(self.last_present):  # nothing arrived at all
            return self.t_first, self.t_last - self.t_first
        length = self.t_last - self.last_present
        return (self.last_present, length) if length > GAP_FACTOR * self.dt0 else None

    @property
    def gaps(self) -> NDArray[np.float64]:
        """The first ``keep`` gaps: rows ``(start, length)``, s."""
        rows = list(self._first)
        end = self._closing()
        if end is not None and len(rows) < self.keep:
            rows.append(end)
        return np.array(rows, dtype=float).reshape(-1, 2)

    @property
    def total_gaps(self) -> int:
        """How many gaps the log has (all of them, not only those kept)."""
        return self.gap_count + (self._closing() is not None)

    @property
    def longest(self) -> tuple[float, float] | None:
        """The longest gap's start and length, s, or None."""
        end = self._closing()
        if end is not None and (self._longest is None or end[1] > self._longest[1]):
            return end
        return self._longest

    @property
    def restarts(self) -> int:
        """Times the filters started again after a gap."""
        return max(self.starts - 1, 0)

    def summary(self) -> str:
        """The one-line report (:func:`fault_line`)."""
        return fault_line(self.lost, self.outliers, self.total_gaps, self.longest, self.restarts)
