"""Open-loop simulation of a scenario: integrate, then add sensor and truth columns."""

from __future__ import annotations

import os
from collections.abc import Iterable, Sequence
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from slipguard.model.lugre import friction_force, stribeck
from slipguard.scenario.loader import load_scenario
from slipguard.scenario.schema import Scenario
from slipguard.scenario.signals import pack
from slipguard.sim.integrator import force_gains, integrate, pack_contact
from slipguard.sim.run import Run
from slipguard.sim.sensor import apply_sensor
from slipguard.sim.truth import cumulative_trapezoid, sliding_flags, utilisation_and_sliding_velocity

__all__ = ["simulate", "simulate_many", "sample_times", "integrate_states", "DEFAULT_RTOL", "DEFAULT_FORCE_TOL"]

#: relative tolerance of the integrator
DEFAULT_RTOL = 1e-6
#: absolute tolerance, in newtons of force per state (scaled by force_gains)
DEFAULT_FORCE_TOL = 1e-6


def sample_times(scenario: Scenario) -> NDArray[np.float64]:
    """t = i / rate from 0 through the duration, s."""
    return np.arange(scenario.n_samples) / scenario.sensor.rate


def _stops(scenario: Scenario, t_end: float) -> NDArray[np.float64]:
    points = {t_end}
    for sig in (scenario.base, scenario.load, scenario.grip, scenario.mu_scale):
        points.update(b for b in sig.breakpoints() if 0.0 < b < t_end)
    return np.array(sorted(points))


def integrate_states(
    scenario: Scenario, t: NDArray[np.float64] | None = None, rtol: float = DEFAULT_RTOL,
    force_tol: float = DEFAULT_FORCE_TOL,
) -> tuple[NDArray[np.float64], dict[str, int]]:
    """The model states x1..x5 at the sample times (prescribed states filled in).

    Parameters
    ----------
    scenario : Scenario
        What to integrate (open loop).
    t : ndarray, optional
        Output times, s (default: the sample times).
    rtol : float
        Relative tolerance of the integrator.
    force_tol : float
        Absolute tolerance in newtons, turned into one per state.

    Returns
    -------
    states : ndarray, shape (n, 5)
    stats : dict
        ``steps`` and ``rejected``.
    """
    t = sample_times(scenario) if t is None else np.asarray(t, dtype=float)
    p = pack_contact(scenario.contact)
    packed = [pack(s) for s in (scenario.base, scenario.load, scenario.grip, scenario.mu_scale)]
    sig_c = tuple(c for c, _ in packed)
    sig_t = tuple(tb for _, tb in packed)
    atol = force_tol / force_gains(p)
    h_max = 0.05
    states, steps, rejected = integrate(t, _stops(scenario, float(t[-1])), p, sig_c, sig_t, rtol, atol, h_max)
    if scenario.contact.rigid_pad:
        states[:, 0] = scenario.base(t)
        states[:, 1] = scenario.base.derivative(t)
    if scenario.contact.fixed_object:
        states[:, 2:4] = 0.0
    return states, {"steps": int(steps), "rejected": int(rejected)}


def _columns(scenario: Scenario, t: NDArray[np.float64], x: NDArray[np.float64]) -> dict[str, NDArray]:
    c = scenario.contact
    base = scenario.base(t)
    fn_true = scenario.grip(t)
    v = x[:, 1] - x[:, 3]
    s = np.where(fn_true > 0, stribeck(v, fn_true * scenario.mu_scale(t), c.mu_s, c.mu_d, c.nu0), 0.0)
    if c.rigid_pad:
        ft_true = -friction_force(v, x[:, 4], s, c.sigma0, c.sigma1, c.sigma2)
    else:
        ft_true = c.k * (x[:, 0] - base) + c.beta * (x[:, 1] - scenario.base.derivative(t))
    ft, fn = apply_sensor(ft_true, fn_true, scenario.sensor)
    rho, w = utilisation_and_sliding_velocity(v, x[:, 4], s, c.sigma0)
    sliding = sliding_flags(rho, w, scenario.truth)
    data: dict[str, NDArray] = {"t": t, "ft": ft, "fn": fn, "ft_true": ft_true, "fn_true": fn_true,
                                "load": scenario.load(t), "base": base}  # fmt: skip
    for i in range(5):
        data[f"x{i + 1}"] = x[:, i]
    data["v_rel"] = v
    data["rho"] = rho
    data["w"] = w
    data["slip_disp"] = cumulative_trapezoid(np.abs(w), t)
    data["sliding"] = sliding
    data["gross_slip"] = cumulative_trapezoid(np.abs(w) * sliding, t)
    return data


def simulate(scenario: Scenario | str | Path, *, rtol: float = DEFAULT_RTOL) -> Run:
    """Simulate a scenario in open loop.

    Parameters
    ----------
    scenario : Scenario, str or Path
        A scenario, a scenario file or a built-in name.
    rtol : float
        Relative tolerance of the integrator (the default meets the accuracy
        stated in docs/model.md).

    Returns
    -------
    Run
        The output table of format v1, one row per sensor sample.
    """
    if not isinstance(scenario, Scenario):
        scenario = load_scenario(scenario)
    t = sample_times(scenario)
    states, stats = integrate_states(scenario, t, rtol=rtol)
    return Run(scenario, _columns(scenario, t, states), stats)


def simulate_many(
    scenarios: Iterable[Scenario | str | Path], *, workers: int | None = None, rtol: float = DEFAULT_RTOL
) -> list[Run]:
    """Simulate a batch of scenarios on threads (the integrator releases the GIL).

    Parameters
    ----------
    scenarios : iterable of Scenario, str or Path
        The scenarios.
    workers : int, optional
        Threads (default: the number of cores).
    rtol : float
        Relative tolerance of the integrator.

    Returns
    -------
    list of Run
        In the order of ``scenarios``.
    """
    items: Sequence[Scenario | str | Path] = list(scenarios)
    loaded = [s if isinstance(s, Scenario) else load_scenario(s) for s in items]
    workers = workers or os.cpu_count() or 1
    if workers == 1 or len(loaded) <= 1:
        return [simulate(s, rtol=rtol) for s in loaded]
    with ThreadPoolExecutor(max_workers=workers) as pool:
        return list(pool.map(lambda s: simulate(s, rtol=rtol), loaded))
