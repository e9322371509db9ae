"""``slipguard demo``: figures and a summary whose numbers are those of simulate()."""

from __future__ import annotations

import contextlib
import csv
import io
import math
import re
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest

import slipguard
from slipguard.cli.main import COMMANDS, build_parser, main
from slipguard.demo import (
    SIMULATION_COLUMNS,
    Column,
    DemoContext,
    StepResult,
    markdown_table,
    run_demo,
)

NAMES = slipguard.builtin_names()
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


def _read_csv(path: Path) -> dict[str, dict[str, str]]:
    """A demo table, one row per scenario, keyed by scenario."""
    with path.open(newline="") as fh:
        return {row["scenario"]: row for row in csv.DictReader(fh)}


@pytest.fixture(scope="module")
def demo_run(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, int, str, str]:
    """``slipguard demo -o FOLDER`` run once: the folder, the exit status, its standard output and error."""
    folder = tmp_path_factory.mktemp("demo") / "out"
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        status = main(["demo", "-o", str(folder)])
    return folder, status, out.getvalue(), err.getvalue()


@pytest.fixture(scope="module")
def demo(demo_run: tuple[Path, int, str, str]) -> tuple[Path, int, str]:
    """The demo's folder, exit status and what it printed."""
    return demo_run[:3]


def test_every_stage_of_the_demo_has_a_progress_bar(demo_run: tuple[Path, int, str, str], slipping: list[str]) -> None:
    """Simulating, drawing, detecting, and exploring + closed loop each count their work on standard error."""
    err = demo_run[3]
    n = len(NAMES)
    for desc, total in (("simulate", n), ("draw runs", n), ("detection", len(slipping)), ("explore and control", 6)):
        assert re.search(rf"{desc}: +0%\|[^|\n]*\| 0/{total} ", err), (desc, err[-2000:])  # the bar, as it starts
    for stage in ("exploring explore-fn3", "lift-and-shake, kf controller", "lift-and-shake, cone controller"):
        assert stage in err


@pytest.fixture(scope="module")
def summary(demo: tuple[Path, int, str]) -> dict[str, dict[str, str]]:
    """summary.csv, one row per scenario, keyed by scenario."""
    return _read_csv(demo[0] / "summary.csv")


def test_demo_is_a_command() -> None:
    assert "demo" in COMMANDS
    args = build_parser().parse_args(["demo"])
    assert args.output == Path("demo-output")


@pytest.fixture(scope="module")
def slipping() -> list[str]:
    """The built-in scenarios with ground-truth slip events."""
    return [run.scenario.label for run in slipguard.simulate_many(NAMES) if run.events()]


def test_demo_writes_one_figure_per_scenario(demo: tuple[Path, int, str], slipping: list[str]) -> None:
    folder, status, _ = demo
    assert status == 0
    for name in NAMES:
        assert (folder / f"sim-{name}.png").read_bytes()[:8] == PNG_MAGIC
    for name in slipping:
        assert (folder / f"det-{name}.png").read_bytes()[:8] == PNG_MAGIC
    expected = {f"sim-{n}.png" for n in NAMES} | {f"det-{n}.png" for n in slipping}
    control = {"explore.png", "control-lift-and-shake.png", "control.csv"}  # the exploration and control step
    assert {p.name for p in folder.iterdir()} == expected | {"summary.csv", "summary.md", "detection.csv"} | control


def test_summary_has_every_scenario_and_column(summary: dict[str, dict[str, str]]) -> None:
    assert list(summary) == NAMES
    assert list(next(iter(summary.values()))) == [c.key for c in SIMULATION_COLUMNS]


def _close(text: str, value: float) -> None:
    assert float(text) == pytest.approx(value, rel=1e-9, abs=1e-12)


@pytest.mark.parametrize("name", NAMES)
def test_summary_matches_simulate(summary: dict[str, dict[str, str]], name: str) -> None:
    run = slipguard.simulate(name)
    row = summary[name]
    events = run.events()
    _close(row["duration_s"], run.scenario.duration)
    assert int(row["samples"]) == len(run)
    assert int(row["slip_events"]) == len(events)
    if events:
        _close(row["first_onset_s"], events[0].onset)
    else:
        assert row["first_onset_s"] == ""
    _close(row["gross_slip_mm"], 1e3 * run.gross_slip[-1])
    _close(row["slip_disp_mm"], 1e3 * run.slip_disp[-1])
    _close(row["peak_ft_true_N"], float(np.max(np.abs(run.ft_true))))
    _close(row["mean_fn_N"], float(np.mean(run.fn_true)))


def test_detection_table_matches_detect(demo: tuple[Path, int, str], slipping: list[str]) -> None:
    from slipguard.estimation.detector import detect
    from slipguard.evaluation.scores import score_detection

    table = _read_csv(demo[0] / "detection.csv")
    assert list(table) == slipping and "canon-presliding" not in table
    for name in slipping:
        run = slipguard.simulate(name)
        found = detect(run, run.scenario.contact, method="kf", mu=0.98 * run.scenario.contact.mu_d)
        score = score_detection(run.t, found.alarm, run.events())
        row = table[name]
        assert int(row["slip_events"]) == score.events == len(run.events())
        assert int(row["detected"]) == score.detected
        assert int(row["false_alarms"]) == score.false_alarms
        if score.delays:
            _close(row["first_delay_ms"], 1e3 * score.delays[0])
        else:
            assert row["first_delay_ms"] == ""
    text = (demo[0] / "summary.md").read_text(encoding="utf-8")
    assert "## Slip detection" in text


def test_markdown_summary_and_printout(demo: tuple[Path, int, str], summary: dict[str, dict[str, str]]) -> None:
    folder, _, printed = demo
    text = (folder / "summary.md").read_text(encoding="utf-8").split("## Slip detection")[0]
    header = "| " + " | ".join(c.header for c in SIMULATION_COLUMNS) + " |"
    assert header in text and header in printed
    for name, row in summary.items():
        (line,) = [ln for ln in text.splitlines() if ln.startswith(f"| {name} |")]
        cells = [c.strip() for c in line.strip("|").split("|")]
        assert cells[2] == row["samples"]
        assert float(cells[5]) == pytest.approx(float(row["gross_slip_mm"]), abs=6e-4)
    assert str(folder) in printed


def test_steps_add_sections(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    """A step appended to the list gets its own table and section."""

    def count_step(context: DemoContext) -> StepResult:
        result = StepResult("Sample counts", "counts", [Column("scenario", "scenario"), Column("n", "samples", "{:d}")])
        result.rows = [{"scenario": r.scenario.label, "n": len(r)} for r in context.runs]
        return result

    report = run_demo(tmp_path, steps=[count_step], names=["ramp-to-slip"])
    assert capsys.readouterr().err == ""  # progress=False (--no-progress): no bar
    assert report == tmp_path / "summary.md"
    assert "## Sample counts" in report.read_text(encoding="utf-8")
    assert (tmp_path / "counts.csv").read_text().splitlines() == ["scenario,n", "ramp-to-slip,3501"]


def test_markdown_table_marks_missing_values() -> None:
    table = markdown_table([Column("a", "A (s)", "{:.1f}")], [{"a": None}, {"a": math.nan}, {"a": 1.25}])
    assert table.splitlines()[2:] == ["| – |", "| – |", "| 1.2 |"]
