"""Estimation: the Kalman filter, the stick model, the slip detector and its baselines.

The detector's names are imported on first use, so that importing a light
submodule (``slipguard.estimation.methods``) does not compile the detector.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from slipguard.estimation.methods import METHODS

if TYPE_CHECKING:
    from slipguard.estimation.detector import DetectionResult, DetectorSettings, SlipDetector, detect

__all__ = ["METHODS", "DetectionResult", "DetectorSettings", "SlipDetector", "detect"]


def __getattr__(name: str) -> Any:
    """Import the detector's public names on first use (PEP 562)."""
    if name in __all__:
        return getattr(importlib.import_module("slipguard.estimation.detector"), name)
    msg = f"module 'slipguard.estimation' has no attribute {name!r}"
    raise AttributeError(msg)
