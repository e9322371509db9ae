"""First-run and start-up cost of the command line, each against its floor measured in the same run.

- A first run with an empty compiled-code cache (a new virtual environment,
  CI job or container): ``slipguard simulate``, ``detect`` and ``control`` of
  one scenario each, in fresh processes with ``NUMBA_CACHE_DIR`` pointing at an
  empty temporary folder; its floor is the same three commands once the cache
  is warm.  Target: at most 3x.
- Start-up of light commands (``slipguard scenarios``, ``slipguard detect
  --help``); the floor is the interpreter starting (``python -c pass``).
  Target: under 1 s.

Every figure is a whole process's wall time, the best of the repeats.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path

from slipguard.bench.common import BenchRow

__all__ = ["run", "commands_seconds"]

#: the first-run benchmark: simulate, detect and control of one scenario each (run in this order)
FIRST_RUN = (
    ("simulate", "ramp-to-slip", "-o", "run.csv"),
    ("detect", "run.csv", "--contact", "ramp-to-slip", "--mu", "0.588", "-o", "alarms.csv"),
    ("control", "lift-and-shake", "--mu", "0.55", "-o", "cl.csv"),
)


def commands_seconds(commands: Sequence[Sequence[str]], cache: Path, folder: Path) -> float:
    """Wall time of ``slipguard`` commands run one after the other, each in a new process, s.

    Parameters
    ----------
    commands : sequence of sequences of str
        The argument lists (without ``slipguard``).
    cache : Path
        The compiled-code cache the processes use (``NUMBA_CACHE_DIR``).
    folder : Path
        Their working folder.
    """
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache))
    t0 = time.perf_counter()
    for args in commands:
        subprocess.run([sys.executable, "-m", "slipguard.cli.main", *args], cwd=folder, env=env, check=True,
                       stdout=subprocess.DEVNULL)  # fmt: skip
    return time.perf_counter() - t0


def _best(command: Sequence[str], repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
        best = min(best, time.perf_counter() - t0)
    return best


def run(quick: bool = False) -> list[BenchRow]:
    """The first-run row and the start-up rows.

    Parameters
    ----------
    quick : bool
        First run of ``simulate`` alone, fewer repeats (a smoke run).
    """
    commands = FIRST_RUN[:1] if quick else FIRST_RUN
    label = " + ".join(c[0] for c in commands)
    folder = Path(tempfile.mkdtemp(prefix="slipguard-bench-"))
    try:
        cold = commands_seconds(commands, folder / "cache", folder)  # the cache starts empty
        warm = min(commands_seconds(commands, folder / "cache", folder) for _ in range(1 if quick else 2))
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    rows = [BenchRow(f"first run, empty compiled-code cache: {label}", cold, "s", floor=warm,
                     floor_name="the same, cache warm", vs_floor=cold / warm, target="<= 3x floor",
                     met=cold <= 3.0 * warm)]  # fmt: skip
    repeat = 2 if quick else 5
    floor = _best([sys.executable, "-c", "pass"], repeat)
    for args in (("scenarios",), ("detect", "--help")):
        took = _best([sys.executable, "-m", "slipguard.cli.main", *args], repeat)
        rows.append(BenchRow(f"start-up: slipguard {' '.join(args)}", took, "s", floor=floor,
                             floor_name="python -c pass", vs_floor=took / floor,
                             target="< 1 s", met=took < 1.0))  # fmt: skip
    return rows
