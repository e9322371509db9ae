"""Slip-avoidance grip control: the KF-residual law and its baselines (docs/method.md section 4).

:class:`Controller` is what a closed loop steps; :data:`CONTROLLER_NAMES`
names every controller of slipguard, and :mod:`slipguard.control.registry` is
the one registry that the simulator, the evaluation, the sweep and the command
line resolve names through.  The controllers are imported on first use, so
that naming one (``slipguard.control.CONTROLLER_NAMES``) imports no numpy.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from slipguard.control.protocol import Controller
from slipguard.control.registry import CONTROLLER_NAMES, check_controller, make_controller, resolve_controller

if TYPE_CHECKING:  # pragma: no cover
    from slipguard.control.baselines import ConeGrip, ConstantGrip, IncreaseOnlyGrip
    from slipguard.control.dither import Dither, default_dither
    from slipguard.control.grip import GripController, GripSettings
    from slipguard.control.registry import CONTROLLERS

__all__ = [
    "CONTROLLERS",
    "CONTROLLER_NAMES",
    "ConeGrip",
    "ConstantGrip",
    "Controller",
    "Dither",
    "GripController",
    "GripSettings",
    "IncreaseOnlyGrip",
    "check_controller",
    "default_dither",
    "make_controller",
    "resolve_controller",
]

#: public name -> the module it is imported from on first use
_LAZY = {
    "ConeGrip": "slipguard.control.baselines",
    "ConstantGrip": "slipguard.control.baselines",
    "IncreaseOnlyGrip": "slipguard.control.baselines",
    "GripController": "slipguard.control.grip",
    "GripSettings": "slipguard.control.grip",
    "CONTROLLERS": "slipguard.control.registry",
    "Dither": "slipguard.control.dither",
    "default_dither": "slipguard.control.dither",
}


def __getattr__(name: str) -> Any:
    """Import a controller's name on first use (PEP 562)."""
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    msg = f"module 'slipguard.control' has no attribute {name!r}"
    raise AttributeError(msg)


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
