"""``evaluate`` with sensor faults: the detectors see them, the truth does not.

``slipguard evaluate SUITE --dropout P`` (and ``--gaps``, ``--spikes``) used
to change only ``--control``'s runs and print the clean detection table; the
faults now reach what the detectors see, drawn as the closed loop draws them
(:func:`~slipguard.sim.closed_loop.fault_masks`), and the alarms are scored
against the run's true slips.  Flags that have no effect without
``--control`` are refused.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import slipguard.evaluation.suite as suite
from slipguard.cli.main import main
from slipguard.sim import simulate
from slipguard.sim.closed_loop import SensorFaults, fault_masks


@pytest.fixture(scope="module")
def run():
    return simulate("ramp-to-slip")


def test_the_log_gets_the_closed_loops_faults_and_the_run_is_untouched(run) -> None:
    faults = SensorFaults(dropout=0.05, gap_rate=2.0, gap_length=0.02, spike_rate=0.01, spike_size=3.0, seed=4)
    ft0 = run.ft.copy()
    log, lost, spikes = suite.faulty_log(run, faults)
    mask, st, sn = fault_masks(faults, len(run.t), 1000.0)  # the truth: the generator drawn independently
    assert lost == mask.sum() > 0.05 * len(run.t) and spikes == np.count_nonzero(st) > 0
    np.testing.assert_array_equal(np.isnan(log["ft"]), mask)
    np.testing.assert_array_equal(np.isnan(log["fn"]), mask)
    np.testing.assert_array_equal(log["ft"][~mask], (run.ft + st)[~mask])
    np.testing.assert_array_equal(log["fn"][~mask], (run.fn + sn)[~mask])
    np.testing.assert_array_equal(log["base"], run.base)
    np.testing.assert_array_equal(run.ft, ft0)
    clean, none, _ = suite.faulty_log(run, None)
    assert none == 0 and clean["ft"] is run.ft


def test_lost_samples_reach_the_detector_and_the_slip_is_scored_against_the_truth(run, monkeypatch) -> None:
    seen = []
    detect = suite.detect

    def spy(*args, **kwargs):
        seen.append(detect(*args, **kwargs))
        return seen[-1]

    monkeypatch.setattr(suite, "detect", spy)
    clean = suite.evaluate_runs([run], ("kf",), "mu")[0]
    faulty = suite.evaluate_runs([run], ("kf",), "mu", faults=SensorFaults(dropout=0.01, seed=1))[0]
    assert seen[0].lost == 0 and seen[1].lost == faulty["lost_samples"] > 20
    assert faulty["events"] == clean["events"] == 1  # the same true slip
    assert faulty["detected"] == 1 and faulty["false_alarms"] == 0


def test_the_command_injects_the_faults_and_says_so(tmp_path: Path, capsys) -> None:
    args = ["evaluate", "ramp-to-slip", "--methods", "kf", "--setting", "mu"]
    out = tmp_path / "m.json"
    assert main([*args, "--dropout", "0.02", "--spikes", "0.001", "--json", str(out)]) == 0
    text = capsys.readouterr().out
    assert "sensor faults in what the detectors see (seed 0): dropout 2 %" in text
    rows = json.loads(out.read_text())
    assert rows[0]["lost_samples"] > 0 and rows[0]["faults"]["dropout"] == 0.02
    assert main(args) == 0
    assert "sensor faults" not in capsys.readouterr().out


@pytest.mark.parametrize(
    ("extra", "word"),
    [
        (["--delay", "2"], "--delay is an option of --control"),
        (["--mu", "0.5"], "--mu is an option of --control"),
        (["--explore", "explore-fn3"], "--explore is an option of --control"),
        (["--dither", "--dropout", "0.01"], "not injected into the dithered runs"),
        (["--dropout", "1.5"], "dropout must be a probability"),
    ],
)
def test_flags_without_effect_are_refused(tmp_path: Path, capsys, extra: list[str], word: str) -> None:
    out = tmp_path / "m.json"
    assert main(["evaluate", "ramp-to-slip", "--methods", "kf", *extra, "--json", str(out)]) == 2
    assert word in capsys.readouterr().err
    assert not out.exists()
