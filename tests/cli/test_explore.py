"""``slipguard explore``: the estimate, its JSON and figure, and clear errors."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import slipguard as sg
from slipguard.cli.main import main


def test_explore_public_scenarios(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out, png = tmp_path / "mu.json", tmp_path / "mu.png"
    assert main(["explore", "explore-fn1.5", "explore-fn3", "explore-fn4.5", "--json", str(out), "--plot", str(png)]) == 0
    data = json.loads(out.read_text())
    assert set(data) >= {"mu", "mu_std", "mu_d", "mu_d_std", "points"}
    assert len(data["points"]) == 3 and all({"t", "ft", "fn"} <= set(p) for p in data["points"])
    assert data["mu"] == pytest.approx(0.6, rel=0.03)
    assert png.stat().st_size > 1000
    assert "mu   =" in capsys.readouterr().out


def test_explore_logs(tmp_path: Path) -> None:
    run = sg.simulate("explore-fn3")
    log = tmp_path / "x.csv"
    run.to_csv(log)
    out = tmp_path / "mu.json"
    assert main(["explore", "--log", str(log), "--contact", "explore-fn3", "--json", str(out)]) == 0
    assert json.loads(out.read_text())["mu"] == pytest.approx(0.6, rel=0.03)


def test_explore_errors_exit_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["explore"]) == 2
    assert "no exploration points" in capsys.readouterr().err
    t = np.arange(500) / 1000.0
    log = tmp_path / "ramp.csv"
    log.write_text("t,ft,fn\n" + "".join(f"{a},{0.5 * a},2.0\n" for a in t))
    assert main(["explore", "--log", str(log)]) == 2
    assert "no break-away" in capsys.readouterr().err
