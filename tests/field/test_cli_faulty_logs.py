"""The commands that take a log, on a log with every fault at once: a result they stand behind, or exit 2.

The field log: 1 kHz with intervals that vary by +-20 % (the run simulated at
10 kHz and read every 8th to 12th sample), 50 ms of missing rows at 0.6 s,
three +50 N spikes in ft, a NaN row, and cut from the run at 0.3 s, so that
its first sample is already loaded and moving (the grip at full force, the
base at full speed).  Each command must give a result checked here against
the run's truth (flagged where it cannot stand behind it), or exit 2 with one
message naming the file, the column and what was expected, and no output.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

import slipguard as sg
from slipguard.cli.main import main
from slipguard.io.tables import write_csv

CUT = 0.3  # s of the run before the log's first sample
FINE = 10  # the run's rate is FINE kHz


def _field_log(name: str, path: Path, cut: float = CUT, seed: int = 0) -> dict[str, object]:
    """Write the field log of a built-in scenario; return what was built into it (times in the log's clock)."""
    sc = sg.load_scenario(name)
    run = sg.simulate(sc.replace(sensor=dataclasses.replace(sc.sensor, rate=FINE * 1000.0)))
    rng = np.random.default_rng(seed)
    n = int((run.t[-1] - cut) * 1000 * 0.95)
    steps = np.round(FINE * (1 + rng.uniform(-0.2, 0.2, n))).astype(int)  # +-20 % of a period
    idx = int(round(cut * FINE * 1000)) + np.concatenate(([0], np.cumsum(steps)))
    idx = idx[idx < len(run.t)]
    t, ft, fn, base = run.t[idx] - run.t[idx[0]], run.ft[idx].copy(), run.fn[idx].copy(), run.base[idx]
    keep = ~((t > 0.6) & (t < 0.65))  # 50 ms of missing rows
    spikes = np.searchsorted(t, [0.25, 0.9, 0.5 * (0.9 + t[-1])])  # three spikes, away from the gap
    ft[spikes] += 50.0
    nan = int(np.searchsorted(t, 0.45))
    ft[nan] = fn[nan] = np.nan  # a NaN row
    write_csv(path, {"t": t[keep], "ft": ft[keep], "fn": fn[keep], "base": base[keep]})
    onsets = [e.onset - run.t[idx[0]] for e in run.events() if e.onset >= run.t[idx[0]]]
    return {"spikes": t[spikes], "nan": t[nan], "onsets": onsets, "ft0": ft[0]}


@pytest.fixture(scope="module")
def field(tmp_path_factory) -> dict[str, tuple[Path, dict[str, object]]]:
    folder = tmp_path_factory.mktemp("field")
    names = ("ramp-to-slip", "explore-fn1.5", "explore-fn3", "explore-fn4.5")
    return {name: (p := folder / f"{name}.csv", _field_log(name, p)) for name in names}


def _lines(out: str, log: Path) -> list[str]:
    return [line for line in out.splitlines()[1:] if not line.startswith(f"{log}: clock")]


def test_detect_one_shot_and_chunked_find_the_slip_and_report_every_fault(field, tmp_path: Path, capsys) -> None:
    log, built = field["ramp-to-slip"]
    args = ["detect", str(log), "--contact", "ramp-to-slip", "--mu", "0.588"]
    assert main([*args, "-o", str(tmp_path / "whole.csv"), "--chunk-rows", "0"]) == 0
    out = capsys.readouterr().out
    assert f"{log}: clock irregular" in out  # +-20 % intervals: taken as they are, and said
    faults = next(line for line in out.splitlines() if "sensor faults" in line)
    assert "1 lost sample(s), 3 outlier(s), 2 gap(s) (longest 5" in faults and "at t = 0.60" in faults
    assert "filters restarted 1 time(s)" in faults  # the 50 ms gap is longer than the filters bridge
    assert main([*args, "-o", str(tmp_path / "parts.csv"), "--chunk-rows", "700"]) == 0
    assert _lines(capsys.readouterr().out, log) == _lines(out, log)
    import pyarrow.csv as pcsv

    whole, parts = pcsv.read_csv(tmp_path / "whole.csv"), pcsv.read_csv(tmp_path / "parts.csv")
    alarm = whole.column("alarm").to_numpy()
    np.testing.assert_array_equal(alarm, parts.column("alarm").to_numpy())
    t = whole.column("t").to_numpy()
    (onset,) = built["onsets"]
    rising = t[np.flatnonzero(np.diff(alarm.astype(int)) == 1) + 1]
    assert rising.size == 1 and onset - 0.05 <= rising[0] <= onset + 0.03  # the slip found, nothing else
    assert not alarm[t < 0.1].any()  # a first sample already loaded and moving raises no alarm


def test_detect_refusals_name_the_file_and_leave_no_output(field, tmp_path: Path, capsys) -> None:
    log, _ = field["ramp-to-slip"]
    out = tmp_path / "o.csv"
    base = ["detect", str(log), "--contact", "ramp-to-slip", "-o", str(out)]
    assert main([*base, "--method", "dither"]) == 2  # no dither in this log's fn
    err = capsys.readouterr().err
    assert err.count("error:") == 1 and f"{log}: fn has no periodic component" in err and "--dither-frequency" in err
    assert main([*base, "--timing", "grid"]) == 2  # +-20 % intervals fit no grid
    err = capsys.readouterr().err
    assert f"{log}: the log's times t do not fit a regular grid" in err and "--timing stamps" not in err.split(";")[0]
    assert not out.exists() and list(tmp_path.iterdir()) == []


def test_fit_refuses_a_log_that_starts_under_load_naming_ft(field, tmp_path: Path, capsys) -> None:
    log, built = field["explore-fn3"]
    out = tmp_path / "fit.toml"
    args = ["fit", str(log), "--contact", "explore-fn3", "--free", "mu_d", "-o", str(out)]
    assert main(args) == 2
    err = capsys.readouterr().err.splitlines()
    error = [line for line in err if "error:" in line]
    assert len(error) == 1 and f"{log}: column ft: the log starts under load, ft = " in error[0]
    ft0 = float(error[0].split("under load, ft = ")[1].split(" N")[0])  # the median of its first samples
    assert ft0 == pytest.approx(built["ft0"], rel=0.05) and abs(ft0) > 1.0
    assert "expected a log recorded from before the contact is loaded" in error[0]
    assert "wrong model family" not in error[0]  # not the generic hint: the cause
    assert not out.exists()


def test_fit_leaves_the_spikes_out_and_finds_mu_d(tmp_path: Path, capsys) -> None:
    log = tmp_path / "uncut.csv"
    built = _field_log("explore-fn3", log, cut=0.0)  # every fault but the loaded start
    out = tmp_path / "fit.toml"
    assert main(["fit", str(log), "--contact", "explore-fn3", "--free", "mu_d", "-o", str(out)]) == 0
    captured = capsys.readouterr()
    times = ", ".join(f"{x:.3f}" for x in built["spikes"])
    assert f"{log}: 3 sample(s) with |ft| beyond any friction" in captured.err and f"at t = {times} s" in captured.err
    assert f"{log}: 1 lost sample (NaN)" in captured.err  # the NaN row, counted apart from the spikes
    fitted = sg.load_scenario(out).contact
    assert fitted.mu_d == pytest.approx(0.6, rel=0.01)  # the truth of the simulated contact


def test_explore_leaves_the_spikes_out_and_flags_a_log_that_starts_sliding(field, capsys) -> None:
    logs = [str(field[n][0]) for n in ("explore-fn1.5", "explore-fn3", "explore-fn4.5")]
    assert main(["explore", "--log", *logs, "--contact", "explore-fn3"]) == 0  # refused before: the spikes
    captured = capsys.readouterr()
    mu_d = float(next(x for x in captured.out.splitlines() if x.startswith("mu_d")).split()[2])
    assert mu_d == pytest.approx(0.6, abs=0.003)  # the truth of the simulated contact
    assert captured.err.count("beyond any friction") == 3
    # explore-fn1.5 slides from before 0.3 s: cut there, its log cannot show the break-away, and says so
    started = [line for line in captured.err.splitlines() if "may start after the break-away" in line]
    assert len(started) == 1 and logs[0] in started[0]
