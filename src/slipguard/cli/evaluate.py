"""``slipguard evaluate SUITE... [--methods kf,cone,highpass,innovation] [--json metrics.json]``.

Simulate each scenario (files, folders, built-in names, or ``builtin`` for all
of them), give the detectors only ``t, ft, fn, base``, score them against the
ground truth (docs/format.md) and print one table per setting: with the
stand-in friction estimate (mu_d lowered by 2 %) and force only.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path

from slipguard.cli.evaluate_control import add_control_arguments, faults_from_args, run_control_cli
from slipguard.engines import ENGINES
from slipguard.errors import EstimationError
from slipguard.evaluation.names import SETTINGS

#: plain-text description of ``slipguard evaluate --help``
DESCRIPTION = """\
Simulate each scenario (files, folders, built-in names, or builtin for all
of them), give the detectors only t, ft, fn, base, score them against the
ground truth (docs/format.md) and print one table per setting: with the
stand-in friction estimate (mu_d lowered by 2 %) and force only.  With
--dropout, --gaps or --spikes the detectors see those sensor faults (lost
samples NaN, spikes added to ft and fn) and are scored against the true
slips all the same.  Columns:
events found, median and 95th-percentile delay (ms, negative: before the
slip), false alarms per minute.  Then, per setting, the sliding state,
velocity and displacement estimated behind the kf alarm (docs/detection.md,
section 11) against the true gross sliding, beside a baseline (the alarm as
the sliding state, the residual integrated over the object's mass):
samples that agree, sliding samples covered, median relative velocity error,
final displacement.

With --control: simulate the closed-loop scenarios with each grip
controller in the loop (mu_hat from --mu, or from exploring the exploration
scenarios) and print the control scores (gross slip, creep, grip force,
efficiency, lost or held), optionally with injected sensor faults.
Writes nothing unless --json is given."""

EPILOG = """\
example:
  slipguard evaluate ramp-to-slip hold-shake-noslip --methods kf,cone
  slipguard evaluate --control lift-and-shake --controllers kf,cone --mu 0.588"""


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "evaluate",
        help="score the slip detectors (or, with --control, the grip controllers) on simulated scenarios",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "suite",
        nargs="+",
        metavar="SUITE",
        help="scenario files, folders of them, built-in names, or builtin (every built-in scenario)",
    )
    p.add_argument(
        "--methods",
        default="kf,cone,highpass,innovation",
        help="comma-separated detection methods (default kf,cone,highpass,innovation)",
    )
    p.add_argument(
        "--setting",
        choices=(*SETTINGS, "both"),
        default="both",
        help="mu: with the stand-in mu_hat (mu_d lowered by 2 %%), force: force only, or both (default)",
    )
    p.add_argument("--json", metavar="PATH", help="also write the scores as JSON (default: printed only)")
    p.add_argument(
        "--engine",
        choices=ENGINES,
        default="lugre",
        help="simulate on slipguard's LuGre model (default) or on MuJoCo's contact (slipguard[mujoco]); "
        "with --control, MuJoCo's pressing motor is what the controller commands",
    )
    p.add_argument(
        "--dither",
        action="store_true",
        help="add the default grip dither to each scenario and score the dither method (force only, "
        "no mu_hat) against kf with mu_hat and the cone with the true mu_d, with its mu_hat "
        "against the truth; with --control: the dither's grip cost to the KF law and the law "
        "with a dither and no mu_hat (docs/dither.md)",
    )
    p.add_argument(
        "--dither-amplitude", type=float, metavar="N", help="with --dither: its amplitude in fn, N (default 0.06)"
    )
    p.add_argument(
        "--dither-frequency",
        type=float,
        metavar="HZ",
        help="with --dither (not --control): its frequency, Hz (default: from each contact's resonances)",
    )
    p.add_argument(
        "--dither-bandwidth",
        type=float,
        metavar="HZ",
        help="with --dither (not --control): the lock-in's corner, Hz (default: a third of the distance "
        "to the nearest stuck mode or to half the dither)",
    )
    add_control_arguments(p)
    p.set_defaults(func=run)


def _label_of(method: str, setting: str) -> str:
    """The method's label in the rows (``cone`` force only is the oracle)."""
    return "cone (oracle)" if method == "cone" and setting == "force" else method


def run(args: argparse.Namespace) -> int:
    from slipguard.evaluation.suite import evaluate, format_sliding_table, format_table, json_rows
    from slipguard.io.tables import check_outputs

    check_outputs(("--json", args.json))
    for flag in ("dither_amplitude", "dither_frequency", "dither_bandwidth"):
        v = getattr(args, flag)
        name = "--" + flag.replace("_", "-")
        if v is not None and not args.dither:
            msg = f"{name} goes with --dither"
            raise EstimationError(msg)
        if v is not None and not v > 0:
            msg = f"{name} must be > 0, got {v}"
            raise EstimationError(msg)
        if v is not None and flag != "dither_amplitude" and getattr(args, "control", False):
            msg = f"{name} is an option of the dithered detection (--dither without --control)"
            raise EstimationError(msg)
    control = getattr(args, "control", False)
    faults = faults_from_args(args)
    if args.dither and (faults is not None or args.delay is not None):
        msg = (
            "--dropout, --gaps, --spikes and --delay are not injected into the dithered runs "
            "(--dither): leave them out, or score the detectors or controllers without --dither"
        )
        raise EstimationError(msg)
    if args.dither:
        return _run_dither(args)
    if control:
        return run_control_cli(args)
    for flag, given in (
        ("--delay", args.delay is not None),
        ("--mu", args.mu is not None),
        ("--explore", args.explore),
    ):
        if given:
            msg = (
                f"{flag} is an option of --control (the closed loop); the detectors are scored with each "
                "scenario's mu_d lowered by 2 % and with no sensor delay"
            )
            raise EstimationError(msg)
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    if not methods:
        msg = "--methods is empty"
        raise EstimationError(msg)
    settings = SETTINGS if args.setting == "both" else (args.setting,)
    rows = evaluate(args.suite, methods, settings, engine=args.engine, faults=faults)
    if args.engine != "lugre":
        print(f"# runs simulated on {args.engine} (docs/foreign-contacts.md)\n")
    print("\n\n".join(format_table(rows, s, faults) for s in settings))
    behind = "kf" if "kf" in methods else methods[0]
    print("\n\n" + "\n\n".join(format_sliding_table(rows, s, _label_of(behind, s)) for s in settings))
    if args.json:
        extra = {} if faults is None else {"faults": dataclasses.asdict(faults)}
        out = [{**r, **extra} for r in json_rows(rows)]
        Path(args.json).write_text(json.dumps(out, indent=1) + "\n", encoding="utf-8")
    return 0


def _run_dither(args: argparse.Namespace) -> int:
    """``evaluate SUITE --dither [--control]``: the dithered suite's detection table, or the dither's grip cost."""
    from slipguard.evaluation import dither_scores as ds

    if args.engine == "mujoco":
        from slipguard.sim.mujoco import require_mujoco

        require_mujoco()  # (before any run: the error names the package and its install command)
    head = "" if args.engine == "lugre" else f"# runs simulated on {args.engine} (docs/foreign-contacts.md)\n\n"
    if getattr(args, "control", False):
        from slipguard.evaluation.control_scores import friction_estimate
        from slipguard.evaluation.suite import expand_suite

        closed = [s for s in expand_suite(args.suite) if s.actuator is not None]
        if not closed:
            msg = "no closed-loop scenario (with an [actuator]) among the given ones"
            raise EstimationError(msg)
        mu = friction_estimate(args.mu, args.explore, args.engine)
        rows = ds.grip_cost(closed, mu, args.engine)
        print(f"{head}mu_hat {mu:.4f} for the runs given one\n" + ds.format_grip_cost(rows))
    else:
        rows = ds.evaluate_dithered(
            args.suite, args.dither_amplitude, args.dither_frequency, args.dither_bandwidth, args.engine
        )
        print(head + ds.format_dithered(rows))
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1) + "\n", encoding="utf-8")
    return 0
