"""Detector speed: streaming us/call and batch samples/s; the same as ``slipguard bench --only detector``.

Run: ``python benchmarks/bench_detector.py [--quick]``.
"""

import sys

from slipguard.bench import format_rows
from slipguard.bench.detector import run

if __name__ == "__main__":
    print(format_rows(run(quick="--quick" in sys.argv)))
