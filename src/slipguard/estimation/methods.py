"""The names of the detection methods (a module light enough for the command line's parsers)."""

from __future__ import annotations

__all__ = ["METHODS", "SUITE_METHODS"]

#: the detection methods: the Kalman-filter detector, the three baselines, and the lock-in of a grip dither
#: (estimation/dither.py: it needs a grip that varies periodically, docs/dither.md)
METHODS = ("kf", "cone", "highpass", "innovation", "dither")
#: the methods any force log can be given, the default of an evaluation (``dither`` needs a grip that varies)
SUITE_METHODS = ("kf", "cone", "highpass", "innovation")
