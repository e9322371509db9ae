"""``slipguard sweep SCENARIO --vary NAME=LO:HI:N ... [--controller C] [--method M] [--json out.json]``.

Vary some numbers of a scenario over a grid (the product of
``linspace(LO, HI, N)`` over every ``--vary``) or over ``--samples N`` random
draws uniform in ``[LO, HI]`` (seeded by ``--seed``), simulate every point
on a Dask cluster, and print one row of scores per point: detection runs by
default (events, found, median delay, false alarms per minute), closed-loop
runs with ``--controller`` (slip_mm, fn_mean, fn_peak, efficiency, lost).

Names: bare fields of [contact], [sensor], [actuator], [truth] (mu_s, sigma0,
noise_t, rate, tau, ...), dotted (contact.mu_s), or duration.  A point whose
mu_s falls below the scenario's mu_d runs with mu_d clamped to mu_s (unless
mu_d is varied too: then it is an error).  See docs/sweeps.md.

Dask is the optional extra ``slipguard[sweep]``; without it the sweep runs
serially in this process (with a note).  ``--workers 0`` runs serially too.
"""

from __future__ import annotations

import argparse
import sys

from slipguard.control.registry import CONTROLLER_NAMES
from slipguard.errors import ScenarioError, SlipguardError
from slipguard.estimation.methods import METHODS

#: plain-text description of ``slipguard sweep --help``
DESCRIPTION = """\
Vary some numbers of a scenario over a grid (the product of
linspace(LO, HI, N) over every --vary) or over --samples N random draws
uniform in [LO, HI] (seeded by --seed), simulate every point on a Dask
cluster, and print one row of scores per point: detection runs by default
(events, found, median delay, false alarms per minute), closed-loop runs
with --controller (slip_mm, fn_mean, fn_peak, efficiency, lost).

Names: bare fields of [contact], [sensor], [actuator], [truth] (mu_s,
sigma0, noise_t, rate, tau, ...), dotted (contact.mu_s), or duration.  A
point whose mu_s falls below the scenario's mu_d runs with mu_d clamped to
mu_s (unless mu_d is varied too: then it is an error).  See docs/sweeps.md.

Dask is the optional extra slipguard[sweep]; without it the sweep runs
serially in this process (with a note).  --workers 0 runs serially too.
Writes nothing unless --json is given."""

EPILOG = """\
example:
  slipguard sweep hold-shake-slip --vary mu_s=0.6:1.0:3 --workers 0
  slipguard sweep lift-and-shake --vary mu_s=0.6:1.0:2 --controller kf --workers 2 --json sweep.json"""


#: the flag of each argument of sweep() (the words of this command's messages)
_FLAGS = {"vary": "--vary", "samples": "--samples", "workers": "--workers", "scheduler": "--scheduler"}


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "sweep",
        help="run a grid of scenario variations on Dask and tabulate the scores",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("scenario", help="scenario file (TOML) or built-in name")
    p.add_argument(
        "--vary",
        action="append",
        default=[],
        metavar="NAME=LO:HI:N",
        help="required, at least one: a varied parameter, its range in the parameter's own SI unit and "
        "the number of values (repeat for a product grid); NAME=VALUE fixes one",
    )
    p.add_argument(
        "--controller",
        choices=CONTROLLER_NAMES,
        help="closed-loop runs with this grip controller (default: open-loop detection runs)",
    )
    p.add_argument("--method", choices=METHODS, default="kf", help="detection method (default kf)")
    p.add_argument(
        "--samples",
        type=int,
        metavar="N",
        help="N random draws uniform in each range instead of the grid (default: the grid)",
    )
    p.add_argument("--seed", type=int, default=0, help="seed of the draws and of each point's noise (default 0)")
    p.add_argument(
        "--common-noise",
        action="store_true",
        help="every point keeps the scenario's own sensor seed, the same noise realisation "
        "(default: a noise seed per point, from --seed)",
    )
    p.add_argument(
        "--scheduler",
        metavar="ADDRESS",
        help="a running Dask scheduler, e.g. tcp://host:8786 (default: start a local cluster)",
    )
    p.add_argument(
        "--workers",
        type=int,
        metavar="N",
        help="worker processes of the local cluster (default: cores; 0: serially, no Dask)",
    )
    p.add_argument(
        "--timeout",
        type=float,
        metavar="S",
        help="give up after S seconds of waiting for results (default: wait as long as it takes)",
    )
    p.add_argument(
        "--no-progress",
        action="store_true",
        help="no progress bar (default: a bar on standard error when it is a terminal)",
    )
    p.add_argument("--json", metavar="PATH", help="also write the result as JSON (default: printed only)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from slipguard.evaluation.sweep import SweepArgumentError, parse_vary, sweep
    from slipguard.io.tables import check_outputs

    check_outputs(("--json", args.json))
    if not args.vary:
        msg = "give at least one --vary NAME=LO:HI:N, e.g. --vary mu_s=0.5:1.0:6"
        raise SlipguardError(msg)
    if args.scheduler is not None and args.workers is not None:
        msg = "--workers applies to the local cluster; with --scheduler the cluster's workers run the sweep"
        raise SlipguardError(msg)
    progress = not args.no_progress and sys.stderr.isatty()
    try:
        vary = [parse_vary(v, samples=args.samples is not None) for v in args.vary]
        result = sweep(
            args.scenario,
            vary,
            samples=args.samples,
            seed=args.seed,
            controller=args.controller,
            method=args.method,
            scheduler=args.scheduler,
            workers=args.workers,
            progress=progress,
            common_noise=args.common_noise,
            timeout=args.timeout,
        )
    except SweepArgumentError as exc:  # the library names sweep()'s arguments; here they are flags
        raise ScenarioError(exc.worded(_FLAGS)) from None
    for note in _short_notes(result.notes):
        print(f"note: {note}", file=sys.stderr)
    m = result.meta
    what = f"controller {m['controller']}" if m["controller"] else f"method {m['method']}"
    print(f"# {m['scenario']}: {m['points']} points, {what}, {m['backend']} ({m['workers']} workers): {_timing(m)}")
    if args.json:
        result.to_json(args.json)
    print(result.table())
    return 0


def _timing(meta: dict[str, object]) -> str:
    text = f"{meta['compute_seconds']:.2f} s"
    if "startup_seconds" in meta:
        text += f" (+ {meta['startup_seconds']:.2f} s cluster start, {meta['warmup_seconds']:.2f} s worker warm-up)"
    return text


def _short_notes(notes: list[str], keep: int = 3) -> list[str]:
    if len(notes) <= keep:
        return notes
    return [*notes[:keep], f"... and {len(notes) - keep} more (see --json)"]
