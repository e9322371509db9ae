"""Simulation: the compiled integrator, sensor effects, ground truth, the Run."""

from slipguard.sim.run import COLUMNS, Run
from slipguard.sim.simulate import simulate, simulate_many
from slipguard.sim.truth import SlipEvent, slip_events

__all__ = ["COLUMNS", "Run", "SlipEvent", "simulate", "simulate_many", "slip_events"]
