"""``slipguard fit LOG --contact INITIAL.toml --free sigma0,sigma1,... [-o fitted.toml] [--report fit.png]``.

Fits the free parameters of the contact to a recorded log by nonlinear least
squares (see docs/identification.md).  INITIAL is a scenario file or a
built-in name: its ``[contact]`` is the starting point and gives the fixed
parameters (its ``[sensor]`` rate does not matter, the log's times are used).
Prints each estimate with its standard error and whether the log determines
it; writes INITIAL with the fitted ``[contact]`` (or, with ``--replay``, a
scenario that replays the log's inputs) atomically.
"""

from __future__ import annotations

import argparse
import os
import tempfile
from pathlib import Path

from slipguard.errors import SlipguardError
from slipguard.estimation.identification import DEFAULT_FREE, FITTABLE, FN_CUTOFF, fit
from slipguard.io.logs import add_log_arguments, log_from_args
from slipguard.io.tables import atomic_path
from slipguard.scenario import load_scenario


def add_parser(sub: argparse._SubParsersAction) -> None:  # type: ignore[type-arg]
    p = sub.add_parser("fit", help="fit contact parameters to a recorded log", description=__doc__,
                       formatter_class=argparse.RawDescriptionHelpFormatter)  # fmt: skip
    p.add_argument("log", help="the log (CSV, Parquet or ROS 2 bag; columns t, ft, fn, and base and/or load)")
    p.add_argument("--contact", required=True, metavar="INITIAL",
                   help="scenario file or built-in name whose [contact] is the start and the fixed values")
    p.add_argument("--free", default=",".join(DEFAULT_FREE),
                   help=f"comma-separated free parameters, among {', '.join(FITTABLE)} "
                        f"(default {','.join(DEFAULT_FREE)})")  # fmt: skip
    p.add_argument("-o", "--output", metavar="TOML", help="write the scenario with the fitted [contact]")
    p.add_argument("--replay", action="store_true",
                   help="with -o: write the log's inputs as table signals instead of INITIAL's (replays the fit)")
    p.add_argument("--report", metavar="PNG", help="draw measured and simulated ft, and the residual")
    p.add_argument("--fn-cutoff", type=float, default=FN_CUTOFF, metavar="HZ",
                   help=f"zero-phase low-pass on the measured fn, Hz; 0: raw samples (default {FN_CUTOFF:g})")
    p.add_argument("--starts", type=int, default=3, help="starting points (default 3; see docs/identification.md)")
    add_log_arguments(p)
    p.set_defaults(func=run)


def _check_outputs(args: argparse.Namespace) -> None:
    """Refuse before fitting an output that could not be written (no fit wasted, no partial output)."""
    for flag, value in (("-o", args.output), ("--report", args.report)):
        if value is None:
            continue
        folder = Path(value).parent
        if not folder.is_dir():
            msg = f"{value}: folder {folder} does not exist ({flag})"
            raise SlipguardError(msg)


def run(args: argparse.Namespace) -> int:
    _check_outputs(args)
    initial = load_scenario(args.contact)
    log = log_from_args(args.log, args)
    cutoff = args.fn_cutoff if args.fn_cutoff and args.fn_cutoff > 0 else None
    result = fit(log, initial.contact, args.free, fn_cutoff=cutoff, starts=args.starts)
    text = result.to_scenario_toml(None if args.replay else initial)
    report_tmp = None
    if args.report:  # drawn first, beside the target, so that a failure leaves neither file
        suffix = Path(args.report).suffix or ".png"
        fd, name = tempfile.mkstemp(prefix=".fit-report.", suffix=suffix, dir=Path(args.report).parent)
        os.close(fd)
        report_tmp = Path(name)
        result.plot(report_tmp)
    try:
        if args.output:
            with atomic_path(args.output) as tmp:
                Path(tmp).write_text(text, encoding="utf-8")
        if report_tmp is not None:
            report_tmp.replace(args.report)
    finally:
        if report_tmp is not None:
            report_tmp.unlink(missing_ok=True)
    print(f"{log.source}: fit of {', '.join(result.free)} on {result.n_samples} samples")
    print(result.summary())
    if args.output:
        print(f"fitted scenario -> {args.output}")
    if args.report:
        print(f"report -> {args.report}")
    return 0
