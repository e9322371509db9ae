"""What every benchmark shares: a result row, timing, and the table printer."""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import asdict, dataclass

__all__ = ["BenchRow", "best_time", "format_rows"]


@dataclass(frozen=True)
class BenchRow:
    """One measured figure beside its baseline.

    Parameters
    ----------
    name : str
        What was measured.
    value : float
        The measured figure, in ``unit``.
    unit : str
        Unit of ``value`` and ``baseline``.
    baseline : float or None
        The same figure for the baseline, measured in the same run.
    baseline_name : str
        What the baseline is.
    ratio : float or None
        How many times better than the baseline (larger is better).
    target : str
        The target the figure must meet, in words.
    met : bool or None
        Whether the target is met.
    """

    name: str
    value: float
    unit: str
    baseline: float | None = None
    baseline_name: str = ""
    ratio: float | None = None
    target: str = ""
    met: bool | None = None

    def as_dict(self) -> dict[str, object]:
        """The row as a plain dict (for JSON)."""
        return asdict(self)


def best_time(fn: Callable[[], object], repeat: int = 3) -> float:
    """Best wall-clock time of ``repeat`` calls of ``fn``, s."""
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


def _fmt(x: float | None) -> str:
    if x is None:
        return "-"
    return f"{x:.4g}"


def format_rows(rows: Sequence[BenchRow]) -> str:
    """The rows as an aligned text table."""
    head = ("benchmark", "value", "unit", "baseline", "ratio", "target", "met")
    body = [
        (r.name, _fmt(r.value), r.unit, f"{_fmt(r.baseline)} {r.baseline_name}".strip(), _fmt(r.ratio),
         r.target, "-" if r.met is None else ("yes" if r.met else "NO"))
        for r in rows
    ]  # fmt: skip
    widths = [max(len(str(x)) for x in col) for col in zip(head, *body)]
    lines = ["  ".join(str(x).ljust(w) for x, w in zip(line, widths)) for line in (head, *body)]
    lines.insert(1, "  ".join("-" * w for w in widths))
    return "\n".join(lines)
