"""The dither method and the kf detector on dithered logs with the faults real sensors have.

Lost samples (NaN), a 300 ms gap in the rows, +-0.2 ms stamp jitter, +1000 N
spikes, a log that starts with the base at full speed, and all at once
(``inject`` of examples/field_dither_sliding.py), on the LuGre model and on
MuJoCo's contact (skipped without mujoco); and malformed logs at the command
line.  docs/foreign-contacts.md, section 9, has the measured table.
"""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

import slipguard as sg
from slipguard.cli.main import main
from slipguard.evaluation.dither_scores import dithered
from slipguard.evaluation.scores import score_detection

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "field_dither_sliding.py"
ENGINES = [
    "lugre",
    pytest.param(
        "mujoco",
        marks=pytest.mark.skipif(
            importlib.util.find_spec("mujoco") is None, reason='needs mujoco: pip install "slipguard[mujoco]"'
        ),
    ),
]


def _example() -> ModuleType:
    spec = importlib.util.spec_from_file_location("field_dither_sliding", EXAMPLE)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    sys.modules["field_dither_sliding"] = module
    spec.loader.exec_module(module)
    return module


inject = _example().inject
MU = 0.98 * 0.6  # the kf detector's stand-in mu_hat (mu_d lowered by 2 %)


@pytest.fixture(scope="module", params=ENGINES)
def runs(request: pytest.FixtureRequest) -> dict[str, sg.sim.Run]:
    return {
        name: sg.simulate(dithered(sg.load_scenario(name)), engine=request.param)
        for name in ("ramp-to-slip", "hold-shake-noslip")
    }


def _detect(log: dict[str, np.ndarray], run: sg.sim.Run, method: str) -> sg.DetectionResult:
    if method == "kf":  # with the sliding observer behind the alarm
        return sg.detect(log, run.scenario.contact, method="kf", mu=MU, sliding=True)
    return sg.detect(log, run.scenario.contact, method=method)


def _no_nan_once_data_resumes(log: dict[str, np.ndarray], res: sg.DetectionResult) -> None:
    used = res.status == 0
    late = used & (log["t"] >= log["t"][0] + 0.3)  # past the lock-in's and the filters' settling
    assert late.sum() > 0.8 * len(log["t"])
    for x in (res.residual, res.statistic):
        assert np.isfinite(x[late]).all()


@pytest.mark.parametrize("method", ["dither", "kf"])
@pytest.mark.parametrize("fault", ["nan", "gap", "jitter", "spike", "all"])
def test_a_slip_under_each_fault_is_found_with_no_false_alarm_and_no_nan(runs, fault: str, method: str) -> None:
    run = runs["ramp-to-slip"]
    log, _ = inject(run, fault)
    res = _detect(log, run, method)
    score = score_detection(log["t"], res.alarm, run.events())
    assert (score.detected, score.false_alarms) == (1, 0)
    _no_nan_once_data_resumes(log, res)
    assert res.alarm[-1]  # the object is still sliding at the end


@pytest.mark.parametrize("method", ["dither", "kf"])
def test_lost_samples_and_a_gap_are_reported(runs, method: str) -> None:
    run = runs["ramp-to-slip"]
    log, _ = inject(run, "nan")
    res = _detect(log, run, method)
    assert res.lost == 10 and len(res.gaps) == 10
    log, _ = inject(run, "gap")
    res = _detect(log, run, method)
    assert res.lost == 0 and len(res.gaps) == 1
    np.testing.assert_allclose(res.gaps[0], [0.8, 0.301], atol=1.5e-3)


def test_jittered_stamps_take_the_grid_and_the_dither_reads_as_on_the_clean_log(runs) -> None:
    run = runs["ramp-to-slip"]
    clean = _detect(inject(run, "clean")[0], run, "dither")
    log, _ = inject(run, "jitter")
    res = _detect(log, run, "dither")
    assert res.clock == "grid" and 1.5e-4 < res.jitter < 2.5e-4  # (the fitted grid may sit a little off)
    assert abs(int(res.sliding.sum()) - int(clean.sliding.sum())) <= 10
    both = res.sliding & clean.sliding & np.isfinite(res.mu_hat) & np.isfinite(clean.mu_hat)
    assert both.sum() > 0.9 * min(res.sliding.sum(), clean.sliding.sum())
    assert np.median(np.abs(res.mu_hat[both] - clean.mu_hat[both])) < 2e-3


@pytest.mark.parametrize("method", ["dither", "kf"])
@pytest.mark.parametrize("fault", ["spike", "nan", "gap", "moving", "all"])
def test_a_stuck_contact_raises_no_alarm_under_any_fault(runs, fault: str, method: str) -> None:
    # hold-shake-noslip: the base shaken at 2 Hz, the object held; "moving" starts the log at 0.5 s, the base
    # at full speed and the contact loaded
    run = runs["hold-shake-noslip"]
    log, _ = inject(run, fault)
    res = _detect(log, run, method)
    assert not res.alarm.any()
    assert len(res.sliding) == len(log["t"]) and not res.sliding.any()
    _no_nan_once_data_resumes(log, res)


def test_the_kf_detector_reports_each_spike_as_an_outlier(runs) -> None:
    run = runs["ramp-to-slip"]
    log, _ = inject(run, "spike")
    res = _detect(log, run, "kf")
    np.testing.assert_allclose(res.outliers, log["t"][[len(log["t"]) // 5, len(log["t"]) // 2, 4 * len(log["t"]) // 5]])


def test_the_command_line_reads_a_faulted_dithered_log_and_says_what_it_met(runs, tmp_path, capsys) -> None:
    run = runs["ramp-to-slip"]
    log, _ = inject(run, "all")
    path = tmp_path / "faulted.csv"
    np.savetxt(
        path,
        np.column_stack([log[c] for c in ("t", "ft", "fn", "base")]),
        delimiter=",",
        header="t,ft,fn,base",
        comments="",
        fmt="%.10g",
    )
    out = tmp_path / "out.csv"
    assert main(["detect", str(path), "--contact", "ramp-to-slip", "--method", "dither", "-o", str(out)]) == 0
    text = capsys.readouterr().out
    assert "9 lost sample(s)" in text and "longest 300.3 ms at t = 0.800 s" in text and "clock grid" in text
    table = np.genfromtxt(out, delimiter=",", names=True)
    late = np.isfinite(log["ft"]) & np.isfinite(log["fn"]) & (log["t"] > 0.3)
    assert np.isfinite(table["statistic"][late]).all()
    assert table["sliding"][-1] == 1


@pytest.mark.parametrize(
    ("edit", "expected"),
    [
        (
            lambda lines: lines.__setitem__(
                102, ",".join([lines[102].split(",")[0], "abc", *lines[102].split(",")[2:]])
            ),
            "column ft, line 103: 'abc' is not a number",
        ),
        (
            lambda lines: lines.__setitem__(slice(None), [",".join(ln.split(",")[:2]) for ln in lines]),
            "missing column(s) fn",
        ),
        (lambda lines: lines.__setitem__(501, lines[401]), "times must be strictly increasing"),
    ],
)
def test_a_malformed_log_is_refused_with_exit_2_and_no_output(runs, tmp_path, capsys, edit, expected) -> None:
    run = runs["ramp-to-slip"]
    log, _ = inject(run, "clean")
    path = tmp_path / "bad.csv"
    np.savetxt(
        path,
        np.column_stack([log[c] for c in ("t", "ft", "fn", "base")]),
        delimiter=",",
        header="t,ft,fn,base",
        comments="",
        fmt="%.10g",
    )
    lines = path.read_text().splitlines()
    edit(lines)
    path.write_text("\n".join(lines) + "\n")
    out = tmp_path / "out.csv"
    assert main(["detect", str(path), "--contact", "ramp-to-slip", "--method", "dither", "-o", str(out)]) == 2
    err = capsys.readouterr().err
    assert "bad.csv" in err and expected in err
    assert not out.exists()


def test_a_log_without_a_dither_is_refused_with_the_reason(tmp_path, capsys) -> None:
    run = sg.simulate("ramp-to-slip")
    path = tmp_path / "plain.csv"
    np.savetxt(path, np.column_stack([run.t, run.ft, run.fn]), delimiter=",", header="t,ft,fn", comments="")
    out = tmp_path / "out.csv"
    assert main(["detect", str(path), "--contact", "ramp-to-slip", "--method", "dither", "-o", str(out)]) == 2
    assert "fn has no periodic component" in capsys.readouterr().err
    assert not out.exists()


@pytest.mark.parametrize("fault", ["jitter", "moving"])
def test_the_kf_sliding_estimate_follows_the_slide_through_jitter_and_a_moving_start(runs, fault: str) -> None:
    # measured: 99.7 % (LuGre) and 99.8 % (MuJoCo) of the sliding samples covered, clean and with these faults
    run = runs["ramp-to-slip"]
    log, keep = inject(run, fault)
    res = _detect(log, run, "kf")
    truth = np.asarray(run["sliding"])[keep].astype(bool)
    assert (res.sliding & truth).sum() / truth.sum() > 0.99
    assert np.mean(res.sliding == truth) > 0.99


@pytest.mark.parametrize("fault", ["gap", "all"])
def test_the_kf_sliding_estimate_keeps_the_velocity_through_a_restart_before_the_slide(runs, fault: str) -> None:
    # the 300 ms gap restarts the filters 0.08 s (MuJoCo) to 0.16 s (LuGre) before the slide; measured before the
    # observer learnt the load's trend afresh and let a new slip follow a stuck one within the alarm: median
    # velocity error 29 % (LuGre) and 58 % (MuJoCo, 94.4 % covered), with all the faults MuJoCo's slide not covered
    run = runs["ramp-to-slip"]
    log, keep = inject(run, fault)
    res = _detect(log, run, "kf")
    truth = np.asarray(run["sliding"])[keep].astype(bool)
    v_rel = np.asarray(run["v_rel"], dtype=float)[keep]
    assert (res.sliding & truth).sum() / truth.sum() > 0.99
    err = np.abs(res.slip_velocity[truth] - v_rel[truth]) / np.abs(v_rel[truth])
    assert np.median(np.where(np.isfinite(err), err, 1.0)) < 0.05
    gross = float(np.asarray(run["gross_slip"])[-1])
    assert abs(float(res.slip_displacement[-1]) - gross) < 0.03 * gross
