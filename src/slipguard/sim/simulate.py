"""The front door of the simulator: one scenario or many, open or closed loop, on either engine.

:func:`simulate` dispatches to the open loop (:mod:`slipguard.sim.open_loop`),
the closed loop (:mod:`slipguard.sim.closed_loop`) or the MuJoCo engine
(:mod:`slipguard.sim.mujoco`); none of them imports this module.
"""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path
from typing import TYPE_CHECKING

from slipguard.engines import ENGINES
from slipguard.errors import ScenarioError
from slipguard.scenario.loader import load_scenario
from slipguard.scenario.schema import Scenario
from slipguard.sim.open_loop import (
    DEFAULT_TOLERANCE,
    Tolerance,
    check_engine,
    fill_prescribed,
    input_breakpoints,
    integrate_states,
    output_columns,
    sample_times,
    simulate_open_loop,
)
from slipguard.sim.run import Run

if TYPE_CHECKING:  # pragma: no cover
    from slipguard.control.protocol import Controller

# the open-loop helpers stay importable from here (they were defined here before slipguard.sim.open_loop)
__all__ = [
    "DEFAULT_TOLERANCE",
    "ENGINES",
    "Tolerance",
    "check_engine",
    "fill_prescribed",
    "input_breakpoints",
    "integrate_states",
    "output_columns",
    "sample_times",
    "simulate",
    "simulate_many",
]


def simulate(
    scenario: Scenario | str | Path,
    *,
    controller: Controller | str | None = None,
    mu: float | None = None,
    tol: Tolerance = DEFAULT_TOLERANCE,
    engine: str = "lugre",
) -> Run:
    """Simulate a scenario, in open loop or with a grip controller in the loop.

    Parameters
    ----------
    scenario : Scenario, str or Path
        A scenario, a scenario file or a built-in name.
    controller : Controller or str, optional
        A grip controller, stepped at the sensor rate on the measured forces
        (see :func:`slipguard.sim.closed_loop.simulate_closed_loop`); its
        command passes through the scenario's ``[actuator]``.  A name of
        :data:`slipguard.control.CONTROLLERS` builds one for the scenario
        (:func:`slipguard.control.resolve_controller`).
    mu : float, optional
        Friction estimate mu_hat of a controller given by name, > 0.
    tol : Tolerance
        Error tolerances of the integrator (the default meets the accuracy
        stated in docs/model.md; not used by the MuJoCo engine).
    engine : {"lugre", "mujoco"}
        ``"lugre"``: slipguard's own model and integrator.  ``"mujoco"``: the
        same inputs, sensor and ground-truth columns on MuJoCo's contact
        (:func:`slipguard.sim.mujoco.simulate_mujoco`, its default settings;
        docs/foreign-contacts.md), with ``x5`` NaN.

    Returns
    -------
    Run
        The output table of format v1, one row per sensor sample.
    """
    check_engine(engine)
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    if controller is not None or mu is not None:
        from slipguard.control.registry import resolve_controller

        if controller is None:
            msg = "mu is the friction estimate of a controller given by name, and no controller is given"
            raise ScenarioError(msg)
        controller = resolve_controller(controller, scenario, mu=mu)
    if engine == "mujoco":
        from slipguard.sim.mujoco import simulate_mujoco

        return simulate_mujoco(scenario, controller=controller)
    if controller is not None:
        from slipguard.sim.closed_loop import simulate_closed_loop

        return simulate_closed_loop(scenario, controller, tol=tol)
    return simulate_open_loop(scenario, tol)


def simulate_many(
    scenarios: Iterable[Scenario | str | Path],
    *,
    workers: int | None = None,
    tol: Tolerance = DEFAULT_TOLERANCE,
    engine: str = "lugre",
) -> list[Run]:
    """Simulate a batch of scenarios on threads (the integrator releases the GIL).

    Parameters
    ----------
    scenarios : iterable of Scenario, str or Path
        The scenarios.
    workers : int, optional
        Threads (default: the number of cores).
    tol : Tolerance
        Error tolerances of the integrator.
    engine : {"lugre", "mujoco"}
        The simulation engine (see :func:`simulate`).  MuJoCo runs are
        stepped from Python, so they run one after the other.

    Returns
    -------
    list of Run
        In the order of ``scenarios``.
    """
    check_engine(engine)
    items: Sequence[Scenario | str | Path] = list(scenarios)
    loaded = [s if isinstance(s, Scenario) else load_scenario(s) for s in items]
    if engine == "mujoco":
        return [simulate(s, engine=engine) for s in loaded]
    workers = workers or os.cpu_count() or 1
    if workers == 1 or len(loaded) <= 1:
        return [simulate(s, tol=tol) for s in loaded]
    with ThreadPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(lambda s: simulate(s, tol=tol), loaded))
