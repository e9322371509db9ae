"""Parameter sweeps: a grid (or random draws) of scenarios, run on Dask, scored.

A sweep takes one scenario and varies some of its numbers: each ``vary``
item (``--vary`` on the command line) names a parameter and a range.  On a
grid, the points are the product of ``numpy.linspace(lo, hi, n)`` over the
parameters (the last one varies fastest); with ``samples=N`` they are ``N`` draws uniform in ``[lo, hi]``
from ``numpy.random.default_rng(seed)`` (whole-number parameters: uniform
integers in ``[lo, hi]``).  Each point is simulated, open loop and scored as
a detection run (as ``slipguard evaluate`` scores it, with the stand-in
friction estimate ``0.98 mu_d``), or, with a controller, closed loop and
scored as a control run.  The controller is a name (each point builds a
fresh one with ``0.98 mu_d``) or a factory, a callable that each point calls
with its scenario for a fresh controller (picklable, to run on Dask workers).

Parameter names address the scenario: ``contact.mu_s``, ``sensor.noise_t``,
``actuator.tau``, ``truth.utilisation``, ``duration``, or the bare field name
(``mu_s``, ``noise_t``, ``tau``): the names of the four sections do not
collide.  Every range is checked against the rule of the format for its field
before any work starts (one :class:`~slipguard.errors.ScenarioError`).  Rules
between two fields:

- ``mu_d <= mu_s``: when ``mu_s`` is varied and ``mu_d`` is not, a point whose
  ``mu_s`` falls below the scenario's ``mu_d`` runs with ``mu_d`` clamped down to
  ``mu_s`` (the row's ``mu_d`` column says so, and the result's notes); when both
  are varied, a point with ``mu_d > mu_s`` is an error.
- ``fn_min < fn_max`` (actuator): a point that breaks it is an error.

Reproducibility: the points (and random draws) are made up front, in one
process; each point's sensor noise is seeded from ``(seed, index)`` (or left
as the scenario's with ``common_noise=True``); results are ordered by index,
not completion.  The same seed gives the same table with any number of
workers, serially or on a cluster.

Dask is an optional extra (``pip install 'slipguard[sweep]'``).  Without it a
sweep runs serially in this process, with a warning; asking for a scheduler
address without it is an error.

The package, by job: :mod:`.spec` (the parameters and their rules, the
points and their scenarios), :mod:`.executors` (one point, serially or on
Dask), :mod:`.result` (:class:`SweepResult`); :func:`sweep` here runs them.
"""

from __future__ import annotations

import inspect
import time
import warnings
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from slipguard.errors import SlipguardError
from slipguard.evaluation.sweep.executors import CONNECT_TIMEOUT as CONNECT_TIMEOUT  # importable as before
from slipguard.evaluation.sweep.executors import (
    ControllerFactory,
    _distributed,
    _run_dask,
    _run_serial,
    built_controller,
    controller_label,
    run_point,
)
from slipguard.evaluation.sweep.executors import local_cluster as local_cluster
from slipguard.evaluation.sweep.executors import warm_up as warm_up
from slipguard.evaluation.sweep.result import CONTROL_COLUMNS, DETECTION_COLUMNS, SweepResult, _rows
from slipguard.evaluation.sweep.spec import (
    _ARG,
    ARGUMENT_NAMES,
    MAX_POINTS,
    PARAMETERS,
    SweepArgumentError,
    Vary,
    _as_vary,
    parse_vary,
    point_scenarios,
    resolve_name,
    sweep_points,
)
from slipguard.scenario import Scenario, load_scenario

__all__ = [
    "SweepArgumentError",
    "ARGUMENT_NAMES",
    "Vary",
    "SweepResult",
    "sweep",
    "parse_vary",
    "resolve_name",
    "sweep_points",
    "point_scenarios",
    "run_point",
    "PARAMETERS",
    "MAX_POINTS",
    "CONTROL_COLUMNS",
    "DETECTION_COLUMNS",
    "ControllerFactory",
]


def _check_mode(scenario: Scenario, method: str, controller: object) -> None:
    """Refuse an unknown method, an unknown controller name, and what is neither a name nor a factory."""
    from slipguard.estimation.detector import METHODS

    if method not in METHODS:
        msg = f"unknown detection method {method!r}; expected one of {', '.join(METHODS)}"
        raise SlipguardError(msg)
    if controller is None:
        return
    from slipguard.control.registry import CONTROLLER_NAMES

    names = ", ".join(CONTROLLER_NAMES)
    if isinstance(controller, str):
        if controller not in CONTROLLER_NAMES:
            msg = f"unknown controller {controller!r}; expected one of {names}"
            raise SlipguardError(msg)
        return
    what = "a factory called with each point's Scenario that returns a fresh controller"
    if callable(getattr(controller, "update", None)):  # a controller, or a controller's class
        kind = "class" if isinstance(controller, type) else "object"
        msg = (
            f"controller: a sweep builds a fresh controller for each point, so it takes a name ({names}) or "
            f"{what}, not a controller {kind} ({controller_label(controller)})"
        )
        raise SweepArgumentError(msg)
    if not callable(controller):
        msg = f"controller must be a name ({names}) or {what}; got {type(controller).__name__}"
        raise SweepArgumentError(msg)
    try:
        inspect.signature(controller).bind(scenario)
    except TypeError as exc:
        msg = (
            f"controller: the factory {controller_label(controller)} is called with one argument, the point's "
            f"Scenario, and cannot be ({exc})"
        )
        raise SweepArgumentError(msg) from exc
    except ValueError:  # a callable whose signature cannot be read: it is tried at the first point
        pass
    if method != "kf":
        msg = (
            f"method={method!r} would be ignored: it sets the detector of a controller given by name, and "
            "controller is a factory, which builds its own"
        )
        raise SweepArgumentError(msg)


def _check_factory(factory: ControllerFactory, scenario: Scenario) -> None:
    """Build the first point's controller twice, before any work: a controller each time, a fresh one each time."""
    if built_controller(factory, scenario) is built_controller(factory, scenario):
        msg = (
            f"controller: the factory {controller_label(factory)} returned the same object twice; each point "
            "needs a fresh controller (a controller keeps the state of the run it commands)"
        )
        raise SweepArgumentError(msg)


def _check_picklable(factory: ControllerFactory) -> None:
    """Refuse, before a cluster starts, a factory that cannot travel to the workers (Dask pickles by cloudpickle)."""
    import cloudpickle

    try:
        cloudpickle.dumps(factory)
    except Exception as exc:  # whatever stops the pickler, reported with its reason
        msg = (
            f"controller: the factory {controller_label(factory)} cannot be pickled for the Dask workers "
            f"({type(exc).__name__}: {exc}); make it picklable, or run the sweep serially with workers=0"
        )
        raise SweepArgumentError(msg) from exc


def _execute(
    scenarios: Sequence[Scenario],
    method: str,
    controller: str | ControllerFactory | None,
    progress: bool,
    scheduler: Any,
    workers: int | None,
    timeout: float | None,
) -> tuple[list[dict[str, Any]], dict[str, Any], list[str]]:
    notes: list[str] = []
    if workers == 0 and scheduler is None:
        return _run_serial(scenarios, method, controller, progress), {"backend": "serial", "workers": 0}, notes
    if _distributed() is None:
        if scheduler is not None:
            msg = f"{_ARG['scheduler']} needs Dask: pip install 'slipguard[sweep]'"
            raise SweepArgumentError(msg)
        note = "Dask is not installed (pip install 'slipguard[sweep]'): the sweep runs serially in this process"
        warnings.warn(note, RuntimeWarning, stacklevel=3)
        notes.append(note)
        return _run_serial(scenarios, method, controller, progress), {"backend": "serial", "workers": 0}, notes
    if controller is not None and not isinstance(controller, str):
        _check_picklable(controller)
    scores, timing = _run_dask(scenarios, method, controller, progress, scheduler, workers, timeout)
    backend = "dask-local" if scheduler is None else "dask"
    return scores, {"backend": backend, **timing}, notes


def sweep(
    scenario: Scenario | str | Path,
    vary: Mapping[str, Any] | Sequence[Vary | str],
    *,
    samples: int | None = None,
    seed: int = 0,
    controller: str | ControllerFactory | None = None,
    method: str = "kf",
    scheduler: Any = None,
    workers: int | None = None,
    progress: bool = True,
    common_noise: bool = False,
    timeout: float | None = None,
) -> SweepResult:
    """Run a grid (or random draws) of variations of a scenario and score each run.

    Parameters
    ----------
    scenario : Scenario, str or Path
        The base scenario (a file, a built-in name or a Scenario).
    vary : mapping or sequence
        The varied parameters: ``"NAME=LO:HI:N"`` strings or :class:`Vary`
        objects, or a mapping ``{name: (lo, hi, n) | value | "LO:HI:N"}``.
        Names as in :func:`resolve_name`; values in SI units.
    samples : int, optional
        ``samples`` random draws uniform in each range instead of the grid.
    seed : int
        Seed of the draws and of every point's sensor noise.
    controller : str or callable, optional
        Closed loop, scored as control runs, with this grip controller: a
        name (``"kf"``, ``"constant"``, ``"increase-only"``, ``"cone"``),
        built fresh at each point for its contact, sensor rate and actuator,
        with mu_hat = 0.98 mu_d of the point; or a factory, called with each
        point's :class:`~slipguard.scenario.Scenario` (and twice with the
        first one's, beforehand, as a check) that returns a fresh
        controller, an object with ``update(ft, fn, base)``.  On Dask
        workers the factory travels by pickle (cloudpickle, which takes
        functions, ``functools.partial`` objects, lambdas and closures).
        The rows name it by its ``__name__``.
        Default: open-loop detection runs.
    method : {"kf", "cone", "highpass", "innovation"}
        Detection method (of the controller's detector in closed loop; a
        factory's controller has its own, so only the default goes with one).
    scheduler : str or distributed.Client, optional
        Address of a running Dask scheduler (``"tcp://host:8786"``) or a
        Client; default: a local cluster of ``workers`` processes.
    workers : int, optional
        Worker processes of the local cluster, one thread each (default: the
        number of cores); ``0``: serially in this process, no Dask.
    progress : bool
        A progress bar on standard error.
    common_noise : bool
        The scenario's own sensor seed at every point instead of one drawn
        from ``(seed, index)``.
    timeout : float, optional
        Give up after this many seconds of waiting for results.

    Returns
    -------
    SweepResult
        One row per point, in index order.

    Raises
    ------
    ScenarioError
        A bad parameter name or range, or a point that breaks a rule of the format.
    SlipguardError
        An unknown method or controller, or a scheduler that cannot be reached
        (a :class:`SweepArgumentError`, naming ``controller``, for a factory
        that cannot be called with a scenario, that returns no controller or
        the same one twice, or that cannot be pickled for Dask, and for a
        controller object).
    """
    base = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    items = _as_vary(vary, samples is not None)
    _check_mode(base, method, controller)
    if workers is not None and workers < 0:
        msg = f"{_ARG['workers']} = {workers} must be >= 0 (0: serially, in this process)"
        raise SweepArgumentError(msg)
    points = sweep_points(items, samples, seed)
    scenarios, notes = point_scenarios(base, points, seed, common_noise)
    if controller is not None and not isinstance(controller, str):
        _check_factory(controller, scenarios[0])
    t0 = time.perf_counter()
    scores, info, more = _execute(scenarios, method, controller, progress, scheduler, workers, timeout)
    seconds = time.perf_counter() - t0
    info.setdefault("compute_seconds", seconds)
    clamped = any("mu_d clamped" in n for n in notes)
    rows = _rows(points, scenarios, scores, clamped)
    label = None if controller is None else controller_label(controller)
    meta = {
        "scenario": base.label,
        "method": method,
        "controller": label,
        "samples": samples,
        "seed": seed,
        "points": len(points),
        "common_noise": common_noise,
        "seconds": seconds,
        **info,
    }
    mode = "detection" if controller is None else "control"
    return SweepResult([v.name for v in items], rows, mode, meta, notes + more)
