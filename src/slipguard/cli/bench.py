"""``slipguard bench [--quick] [--only NAME] [--json out.json]``: speed and memory against baselines.

Every figure is printed with its floor measured in the same run (the least
the same work could cost: a trivial compiled call per streaming step, an
order-6 lfilter over the same array for the batch detector, the model's own
evaluations for the integrator, the warm run for a first run with an empty
compiled-code cache, ...) and its cost in floors ("x floor"); then beside a
baseline also measured in the same run (scipy's Radau, filterpy, one thread,
...) and the ratio between them, with the target it must meet.
"""

from __future__ import annotations

import argparse
import importlib
import json
from pathlib import Path

#: plain-text description of ``slipguard bench --help``
DESCRIPTION = """\
Measure the speed and memory of the simulator, the detector, the
identification, the log readers and start-up, and print one table per
group.  Every figure is printed with its floor measured in the same run (the
least the same work could cost: a trivial compiled call per streaming step,
an order-6 lfilter over the same array for the batch detector, the model's
own evaluations for the integrator, the warm run for a first run with an
empty compiled-code cache, ...) and its cost in floors ("x floor"); then
beside a baseline also measured in the same run (scipy's Radau, filterpy,
one thread, ...) and the ratio between them, with the target it must meet.
Lists the targets missed at the end.  Takes minutes; --quick is a smoke test."""

EPILOG = """\
example:
  slipguard bench --quick --only detector"""

#: benchmark modules of slipguard.bench, in the order they run
BENCHES = ("simulator", "detector", "sliding", "control", "identification", "logs", "startup")


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "bench",
        help="measure speed and memory against baselines",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--quick",
        action="store_true",
        help="shorter runs: a smoke test, targets not checked (default: full runs, targets checked)",
    )
    p.add_argument(
        "--only",
        choices=BENCHES,
        help="run one group of benchmarks (default: every group whose dependencies are installed)",
    )
    p.add_argument("--json", metavar="FILE", help="also write the rows as JSON (default: printed only)")
    p.set_defaults(func=run)


def _available() -> list[str]:
    names = []
    for name in BENCHES:
        try:
            importlib.import_module(f"slipguard.bench.{name}")
        except ModuleNotFoundError:
            continue
        names.append(name)
    return names


def run(args: argparse.Namespace) -> int:
    from slipguard.bench.common import BenchRow, format_rows
    from slipguard.io.tables import atomic_path, check_outputs

    check_outputs(("--json", args.json))
    rows: list[BenchRow] = []
    for name in [args.only] if args.only else _available():
        module = importlib.import_module(f"slipguard.bench.{name}")
        group = module.run(quick=args.quick)
        rows.extend(group)
        print(f"[{name}]\n{format_rows(group)}\n", flush=True)
    if args.json:
        with atomic_path(args.json) as tmp:
            Path(tmp).write_text(json.dumps([r.as_dict() for r in rows], indent=2))
    missed = [r.name for r in rows if r.met is False]
    if missed and not args.quick:
        print("targets missed: " + "; ".join(missed))
    return 0
