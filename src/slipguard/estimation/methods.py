"""The names of the detection methods (a module light enough for the command line's parsers)."""

from __future__ import annotations

__all__ = ["METHODS"]

#: the detection methods: the Kalman-filter detector and the three baselines
METHODS = ("kf", "cone", "highpass", "innovation")
