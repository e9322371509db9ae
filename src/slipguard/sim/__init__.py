"""Simulation: the compiled integrator, sensor effects, ground truth, the Run."""

from slipguard.sim.run import COLUMNS, Run
from slipguard.sim.simulate import DEFAULT_TOLERANCE, Tolerance, simulate, simulate_many
from slipguard.sim.truth import SlipEvent, slip_events

__all__ = ["COLUMNS", "DEFAULT_TOLERANCE", "Run", "Tolerance", "SlipEvent", "simulate", "simulate_many", "slip_events"]
