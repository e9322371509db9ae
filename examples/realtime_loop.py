"""A 1 kHz slip-detection and grip-control loop on a log replayed in real time.

The "driver" here replays a force log sample by sample at its own rate,
standing in for a force sensor's driver: by default a log written by
simulating a built-in scenario (open loop: the controller's commands are
computed and timed, but cannot act on a recorded log), or any CSV log given
as an argument (read with :func:`slipguard.io.logs.read_log`).  Each tick the
loop reads one sample, steps the detector (:class:`slipguard.SlipDetector`)
and the grip controller (:class:`GripController`, when the installed
slipguard has it; otherwise the detector only, with a note), then sleeps to
the next tick.  Ticks are absolute deadlines ``t0 + (i + 1) / rate`` on
:func:`time.perf_counter`, so the loop does not drift when a step is slow.

It reports its own per-sample latency (the detector + controller step, us):
p50, p90, p99 and max, and deadline misses (ticks whose step finished after
their deadline).

Run::

    python examples/realtime_loop.py                     # 3 s of lift-and-shake
    python examples/realtime_loop.py --seconds 10 --scenario hold-shake-slip
    python examples/realtime_loop.py my_log.csv --contact ramp-to-slip --mu 0.58
    python examples/realtime_loop.py --seconds 0.3 --no-realtime   # as fast as possible
"""

from __future__ import annotations

import argparse
import math
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

import slipguard
from slipguard.io.logs import Log, read_log, write_log_csv


@dataclass
class ReplayDriver:
    """A force sensor's driver, replaying a log (looping when it runs out).

    Parameters
    ----------
    log : Log
        The recorded forces, N, and base position, m.
    """

    log: Log

    def read(self, i: int) -> tuple[float, float, float]:
        """The ``i``-th sample: ``(ft N, fn N, base m)``."""
        k = i % len(self.log)
        return float(self.log.ft[k]), float(self.log.fn[k]), float(self.log.base[k])


def _controller_class() -> Any:
    """``GripController`` if this slipguard has it, else None."""
    cls = getattr(slipguard, "GripController", None)
    if cls is not None:
        return cls
    try:
        from slipguard.control.grip import GripController
    except ImportError:
        return None
    return GripController


def make_log(args: argparse.Namespace, folder: Path) -> tuple[Log, Any]:
    """The log to replay and the scenario whose contact the detector is given."""
    contact_scenario = slipguard.load_scenario(args.contact or args.scenario)
    if args.log:
        return read_log(args.log), contact_scenario
    run = slipguard.simulate(slipguard.load_scenario(args.scenario))
    path = folder / f"{args.scenario}.csv"
    write_log_csv(path, run.t, run.ft, run.fn, base=run.base)
    return read_log(path), contact_scenario


class Step:
    """What runs every tick: the detector, and the controller when there is one.

    Parameters
    ----------
    scenario : Scenario
        Gives the contact (and the actuator, if any) the controller is designed for.
    rate : float
        Loop rate, Hz.
    mu : float
        Friction estimate mu_hat.
    method : str
        Detection method.
    noise : float
        Noise std on ft, N (known before the loop starts: see :func:`calibrate`).
    """

    def __init__(self, scenario: Any, rate: float, mu: float, method: str, noise: float) -> None:
        cls = _controller_class()
        self.controller = None
        self.detector = None
        if cls is not None:
            self.controller = cls(
                scenario.contact, rate=rate, mu=mu, method=method, actuator=scenario.actuator, noise=noise
            )
        else:
            self.detector = slipguard.SlipDetector(scenario.contact, rate=rate, mu=mu, method=method, noise=noise)
        self.alarms = 0
        self.cmd_min, self.cmd_max = math.inf, -math.inf

    @property
    def description(self) -> str:
        """What each tick runs, in words."""
        if self.controller is not None:
            return "detector + GripController"
        return "detector only (note: this slipguard has no GripController yet)"

    def __call__(self, ft: float, fn: float, base: float) -> None:
        """One tick on one sample (forces N, base m)."""
        if self.controller is not None:
            cmd = self.controller.update(ft, fn, base)
            alarm = self.controller.alarm
            self.cmd_min, self.cmd_max = min(self.cmd_min, cmd), max(self.cmd_max, cmd)
        else:
            alarm = self.detector.update(ft, fn, base)[2]
        self.alarms += bool(alarm)


def calibrate(log: Log, seconds: float = 0.1) -> float:
    """Noise std on ft, N, from the first ``seconds`` of the log (a driver's calibration at rest).

    Given to the detector up front, so that it does not estimate it online
    (which builds its filters on the 100th sample: a one-off stall of tens
    of milliseconds inside the loop).
    """
    from slipguard.estimation.detector import estimate_noise

    n = max(int(round(seconds * log.rate)), 8)
    return estimate_noise(log.ft[:n])


def warm_up(scenario: Any, rate: float, mu: float, method: str, noise: float, log: Log) -> None:
    """Load the compiled kernels before the loop (their first call costs milliseconds)."""
    step = Step(scenario, rate, mu, method, noise)
    for i in range(min(len(log), 300)):
        step(float(log.ft[i]), float(log.fn[i]), float(log.base[i]))


def loop(driver: ReplayDriver, step: Step, rate: float, n: int, realtime: bool) -> tuple[np.ndarray, np.ndarray, int]:
    """Run ``n`` ticks: the step latency of each (s), how late each step started (s), the deadline misses.

    Parameters
    ----------
    driver : ReplayDriver
        Where the samples come from.
    step : Step
        What runs every tick.
    rate : float
        Ticks per second, Hz.
    n : int
        Number of ticks.
    realtime : bool
        Sleep to each tick's deadline (else run as fast as possible; no misses counted).
    """
    period = 1.0 / rate
    latency, late = np.empty(n), np.zeros(n)
    misses = 0
    clock = time.perf_counter
    t0 = clock()
    for i in range(n):
        ft, fn, base = driver.read(i)
        start = clock()
        step(ft, fn, base)
        end = clock()
        latency[i] = end - start
        if realtime:
            late[i] = start - (t0 + i * period)
            deadline = t0 + (i + 1) * period
            if end > deadline:
                misses += 1
            else:
                time.sleep(deadline - end)
    return latency, late, misses


def report(latency: np.ndarray, late: np.ndarray, misses: int, realtime: bool, wall: float) -> str:
    """The latency percentiles (us), the wake-up lateness, the misses and the achieved rate."""
    us = 1e6 * latency
    p50, p90, p99 = np.percentile(us, [50, 90, 99])
    lines = [
        f"step latency over {len(us)} samples: p50 {p50:.1f} us, p90 {p90:.1f} us, "
        f"p99 {p99:.1f} us, max {us.max():.1f} us (at sample {int(us.argmax())})"
    ]
    if realtime:
        q = 1e6 * np.percentile(late, [50, 99])
        lines.append(
            f"wake-up lateness (step start after its tick): p50 {q[0]:.1f} us, p99 {q[1]:.1f} us, "
            f"max {1e6 * late.max():.1f} us"
        )
        lines.append(f"deadline misses: {misses} of {len(us)} ({100 * misses / len(us):.2f} %)")
    else:
        lines.append("deadline misses: not counted (--no-realtime: no sleeping)")
    lines.append(f"wall time {wall:.3f} s, {len(us) / wall:.0f} samples/s")
    return "\n".join(lines)


def parse(argv: list[str] | None) -> argparse.Namespace:
    """The command line."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("log", nargs="?", help="a CSV log (t, ft, fn[, base]) to replay; default: simulate --scenario")
    p.add_argument(
        "--scenario", default="lift-and-shake", help="built-in scenario to simulate (default lift-and-shake)"
    )
    p.add_argument("--contact", help="scenario giving the contact (default: --scenario)")
    p.add_argument("--mu", type=float, help="friction estimate mu_hat (default 0.98 * the contact's mu_d)")
    p.add_argument("--noise", type=float, help="noise std on ft, N (default: from the log's first 0.1 s)")
    p.add_argument("--method", default="kf", choices=("kf", "cone", "highpass", "innovation"))
    p.add_argument("--seconds", type=float, default=3.0, help="how long to run, s (default 3; the log loops)")
    p.add_argument("--no-realtime", action="store_true", help="do not sleep: run the ticks back to back")
    return p.parse_args(argv)


def main(argv: list[str] | None = None) -> int:
    """Build the log and the loop, run it, print the report."""
    args = parse(argv)
    with tempfile.TemporaryDirectory() as tmp:
        try:
            log, scenario = make_log(args, Path(tmp))
        except slipguard.SlipguardError as exc:
            print(f"realtime_loop: error: {exc}", file=sys.stderr)
            return 2
    rate = log.rate
    mu = args.mu if args.mu is not None else 0.98 * scenario.contact.mu_d
    n = max(int(round(args.seconds * rate)), 1)
    noise = args.noise if args.noise is not None else calibrate(log)
    warm_up(scenario, rate, mu, args.method, noise, log)
    step = Step(scenario, rate, mu, args.method, noise)
    mode = "no sleeping" if args.no_realtime else "real time"
    print(
        f"replaying {log.source} ({len(log)} samples at {rate:.0f} Hz) for {n} ticks, {mode}; "
        f"each tick: {step.description}"
    )
    t0 = time.perf_counter()
    latency, late, misses = loop(ReplayDriver(log), step, rate, n, not args.no_realtime)
    wall = time.perf_counter() - t0
    print(report(latency, late, misses, not args.no_realtime, wall))
    extra = f", fn_cmd in [{step.cmd_min:.2f}, {step.cmd_max:.2f}] N" if step.controller is not None else ""
    print(f"alarm on {step.alarms} samples{extra}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
