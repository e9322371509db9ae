"""The LuGre plant in open loop: integrate the states, then derive the output columns of format v1.

The pieces shared by every engine and loop: the integrator's tolerances, the
sample times, the prescribed states, the input breakpoints and the output
columns (forces, sensor, ground truth) computed from the states.  The front
door is :func:`slipguard.sim.simulate.simulate`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slipguard import _jit
from slipguard.engines import ENGINES
from slipguard.errors import ScenarioError
from slipguard.model.contact import contact_stribeck, tangential_force
from slipguard.model.sensor import apply_sensor
from slipguard.scenario.schema import Scenario
from slipguard.sim.integrator import integrate, pack_contact, pack_inputs
from slipguard.sim.run import Run
from slipguard.sim.truth import cumulative_trapezoid, sliding_flags, utilisation_and_sliding_velocity

__all__ = [
    "DEFAULT_TOLERANCE",
    "H_MAX",
    "Tolerance",
    "check_engine",
    "fill_prescribed",
    "input_breakpoints",
    "integrate_states",
    "output_columns",
    "sample_times",
    "simulate_open_loop",
]


@dataclass(frozen=True)
class Tolerance:
    """Error tolerances of the integrator (see docs/model.md, "Accuracy").

    A step is accepted when every state's local error is below
    ``atol + rtol * |state|``, where ``atol`` is the one of the state's kind.

    Parameters
    ----------
    rtol : float
        Relative tolerance.
    position : float
        Absolute tolerance of the positions x1, x3, m.
    velocity : float
        Absolute tolerance of the velocities x2, x4, m/s.  Tiny on purpose: a
        contact near break-away creeps at 1e-9 m/s and the instant it breaks
        away depends on that creep.
    bristle : float
        Absolute tolerance of the bristle deflection x5, m.
    """

    rtol: float = 1e-5
    position: float = 1e-9
    velocity: float = 1e-15
    bristle: float = 1e-13

    def atol(self) -> NDArray[np.float64]:
        """The absolute tolerance of each state x1..x5."""
        return np.array([self.position, self.velocity, self.position, self.velocity, self.bristle])


#: the tolerance that meets the accuracy of docs/model.md on every built-in scenario
DEFAULT_TOLERANCE = Tolerance()
#: the largest step the integrator takes, s
H_MAX = 0.05


def sample_times(scenario: Scenario) -> NDArray[np.float64]:
    """t = i / rate from 0 through the duration, s."""
    return np.arange(scenario.n_samples) / scenario.sensor.rate


def fill_prescribed(scenario: Scenario, t: NDArray[np.float64], states: NDArray[np.float64]) -> None:
    """Write the prescribed states in place: a rigid pad's x1, x2 = xb, xb'; a fixed object's x3, x4 = 0."""
    if scenario.contact.rigid_pad:
        states[:, 0] = scenario.base(t)
        states[:, 1] = scenario.base.derivative(t)
    if scenario.contact.fixed_object:
        states[:, 2:4] = 0.0


def input_breakpoints(scenario: Scenario, t_end: float) -> NDArray[np.float64]:
    """Sorted times in (0, t_end] where an input or its derivative jumps, and t_end: the integrator's stops."""
    points = {t_end}
    for sig in (scenario.base, scenario.load, scenario.grip, scenario.mu_scale):
        points.update(b for b in sig.breakpoints() if 0.0 < b < t_end)
    return np.array(sorted(points))


def integrate_states(
    scenario: Scenario, t: NDArray[np.float64] | None = None, tol: Tolerance = DEFAULT_TOLERANCE
) -> tuple[NDArray[np.float64], dict[str, int]]:
    """The model states x1..x5 at the sample times (prescribed states filled in).

    Parameters
    ----------
    scenario : Scenario
        What to integrate (open loop).
    t : ndarray, optional
        Output times, s (default: the sample times).
    tol : Tolerance
        Error tolerances of the integrator.

    Returns
    -------
    states : ndarray, shape (n, 5)
    stats : dict
        ``steps`` and ``rejected``.
    """
    t = sample_times(scenario) if t is None else np.asarray(t, dtype=float)
    p = pack_contact(scenario.contact)
    rows, table = pack_inputs((scenario.base, scenario.load, scenario.grip, scenario.mu_scale))
    stops = input_breakpoints(scenario, float(t[-1]))
    y0 = np.zeros(5)
    _jit.for_size(len(t), "a simulation")
    states, _, _, steps, rejected = integrate(t, stops, p, rows, table, tol.rtol, tol.atol(), H_MAX, y0, 1e-5)
    fill_prescribed(scenario, t, states)
    return states, {"steps": int(steps), "rejected": int(rejected)}


def output_columns(
    scenario: Scenario,
    t: NDArray[np.float64],
    x: NDArray[np.float64],
    fn_true: NDArray[np.float64] | None = None,
    measured: tuple[NDArray[np.float64], NDArray[np.float64]] | None = None,
) -> dict[str, NDArray[Any]]:
    """The output columns of format v1 from the states (and, in closed loop, fn and the measurements)."""
    c = scenario.contact
    base = scenario.base(t)
    fn_true = scenario.grip(t) if fn_true is None else fn_true
    dbase = scenario.base.derivative(t)
    v = x[:, 1] - x[:, 3]
    f_lim = fn_true * scenario.mu_scale(t)
    s = contact_stribeck(c, v, f_lim)
    ft_true = tangential_force(c, x, base, dbase, f_lim)
    ft, fn = apply_sensor(ft_true, fn_true, scenario.sensor) if measured is None else measured
    rho, w = utilisation_and_sliding_velocity(v, x[:, 4], s, c.sigma0)
    sliding = sliding_flags(rho, w, scenario.truth)
    data: dict[str, NDArray[Any]] = {
        "t": t,
        "ft": ft,
        "fn": fn,
        "ft_true": ft_true,
        "fn_true": fn_true,
        "load": scenario.load(t),
        "base": base,
    }
    for i in range(5):
        data[f"x{i + 1}"] = x[:, i]
    data["v_rel"] = v
    data["rho"] = rho
    data["w"] = w
    data["slip_disp"] = cumulative_trapezoid(np.abs(w), t)
    data["sliding"] = sliding
    data["gross_slip"] = cumulative_trapezoid(np.abs(w) * sliding, t)
    return data


def check_engine(engine: str) -> str:
    """The engine's name, or a :class:`~slipguard.errors.ScenarioError` naming the choices.

    Parameters
    ----------
    engine : str
        ``"lugre"`` or ``"mujoco"``.
    """
    if engine not in ENGINES:
        msg = f"unknown simulation engine {engine!r}; expected one of {', '.join(ENGINES)}"
        raise ScenarioError(msg)
    return engine


def simulate_open_loop(scenario: Scenario, tol: Tolerance = DEFAULT_TOLERANCE) -> Run:
    """Simulate a scenario in open loop on slipguard's own model and integrator.

    Parameters
    ----------
    scenario : Scenario
        What to simulate; its ``[[grip]]`` gives the normal force.
    tol : Tolerance
        Error tolerances of the integrator.

    Returns
    -------
    Run
        The output table of format v1, one row per sensor sample.
    """
    t = sample_times(scenario)
    states, stats = integrate_states(scenario, t, tol)
    return Run(scenario, output_columns(scenario, t, states), stats)
