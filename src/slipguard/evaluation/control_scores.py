"""Control scores of docs/format.md and the grip efficiency (``slipguard evaluate --control``).

Per closed-loop run: the final ``gross_slip`` (mm; scored) with the final
``slip_disp`` beside it as the creep, the mean and peak of fn (N), whether the
object was lost (``gross_slip`` > 5 mm), and the **efficiency**: the mean fn
over the mean of the least grip that would hold the force the contact
transmits, ``|ft_true(t)| / (mu_d * mu_scale(t))``.  The controllers see only
what a robot has; the scores read the ground truth.

:func:`oracle_slip` bounds from below the slip of any force-only causal
controller with the same grip before the slip: it replays the KF controller
until the ground truth says the contact starts sliding, then commands
``fn_max`` (the fastest the actuator can raise the grip), which no controller
that learns of a slip from the forces can beat.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slipguard.control.protocol import Controller
from slipguard.errors import ScenarioError
from slipguard.evaluation.names import EXPLORATION
from slipguard.scenario import Scenario
from slipguard.sim import Run
from slipguard.sim.closed_loop import SensorFaults
from slipguard.sim.truth import LOST_MM

__all__ = [
    "LOST_MM",
    "EXPLORATION",
    "least_grip",
    "control_score",
    "closed_loop_run",
    "evaluate_control",
    "oracle_slip",
    "format_control_table",
    "friction_estimate",
    "with_delay",
]


def least_grip(run: Run) -> NDArray[np.float64]:
    """The least normal force that holds the transmitted force, ``|ft_true| / (mu_d mu_scale(t))``, N."""
    sc = run.scenario
    least: NDArray[np.float64] = np.abs(np.asarray(run.data["ft_true"], dtype=float)) / (
        sc.contact.mu_d * sc.mu_scale(run.data["t"])
    )
    return least


def control_score(run: Run, controller: str) -> dict[str, Any]:
    """The control scores of one closed-loop run.

    Parameters
    ----------
    run : Run
        A closed-loop run (its ground-truth columns are read).
    controller : str
        The controller's name, for the row.

    Returns
    -------
    dict
        ``scenario, controller, slip_mm, creep_mm, fn_mean (N), fn_peak (N),
        efficiency, lost``.
    """
    fn = np.asarray(run.data["fn_true"], dtype=float)
    slip = 1e3 * float(run.data["gross_slip"][-1])
    least = float(np.mean(least_grip(run)))
    return {
        "scenario": run.scenario.label,
        "controller": controller,
        "slip_mm": slip,
        "creep_mm": 1e3 * float(run.data["slip_disp"][-1]),
        "fn_mean": float(np.mean(fn)),
        "fn_peak": float(np.max(fn)),
        "efficiency": float(np.mean(fn)) / least if least > 0 else math.inf,
        "lost": bool(slip > LOST_MM),
    }


def friction_estimate(
    mu: float | None = None, explore_items: Sequence[str | Path] | None = None, engine: str = "lugre"
) -> float:
    """mu_hat: the given one, or the exploration of ``explore_items`` (default :data:`EXPLORATION`).

    Parameters
    ----------
    mu : float, optional
        A given friction estimate.
    explore_items : sequence, optional
        Exploration scenarios or logs.
    engine : {"lugre", "mujoco"}
        The simulator of the exploration scenarios (logs are read as they are).
    """
    from slipguard.control.grip import check_mu

    if mu is not None:
        return check_mu(mu, "mu")
    from slipguard.estimation.exploration import explore

    items: list[Any] = list(explore_items or EXPLORATION)
    if engine != "lugre":
        from slipguard.sim import simulate

        items = [simulate(i, engine=engine) if isinstance(i, (str, Path, Scenario)) else i for i in items]
    return check_mu(explore(items).mu, "the exploration's mu")


def with_delay(scenario: Scenario, delay: int | None) -> Scenario:
    """The scenario with its sensor ``delay`` (samples) replaced; ``None`` keeps it."""
    if delay is None:
        return scenario
    if isinstance(delay, bool) or not isinstance(delay, int) or delay < 0:
        msg = f"the sensor delay must be a whole number of samples >= 0, got {delay!r}"
        raise ScenarioError(msg)
    return dataclasses.replace(scenario, sensor=dataclasses.replace(scenario.sensor, delay=delay))


def closed_loop_run(
    scenario: Scenario | str | Path,
    controller: Controller | str,
    mu: float | None = None,
    *,
    engine: str = "lugre",
    faults: SensorFaults | None = None,
    delay: int | None = None,
    **kwargs: Any,
) -> Run:
    """Simulate a scenario with a controller (one given by name knows the actuator and the sensor's delay).

    Parameters
    ----------
    scenario : Scenario, str or Path
        The scenario (should have an ``[actuator]``).
    controller : Controller or {"kf", "constant", "increase-only", "cone"}
        The controller: an object, or a name (:func:`slipguard.control.resolve_controller`).
    mu : float, optional
        Friction estimate mu_hat of a controller given by name.
    engine : {"lugre", "mujoco"}
        The simulator the controller commands (:func:`slipguard.simulate`).
    faults : SensorFaults, optional
        Faults injected into the controller's sensor feed.
    delay : int, optional
        Sensor delay, samples (default: the scenario's); the KF law is told it.
    **kwargs
        Passed to a controller given by name.
    """
    from slipguard.control import resolve_controller
    from slipguard.scenario import load_scenario
    from slipguard.sim import simulate
    from slipguard.sim.closed_loop import simulate_closed_loop

    sc = with_delay(scenario if isinstance(scenario, Scenario) else load_scenario(scenario), delay)
    ctl = resolve_controller(controller, sc, mu=mu, **kwargs)
    if engine == "mujoco":
        from slipguard.sim.mujoco import simulate_mujoco

        return simulate_mujoco(sc, controller=ctl, faults=faults)
    if engine != "lugre":  # (simulate refuses an engine it does not know)
        return simulate(sc, controller=ctl, engine=engine)
    return simulate_closed_loop(sc, ctl, faults=faults)


class _Oracle:
    """The KF controller until sample ``switch``, then ``fn_max``."""

    def __init__(self, inner: Any, switch: int, fn_max: float) -> None:
        self.inner, self.switch, self.fn_max, self.i = inner, switch, fn_max, 0
        self.residual, self.alarm, self.mu_hat = math.nan, False, inner.mu_hat

    def update(self, ft: float, fn: float, base: float = 0.0) -> float:
        cmd = self.inner.update(ft, fn, base)
        self.residual, self.alarm, self.mu_hat = self.inner.residual, self.inner.alarm, self.inner.mu_hat
        i, self.i = self.i, self.i + 1
        return self.fn_max if i >= self.switch else cmd


def oracle_slip(scenario: Scenario | str | Path, mu: float) -> dict[str, Any]:
    """The least slip of a force-only causal controller with the KF law's grip before the slip.

    Runs the KF controller; at the first sample the ground truth marks
    sliding, the contact's state, and so the run up to there, is the same
    for every controller that has gripped like it (none can see a friction
    change before the contact slides); from that sample the oracle commands
    ``fn_max``, the fastest rise the actuator allows.

    Parameters
    ----------
    scenario : Scenario, str or Path
        A closed-loop scenario.
    mu : float
        Friction estimate mu_hat.

    Returns
    -------
    dict
        ``scenario``, ``onset`` (s; None without sliding), ``slip_mm`` (the
        oracle's final gross slip) and ``kf_slip_mm``.
    """
    from slipguard.control import GripController
    from slipguard.scenario import Actuator, load_scenario
    from slipguard.sim import simulate

    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    act = sc.actuator or Actuator()
    first = closed_loop_run(sc, "kf", mu)
    sliding = np.flatnonzero(np.asarray(first.data["sliding"]) > 0)
    kf = 1e3 * float(first.data["gross_slip"][-1])
    if sliding.size == 0:
        return {"scenario": sc.label, "onset": None, "slip_mm": 0.0, "kf_slip_mm": kf}
    i0 = int(sliding[0])
    oracle = _Oracle(GripController(sc.contact, rate=sc.sensor.rate, mu=mu, actuator=act), i0, act.fn_max)
    run = simulate(sc, controller=oracle)
    return {
        "scenario": sc.label,
        "onset": float(first.data["t"][i0]),
        "slip_mm": 1e3 * float(run.data["gross_slip"][-1]),
        "kf_slip_mm": kf,
    }


def _closed_loop(scenarios: Iterable[Scenario]) -> list[Scenario]:
    out = [s for s in scenarios if s.actuator is not None]
    if not out:
        msg = "no closed-loop scenario (one with an [actuator] table) in the suite"
        raise ScenarioError(msg)
    return out


def evaluate_control(
    suite: Iterable[str | Path | Scenario],
    controllers: Sequence[str] = ("kf", "increase-only", "cone", "constant"),
    mu: float | None = None,
    explore_items: Sequence[str | Path] | None = None,
    engine: str = "lugre",
    faults: SensorFaults | None = None,
    delay: int | None = None,
) -> list[dict[str, Any]]:
    """Score every controller on every closed-loop scenario of a suite.

    Parameters
    ----------
    suite : iterable
        Scenario files, folders, built-in names, ``builtin`` or Scenarios;
        those without ``[actuator]`` are skipped.
    controllers : sequence of str
        Controller names (:data:`slipguard.control.CONTROLLERS`).
    mu : float, optional
        Friction estimate (default: from the exploration).
    explore_items : sequence, optional
        Exploration scenarios or logs (default :data:`EXPLORATION`).
    engine : {"lugre", "mujoco"}
        The simulator of the closed loop and of the exploration scenarios.
    faults : SensorFaults, optional
        Faults injected into every controller's sensor feed (the same for each).
    delay : int, optional
        Sensor delay, samples, for every scenario (default: each scenario's).

    Returns
    -------
    list of dict
        One row per scenario and controller (:func:`control_score`), with
        ``mu_hat``, ``delay`` (samples) and the injected ``lost`` samples and ``spikes``.
    """
    from slipguard.control import check_controller
    from slipguard.evaluation.suite import expand_suite

    for c in controllers:
        check_controller(c)
    items = list(suite)
    scenarios = [s for s in items if isinstance(s, Scenario)]
    names = [s for s in items if not isinstance(s, Scenario)]
    scenarios += expand_suite(names) if names else []
    mu_hat = friction_estimate(mu, explore_items, engine)
    rows = []
    for sc in _closed_loop(scenarios):
        sc = with_delay(sc, delay)
        for c in controllers:
            run = closed_loop_run(sc, c, mu_hat, engine=engine, faults=faults)
            row = control_score(run, c)
            row.update(
                mu_hat=mu_hat,
                delay=sc.sensor.delay,
                lost_samples=run.stats.get("lost", 0),
                spikes=run.stats.get("spikes", 0),
            )
            rows.append(row)
    return rows


def format_control_table(rows: Sequence[dict[str, Any]], faults: SensorFaults | None = None) -> str:
    """Per scenario and controller: slip, creep, mean and peak fn, efficiency, lost (and the faults injected)."""
    head = (
        f"{'scenario':18s} {'controller':14s} {'slip mm':>8s} {'creep mm':>9s} {'fn mean':>8s} "
        f"{'fn peak':>8s} {'effic.':>7s} {'lost':>5s}"
    )
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(
            f"{r['scenario']:18s} {r['controller']:14s} {r['slip_mm']:8.3f} {r['creep_mm']:9.3f} "
            f"{r['fn_mean']:8.3f} {r['fn_peak']:8.3f} {r['efficiency']:7.2f} "
            f"{'yes' if r['lost'] else 'no':>5s}"
        )
    if rows:
        lines.append(
            f"mu_hat = {rows[0].get('mu_hat', math.nan):.4f}; slip = final gross slip (scored), creep = "
            f"final slip_disp; efficiency = mean fn / mean |ft_true|/(mu_d mu_scale)"
        )
        f = faults or SensorFaults()
        if f.any or any(r.get("delay", 0) for r in rows):
            lost = sorted({int(r.get("lost_samples", 0)) for r in rows})
            spikes = sorted({int(r.get("spikes", 0)) for r in rows})
            lines.append(
                f"sensor faults (seed {f.seed}): dropout {100 * f.dropout:g} %, {f.gap_rate:g} gaps/s of "
                f"{1e3 * f.gap_length:g} ms, spikes {100 * f.spike_rate:g} % of +-{f.spike_size:g} N, delay "
                f"{sorted({int(r.get('delay', 0)) for r in rows})} samples; lost samples per run "
                f"{lost[0]}-{lost[-1]}, spikes per run {spikes[0]}-{spikes[-1]}"
            )
    return "\n".join(lines)
