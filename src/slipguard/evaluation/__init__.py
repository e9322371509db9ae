"""Evaluation: slip-detection scores (docs/format.md) and suites of scenarios."""

from slipguard.evaluation.scores import DetectionScore, rising_edges, score_detection
from slipguard.evaluation.suite import evaluate, evaluate_runs, expand_suite, format_table, summarise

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
