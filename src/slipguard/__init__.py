"""slipguard: slip detection and avoidance for robot fingertips.

The system of Cavallo, De Maria, Natale and Pirozzi, "Slipping detection and
avoidance based on Kalman filter" (Mechatronics, 2014): a LuGre contact
simulator, a Kalman-filter slip detector, friction estimation by exploration,
slip-avoidance grip control and model identification.

The names below are imported on first use (``slipguard.simulate`` imports the
simulator, ``slipguard.detect`` the detector), so ``import slipguard`` and the
command line start quickly and compile nothing they do not run.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from slipguard import _cache
from slipguard.errors import EstimationError, LogError, ScenarioError, SlipguardError

_cache.configure()

if TYPE_CHECKING:
    from slipguard.control import GripController
    from slipguard.estimation import SlipDetector, detect
    from slipguard.estimation.exploration import FrictionEstimate, explore
    from slipguard.estimation.identification import FitResult, fit
    from slipguard.io import Log, read_log
    from slipguard.scenario import Contact, Scenario, builtin_names, load_scenario
    from slipguard.sim import Run, simulate_many
    from slipguard.sim.simulate import simulate  # the function: via slipguard.sim, mypy binds the submodule

__version__ = "0.1.0"

#: public name -> the module it is imported from on first use
_LAZY = {
    "Contact": "slipguard.scenario",
    "Scenario": "slipguard.scenario",
    "builtin_names": "slipguard.scenario",
    "load_scenario": "slipguard.scenario",
    "Run": "slipguard.sim",
    "simulate": "slipguard.sim",
    "simulate_many": "slipguard.sim",
    "SlipDetector": "slipguard.estimation",
    "detect": "slipguard.estimation",
    "FrictionEstimate": "slipguard.estimation.exploration",
    "explore": "slipguard.estimation.exploration",
    "FitResult": "slipguard.estimation.identification",
    "fit": "slipguard.estimation.identification",
    "GripController": "slipguard.control",
    "Log": "slipguard.io",
    "read_log": "slipguard.io",
}
#: subpackages reachable as attributes (``slipguard.io.logs.read_log``) without an import of their own
_SUBPACKAGES = ("bench", "control", "estimation", "evaluation", "io", "model", "scenario", "sim")

__all__ = [
    "Contact",
    "EstimationError",
    "FrictionEstimate",
    "GripController",
    "FitResult",
    "Log",
    "LogError",
    "Run",
    "Scenario",
    "ScenarioError",
    "SlipDetector",
    "SlipguardError",
    "builtin_names",
    "fit",
    "detect",
    "explore",
    "load_scenario",
    "read_log",
    "simulate",
    "simulate_many",
]


def __getattr__(name: str) -> Any:
    """Import a public name, or a subpackage, on first use (PEP 562)."""
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
    elif name in _SUBPACKAGES:
        value = importlib.import_module(f"slipguard.{name}")
    else:
        msg = f"module 'slipguard' has no attribute {name!r}"
        raise AttributeError(msg)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__, *_SUBPACKAGES})
