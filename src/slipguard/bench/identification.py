"""Identification benchmark: a five-parameter fit of a 2 s log, against a Radau-driven fit.

Target (issue 5): fitting sigma0, sigma1, mu_s, mu_d and nu0 to a 2 s, 1 kHz
log of the default contact (the exploration ``explore-fn3``: the finger slid
at 3 mm/s over a fixed surface, 0.004 N noise) takes under 30 s on 2 cores.
The baseline, measured in the same run, is the same fit with scipy's
``solve_ivp`` Radau (rtol 1e-9, the project's reference) as its simulator:
the time of one Radau simulation of the log (measured on a prefix of the log,
scaled to its length: Radau restarts at every sample of the table inputs)
times the number of simulations the fit ran.
"""

from __future__ import annotations

import time
import warnings

import numpy as np

from slipguard.bench.common import BenchRow, best_time
from slipguard.estimation.identification import DEFAULT_FREE, fit, fit_scenario
from slipguard.io.logs import Log
from slipguard.scenario.loader import load_scenario
from slipguard.scenario.schema import Contact
from slipguard.sim.simulate import simulate

__all__ = ["exploration_log", "perturbed", "run"]


def exploration_log(duration: float = 2.0) -> tuple[Log, Contact]:
    """A simulated log of ``explore-fn3`` (base recorded) and the true contact."""
    scenario = load_scenario("explore-fn3").replace(duration=duration)
    r = simulate(scenario)
    return Log.from_arrays(r.t, r.ft, r.fn, r.base, source="explore-fn3"), scenario.contact


def perturbed(contact: Contact, free: tuple[str, ...], seed: int = 0) -> Contact:
    """The contact with each free parameter moved by 20-30 % up or down (seeded); mu_d kept <= mu_s."""
    rng = np.random.default_rng(seed)
    values = {n: getattr(contact, n) * (1.0 + rng.choice([-1.0, 1.0]) * rng.uniform(0.2, 0.3)) for n in free}
    mu_s = values.get("mu_s", contact.mu_s)
    if values.get("mu_d", contact.mu_d) > mu_s:
        values["mu_d"] = 0.95 * mu_s
    return contact.replace(**values)


def _radau_seconds(log: Log, contact: Contact, prefix: float) -> float:
    """Seconds Radau takes to simulate the whole log, from a timed prefix of ``prefix`` s."""
    from slipguard.sim.reference import reference_states

    n = int(np.searchsorted(log.t, log.t[0] + prefix)) + 1
    head = Log.from_arrays(log.t[:n], log.ft[:n], log.fn[:n], log.base[:n] if log.has_base else None)
    replay = fit_scenario(head, contact)
    t = np.asarray(replay.grip.components[0].params["t"], dtype=float)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        t0 = time.perf_counter()
        reference_states(replay, t)
        elapsed = time.perf_counter() - t0
    return elapsed * float(log.t[-1] - log.t[0]) / float(t[-1] - t[0])


def _one_simulation_seconds(log: Log, contact: Contact) -> float:
    """Seconds our integrator takes to simulate the whole log once (what each of the fit's evaluations runs)."""
    from slipguard.sim.simulate import integrate_states

    replay = fit_scenario(log, contact)
    t = np.asarray(replay.grip.components[0].params["t"], dtype=float)
    integrate_states(replay, t)
    return best_time(lambda: integrate_states(replay, t))


def run(quick: bool = False) -> list[BenchRow]:
    """The fit's wall time, its recovery error, and the Radau baseline."""
    log, truth = exploration_log(1.0 if quick else 2.0)
    start = perturbed(truth, DEFAULT_FREE, seed=0)
    head = Log.from_arrays(log.t[:200], log.ft[:200], log.fn[:200], log.base[:200])
    fit(head, start, free=("mu_d",), starts=1)  # compile
    t0 = time.perf_counter()
    result = fit(log, start, free=DEFAULT_FREE)
    elapsed = time.perf_counter() - t0
    radau = _radau_seconds(log, truth, 0.05 if quick else 0.1) * result.nfev
    floor = _one_simulation_seconds(log, truth) * result.nfev
    determined = [n for n in DEFAULT_FREE if result.well_determined[n]]
    worst = max((abs(result.estimates[n] / getattr(truth, n) - 1.0) for n in determined), default=float("nan"))
    duration = log.t[-1] - log.t[0]
    label = f"fit {len(DEFAULT_FREE)} parameters, {duration:g} s explore-fn3 log, {result.nfev} simulations"
    return [
        BenchRow(
            label,
            elapsed,
            "s",
            radau,
            "same fit, Radau simulator (estimated)",
            radau / elapsed,
            "< 30 s",
            elapsed < 30.0,
            floor,
            f"its {result.nfev} simulations alone",
            elapsed / floor,
        ),
        BenchRow(
            f"  worst error of the determined ({', '.join(determined)})",
            100.0 * worst,
            "%",
            target="<= 5 %",
            met=bool(worst <= 0.05),
        ),
        BenchRow(
            f"  poorly determined: {', '.join(n for n in DEFAULT_FREE if n not in determined) or 'none'}",
            float(len(DEFAULT_FREE) - len(determined)),
            "parameters",
            target="sigma1 (see docs)",
            met=not result.well_determined["sigma1"],
        ),
    ]
