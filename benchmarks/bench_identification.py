"""Identification speed: a five-parameter fit of a 2 s log; the same as ``slipguard bench --only identification``.

Run: ``python benchmarks/bench_identification.py [--quick]``.
"""

import sys

from slipguard.bench import format_rows
from slipguard.bench.identification import run

if __name__ == "__main__":
    print(format_rows(run(quick="--quick" in sys.argv)))
