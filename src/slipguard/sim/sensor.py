"""Sensor effects of format v1 (delay, noise, quantisation, dropout): the law lives in :mod:`slipguard.model.sensor`.

``slipguard.sim.sensor.apply_sensor`` stays importable from here.
"""

from __future__ import annotations

from slipguard.model.sensor import apply_sensor

__all__ = ["apply_sensor"]
