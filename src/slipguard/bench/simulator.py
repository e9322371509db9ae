"""Simulator benchmarks: speed against scipy Radau, batch throughput, memory.

Targets (issue 2): the compiled integrator at least 100 times faster than
``solve_ivp`` Radau (rtol 1e-9) on the same 10 s run of the default contact,
at the accuracy of docs/model.md; ``simulate_many`` at 1000 simulated seconds
per wall-clock second on 2 cores; a 600 s run at 1 kHz within 200 MB.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
import warnings

import numpy as np
from numpy.typing import NDArray

from slipguard.bench.common import BenchRow, best_time
from slipguard.scenario.schema import Contact, Scenario, Sensor
from slipguard.scenario.signals import Component, Signal
from slipguard.sim.simulate import integrate_states, sample_times, simulate, simulate_many

__all__ = ["default_contact_run", "batch_scenarios", "run"]


def default_contact_run(duration: float = 10.0) -> Scenario:
    """The benchmark run: the default contact held, shaken, then let slip.

    A 0.8 N load is taken up in 0.4 s under a 2.5 N grip; the base is shaken
    at 2 Hz, 5 mm from 2 s; the grip is released at 0.5 N/s from 6 s, so the
    object slips before the end.
    """
    grip = Signal((Component("constant", {"value": 2.5}), Component("ramp", {"rate": -0.5, "start": 6.0})))
    load = Signal((Component("ramp", {"rate": 2.0, "stop": 0.4}),))
    base = Signal((Component("sine", {"amplitude": 0.005, "frequency": 2.0, "start": 2.0}),))
    return Scenario(
        duration=duration,
        contact=Contact(),
        sensor=Sensor(rate=1000.0, noise_t=0.004, noise_n=0.004),
        load=load,
        grip=grip,
        base=base,
        name="bench: hold, shake, release",
        source="<bench>",
    )


def batch_scenarios(n: int = 200, duration: float = 5.0, seed: int = 0) -> list[Scenario]:
    """``n`` varied runs of the default contact (grip, load, shaking, friction drawn at random)."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        hold = rng.uniform(0.2, 1.2)
        grip = Signal((Component("constant", {"value": rng.uniform(1.0, 4.0)}),))
        load = Signal((Component("ramp", {"rate": hold / rng.uniform(0.2, 1.0), "stop": 1.0}),))
        base = Signal()
        if rng.random() < 0.5:
            base = Signal(
                (
                    Component(
                        "sine",
                        {"amplitude": rng.uniform(0.001, 0.008), "frequency": rng.uniform(0.5, 4.0), "start": 1.0},
                    ),
                )
            )
        mu_s = rng.uniform(0.6, 1.0)
        contact = Contact(mu_s=mu_s, mu_d=mu_s * rng.uniform(0.6, 0.9))
        sensor = Sensor(rate=1000.0, noise_t=0.004, noise_n=0.004, seed=i)
        out.append(
            Scenario(
                duration=duration,
                contact=contact,
                sensor=sensor,
                load=load,
                grip=grip,
                base=base,
                name=f"batch-{i}",
                source="<bench>",
            )
        )
    return out


def _rhs_floor_seconds(states: np.ndarray, contact: Contact, steps: int, rejected: int) -> float:
    """Seconds of the right-hand sides a run's steps evaluate, alone in a compiled loop (the run's floor).

    RODAS4 evaluates the model six times per step tried and its Jacobian once
    per step taken; the floor evaluates :func:`~slipguard.sim.integrator.rhs_jac`
    as often, at the run's states, with nothing else around it.
    """
    import numba

    from slipguard.sim.integrator import pack_contact, rhs_jac

    @numba.njit(cache=False)
    def evaluate(states: NDArray[np.float64], p: NDArray[np.float64], n_rhs: int, n_jac: int) -> float:
        u = np.array([0.0, 0.0, 0.0, 0.8, 0.0, 2.5, 0.0, 1.0, 0.0])
        f, jac, ft = np.zeros(5), np.zeros((5, 5)), np.zeros(5)
        acc = 0.0
        m = states.shape[0]
        for i in range(n_rhs + n_jac):
            rhs_jac(0.0, states[i % m], p, u, f, jac, ft, i >= n_rhs)
            acc += f[4]
        return acc

    p = pack_contact(contact)
    evaluate(states[:2], p, 1, 1)
    return best_time(lambda: evaluate(states, p, 6 * (steps + rejected), steps))


def _speed_rows(quick: bool) -> list[BenchRow]:
    from slipguard.sim.reference import reference_states

    scenario = default_contact_run(3.0 if quick else 10.0)
    simulate(scenario)  # compile
    ours = best_time(lambda: simulate(scenario))
    t = sample_times(scenario)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        t0 = time.perf_counter()
        ref = reference_states(scenario, t)
        radau = time.perf_counter() - t0
    states, info = integrate_states(scenario, t)
    floor = _rhs_floor_seconds(np.ascontiguousarray(states), scenario.contact, info["steps"], info["rejected"])
    c = scenario.contact
    ft = c.k * (states[:, 0] - scenario.base(t)) + c.beta * (states[:, 1] - scenario.base.derivative(t))
    ft_ref = c.k * (ref[:, 0] - scenario.base(t)) + c.beta * (ref[:, 1] - scenario.base.derivative(t))
    err = float(np.max(np.abs(ft - ft_ref)))
    label = f"simulate, {scenario.duration:g} s default contact"
    return [
        BenchRow(
            label,
            ours,
            "s",
            radau,
            "solve_ivp Radau rtol 1e-9",
            radau / ours,
            ">= 100x",
            radau / ours >= 100,
            floor,
            f"its {6 * (info['steps'] + info['rejected']) + info['steps']} model evaluations alone",
            ours / floor,
        ),
        BenchRow("  accuracy: max |ft_true - Radau|", err, "N", target="<= 1e-3 N", met=err <= 1e-3),
    ]


def _batch_rows(quick: bool) -> list[BenchRow]:
    batch = batch_scenarios(40 if quick else 200)
    simulate_many(batch[:2])  # compile
    simulated = sum(s.duration for s in batch)
    t0 = time.perf_counter()
    simulate_many(batch, workers=1)
    serial = time.perf_counter() - t0
    workers = os.cpu_count() or 1
    t0 = time.perf_counter()
    simulate_many(batch, workers=workers)
    parallel = time.perf_counter() - t0
    rate, base = simulated / parallel, simulated / serial
    return [
        BenchRow(
            f"simulate_many, {len(batch)} x 5 s, {workers} threads",
            rate,
            "sim-s/s",
            base,
            "same batch on 1 thread",
            rate / base,
            ">= 1000 sim-s/s",
            rate >= 1000,
            workers * base,
            f"1 thread x {workers} (perfect scaling)",
            workers * base / rate,
        )
    ]


_MEMORY_CHILD = """
import json, sys
import numpy as np
from slipguard.bench.simulator import default_contact_run
from slipguard.sim.simulate import simulate

def status(key):
    with open("/proc/self/status") as fh:
        return next(int(line.split()[1]) for line in fh if line.startswith(key + ":"))

simulate(default_contact_run(1.0))
with open("/proc/self/clear_refs", "w") as fh:  # reset the high-water mark to the present RSS
    fh.write("5")
before = status("VmRSS")
run = simulate(default_contact_run(float(sys.argv[1])))
peak = status("VmHWM")
table = sum(np.asarray(v).nbytes for v in run.data.values())
print(json.dumps({"peak_mib": (peak - before) / 1024, "table_mib": table / 2**20, "rows": len(run)}))
"""


def _memory_rows(quick: bool) -> list[BenchRow]:
    duration = 60.0 if quick else 600.0
    out = subprocess.run(
        [sys.executable, "-c", _MEMORY_CHILD, str(duration)], capture_output=True, text=True, check=True
    )
    res = json.loads(out.stdout.strip().splitlines()[-1])
    peak = res["peak_mib"] * 1.048576  # MiB -> MB
    table = res["table_mib"] * 1.048576
    return [
        BenchRow(
            f"peak memory added by a {duration:g} s run at 1 kHz",
            peak,
            "MB",
            table,
            "its output table",
            None,
            "<= 200 MB",
            peak <= 200,
            table,
            "its output table",
            peak / table,
        )
    ]


def run(quick: bool = False) -> list[BenchRow]:
    """All simulator benchmarks (``quick``: shorter runs, for a smoke test)."""
    return _speed_rows(quick) + _batch_rows(quick) + _memory_rows(quick)
