"""``slipguard detect``: a good log gives the table, every bad one a clear error and exit 2."""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
import pytest

from slipguard.cli.main import main
from slipguard.sim import simulate


@pytest.fixture(scope="module")
def log_csv(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("logs") / "ramp.csv"
    simulate("ramp-to-slip").to_csv(path)
    return path


def _write(path: Path, rows: list[list[object]]) -> Path:
    with path.open("w", newline="") as fh:
        csv.writer(fh).writerows(rows)
    return path


def _rows(n: int = 200) -> list[list[object]]:
    return [["t", "ft", "fn"]] + [[i / 1000, 0.1, 2.0] for i in range(n)]


def test_detect_writes_the_table_and_the_figure(log_csv: Path, tmp_path: Path, capsys) -> None:
    out, png = tmp_path / "out.csv", tmp_path / "out.png"
    code = main(
        ["detect", str(log_csv), "--contact", "ramp-to-slip", "--mu", "0.588", "-o", str(out), "--plot", str(png)]
    )
    assert code == 0
    with out.open() as fh:
        reader = csv.reader(fh)
        assert next(reader) == ["t", "residual", "statistic", "alarm", "sliding", "slip_velocity", "slip_displacement"]
        rows = np.array([[float(x) for x in r] for r in reader])
    assert len(rows) == 3501
    alarm_t = rows[rows[:, 3] == 1, 0]
    # the ground truth onset of this run is at 1.264 s
    assert 1.214 <= alarm_t.min() <= 1.274
    assert png.stat().st_size > 10_000
    assert "alarm" in capsys.readouterr().out


@pytest.mark.parametrize("method", ["cone", "highpass", "innovation"])
def test_detect_runs_every_baseline(log_csv: Path, tmp_path: Path, method: str) -> None:
    assert (
        main(["detect", str(log_csv), "--contact", "ramp-to-slip", "--method", method, "-o", str(tmp_path / "o.csv")])
        == 0
    )


def _bad_cases(tmp_path: Path) -> dict[str, tuple[Path, str]]:
    rows = _rows()
    unsorted = [rows[0], *rows[1:50], rows[60], *rows[50:60], *rows[61:]]
    duplicate = [rows[0], *rows[1:50], rows[49], *rows[50:]]
    negative = [rows[0]] + [[r[0], r[1], -1.0 if i == 30 else r[2]] for i, r in enumerate(rows[1:])]
    text = [rows[0]] + [[r[0], "abc" if i == 10 else r[1], r[2]] for i, r in enumerate(rows[1:])]
    return {
        "missing": (_write(tmp_path / "missing.csv", [[r[0], r[1]] for r in rows]), "fn"),
        "non-numeric": (_write(tmp_path / "text.csv", text), "ft"),
        "unsorted": (_write(tmp_path / "unsorted.csv", unsorted), "t"),
        "duplicate": (_write(tmp_path / "duplicate.csv", duplicate), "t"),
        "negative fn": (_write(tmp_path / "negative.csv", negative), "fn"),
        "empty": (_write(tmp_path / "empty.csv", []), "empty"),
    }


@pytest.mark.parametrize("case", ["missing", "non-numeric", "unsorted", "duplicate", "negative fn", "empty"])
def test_bad_logs_exit_2_with_a_clear_message(tmp_path: Path, capsys, case: str) -> None:
    path, word = _bad_cases(tmp_path)[case]
    out = tmp_path / "out.csv"
    code = main(["detect", str(path), "--contact", "ramp-to-slip", "-o", str(out)])
    err = capsys.readouterr().err
    assert code == 2
    assert path.name in err and word in err.lower()
    assert not out.exists()


def test_bad_contact_and_mu_exit_2(log_csv: Path, tmp_path: Path, capsys) -> None:
    out = str(tmp_path / "o.csv")
    assert main(["detect", str(log_csv), "--contact", "no-such-scenario", "-o", out]) == 2
    assert main(["detect", str(log_csv), "--contact", "ramp-to-slip", "--mu", "-0.5", "-o", out]) == 2
    assert "--mu" in capsys.readouterr().err


# ---------------------------------------------------------------- long logs, in chunks


def _table(path: Path) -> dict[str, np.ndarray]:
    import pyarrow.csv as pcsv
    import pyarrow.parquet as pq

    table = pq.read_table(path) if path.suffix == ".parquet" else pcsv.read_csv(path)
    return {name: table.column(name).to_numpy(zero_copy_only=False).astype(float) for name in table.column_names}


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_chunked_detect_writes_the_one_shot_table(log_csv: Path, tmp_path: Path, capsys, suffix: str) -> None:
    whole, parts = tmp_path / f"whole{suffix}", tmp_path / f"parts{suffix}"
    args = ["detect", str(log_csv), "--contact", "ramp-to-slip", "--mu", "0.588"]
    assert main([*args, "-o", str(whole), "--chunk-rows", "0"]) == 0
    first = capsys.readouterr().out
    assert main([*args, "-o", str(parts), "--chunk-rows", "1264"]) == 0  # a boundary at the onset
    second = capsys.readouterr().out
    a, b = _table(whole), _table(parts)
    assert (
        list(a) == list(b) == ["t", "residual", "statistic", "alarm", "sliding", "slip_velocity", "slip_displacement"]
    )
    np.testing.assert_array_equal(a["sliding"], b["sliding"])
    np.testing.assert_allclose(b["slip_velocity"], a["slip_velocity"], rtol=0, atol=1e-12, equal_nan=True)
    np.testing.assert_array_equal(a["t"], b["t"])
    np.testing.assert_allclose(b["residual"], a["residual"], rtol=0, atol=1e-12, equal_nan=True)
    np.testing.assert_array_equal(a["alarm"], b["alarm"])
    assert a["alarm"].any()
    assert "in chunks of 1264" in second
    assert first.split("method")[1].split("->")[0] == second.split("method")[1].split("->")[0]  # noise, alarms
    if suffix == ".csv":
        assert whole.read_bytes() == parts.read_bytes()


def test_long_logs_go_in_chunks_by_themselves(log_csv: Path, tmp_path: Path, capsys, monkeypatch) -> None:
    import slipguard.cli.detect as cli

    monkeypatch.setattr(cli, "AUTO_CHUNK_ROWS", 1000)
    assert main(["detect", str(log_csv), "--contact", "ramp-to-slip", "-o", str(tmp_path / "o.csv")]) == 0
    assert "in chunks of 250000" in capsys.readouterr().out
    assert (
        main(
            [
                "detect",
                str(log_csv),
                "--contact",
                "ramp-to-slip",
                "-o",
                str(tmp_path / "o.csv"),
                "--plot",
                str(tmp_path / "o.png"),
            ]
        )
        == 0
    )
    assert "in chunks" not in capsys.readouterr().out


def test_chunked_bad_log_leaves_no_output(tmp_path: Path, capsys) -> None:
    rows = _rows(500)
    rows[-1] = [rows[-3][0], 0.1, 2.0]  # time goes back in the last chunk
    path = _write(tmp_path / "late.csv", rows)
    out = tmp_path / "out.parquet"
    assert main(["detect", str(path), "--contact", "ramp-to-slip", "-o", str(out), "--chunk-rows", "100"]) == 2
    err = capsys.readouterr().err
    assert "late.csv: column t, line 501" in err and "strictly increasing" in err
    assert sorted(p.name for p in tmp_path.iterdir()) == ["late.csv"]


def test_chunked_flag_checks(log_csv: Path, tmp_path: Path, capsys) -> None:
    out = str(tmp_path / "o.csv")
    base = ["detect", str(log_csv), "--contact", "ramp-to-slip", "-o", out]
    assert main([*base, "--chunk-rows", "-1"]) == 2
    assert main([*base, "--chunk-rows", "10", "--plot", str(tmp_path / "p.png")]) == 2
    err = capsys.readouterr().err
    assert "--chunk-rows must be >= 0" in err and "--plot draws the whole log" in err
    assert not (tmp_path / "o.csv").exists()


def test_chunked_detect_reads_parquet_in_chunks(log_csv: Path, tmp_path: Path, capsys) -> None:
    from slipguard.io.logs import read_log
    from slipguard.io.tables import write_parquet

    log = read_log(log_csv)
    source = tmp_path / "log.parquet"
    write_parquet(source, {"t": log.t, "ft": log.ft, "fn": log.fn})
    whole, parts = tmp_path / "whole.csv", tmp_path / "parts.csv"
    args = ["detect", str(source), "--contact", "ramp-to-slip", "--mu", "0.588"]
    assert main([*args, "-o", str(whole), "--chunk-rows", "0"]) == 0
    assert main([*args, "-o", str(parts), "--chunk-rows", "999"]) == 0
    assert "in chunks of 999" in capsys.readouterr().out
    assert whole.read_bytes() == parts.read_bytes()


def test_detect_reports_lost_samples_gaps_and_outliers(tmp_path: Path, capsys) -> None:
    run = simulate("load-steps-noslip")
    ft, fn = run.ft.copy(), run.fn.copy()
    ft[[300, 301, 302]] = np.nan  # three lost samples
    ft[900] = 1000.0  # an impossible spike
    keep = (run.t < 1.2) | (run.t > 1.5)  # 0.3 s of missing rows
    samples = zip(run.t[keep], ft[keep], fn[keep], strict=True)
    rows = [["t", "ft", "fn"]] + [[t, "" if np.isnan(f) else f, n] for t, f, n in samples]
    log = _write(tmp_path / "faulty.csv", rows)
    assert (
        main(["detect", str(log), "--contact", "load-steps-noslip", "--mu", "0.588", "-o", str(tmp_path / "o.csv")])
        == 0
    )
    out = capsys.readouterr().out
    # each fault once: the lost samples and the missing rows are gaps, the spike is an outlier and no gap
    assert "3 lost sample(s), 1 outlier(s), 2 gap(s)" in out
    assert "filters restarted 1 time(s)" in out
    assert "gap at t = 0.299 s, 4.0 ms without data" in out  # rows 0.300 to 0.302 s lost
    assert "gap at t = 1.199 s, 302.0 ms without data" in out  # rows 1.200 to 1.500 s are missing
    assert "gap at t = 0.899 s" not in out
    assert "0 alarm(s)" in out


@pytest.mark.parametrize("method", ["cone", "highpass", "innovation"])
def test_chunked_baselines_write_the_one_shot_table(log_csv: Path, tmp_path: Path, method: str) -> None:
    """The baselines go sample by sample through their streaming form in chunks: the same table as their batch form."""
    whole, parts = tmp_path / "whole.csv", tmp_path / "parts.csv"
    args = ["detect", str(log_csv), "--contact", "ramp-to-slip", "--mu", "0.588", "--method", method]
    assert main([*args, "-o", str(whole), "--chunk-rows", "0"]) == 0
    assert main([*args, "-o", str(parts), "--chunk-rows", "1000"]) == 0
    a, b = _table(whole), _table(parts)
    np.testing.assert_allclose(b["statistic"], a["statistic"], rtol=0, atol=1e-12, equal_nan=True)
    np.testing.assert_array_equal(a["alarm"], b["alarm"])


def test_chunked_progress_only_on_a_terminal(log_csv: Path, tmp_path: Path, monkeypatch, capsys) -> None:
    import io
    import sys

    class Terminal(io.StringIO):
        def isatty(self) -> bool:
            return True

    out = str(tmp_path / "o.csv")
    args = ["detect", str(log_csv), "--contact", "ramp-to-slip", "-o", out, "--chunk-rows", "500"]
    assert main(args) == 0
    assert "sample/s" not in capsys.readouterr().err  # not a terminal: no bar
    terminal = Terminal()
    monkeypatch.setattr(sys, "stderr", terminal)
    assert main(args) == 0
    shown = terminal.getvalue()
    assert "check:" in shown and "detect:" in shown and "/3.50k" in shown and "sample/s" in shown


# ---------------------------------------------------------------- the report, one shot and in chunks


def _faulty_log(path: Path) -> Path:
    """load-steps-noslip with lost samples, a NaN row, a spike and eight stretches of missing rows."""
    from slipguard.io.tables import write_parquet

    run = simulate("load-steps-noslip")
    ft, fn = run.ft.copy(), run.fn.copy()
    ft[[300, 301, 302]] = np.nan  # three lost samples: a gap from 0.299 to 0.303 s
    ft[1700] = fn[1700] = np.nan  # a NaN row: from 1.699 to 1.701 s
    ft[900] = 1000.0  # an impossible spike: an outlier, not a gap
    keep = (run.t < 1.2) | (run.t > 1.5)  # 0.3 s of missing rows: from 1.199 to 1.501 s
    for start in (2.0, 2.2, 2.4, 2.6, 2.8):  # five more of 5 ms: from start - 0.001 to start + 0.005 s
        keep &= ~((run.t > start - 1e-9) & (run.t < start + 0.0045))
    t, ft, fn = run.t[keep], ft[keep], fn[keep]
    if path.suffix == ".parquet":
        write_parquet(path, {"t": t, "ft": ft, "fn": fn})
    else:
        rows = [["t", "ft", "fn"]] + [
            [a, "" if b != b else b, "" if c != c else c] for a, b, c in zip(t, ft, fn, strict=True)
        ]
        _write(path, rows)
    return path


def _report(out: str, log: Path) -> list[str]:
    """The lines after the head line, but the clock line (one shot fits the grid to the whole log, chunks online)."""
    lines = out.splitlines()
    assert lines[0].startswith(f"{log}: ")
    return [line for line in lines[1:] if not line.startswith(f"{log}: clock")]


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_chunked_detect_prints_the_one_shot_faults_and_gaps(tmp_path: Path, capsys, suffix: str) -> None:
    log = _faulty_log(tmp_path / f"faulty{suffix}")
    args = ["detect", str(log), "--contact", "load-steps-noslip", "--mu", "0.588"]
    assert main([*args, "-o", str(tmp_path / "whole.csv"), "--chunk-rows", "0"]) == 0
    whole = _report(capsys.readouterr().out, log)
    # the truth, from the construction: each fault once, the first five gaps listed, the rest counted
    expected = [
        "sensor faults: 4 lost sample(s), 1 outlier(s), 8 gap(s) (longest 302.0 ms at t = 1.199 s), "
        "filters restarted 1 time(s)",
        "  gap at t = 0.299 s, 4.0 ms without data",
        "  gap at t = 1.199 s, 302.0 ms without data",
        "  gap at t = 1.699 s, 2.0 ms without data",
        "  gap at t = 1.999 s, 6.0 ms without data",
        "  gap at t = 2.199 s, 6.0 ms without data",
        "  ... and 3 more gap(s)",
    ]
    assert whole[1:] == [f"{log}: {expected[0]}", *expected[1:]]
    assert whole[0] == f"{log}: sliding 0 time(s), 0.000 s in all, slip displacement 0.000 mm (estimated)"
    a = _table(tmp_path / "whole.csv")
    for rows in ("7", "301", "1000"):  # boundaries inside the lost run, the missing rows, a gap
        out = tmp_path / f"parts{rows}.csv"
        assert main([*args, "-o", str(out), "--chunk-rows", rows]) == 0
        assert _report(capsys.readouterr().out, log) == whole
        b = _table(out)
        np.testing.assert_array_equal(a["alarm"], b["alarm"])
        np.testing.assert_array_equal(a["sliding"], b["sliding"])
        np.testing.assert_allclose(b["residual"], a["residual"], rtol=0, atol=1e-9, equal_nan=True)


def _dithered_log(path: Path) -> tuple[Path, float]:
    """ramp-to-slip with the default grip dither, five lost samples, a spike and 50 ms of missing rows."""
    from slipguard.control.dither import default_dither
    from slipguard.io.tables import write_csv
    from slipguard.scenario import load_scenario
    from slipguard.scenario.signals import Component, Signal

    sc = load_scenario("ramp-to-slip")
    d = default_dither(sc.contact, None, sc.sensor.rate, 0.06)
    sine = Component("sine", {"amplitude": d.amplitude, "frequency": d.frequency})
    run = simulate(sc.replace(grip=Signal((*sc.grip.components, sine), sc.grip.default)))
    ft = run.ft.copy()
    ft[500:505] = np.nan
    ft[2000] = 500.0
    keep = (run.t < 1.0) | (run.t > 1.05)
    write_csv(path, {"t": run.t[keep], "ft": ft[keep], "fn": run.fn[keep]})
    return path, d.frequency


def test_chunked_dither_writes_the_one_shot_columns_and_report(tmp_path: Path, capsys) -> None:
    log, frequency = _dithered_log(tmp_path / "dithered.csv")
    args = [
        "detect",
        str(log),
        "--contact",
        "ramp-to-slip",
        "--method",
        "dither",
        "--dither-frequency",
        repr(frequency),
    ]
    assert main([*args, "-o", str(tmp_path / "whole.csv"), "--chunk-rows", "0"]) == 0
    whole = _report(capsys.readouterr().out, log)
    assert main([*args, "-o", str(tmp_path / "parts.csv"), "--chunk-rows", "900"]) == 0
    assert _report(capsys.readouterr().out, log) == whole
    assert f"{log}: sensor faults: 5 lost sample(s), 1 outlier(s), 2 gap(s) (longest 52.0 ms at t = 0.999 s)" in whole
    assert any(line.startswith(f"{log}: dither at ") and "mu_hat 0.59" in line for line in whole)
    a, b = _table(tmp_path / "whole.csv"), _table(tmp_path / "parts.csv")
    assert list(a) == list(b) and list(a)[-3:] == ["mu_hat", "mu_std", "tellable"]
    for flag in ("alarm", "sliding", "tellable"):
        np.testing.assert_array_equal(a[flag], b[flag])
    assert a["sliding"].any() and not a["tellable"].all()
    for name in ("residual", "statistic", "mu_hat", "mu_std", "slip_velocity"):
        np.testing.assert_allclose(b[name], a[name], rtol=0, atol=1e-9, equal_nan=True)


def test_chunked_dither_on_a_log_without_a_dither_leaves_no_output(log_csv: Path, tmp_path: Path, capsys) -> None:
    out = tmp_path / "o.csv"
    args = ["detect", str(log_csv), "--contact", "ramp-to-slip", "--method", "dither", "--dither-frequency", "40"]
    assert main([*args, "-o", str(out), "--chunk-rows", "1000"]) == 2
    assert "too small to tell sliding from stuck anywhere" in capsys.readouterr().err
    assert not out.exists() and list(tmp_path.iterdir()) == []
