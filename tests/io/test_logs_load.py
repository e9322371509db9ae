"""The optional ``load`` column of a log (read for ``slipguard fit``)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from slipguard.errors import LogError
from slipguard.io.logs import Log, read_log, write_log_csv
from slipguard.io.tables import write_csv

N = 40


def _columns() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.arange(N) / 1000.0
    return t, np.linspace(0.0, 0.5, N), np.full(N, 2.0)


def test_csv_load_column_round_trip(tmp_path: Path) -> None:
    t, ft, fn = _columns()
    load = 0.01 * np.arange(N)
    write_log_csv(tmp_path / "log.csv", t, ft, fn, load=load)
    log = read_log(tmp_path / "log.csv")
    assert log.has_load and not log.has_base
    np.testing.assert_array_equal(log.load, load)


def test_no_load_column_is_none(tmp_path: Path) -> None:
    write_log_csv(tmp_path / "log.csv", *_columns())
    log = read_log(tmp_path / "log.csv")
    assert log.load is None and not log.has_load


def test_load_converted_with_the_force_unit(tmp_path: Path) -> None:
    t, ft, fn = _columns()
    write_csv(tmp_path / "log.csv", {"t": t, "ft": 1e3 * ft, "fn": 1e3 * fn, "load": np.full(N, 500.0)})
    log = read_log(tmp_path / "log.csv", force_unit="mN")
    np.testing.assert_allclose(log.load, 0.5)


def test_load_must_be_finite(tmp_path: Path) -> None:
    t, ft, fn = _columns()
    path = tmp_path / "log.csv"
    write_csv(path, {"t": t, "ft": ft, "fn": fn, "load": np.where(np.arange(N) == 3, np.nan, 1.0)})
    with pytest.raises(LogError, match="column load, line 5"):
        read_log(path)


def test_from_arrays_load_read_only_and_checked() -> None:
    t, ft, fn = _columns()
    log = Log.from_arrays(t, ft, fn, load=np.ones(N))
    assert log.has_load and not log.load.flags.writeable
    assert Log(t, ft, fn, np.zeros(N)).load is None  # positional construction unchanged
    with pytest.raises(LogError, match="load"):
        Log.from_arrays(t, ft, fn, load=np.ones(N - 1))
