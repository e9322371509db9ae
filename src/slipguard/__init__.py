"""slipguard: slip detection and avoidance for robot fingertips.

The system of Cavallo, De Maria, Natale and Pirozzi, "Slipping detection and
avoidance based on Kalman filter" (Mechatronics, 2014): a LuGre contact
simulator, a Kalman-filter slip detector, friction estimation by exploration,
slip-avoidance grip control and model identification.
"""

from slipguard.errors import EstimationError, LogError, ScenarioError, SlipguardError
from slipguard.estimation.identification import FitResult, fit
from slipguard.scenario import Contact, Scenario, builtin_names, load_scenario
from slipguard.sim import Run, simulate, simulate_many
from slipguard.estimation import SlipDetector, detect
from slipguard.estimation.exploration import FrictionEstimate, explore
from slipguard.control import GripController

__version__ = "0.1.0"

__all__ = [
    "Contact",
    "EstimationError",
    "FrictionEstimate",
    "GripController",
    "FitResult",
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
    "simulate",
    "simulate_many",
]
