"""The examples run: the real-time loop by itself (a subprocess), the log walk-through in process."""

from __future__ import annotations

import re
import subprocess
import sys
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

import pytest

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_realtime_loop_runs_by_itself_and_reports_percentiles() -> None:
    cmd = [sys.executable, str(EXAMPLES / "realtime_loop.py"), "--seconds", "0.3", "--no-realtime"]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=240, check=False)
    assert proc.returncode == 0, proc.stderr
    line = next(ln for ln in proc.stdout.splitlines() if ln.startswith("step latency"))
    assert "over 300 samples" in line
    for name in ("p50", "p90", "p99", "max"):
        assert re.search(rf"{name} [0-9.]+ us", line), line
    assert "deadline misses" in proc.stdout


def test_realtime_loop_in_real_time_counts_deadline_misses(
    load_example: Callable[[str], ModuleType], capsys: pytest.CaptureFixture[str]
) -> None:
    module = load_example("realtime_loop")
    assert module.main(["--seconds", "0.05"]) == 0
    out = capsys.readouterr().out
    assert re.search(r"deadline misses: \d+ of 50", out), out
    # Each tick sleeps to its absolute deadline, so the loop cannot end before
    # the last one (50 ticks at 1 kHz); how much later it ends depends on the
    # machine's load and is not asserted.
    wall = re.search(r"wall time ([0-9.]+) s", out)
    assert wall is not None, out
    assert float(wall.group(1)) >= 0.050


def test_realtime_loop_replays_a_csv_log(
    load_example: Callable[[str], ModuleType], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import slipguard
    from slipguard.io.logs import write_log_csv

    run = slipguard.simulate(slipguard.load_scenario("ramp-to-slip").replace(duration=0.4))
    path = tmp_path / "log.csv"
    write_log_csv(path, run.t, run.ft, run.fn)
    module = load_example("realtime_loop")
    assert module.main([str(path), "--contact", "ramp-to-slip", "--seconds", "0.2", "--no-realtime"]) == 0
    assert "over 200 samples" in capsys.readouterr().out


def test_walkthrough_writes_the_log_and_the_figures(
    load_example: Callable[[str], ModuleType], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    module = load_example("walkthrough_log")
    assert module.main(["--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    assert "kf" in out and "found 1/1" in out
    for name in ("ramp-to-slip.csv", "run.png", "detection.png"):
        assert (tmp_path / name).stat().st_size > 0
