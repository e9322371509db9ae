"""Entry point of the ``slipguard`` command: dispatch to one module per command.

Each command module defines ``add_parser(subparsers)``, which registers its
sub-parser with ``func=run`` where ``run(args) -> int`` does the work.  A
:class:`~slipguard.errors.SlipguardError` becomes one message on standard
error (the parameters it names spelled as this command line's options,
:func:`slipguard.cli.flags.as_flags`) and exit status 2.

Only the module of the command being run is imported (the others are listed
by name and one-line help from :data:`HELP`), and the command modules import
numba, scipy and matplotlib inside ``run``, so ``slipguard CMD --help`` and
light commands start in well under a second.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from slipguard.errors import SlipguardError

#: the commands, in the order ``--help`` lists them, with the one-line help each
#: module's ``add_parser`` gives (a test checks that the two agree)
HELP = {
    "scenarios": "list the built-in scenarios",
    "simulate": "simulate a scenario, write its table",
    "demo": "simulate, detect, explore and control on the built-in scenarios, draw and summarise",
    "warmup": "compile the kernels now (a first run compiles them otherwise)",
    "bench": "measure speed and memory against baselines",
    "detect": "detect slip in a recorded force log",
    "evaluate": "score the slip detectors (or, with --control, the grip controllers) on simulated scenarios",
    "sweep": "run a grid of scenario variations on Dask and tabulate the scores",
    "fit": "fit contact parameters to a recorded log",
    "explore": "estimate the friction coefficient by exploration",
    "control": "simulate a scenario with a grip controller in the loop",
}
#: the command modules, in the order ``--help`` lists them
COMMANDS = tuple(HELP)

#: the example section of ``slipguard --help``
EPILOG = """\
example:
  slipguard demo
  slipguard simulate ramp-to-slip -o run.csv --plot run.png
  slipguard detect run.csv --contact ramp-to-slip --mu 0.588 -o alarms.csv"""


def _command_of(argv: Sequence[str]) -> str | None:
    """The command named on the line (the first word that is one), or None."""
    for word in argv:
        if word in HELP:
            return word
        if not word.startswith("-"):
            return None
    return None


def build_parser(only: str | None = None, *, every: bool = True) -> argparse.ArgumentParser:
    """The argument parser.

    Parameters
    ----------
    only : str, optional
        The command whose module is imported and whose full sub-parser is
        registered; the others get a stub (name and help).
    every : bool
        With ``only`` None: register every command's full sub-parser
        (imports every command module) when True, only stubs when False.
    """
    from slipguard import __version__

    parser = argparse.ArgumentParser(
        prog="slipguard",
        description="Simulate a fingertip contact, detect slip, estimate friction, control the grip.\n"
        "slipguard COMMAND --help shows a command's options, their defaults and an example.",
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--version", action="version", version=f"slipguard {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        if name == only or (only is None and every):
            module = importlib.import_module(f"slipguard.cli.{name.replace('-', '_')}")
            module.add_parser(sub)
        else:
            sub.add_parser(name, help=HELP[name])
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status."""
    argv = sys.argv[1:] if argv is None else list(argv)
    parser = build_parser(_command_of(argv), every=False)
    args = parser.parse_args(argv)
    try:
        return int(args.func(args) or 0)
    except SlipguardError as exc:
        from slipguard.cli.flags import as_flags

        print(f"slipguard {args.command}: error: {as_flags(str(exc))}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:  # pragma: no cover - interactive
        return 130


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
