"""A reference solution with scipy's ``solve_ivp`` (Radau), for tests and benchmarks.

Independent of the compiled integrator: the right-hand side is written here
again, from the equations of format v1, with :mod:`slipguard.model.lugre`, and
integrated segment by segment between the inputs' discontinuities.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import solve_ivp

from slipguard.model.lugre import CONTACT_FORCE_MIN, bristle_rate, friction_force, stribeck
from slipguard.scenario.schema import Scenario
from slipguard.scenario.signals import Signal
from slipguard.sim.run import Run
from slipguard.sim.simulate import fill_prescribed, input_breakpoints, output_columns, sample_times

__all__ = ["reference_states", "simulate_reference"]


def _value(signal: Signal, t: float, t_mid: float) -> float:
    """Signal value at ``t``, its steps switched by the segment's midpoint."""
    if not signal.components:
        return signal.default
    return float(sum(c.value(t_mid if c.kind == "step" else t) for c in signal.components))


def _rhs(scenario: Scenario, t_mid: float):  # type: ignore[no-untyped-def]
    c = scenario.contact

    def f(t: float, y: NDArray[np.float64]) -> NDArray[np.float64]:
        xb = _value(scenario.base, t, t_mid)
        dxb = float(scenario.base.derivative(t_mid if t == t_mid else t))
        fn = _value(scenario.grip, t, t_mid) * _value(scenario.mu_scale, t, t_mid)
        load = _value(scenario.load, t, t_mid)
        x1, x2, _, x4, z = y
        if c.rigid_pad:
            x1, x2 = xb, dxb
        if c.fixed_object:
            x4 = 0.0
        v = x2 - x4
        dy = np.zeros(5)
        g = 0.0
        if fn > CONTACT_FORCE_MIN:
            s = float(stribeck(v, fn, c.mu_s, c.mu_d, c.nu0))
            dy[4] = float(bristle_rate(v, z, s, c.sigma0))
            g = float(friction_force(v, z, s, c.sigma0, c.sigma1, c.sigma2))
        else:
            dy[4] = -z * c.sigma0 / max(c.sigma1, 1e-6 * c.sigma0)
        if not c.rigid_pad:
            dy[0] = x2
            dy[1] = (-c.k * (x1 - xb) - c.beta * (x2 - dxb) - g) / c.m
        if not c.fixed_object:
            dy[2] = x4
            dy[3] = (g + load) / c.object_mass
        return dy

    return f


def reference_states(
    scenario: Scenario, t: NDArray[np.float64] | None = None, rtol: float = 1e-9, atol: float = 1e-12
) -> NDArray[np.float64]:
    """States at ``t`` by Radau, restarted at every input discontinuity.

    Parameters
    ----------
    scenario : Scenario
        What to integrate (open loop).
    t : ndarray, optional
        Output times, s (default: the sample times).
    rtol, atol : float
        Tolerances of ``solve_ivp``.
    """
    t = sample_times(scenario) if t is None else np.asarray(t, dtype=float)
    stops = np.concatenate(([t[0]], input_breakpoints(scenario, float(t[-1]))))
    out = np.zeros((len(t), 5))
    y = np.zeros(5)
    for a, b in zip(stops[:-1], stops[1:]):
        mask = (t > a) & (t <= b) if a > t[0] else (t >= a) & (t <= b)
        t_eval = np.union1d(t[mask], [b])
        sol = solve_ivp(_rhs(scenario, 0.5 * (a + b)), (a, b), y, method="Radau", rtol=rtol, atol=atol, t_eval=t_eval)
        if not sol.success:
            msg = f"reference integration failed on [{a}, {b}]: {sol.message}"
            raise RuntimeError(msg)
        out[mask] = sol.y[:, np.isin(t_eval, t[mask])].T
        y = sol.y[:, -1]
    fill_prescribed(scenario, t, out)
    return out


def simulate_reference(scenario: Scenario, rtol: float = 1e-9, atol: float = 1e-12) -> Run:
    """The full output table of a scenario from the Radau reference (noise as in :func:`simulate`)."""
    t = sample_times(scenario)
    return Run(scenario, output_columns(scenario, t, reference_states(scenario, t, rtol, atol)))
