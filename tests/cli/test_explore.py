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
    argv = ["explore", "explore-fn1.5", "explore-fn3", "explore-fn4.5", "--json", str(out), "--plot", str(png)]
    assert main(argv) == 0
    data = json.loads(out.read_text())
    assert set(data) >= {"mu", "mu_std", "mu_d", "mu_d_std", "points"}
    assert len(data["points"]) == 3 and all({"t", "ft", "fn"} <= set(p) for p in data["points"])
    # the truth at 3 mm/s is the plateau, mu_d = 0.6 (no Stribeck peak); measured 0.17 % off, tolerance 0.6 %
    assert data["mu"] == pytest.approx(0.6, rel=6e-3)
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
    err = capsys.readouterr().err
    assert "no break-away" in err or "not an exploration" in err


@pytest.mark.parametrize(
    ("scenario", "needle"),
    [
        ("hold-shake-noslip", "nothing shows the contact sliding"),
        ("ramp-to-slip", "never settles on a sliding plateau"),
    ],
)
def test_runs_that_are_not_explorations_exit_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], scenario: str, needle: str
) -> None:
    out = tmp_path / "mu.json"
    assert main(["explore", scenario, "--json", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("slipguard explore: error:") and needle in err and err.count("\n") == 1
    assert not out.exists()


def test_the_sliding_evidence_is_printed(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["explore", "explore-fn3"]) == 0
    assert "sliding: the base travelled" in capsys.readouterr().out


def test_implausible_mu_is_warned(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    run = sg.simulate("explore-fn3")
    log = tmp_path / "x.csv"
    run.to_csv(log)
    assert main(["detect", str(log), "--contact", "explore-fn3", "--mu", "5", "-o", str(tmp_path / "d.csv")]) == 0
    err = capsys.readouterr().err
    assert "slipguard detect: warning: --mu = 5 is far outside plausible friction" in err
    assert main(["detect", str(log), "--contact", "explore-fn3", "--mu", "0.6", "-o", str(tmp_path / "d.csv")]) == 0
    assert "warning" not in capsys.readouterr().err
