"""Evaluation: slip-detection scores (docs/format.md) and suites of scenarios.

The public names are imported on first use, so that importing a light
submodule (``slipguard.evaluation.names``, for the command line's parsers)
does not import the simulator and its compiled kernels.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:
    from slipguard.evaluation.scores import DetectionScore, rising_edges, score_detection
    from slipguard.evaluation.suite import evaluate, evaluate_runs, expand_suite, format_table, summarise

#: each public name -> the module that defines it
_HOME = {
    "DetectionScore": "slipguard.evaluation.scores",
    "rising_edges": "slipguard.evaluation.scores",
    "score_detection": "slipguard.evaluation.scores",
    "evaluate": "slipguard.evaluation.suite",
    "evaluate_runs": "slipguard.evaluation.suite",
    "expand_suite": "slipguard.evaluation.suite",
    "format_table": "slipguard.evaluation.suite",
    "summarise": "slipguard.evaluation.suite",
}

__all__ = [
    "DetectionScore",
    "evaluate",
    "evaluate_runs",
    "expand_suite",
    "format_table",
    "rising_edges",
    "score_detection",
    "summarise",
]


def __getattr__(name: str) -> Any:
    """Import the public names on first use (PEP 562)."""
    if name in _HOME:
        return getattr(importlib.import_module(_HOME[name]), name)
    msg = f"module 'slipguard.evaluation' has no attribute {name!r}"
    raise AttributeError(msg)
