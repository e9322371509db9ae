"""``slipguard evaluate SUITE... [--methods kf,cone,highpass,innovation] [--json metrics.json]``.

Simulate each scenario (files, folders, built-in names, or ``builtin`` for all
of them), give the detectors only ``t, ft, fn, base``, score them against the
ground truth (docs/format.md) and print one table per setting: with the
stand-in friction estimate (mu_d lowered by 2 %) and force only.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from slipguard.cli.evaluate_control import add_control_arguments, run_control_cli
from slipguard.engines import ENGINES
from slipguard.errors import EstimationError
from slipguard.evaluation.suite import SETTINGS, evaluate, format_table

#: plain-text description of ``slipguard evaluate --help``
DESCRIPTION = """\
Simulate each scenario (files, folders, built-in names, or builtin for all
of them), give the detectors only t, ft, fn, base, score them against the
ground truth (docs/format.md) and print one table per setting: with the
stand-in friction estimate (mu_d lowered by 2 %) and force only.  Columns:
events found, median and 95th-percentile delay (ms, negative: before the
slip), false alarms per minute.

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
    p = sub.add_parser("evaluate", help="score the slip detectors (or, with --control, the grip controllers) on "
                       "simulated scenarios", description=DESCRIPTION, epilog=EPILOG,
                       formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    p.add_argument("suite", nargs="+", metavar="SUITE",
                   help="scenario files, folders of them, built-in names, or builtin (every built-in scenario)")
    p.add_argument("--methods", default="kf,cone,highpass,innovation",
                   help="comma-separated detection methods (default kf,cone,highpass,innovation)")
    p.add_argument("--setting", choices=(*SETTINGS, "both"), default="both",
                   help="mu: with the stand-in mu_hat (mu_d lowered by 2 %%), force: force only, "
                        "or both (default)")  # fmt: skip
    p.add_argument("--json", metavar="PATH", help="also write the scores as JSON (default: printed only)")
    p.add_argument("--engine", choices=ENGINES, default="lugre",
                   help="simulate on slipguard's LuGre model (default) or on MuJoCo's contact (slipguard[mujoco]); "
                        "with --control, MuJoCo's pressing motor is what the controller commands")  # fmt: skip
    add_control_arguments(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from slipguard.io.tables import check_outputs

    check_outputs(("--json", args.json))
    if getattr(args, "control", False):
        return run_control_cli(args)
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    if not methods:
        msg = "--methods is empty"
        raise EstimationError(msg)
    settings = SETTINGS if args.setting == "both" else (args.setting,)
    rows = evaluate(args.suite, methods, settings, engine=args.engine)
    if args.engine != "lugre":
        print(f"# runs simulated on {args.engine} (docs/foreign-contacts.md)\n")
    print("\n\n".join(format_table(rows, s) for s in settings))
    if args.json:
        Path(args.json).write_text(json.dumps(rows, indent=1) + "\n", encoding="utf-8")
    return 0
