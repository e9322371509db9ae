"""``slipguard simulate SCENARIO -o run.csv [--plot run.png] [--engine lugre|mujoco]``: one open-loop run."""

from __future__ import annotations

import argparse

from slipguard.engines import ENGINES

#: plain-text description of ``slipguard simulate --help``
DESCRIPTION = """\
Simulate one scenario open loop (the grip follows the file; for a grip
controller in the loop see "slipguard control") and write its table: the
measured t, ft, fn, base, the true forces, the states and the slip ground
truth (sliding, gross_slip; columns in docs/format.md).  Prints the number of
samples, the slip events and the final gross slip."""

EPILOG = """\
example:
  slipguard simulate ramp-to-slip -o run.csv --plot run.png"""


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "simulate",
        help="simulate a scenario, write its table",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("scenario", help="scenario file (TOML) or built-in name (see: slipguard scenarios)")
    p.add_argument(
        "-o",
        "--output",
        required=True,
        metavar="TABLE",
        help="output table, required: .csv, or .parquet (needs pyarrow); times in s, forces in N, positions in m",
    )
    p.add_argument("--plot", metavar="PNG", help="also draw the forces and the slip (default: no figure)")
    p.add_argument(
        "--engine",
        choices=ENGINES,
        default="lugre",
        help="slipguard's LuGre model (default) or MuJoCo's contact (needs slipguard[mujoco])",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from slipguard.io.tables import check_outputs, write_table
    from slipguard.scenario import load_scenario
    from slipguard.sim import simulate

    check_outputs(("-o", args.output), ("--plot", args.plot))
    scenario = load_scenario(args.scenario)
    result = simulate(scenario, engine=args.engine)
    write_table(args.output, result.data)
    if args.plot:
        result.plot(args.plot)
    events = result.events()
    print(
        f"{scenario.label} ({args.engine}): {len(result)} samples, {len(events)} slip event(s), "
        f"final gross slip {1e3 * result.gross_slip[-1]:.3f} mm -> {args.output}"
    )
    return 0
