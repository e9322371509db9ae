"""``slipguard warmup [--jobs N] [--quiet]``: compile the kernels now, not on first use.

The simulator, the detector and the baseline detectors are compiled once in
an environment (a new virtual environment, CI job or container), then loaded
from numba's cache; until then a run interprets them while a background
process compiles them.  Run this once after installing (e.g. in a Dockerfile)
so that no later command runs them interpreted or waits for them.  The
cache is next to the package's sources, or, when those are read only, in
``~/.cache/slipguard/numba`` (``NUMBA_CACHE_DIR`` overrides both).
"""

from __future__ import annotations

import argparse
import sys

#: plain-text description of ``slipguard warmup --help``
DESCRIPTION = """\
Compile the simulator, the detector and the baseline detectors now.  They
are compiled once in an environment (a new virtual environment, CI job or
container; some 20 s of processor time), then loaded from numba's cache;
until then a command runs them in the interpreter (same results, slower per
sample) and starts a background process that compiles them, and a job of
more than 50,000 samples waits for it.  Run this once after installing (e.g.
in a Dockerfile) so that no later command runs them interpreted or waits.
Setting SLIPGUARD_JIT=compile makes a command compile them itself instead.
The cache is next to the package's sources,
or, when those are read only, in ~/.cache/slipguard/numba (the environment
variable NUMBA_CACHE_DIR overrides both).  Prints the compile time of each
group of kernels."""

EPILOG = """\
example:
  slipguard warmup --jobs 2"""


def add_parser(sub: argparse._SubParsersAction[argparse.ArgumentParser]) -> None:
    p = sub.add_parser(
        "warmup",
        help="compile the kernels now (a first run compiles them otherwise)",
        description=DESCRIPTION,
        epilog=EPILOG,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--jobs", type=int, default=2, metavar="N", help="processes compiling at once, >= 1 (default 2)")
    p.add_argument(
        "--quiet", action="store_true", help="print nothing (default: each group as it compiles, then the times)"
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from slipguard.errors import SlipguardError
    from slipguard.warmup import KERNELS, warmup

    if args.jobs < 1:
        msg = f"--jobs must be >= 1, got {args.jobs}"
        raise SlipguardError(msg)
    echo = None if args.quiet else (lambda text: print(text, file=sys.stderr, flush=True))
    times = warmup(jobs=args.jobs, echo=echo)
    if not args.quiet:
        print("kernels ready: " + ", ".join(f"{name} {times[name]:.1f} s" for name in KERNELS))
    return 0
