"""``slipguard detect LOG --contact SCENARIO [--method M] [--mu X] -o out.csv [--plot out.png]``.

Run a slip detector over a recorded log (columns ``t, ft, fn`` and optionally
``base``; other columns are ignored) with the contact parameters of a scenario
file's ``[contact]``; write ``t, residual, statistic, alarm``.
"""

from __future__ import annotations

import argparse

from slipguard.errors import EstimationError
from slipguard.estimation.detector import METHODS, detect
from slipguard.evaluation.scores import rising_edges
from slipguard.io.logs import add_log_arguments, log_from_args
from slipguard.io.tables import write_table
from slipguard.scenario import load_scenario


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("detect", help="detect slip in a recorded force log", description=__doc__,
                       formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    p.add_argument("log", help="the log (CSV, Parquet or ROS 2 bag)")
    p.add_argument("--contact", required=True, metavar="SCENARIO", help="scenario file or built-in name giving [contact]")
    p.add_argument("--method", choices=METHODS, default="kf", help="detector (default kf)")
    p.add_argument("--mu", type=float, help="friction estimate mu_hat (from exploration)")
    p.add_argument("--noise", type=float, help="noise std on ft, N (default: estimated from the log)")
    p.add_argument("-o", "--output", required=True, help="output table (.csv or .parquet)")
    p.add_argument("--plot", metavar="PNG", help="also draw forces, residual, statistic and alarms")
    add_log_arguments(p)
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    if args.mu is not None and not args.mu > 0:
        msg = f"--mu must be > 0, got {args.mu}"
        raise EstimationError(msg)
    contact = load_scenario(args.contact).contact
    log = log_from_args(args.log, args)
    result = detect(log, contact, args.method, args.mu, noise=args.noise)
    write_table(args.output, {"t": result.t, "residual": result.residual, "statistic": result.statistic,
                              "alarm": result.alarm.astype("int8")})  # fmt: skip
    if args.plot:
        result.plot(args.plot)
    edges = rising_edges(result.alarm)
    first = f", first at t = {result.t[edges[0]]:.3f} s" if edges.size else ""
    print(f"{args.log}: {len(result)} samples, method {args.method}, noise {1e3 * result.noise:.2f} mN, "
          f"{edges.size} alarm(s){first} -> {args.output}")  # fmt: skip
    return 0
