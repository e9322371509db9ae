"""Entry point of the ``slipguard`` command: dispatch to one module per command.

Each command module defines ``add_parser(subparsers)``, which registers its
sub-parser with ``func=run`` where ``run(args) -> int`` does the work.  A
:class:`~slipguard.errors.SlipguardError` becomes one message on standard
error and exit status 2.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from slipguard.errors import SlipguardError

#: the command modules, in the order ``--help`` lists them
COMMANDS = ("scenarios", "simulate", "demo", "bench", "detect", "evaluate", "sweep", "fit", "explore", "control")


def build_parser() -> argparse.ArgumentParser:
    """The argument parser with every command registered."""
    from slipguard import __version__

    parser = argparse.ArgumentParser(
        prog="slipguard",
        description="Simulate a fingertip contact, detect slip, estimate friction, control the grip.",
    )
    parser.add_argument("--version", action="version", version=f"slipguard {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        module = importlib.import_module(f"slipguard.cli.{name.replace('-', '_')}")
        module.add_parser(sub)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except SlipguardError as exc:
        print(f"slipguard {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # pragma: no cover - interactive
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
