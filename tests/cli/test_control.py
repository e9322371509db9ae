"""``slipguard control`` and ``slipguard evaluate --control``."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import pytest

from slipguard.cli.main import main


def test_control_writes_the_run(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out, png = tmp_path / "run.csv", tmp_path / "run.png"
    assert main(["control", "payload-bump", "--mu", "0.6", "-o", str(out), "--plot", str(png)]) == 0
    with out.open() as fh:
        header = next(csv.reader(fh))
    assert {"fn_cmd", "residual", "alarm", "mu_hat"} <= set(header)
    assert png.stat().st_size > 1000
    assert "held" in capsys.readouterr().out


def test_control_bad_mu_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["control", "payload-bump", "--mu", "0", "-o", str(tmp_path / "r.csv")]) == 2
    assert "must be a finite number > 0" in capsys.readouterr().err
    assert not (tmp_path / "r.csv").exists()


def test_evaluate_control_json(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "c.json"
    assert (
        main(
            [
                "evaluate",
                "--control",
                "grip-release",
                "ramp-to-slip",
                "--controllers",
                "kf,constant",
                "--mu",
                "0.6",
                "--json",
                str(out),
            ]
        )
        == 0
    )
    rows = json.loads(out.read_text())
    assert [r["controller"] for r in rows] == ["kf", "constant"]  # ramp-to-slip has no [actuator]: skipped
    for r in rows:
        assert {"scenario", "controller", "slip_mm", "fn_mean", "fn_peak", "efficiency", "lost"} <= set(r)
    assert "efficiency" in capsys.readouterr().out


def test_evaluate_control_without_closed_loop_scenarios_exits_2(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["evaluate", "--control", "ramp-to-slip", "--mu", "0.6"]) == 2
    assert "no closed-loop scenario" in capsys.readouterr().err
