"""The compiled integrator's layout: every input slot and component code, named once.

Kernels read these module-level integers as compile-time constants, so naming
them costs nothing at run time.  Users: :mod:`slipguard.sim.integrator` (the
input vector ``u`` and the packed rows), :mod:`slipguard.sim.closed_loop` (the
actuator's row) and :mod:`slipguard.scenario.signals` (the packed codes).
"""

from __future__ import annotations

__all__ = [
    "U_BASE",
    "U_BASE_D1",
    "U_BASE_D2",
    "U_LOAD",
    "U_LOAD_D1",
    "U_GRIP",
    "U_GRIP_D1",
    "U_MU",
    "U_MU_D1",
    "N_INPUTS",
    "CODE_CONSTANT",
    "CODE_STEP",
    "CODE_RAMP",
    "CODE_SINE",
    "CODE_TABLE",
    "CODE_ACTUATOR",
]

# --- slots of the input vector ``u`` (a signal's value, then its derivatives)
U_BASE = 0  # base position xb, m
U_BASE_D1 = 1  # base velocity dxb/dt, m/s
U_BASE_D2 = 2  # base acceleration d2xb/dt2, m/s^2 (only the base carries a second derivative)
U_LOAD = 3  # external load on the object, N
U_LOAD_D1 = 4  # its rate, N/s
U_GRIP = 5  # normal (grip) force, N
U_GRIP_D1 = 6  # its rate, N/s
U_MU = 7  # friction scale mu_scale, 1
U_MU_D1 = 8  # its rate, 1/s
N_INPUTS = 9  # length of ``u``

# --- codes of a packed component (column 0 of a signal's row, column 1 of an integrator row)
CODE_CONSTANT = 0  # [0, value]
CODE_STEP = 1  # [1, time, value]
CODE_RAMP = 2  # [2, rate, start, stop]
CODE_SINE = 3  # [3, amplitude, frequency, phase, start]
CODE_TABLE = 4  # [4, offset, length]: piecewise linear, t and value in the table
CODE_ACTUATOR = 5  # [5, t0, fn0, command, tau, rate_limit]: the closed loop's actuator, grip slot only
