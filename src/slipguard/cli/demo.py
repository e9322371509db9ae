"""``slipguard demo [-o FOLDER]``: simulate, detect, explore and control on the built-in scenarios; draw, summarise."""

from __future__ import annotations

import argparse
from pathlib import Path

from slipguard.demo import DEFAULT_FOLDER

#: the one-line help (also in slipguard.cli.main.HELP)
HELP = "simulate, detect, explore and control on the built-in scenarios, draw and summarise"

#: plain-text description of ``slipguard demo --help``
DESCRIPTION = """\
The whole pipeline on the built-in scenarios, into one folder:
  1. simulate and draw every built-in scenario (one figure each);
  2. detect slip with the KF detector in every run that slips, scored
     against the ground truth (one figure each);
  3. estimate the friction coefficient from the exploration scenarios
     (explore.png), then hold a lifted, shaken object with the KF grip
     controller and the cone baseline (control-lift-and-shake.png).
Writes the figures, one table per step (.csv) and a report, summary.md,
which is also printed.  A first run also compiles the kernels (minutes;
see slipguard warmup)."""

EPILOG = """\
example:
  slipguard demo -o demo-output"""


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "demo", help=HELP, description=DESCRIPTION, epilog=EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    p.add_argument(
        "-o",
        "--output",
        type=Path,
        default=DEFAULT_FOLDER,
        metavar="FOLDER",
        help=f"output folder, created if missing (default: ./{DEFAULT_FOLDER})",
    )
    p.add_argument(
        "--no-progress", action="store_true", help="draw no progress bars (default: progress bars on standard error)"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from slipguard.demo import run_demo

    report = run_demo(args.output, progress=not args.no_progress)
    print(report.read_text(encoding="utf-8"))
    print(f"figures, tables and report in {report.parent}/ (report: {report})")
    return 0
