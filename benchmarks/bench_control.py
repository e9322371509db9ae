"""The grip controller's cost per sample with its velocity term against without it.

The same as ``slipguard bench --only control``.

Run: ``python benchmarks/bench_control.py [--quick]``.
"""

import sys

from slipguard.bench import format_rows
from slipguard.bench.control import run

if __name__ == "__main__":
    print(format_rows(run(quick="--quick" in sys.argv)))
