"""Long logs: ``slipguard detect`` on a 3 M-row CSV against pyarrow read + write.

The same as ``slipguard bench --only logs``.

Run: ``python benchmarks/bench_logs.py [--quick]``.
"""

import sys

from slipguard.bench import format_rows
from slipguard.bench.logs import run

if __name__ == "__main__":
    print(format_rows(run(quick="--quick" in sys.argv)))
