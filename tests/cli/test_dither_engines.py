"""``slipguard evaluate --dither --engine mujoco`` and ``slipguard control --engine mujoco`` (docs/dither.md, 6)."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from slipguard.cli.main import main


def _no_mujoco(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setitem(sys.modules, "mujoco", None)  # `import mujoco` now raises ImportError


def test_without_mujoco_both_commands_say_how_to_install_it(
    tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: pytest.CaptureFixture[str]
) -> None:
    _no_mujoco(monkeypatch)
    out, js = tmp_path / "cl.csv", tmp_path / "rows.json"
    assert main(["control", "payload-bump", "--mu", "0.6", "--engine", "mujoco", "-o", str(out)]) == 2
    assert 'pip install "slipguard[mujoco]"' in capsys.readouterr().err
    assert main(["evaluate", "ramp-to-slip", "--dither", "--engine", "mujoco", "--json", str(js)]) == 2
    assert 'pip install "slipguard[mujoco]"' in capsys.readouterr().err
    assert not out.exists() and not js.exists()


def test_control_runs_on_mujoco(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("mujoco", reason='the MuJoCo engine needs mujoco: pip install "slipguard[mujoco]"')
    runs = {}
    for engine in ("lugre", "mujoco"):
        out = tmp_path / f"{engine}.csv"
        argv = ["control", "payload-bump", "--mu", "0.6", "--dither", "--engine", engine, "-o", str(out)]
        assert main(argv) == 0
        text = capsys.readouterr().out
        assert "dither 0.06 N at 43.6 Hz" in text and ("on mujoco" in text) == (engine == "mujoco")
        runs[engine] = pd.read_csv(out)
    mj, lg = runs["mujoco"], runs["lugre"]
    assert len(mj) == len(lg)
    assert mj["x5"].isna().all() and lg["x5"].notna().all()  # (MuJoCo's contact has no bristle)
    # the dither reaches MuJoCo's contact: fn swings by its 60 mN at 43.6 Hz there too (a lock-in of fn_true)
    t, fn = mj["t"].to_numpy(), mj["fn_true"].to_numpy()
    keep = (t > 0.3) & (t < 1.0)
    z = np.mean((fn[keep] - fn[keep].mean()) * np.exp(-2j * np.pi * 43.6 * t[keep]))
    assert 2 * abs(z) == pytest.approx(0.06, rel=0.1)
    assert (mj["gross_slip"].iloc[-1] < 5e-3) and mj["mu_hat"].iloc[-1] == pytest.approx(0.6)


def test_evaluate_dither_runs_on_mujoco(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    pytest.importorskip("mujoco", reason='the MuJoCo engine needs mujoco: pip install "slipguard[mujoco]"')
    js = tmp_path / "rows.json"
    assert main(["evaluate", "ramp-to-slip", "--dither", "--engine", "mujoco", "--json", str(js)]) == 0
    text = capsys.readouterr().out
    assert text.startswith("# runs simulated on mujoco")
    rows = {r["method"]: r for r in json.loads(js.read_text())}
    dither = rows["dither"]
    assert (dither["events"], dither["detected"], dither["false_alarms"]) == (1, 1, 0)
    assert dither["mu_within"] > 0.9  # mu_hat within 5 % of MuJoCo's mu_d = 0.6 on most sliding samples
