"""``slipguard simulate SCENARIO -o run.csv [--plot run.png] [--engine lugre|mujoco]``: one open-loop run."""

from __future__ import annotations

import argparse

from slipguard.engines import ENGINES


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("simulate", help="simulate a scenario, write its table", description=__doc__)
    p.add_argument("scenario", help="scenario file or built-in name")
    p.add_argument("-o", "--output", required=True, help="output table (.csv, or .parquet)")
    p.add_argument("--plot", metavar="PNG", help="also draw the run")
    p.add_argument("--engine", choices=ENGINES, default="lugre",
                   help="slipguard's LuGre model (default) or MuJoCo's contact (needs slipguard[mujoco])")  # fmt: skip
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
    print(f"{scenario.label} ({args.engine}): {len(result)} samples, {len(events)} slip event(s), "
          f"final gross slip {1e3 * result.gross_slip[-1]:.3f} mm -> {args.output}")  # fmt: skip
    return 0
