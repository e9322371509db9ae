"""Epoch time stamps are shifted to start at 0 (the start kept), and lost samples are counted and reported."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from slipguard.cli.main import main
from slipguard.io.logs import EPOCH_MIN, Log, LogStream, log_notes, read_log
from slipguard.scenario import load_scenario
from slipguard.sim import simulate

T0_NS = 1_765_000_000_123_456_789  # a Unix time in ns
N = 2000


def _write_csv(path: Path, t: list[str], fn: np.ndarray | None = None) -> Path:
    k = np.arange(len(t))
    fn = 2.0 + 0.001 * k if fn is None else fn
    rows = [
        f"{ti},{float(0.01 * ki)!r},{'' if np.isnan(f) else repr(float(f))}" for ti, ki, f in zip(t, k, fn, strict=True)
    ]
    path.write_text("t,ft,fn\n" + "\n".join(rows) + "\n")
    return path


def test_epoch_ns_csv_starts_at_0_and_keeps_its_start(tmp_path):
    stamps = [str(T0_NS + i * 1_000_000) for i in range(N)]
    log = read_log(_write_csv(tmp_path / "epoch.csv", stamps), time_unit="ns")
    # a float64 holds the epoch to 256 ns: the shift is exact on those values, each time within 128 ns
    np.testing.assert_allclose(log.t, np.arange(N) * 1e-3, rtol=0, atol=130e-9)
    assert log.t[0] == 0.0
    assert log.t_start == pytest.approx(T0_NS * 1e-9, abs=1e-6)
    assert log.rate == pytest.approx(1000.0, rel=1e-3)


def test_epoch_seconds_csv_and_chunked_read_agree(tmp_path):
    t0 = 1_765_000_000.25
    path = _write_csv(tmp_path / "epoch_s.csv", [repr(t0 + i * 1e-3) for i in range(N)])
    log = read_log(path)
    np.testing.assert_allclose(log.t, np.arange(N) * 1e-3, rtol=0, atol=1e-6)
    assert log.t_start == t0
    stream = LogStream(path, chunk_rows=300).scan()
    assert stream.t_start == t0
    chunked = np.concatenate([chunk.t for chunk in stream.chunks()])
    np.testing.assert_array_equal(chunked, log.t)  # the same shift for every chunk as for the whole read


def test_integer_epoch_arrays_shift_exactly():
    t = T0_NS + np.arange(N, dtype=np.int64) * 1_000_000
    log = Log.from_arrays(t, np.zeros(N), np.ones(N), time_unit="ns")
    np.testing.assert_array_equal(log.t, np.arange(N) * 1_000_000 * 1e-9)
    assert log.t_start == pytest.approx(T0_NS * 1e-9)


@pytest.mark.parametrize("t0", [0.0, 5.0, EPOCH_MIN / 2])
def test_times_of_a_run_are_kept_as_they_are(t0):
    """A log that starts late on its own clock (a trimmed log) keeps its times."""
    t = t0 + np.arange(N) * 1e-3
    log = Log.from_arrays(t, np.zeros(N), np.ones(N))
    np.testing.assert_array_equal(log.t, t)
    assert log.t_start == 0.0
    assert log_notes(log) == []


def test_lost_samples_are_counted():
    fn = np.ones(N)
    fn[[3, 40, 41]] = np.nan
    log = Log.from_arrays(
        T0_NS + np.arange(N, dtype=np.int64) * 1_000_000, np.zeros(N), fn, time_unit="ns", source="x.csv"
    )
    assert log_notes(log) == [
        f"warning: x.csv: 3 lost samples (NaN) of {N}",
        f"note: x.csv: times shifted to start at 0 (first time stamp {T0_NS * 1e-9:.3f} s)",
    ]


def test_explore_and_fit_report_lost_samples(tmp_path, capsys):
    sc = load_scenario("explore-fn3")
    sc = sc.replace(sensor=replace(sc.sensor, dropout=0.02, seed=4))
    path = tmp_path / "explore.csv"
    simulate(sc).to_csv(path)
    lines = path.read_text().splitlines()
    header = lines[0].split(",")
    lost = sum(1 for line in lines[1:] if line.split(",")[header.index("fn")] == "")  # counted from the file
    assert lost > 0
    expected = f"{path}: {lost} lost samples (NaN) of {len(lines) - 1}"
    assert main(["explore", "--log", str(path), "--contact", "explore-fn3"]) == 0
    assert f"slipguard explore: warning: {expected}" in capsys.readouterr().err.splitlines()
    # fit says it before fitting: a refused parameter list stops it right after
    assert main(["fit", str(path), "--contact", "explore-fn3", "--free", "nonsense"]) == 2
    err = capsys.readouterr().err.splitlines()
    assert err[0] == f"slipguard fit: warning: {expected}"
