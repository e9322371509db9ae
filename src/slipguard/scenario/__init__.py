"""Scenario format v1: the contact, the sensor and the inputs of one run."""

from slipguard.scenario.loader import builtin_names, load_scenario, parse_scenario
from slipguard.scenario.schema import Actuator, Contact, Scenario, Sensor, Truth
from slipguard.scenario.signals import Component, Signal

__all__ = [
    "Actuator",
    "Component",
    "Contact",
    "Scenario",
    "Sensor",
    "Signal",
    "Truth",
    "builtin_names",
    "load_scenario",
    "parse_scenario",
]
