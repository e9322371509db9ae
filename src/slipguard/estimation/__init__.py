"""Estimation: the Kalman filter, the stick model, the slip detector and its baselines."""

from slipguard.estimation.detector import METHODS, DetectionResult, DetectorSettings, SlipDetector, detect

__all__ = ["METHODS", "DetectionResult", "DetectorSettings", "SlipDetector", "detect"]
