"""``slipguard evaluate --control``: its flags, the sensor faults they ask for, and the run that prints the table.

The scores themselves are :mod:`slipguard.evaluation.control_scores`.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path
from typing import TYPE_CHECKING

from slipguard.errors import EstimationError
from slipguard.evaluation.names import EXPLORATION

if TYPE_CHECKING:
    from slipguard.sim.closed_loop import SensorFaults

__all__ = ["add_control_arguments", "faults_from_args", "run_control_cli"]


def add_control_arguments(parser: argparse.ArgumentParser) -> None:
    """The flags of ``evaluate --control`` (the mode itself: :func:`run_control_cli`)."""
    g = parser.add_argument_group(
        "grip control (--control)",
        "the sensor faults (--dropout, --gaps, --gap-length, --spikes, --spike-size, --seed) also go into what "
        "the detectors see without --control",
    )
    g.add_argument(
        "--control",
        action="store_true",
        help="score the grip controllers on the closed-loop scenarios (default: score the detectors)",
    )
    g.add_argument(
        "--controllers",
        default="kf,increase-only,cone,constant",
        metavar="LIST",
        help="comma-separated grip controllers, among kf, kf-velocity (the KF law with its term on the estimated "
        "sliding velocity, docs/control.md), increase-only, cone, constant (default kf,increase-only,cone,constant)",
    )
    g.add_argument(
        "--mu",
        type=float,
        metavar="X",
        help="friction estimate mu_hat, dimensionless, > 0 (default: estimated by exploring --explore's scenarios)",
    )
    g.add_argument(
        "--explore",
        nargs="+",
        metavar="SCENARIO",
        help=f"exploration scenarios giving mu_hat (default: {' '.join(EXPLORATION)})",
    )
    g.add_argument(
        "--dropout",
        type=float,
        default=0.0,
        metavar="P",
        help="sensor faults: probability that a sample is lost (default 0)",
    )
    g.add_argument(
        "--gaps", type=float, default=0.0, metavar="PER_S", help="sensor faults: gaps per second (default 0)"
    )
    g.add_argument("--gap-length", type=float, default=0.02, metavar="S", help="length of each gap, s (default 0.02)")
    g.add_argument(
        "--spikes",
        type=float,
        default=0.0,
        metavar="P",
        help="sensor faults: probability that a sample is a spike (default 0)",
    )
    g.add_argument(
        "--spike-size", type=float, default=10.0, metavar="N", help="a spike adds +-N newtons to ft and fn (default 10)"
    )
    g.add_argument(
        "--delay",
        type=int,
        metavar="SAMPLES",
        help="sensor delay for every scenario, samples (default: each scenario's; the KF law is told it)",
    )
    g.add_argument("--seed", type=int, default=0, help="seed of the injected faults (default 0)")


def faults_from_args(args: argparse.Namespace) -> SensorFaults | None:
    """The :class:`SensorFaults` of ``evaluate --control``'s flags, or None when none is asked for."""
    from slipguard.sim.closed_loop import SensorFaults

    faults = SensorFaults(
        dropout=args.dropout,
        gap_rate=args.gaps,
        gap_length=args.gap_length,
        spike_rate=args.spikes,
        spike_size=args.spike_size,
        seed=args.seed,
    )
    return faults if faults.any else None


def run_control_cli(args: argparse.Namespace) -> int:
    """``slipguard evaluate --control SUITE... [--json out.json]``: print the table, write the rows."""
    from slipguard.evaluation.control_scores import evaluate_control, format_control_table
    from slipguard.sim.closed_loop import SensorFaults

    controllers = [c.strip() for c in str(args.controllers).split(",") if c.strip()]
    if not controllers:
        msg = "no controllers given; expected one name or more, separated by commas"
        raise EstimationError(msg)
    faults = faults_from_args(args)
    rows = evaluate_control(
        args.suite,
        controllers,
        args.mu,
        args.explore,
        getattr(args, "engine", "lugre"),
        faults=faults,
        delay=args.delay,
    )
    print(format_control_table(rows, faults))
    if getattr(args, "json", None):
        keys = (
            "scenario",
            "controller",
            "slip_mm",
            "creep_mm",
            "fn_mean",
            "fn_peak",
            "efficiency",
            "lost",
            "mu_hat",
            "delay",
            "lost_samples",
            "spikes",
        )
        extra = dataclasses.asdict(faults or SensorFaults())
        Path(args.json).write_text(
            json.dumps([{**{k: r[k] for k in keys}, "faults": extra} for r in rows], indent=1) + "\n", encoding="utf-8"
        )
    return 0
