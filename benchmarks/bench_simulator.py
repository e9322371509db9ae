"""Simulator speed, batch throughput and memory; the same as ``slipguard bench --only simulator``.

Run: ``python benchmarks/bench_simulator.py [--quick]``.
"""

import sys

from slipguard.bench import format_rows
from slipguard.bench.simulator import run

if __name__ == "__main__":
    print(format_rows(run(quick="--quick" in sys.argv)))
