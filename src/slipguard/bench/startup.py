"""First-run and start-up cost of the command line, each against its floor measured in the same run.

- A first run with an empty compiled-code cache (a new virtual environment,
  CI job or container): ``slipguard simulate``, ``detect`` and ``control`` of
  one scenario each, in fresh processes with ``NUMBA_CACHE_DIR`` pointing at an
  empty temporary folder.  The kernels then run in the interpreter while one
  background process compiles them (see :mod:`slipguard._jit`); its floor is
  the same three commands once that compile has finished and the cache is
  warm.  Target: at most 3x, in wall time and in the commands' processor time.
  The background compile's own processor time is a row of its own, and so
  (not in a quick run) is the first run that compiles in the process
  (``SLIPGUARD_JIT=compile``, numba's behaviour), against the same floor.
- Start-up of light commands (``slipguard scenarios``, ``slipguard detect
  --help``); the floor is the interpreter starting (``python -c pass``).
  Target: under 1 s.

Wall figures are a whole process's wall time, processor figures the user +
system time of the command processes (not of the detached background
compile); the warm floor is the best of the repeats.
"""

from __future__ import annotations

import os
import resource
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


def _children_cpu() -> float:
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime


def commands_seconds(
    commands: Sequence[Sequence[str]], cache: Path, folder: Path, mode: str = "auto"
) -> tuple[float, float]:
    """Wall and processor time of ``slipguard`` commands run one after the other, each in a new process, s.

    Parameters
    ----------
    commands : sequence of sequences of str
        The argument lists (without ``slipguard``).
    cache : Path
        The compiled-code cache the processes use (``NUMBA_CACHE_DIR``).
    folder : Path
        Their working folder.
    mode : str
        Their ``SLIPGUARD_JIT``.

    Returns
    -------
    wall, cpu : float
        Wall time, and user + system time of the command processes, s.
    """
    env = dict(os.environ, NUMBA_CACHE_DIR=str(cache), SLIPGUARD_JIT=mode)
    c0, t0 = _children_cpu(), time.perf_counter()
    for args in commands:
        subprocess.run(
            [sys.executable, "-m", "slipguard.cli.main", *args],
            cwd=folder,
            env=env,
            check=True,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
    return time.perf_counter() - t0, _children_cpu() - c0


def _best(command: Sequence[str], repeat: int) -> float:
    best = float("inf")
    for _ in range(repeat):
        t0 = time.perf_counter()
        subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
        best = min(best, time.perf_counter() - t0)
    return best


def _wait_for_compile(cache: Path, timeout: float = 1800.0) -> None:
    from slipguard import _jit

    t0 = time.monotonic()
    time.sleep(0.5)
    while _jit.compile_status(cache) is not None and time.monotonic() - t0 < timeout:
        time.sleep(0.5)


def run(quick: bool = False) -> list[BenchRow]:
    """The first-run rows and the start-up rows.

    Parameters
    ----------
    quick : bool
        First run of ``simulate`` alone, fewer repeats, no in-process compile row (a smoke run).
    """
    from slipguard.warmup import last_compile

    commands = FIRST_RUN[:1] if quick else FIRST_RUN
    label = " + ".join(c[0] for c in commands)
    folder = Path(tempfile.mkdtemp(prefix="slipguard-bench-"))
    rows = []
    try:
        cache = folder / "cache"
        cold, cold_cpu = commands_seconds(commands, cache, folder)  # the cache starts empty
        _wait_for_compile(cache)  # the background compile the first command started
        compiled = last_compile(cache)
        warm_runs = [commands_seconds(commands, cache, folder) for _ in range(1 if quick else 2)]
        warm, warm_cpu = min(w for w, _ in warm_runs), min(c for _, c in warm_runs)
        if not quick:
            inproc, inproc_cpu = commands_seconds(commands, folder / "cache-compile", folder, mode="compile")
    finally:
        shutil.rmtree(folder, ignore_errors=True)
    name = f"first run, empty compiled-code cache: {label}"
    rows.append(
        BenchRow(
            f"{name}, wall",
            cold,
            "s",
            floor=warm,
            floor_name="the same, cache warm",
            vs_floor=cold / warm,
            target="<= 3x floor",
            met=cold <= 3.0 * warm,
        )
    )
    rows.append(
        BenchRow(
            f"{name}, processor time",
            cold_cpu,
            "s",
            floor=warm_cpu,
            floor_name="the same, cache warm",
            vs_floor=cold_cpu / warm_cpu,
            target="<= 3x floor",
            met=cold_cpu <= 3.0 * warm_cpu,
        )
    )
    if compiled is not None:
        rows.append(
            BenchRow(
                "background compile after that first run (every kernel), processor time",
                compiled["cpu"],
                "s",
                floor=warm_cpu,
                floor_name="the first run's commands, cache warm",
                vs_floor=compiled["cpu"] / warm_cpu,
            )
        )
    if not quick:
        rows.append(
            BenchRow(
                f"{name}, compiling in the process (SLIPGUARD_JIT=compile), wall",
                inproc,
                "s",
                floor=warm,
                floor_name="the same, cache warm",
                vs_floor=inproc / warm,
            )
        )
        rows.append(
            BenchRow(
                f"{name}, compiling in the process, processor time",
                inproc_cpu,
                "s",
                floor=warm_cpu,
                floor_name="the same, cache warm",
                vs_floor=inproc_cpu / warm_cpu,
            )
        )
    repeat = 2 if quick else 5
    floor = _best([sys.executable, "-c", "pass"], repeat)
    for args in (("scenarios",), ("detect", "--help")):
        took = _best([sys.executable, "-m", "slipguard.cli.main", *args], repeat)
        rows.append(
            BenchRow(
                f"start-up: slipguard {' '.join(args)}",
                took,
                "s",
                floor=floor,
                floor_name="python -c pass",
                vs_floor=took / floor,
                target="< 1 s",
                met=took < 1.0,
            )
        )
    return rows
