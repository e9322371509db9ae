"""The result of a sweep: :class:`SweepResult`, its rows, text table and JSON."""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from slipguard.errors import SlipguardError
from slipguard.scenario import Scenario

__all__ = ["SweepResult", "DETECTION_COLUMNS", "CONTROL_COLUMNS"]

#: the score columns of a detection sweep
DETECTION_COLUMNS = ("events", "detected", "delay_median_ms", "false_alarms", "fa_per_min")
#: the score columns of a control sweep
CONTROL_COLUMNS = ("slip_mm", "fn_mean", "fn_peak", "efficiency", "lost")


@dataclass
class SweepResult:
    """The scores of every point of a sweep, in index order.

    Parameters
    ----------
    parameters : list of str
        The varied parameters (dotted names), the first columns of each row.
    rows : list of dict
        Per point: ``index``, the parameter values (bare names; ``mu_d`` too
        when it was clamped), then the scores (:data:`DETECTION_COLUMNS` with
        ``minutes``, or :data:`CONTROL_COLUMNS`).
    mode : {"detection", "control"}
        What was scored.
    meta : dict
        The sweep's settings: scenario, method, controller, samples, seed,
        workers, seconds (wall-clock), backend.
    notes : list of str
        What was changed to keep points valid, and fallbacks.
    """

    parameters: list[str]
    rows: list[dict[str, Any]]
    mode: str
    meta: dict[str, Any] = field(default_factory=dict)
    notes: list[str] = field(default_factory=list)

    @property
    def columns(self) -> list[str]:
        """The score columns of this sweep's mode."""
        return list(DETECTION_COLUMNS if self.mode == "detection" else CONTROL_COLUMNS)

    def to_json(self, path: str | Path | None = None) -> str:
        """The result as JSON text (``parameters, mode, meta, notes, rows``); also written to ``path``."""
        doc = {
            "parameters": self.parameters,
            "mode": self.mode,
            "meta": self.meta,
            "notes": self.notes,
            "rows": self.rows,
        }
        text = json.dumps(doc, indent=1, default=_json_default) + "\n"
        if path is not None:
            Path(path).write_text(text, encoding="utf-8")
        return text

    def to_pandas(self) -> Any:
        """The rows as a :class:`pandas.DataFrame` indexed by ``index`` (needs pandas)."""
        try:
            import pandas as pd
        except ImportError as exc:
            msg = "SweepResult.to_pandas needs pandas: pip install pandas"
            raise SlipguardError(msg) from exc
        return pd.DataFrame(self.rows).set_index("index")

    def table(self) -> str:
        """An aligned text table, one line per point."""
        keys = ["index", *_param_keys(self.rows), *self.columns]
        body = [[_cell(r.get(k)) for k in keys] for r in self.rows]
        heads = [_HEADS.get(k, k) for k in keys]
        widths = [max(len(x) for x in col) for col in zip(heads, *body, strict=True)]
        lines = ["  ".join(x.rjust(w) for x, w in zip(line, widths, strict=True)) for line in (heads, *body)]
        lines.insert(1, "  ".join("-" * w for w in widths))
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.table()


_HEADS = {"delay_median_ms": "med_ms", "false_alarms": "FA", "fa_per_min": "FA/min", "detected": "found"}
_SCORES = {"index", "minutes", *DETECTION_COLUMNS, *CONTROL_COLUMNS, "creep_mm"}


def _param_keys(rows: Sequence[Mapping[str, Any]]) -> list[str]:
    keys: list[str] = []
    for r in rows:
        keys.extend(k for k in r if k not in _SCORES and k not in keys)
    return keys


def _cell(x: Any) -> str:
    if x is None:
        return "-"
    if isinstance(x, bool):
        return "yes" if x else "no"
    if isinstance(x, (int, np.integer)):
        return str(int(x))
    if isinstance(x, float):
        return f"{x:.4g}"
    return str(x)


def _json_default(x: Any) -> Any:
    if isinstance(x, np.generic):
        return x.item()
    msg = f"not JSON serialisable: {type(x).__name__}"
    raise TypeError(msg)


def _rows(
    points: Sequence[Mapping[str, float]],
    scenarios: Sequence[Scenario],
    scores: Sequence[dict[str, Any]],
    clamped: bool,
) -> list[dict[str, Any]]:
    rows = []
    for values, s, sc in zip(points, scenarios, scores, strict=True):
        row: dict[str, Any] = {"index": sc["index"]}
        row.update({k.split(".")[-1]: v for k, v in values.items()})
        if clamped:
            row["mu_d"] = s.contact.mu_d
        row.update({k: v for k, v in sc.items() if k != "index"})
        rows.append(row)
    return rows
