"""``slipguard scenarios``: list the built-in scenarios."""

from __future__ import annotations

import argparse

from slipguard.scenario import builtin_names, load_scenario


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("scenarios", help="list the built-in scenarios", description=__doc__)
    p.add_argument("--show", metavar="NAME", help="print one built-in scenario's file")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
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
