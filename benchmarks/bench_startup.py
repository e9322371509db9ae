"""First run with an empty compiled-code cache against a warm one, and command start-up.

The same as ``slipguard bench --only startup``.

Run: ``python benchmarks/bench_startup.py [--quick]``.
"""

import sys

from slipguard.bench import format_rows
from slipguard.bench.startup import run

if __name__ == "__main__":
    print(format_rows(run(quick="--quick" in sys.argv)))
