"""``slipguard scenarios``: list the built-in scenarios."""

from __future__ import annotations

import argparse

#: plain-text description of ``slipguard scenarios --help``
DESCRIPTION = """\
List the built-in scenarios: name, duration (s), open or closed loop (closed
loop: the file has an [actuator], for the grip controllers) and title.  Every
command that takes a SCENARIO accepts these names as well as a scenario file
(TOML, docs/format.md).  Writes nothing."""

EPILOG = """\
example:
  slipguard scenarios
  slipguard scenarios --show ramp-to-slip > my-scenario.toml"""


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "scenarios",
        help="list the built-in scenarios",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument(
        "--show",
        metavar="NAME",
        help="print that built-in scenario's TOML file to standard output (a start for your own) "
        "instead of the list (default: the list)",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from slipguard.scenario import builtin_names, load_scenario

    if args.show:
        from slipguard.scenario.loader import resolve

        text, _ = resolve(args.show)
        print(text, end="")
        return 0
    for name in builtin_names():
        sc = load_scenario(name)
        kind = "closed loop" if sc.actuator else "open loop"
        print(f"{name:20s} {sc.duration:6.1f} s  {kind:11s}  {sc.name}")
    return 0
