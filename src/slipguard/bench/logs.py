"""Long logs through ``slipguard detect``: time and peak memory against pyarrow reading and writing the same file.

A synthetic 1 kHz sensor log of 3 M rows (50 min; ``t, ft, fn, base``, 0.1 %
lost samples) is written as CSV.  The baseline is pyarrow reading that CSV
and writing a four-column CSV of the same length back, the floor of any
reader-detector-writer.  Every figure is measured in fresh processes (so that
peak memory is the process's own) and net of the same process on a 1000-row
log (interpreter start, imports, loading compiled code): ``slipguard detect``
read whole and in chunks of 250 000 rows (the default), and the baseline.  Peak memory is
given against the bytes of the log's columns (4 x 8 bytes a row).
``slipguard bench --only logs`` calls :func:`run`.
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from slipguard.bench.common import BenchRow
from slipguard.io.tables import write_csv

__all__ = ["run", "write_log"]

#: detect may take this many times pyarrow's read + write of the same CSV
TIME_TARGET = 4.0
#: and its peak memory (above a 1000-row run's) this many times the log's columns
MEMORY_TARGET = 6.0

_BASELINE = """
import sys, pyarrow as pa, pyarrow.csv as pcsv
table = pcsv.read_csv(sys.argv[1], convert_options=pcsv.ConvertOptions(include_columns=["t", "ft", "fn", "base"]))
out = pa.table({"t": table["t"], "residual": table["ft"], "statistic": table["fn"], "alarm": table["base"]})
pcsv.write_csv(out, sys.argv[2])
"""

#: run a command's code, then write the process's peak resident memory (VmHWM, kB) to the file in argv[1]
_PEAK = """
import runpy, sys
out = sys.argv.pop(1)
try:
    if sys.argv[1] == "-c":
        code = sys.argv.pop(2)
        sys.argv.pop(1)
        exec(compile(code, "<baseline>", "exec"), {"__name__": "__main__"})
    else:
        sys.argv.pop(1)
        from slipguard.cli.main import main
        status = main(sys.argv[1:])
        if status:
            raise SystemExit(status)
finally:
    with open("/proc/self/status") as fh:
        peak = next(line.split()[1] for line in fh if line.startswith("VmHWM"))
    with open(out, "w") as fh:
        fh.write(peak)
"""


def write_log(path: Path, n: int, seed: int = 0) -> None:
    """A 1 kHz log of ``n`` rows: a held object, slow load cycles, noise of 4 mN, 0.1 % lost samples.

    Parameters
    ----------
    path : Path
        The CSV file to write.
    n : int
        Rows.
    seed : int
        Seed of the noise and of the lost samples.
    """
    rng = np.random.default_rng(seed)
    t = np.arange(n) / 1000.0
    ft = 0.6 + 0.3 * np.sin(2 * np.pi * t / 20.0) + 0.004 * rng.standard_normal(n)
    fn = 2.0 + 0.004 * rng.standard_normal(n)
    lost = rng.random(n) < 1e-3
    ft[lost] = np.nan
    fn[lost] = np.nan
    write_csv(path, {"t": t, "ft": ft, "fn": fn, "base": np.zeros(n)})


def _measure(argv: list[str]) -> tuple[float, float]:
    """Wall time, s, and peak resident memory, MB, of one fresh process running ``argv``.

    ``argv`` is ``["-c", code, args...]`` or ``["slipguard", args...]``.  The
    peak is the process's own high-water mark (``VmHWM``), which, unlike the
    rusage of a forked child, does not count the parent's memory.
    """
    env = dict(os.environ, MPLBACKEND="Agg")
    with tempfile.TemporaryDirectory() as tmp:
        peak, err = Path(tmp) / "peak", Path(tmp) / "err"
        t0 = time.perf_counter()
        with err.open("w") as fh:
            code = subprocess.call(
                [sys.executable, "-c", _PEAK, str(peak), *argv], stdout=subprocess.DEVNULL, stderr=fh, env=env
            )
        wall = time.perf_counter() - t0
        if code != 0:
            msg = f"benchmark command failed: {' '.join(argv[:4])}: {err.read_text().strip()}"
            raise RuntimeError(msg)
        return wall, int(peak.read_text()) / 1024.0


def _detect(log: Path, out: Path, chunk: str) -> list[str]:
    return [
        "slipguard",
        "detect",
        str(log),
        "--contact",
        "ramp-to-slip",
        "--mu",
        "0.588",
        "-o",
        str(out),
        "--chunk-rows",
        chunk,
    ]


def _net(big: tuple[float, float], small: tuple[float, float]) -> tuple[float, float]:
    return big[0] - small[0], big[1] - small[1]


def run(quick: bool = False) -> list[BenchRow]:
    """Time and peak memory of ``slipguard detect`` on a long CSV log, against pyarrow read + write.

    Parameters
    ----------
    quick : bool
        300 000 rows instead of 3 000 000 (a smoke run).

    Returns
    -------
    list of BenchRow
        Detect read whole, detect in chunks of 250 000 rows (time and memory each).
    """
    n = 300_000 if quick else 3_000_000
    rows = []
    with tempfile.TemporaryDirectory(prefix="slipguard-bench-logs-") as tmp:
        folder = Path(tmp)
        big, small = folder / "big.csv", folder / "small.csv"
        write_log(big, n)
        write_log(small, 1000)
        columns_mb = 4 * 8 * n / 2**20
        out = folder / "out.csv"
        for chunk in ("0", "300"):  # each path's compiled code loaded (or compiled) once, outside the timings
            _measure(_detect(small, out, chunk))
        base = _net(_measure(["-c", _BASELINE, str(big), str(out)]), _measure(["-c", _BASELINE, str(small), str(out)]))
        for label, chunk in (("read whole", "0"), ("in chunks of 250 000 rows", "250000")):
            cost = _net(_measure(_detect(big, out, chunk)), _measure(_detect(small, out, chunk)))
            name = f"detect, {n / 1e6:g} M-row CSV, {label}"
            rows.append(
                BenchRow(
                    f"{name}: time",
                    cost[0],
                    "s",
                    base[0],
                    "pyarrow read + write of the same CSV",
                    base[0] / cost[0],
                    f"<= {TIME_TARGET:g}x the baseline",
                    cost[0] <= TIME_TARGET * base[0],
                    base[0],
                    "pyarrow read + write",
                    cost[0] / base[0],
                )
            )
            rows.append(
                BenchRow(
                    f"{name}: peak memory",
                    cost[1],
                    "MB",
                    columns_mb,
                    "the log's 4 columns",
                    columns_mb / cost[1],
                    f"<= {MEMORY_TARGET:g}x the columns",
                    cost[1] <= MEMORY_TARGET * columns_mb,
                    columns_mb,
                    "the columns",
                    cost[1] / columns_mb,
                )
            )
        rows.append(
            BenchRow(
                "pyarrow read + write peak memory (baseline)",
                base[1],
                "MB",
                columns_mb,
                "the log's 4 columns",
                columns_mb / base[1] if base[1] > 0 else None,
            )
        )
    return rows
