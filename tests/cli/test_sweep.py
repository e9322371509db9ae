"""``slipguard sweep``: bad --vary strings are one message and exit 2; a small serial sweep prints its table."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Any

import pytest

from slipguard.cli.main import main

BAD = [
    "foo=0.5:1.0:6",  # no such parameter
    "mu_s=0.5:1.0",  # a grid needs N
    "mu_s=0.5:x:3",  # not a number
    "mu_s=1.0:0.5:3",  # lo > hi
    "mu_s=-0.5:1.0:3",  # outside the rule of the format
    "mu_s=0.5:1.0:0",  # N < 1
    "mu_s",  # no '='
    "sensor.dropout=0:1:3",  # dropout must stay < 1
    "delay=0:1:3",  # whole numbers only
]


def _error_lines(capsys: pytest.CaptureFixture[str]) -> list[str]:
    return [line for line in capsys.readouterr().err.splitlines() if line.strip()]


@pytest.mark.parametrize("spec", BAD)
def test_bad_vary_exits_2_with_one_message(spec: str, capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["sweep", "ramp-to-slip", "--vary", spec, "--workers", "0", "--no-progress"]) == 2
    err = _error_lines(capsys)
    assert len(err) == 1
    assert err[0].startswith("slipguard sweep: error: --vary")


@pytest.mark.parametrize(
    "argv",
    [
        ["sweep", "ramp-to-slip"],
        ["sweep", "ramp-to-slip", "--vary", "mu_s=0.6:0.8:2", "--vary", "mu_s=0.6:0.8:2"],
        ["sweep", "ramp-to-slip", "--vary", "mu_s=0.6:0.8:2", "--vary", "mu_d=0.5:0.7:2"],
        ["sweep", "no-such-scenario", "--vary", "mu_s=0.6:0.8:2"],
        ["sweep", "ramp-to-slip", "--vary", "mu_s=0.6:0.8:2", "--scheduler", "tcp://127.0.0.1:1", "--workers", "2"],
    ],
)
def test_other_bad_requests_exit_2_with_one_message(argv: list[str], capsys: pytest.CaptureFixture[str]) -> None:
    assert main([*argv, "--no-progress"]) == 2
    err = _error_lines(capsys)
    assert len(err) == 1 and err[0].startswith("slipguard sweep: error:")


def test_a_small_serial_sweep_prints_and_writes_json(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], write_scenario: Any, valid_doc: dict[str, Any]
) -> None:
    valid_doc["load"] = [{"kind": "ramp", "rate": 4.0}]
    path = write_scenario(valid_doc)
    out = tmp_path / "sweep.json"
    argv = [
        "sweep",
        str(path),
        "--vary",
        "mu_s=0.5:0.8:2",
        "--vary",
        "noise_t=0.002:0.004:2",
        "--workers",
        "0",
        "--no-progress",
        "--json",
        str(out),
    ]
    assert main(argv) == 0
    cap = capsys.readouterr()
    lines = cap.out.splitlines()
    assert lines[0].startswith("# scenario: 4 points, method kf, serial")
    assert "mu_s" in lines[1] and "FA/min" in lines[1] and len(lines) == 3 + 4
    assert "mu_d clamped" in cap.err  # mu_s = 0.5 < mu_d = 0.6
    doc = json.loads(out.read_text())
    assert len(doc["rows"]) == 4 and doc["rows"][0]["mu_d"] == 0.5
