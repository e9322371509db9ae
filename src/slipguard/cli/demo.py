"""``slipguard demo [-o FOLDER]``: simulate and draw every built-in scenario, summarise them."""

from __future__ import annotations

import argparse
from pathlib import Path

from slipguard.demo import DEFAULT_FOLDER


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("demo", help="simulate and draw every built-in scenario", description=__doc__)
    p.add_argument("-o", "--output", type=Path, default=DEFAULT_FOLDER, metavar="FOLDER",
                   help=f"output folder (default: ./{DEFAULT_FOLDER})")  # fmt: skip
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from slipguard.demo import run_demo

    report = run_demo(args.output, progress=not args.no_progress)
    print(report.read_text(encoding="utf-8"))
    print(f"figures, tables and report in {report.parent}/ (report: {report})")
    return 0
