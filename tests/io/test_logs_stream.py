"""Logs read in chunks (:class:`LogStream`) against the whole-log reader, and the bounded subsample.

The truth is :func:`read_log` on the same file: a stream gives the same
samples for every chunk size, and refuses the same bad files with the same
message, whether the error falls inside a chunk or on a boundary.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from slipguard.errors import LogError
from slipguard.estimation.detector import estimate_noise, estimate_noise_blocks
from slipguard.io.logs import LogStream, read_log, write_log_csv
from slipguard.io.subsample import BLOCK, MAX_SAMPLES, BlockSampler, block_ranges, blocks_of
from slipguard.io.tables import TableWriter, write_csv

N = 120
CHUNKS = [1, 2, 7, 50, N - 1, N, 10 * N]


def _columns(n: int = N) -> dict[str, np.ndarray]:
    rng = np.random.default_rng(3)
    t = np.arange(n) / 1000.0
    ft = 0.3 + 0.01 * rng.standard_normal(n)
    fn = 2.0 + 0.01 * rng.standard_normal(n)
    ft[40:47] = np.nan  # a lost run
    fn[90] = np.nan
    return {"t": t, "ft": ft, "fn": fn, "base": 1e-4 * np.arange(n), "load": np.linspace(0.0, 1.0, n)}


def _stream(path: Path, rows: int, **kwargs: object) -> tuple[LogStream, dict[str, np.ndarray]]:
    stream = LogStream(path, chunk_rows=rows, **kwargs).scan()  # type: ignore[arg-type]
    chunks = list(stream.chunks())
    assert all(len(c) == rows for c in chunks[:-1]) and [c.start for c in chunks] == list(range(0, stream.n, rows))
    names = ("t", "ft", "fn") + (("base",) if stream.has_base else ()) + (("load",) if stream.has_load else ())
    return stream, {name: np.concatenate([getattr(c, name) for c in chunks]) for name in names}


def _write_parquet(path: Path, columns: dict[str, np.ndarray]) -> Path:
    import pyarrow as pa
    import pyarrow.parquet as pq

    table = pa.table({k: pa.array(v, mask=np.isnan(v)) for k, v in columns.items()})
    pq.write_table(table, path, row_group_size=33)
    return path


@pytest.mark.parametrize("rows", CHUNKS)
@pytest.mark.parametrize("kind", ["csv", "parquet"])
def test_stream_gives_the_whole_log(tmp_path: Path, rows: int, kind: str) -> None:
    cols = _columns()
    path = tmp_path / f"log.{kind}"
    if kind == "csv":
        write_csv(path, cols)
    else:
        _write_parquet(path, cols)
    whole = read_log(path)
    stream, got = _stream(path, rows)
    assert stream.n == N and stream.has_base and stream.has_load
    for name in ("t", "ft", "fn", "base", "load"):
        np.testing.assert_array_equal(got[name], getattr(whole, name))
    np.testing.assert_array_equal(stream.first_t, whole.t)
    assert estimate_noise_blocks(stream.ft_blocks) == estimate_noise(whole.ft)


def test_stream_of_a_hand_written_csv_goes_through_python(tmp_path: Path) -> None:
    """Blank lines, spaces and a ,, row: pyarrow refuses, Python's csv module reads it, as the whole reader does."""
    text = "t, ft ,fn\n" + "".join(f" {i / 1000} ,0.1, 2.0\n" + ("\n,,\n" if i == 30 else "") for i in range(60))
    path = tmp_path / "hand.csv"
    path.write_text(text)
    whole = read_log(path)
    for rows in (1, 13, 60):
        _, got = _stream(path, rows)
        np.testing.assert_array_equal(got["t"], whole.t)


def _rows(n: int = N) -> list[list[str]]:
    c = _columns(n)
    return [[repr(float(c["t"][i])), "0.1", "2.0"] for i in range(n)]


def _text(rows: list[list[str]], header: str = "t,ft,fn", end: str = "\n") -> str:
    return header + "\n" + "\n".join(",".join(r) for r in rows) + end


def _bad_files() -> dict[str, str]:
    def edit(i: int, col: int, value: str) -> list[list[str]]:
        rows = _rows()
        rows[i][col] = value
        return rows

    swapped = _rows()
    swapped[60], swapped[61] = swapped[61], swapped[60]
    blank = _rows()
    blank.insert(30, [""])
    blank[99][0] = blank[98][0]  # a duplicate time after a blank line: the line number must count it
    return {
        "unsorted across a boundary": _text(swapped),
        "duplicate after a blank line": _text(blank),
        "non-numeric": _text(edit(75, 1, "abc")),
        "infinite force": _text(edit(100, 2, "inf")),
        "nan time": _text(edit(3, 0, "nan")),
        "empty time": _text(edit(64, 0, "")),
        "negative fn late": _text(edit(117, 2, "-0.5")),
        "short row": _text(_rows()[:50] + [["0.5", "1"]] + _rows()[51:]),
        "truncated": _text(_rows()[:-1] + [[_rows()[-1][0], "0.1", ""]], end=""),
        "all lost": _text([[r[0], "", ""] for r in _rows()]),
        "mN as N": _text([[r[0], "100", "2000"] for r in _rows()]),
        "ms as s": _text([[str(i), "0.1", "2.0"] for i in range(N)]),
        "header only": "t,ft,fn\n",
        "one row": _text(_rows()[:1]),
    }


@pytest.mark.parametrize("case", list(_bad_files()))
def test_stream_refuses_what_read_log_refuses_with_the_same_message(tmp_path: Path, case: str) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(_bad_files()[case])
    with pytest.raises(LogError) as whole:
        read_log(path)
    for rows in (1, 7, 61, 1000):
        with pytest.raises(LogError) as chunked:
            LogStream(path, chunk_rows=rows).scan()
        assert str(chunked.value) == str(whole.value), case


def test_stream_messages_name_the_line(tmp_path: Path) -> None:
    path = tmp_path / "bad.csv"
    path.write_text(_bad_files()["negative fn late"])
    with pytest.raises(LogError, match=r"column fn, line 119: fn = -0.5 N"):
        LogStream(path, chunk_rows=10).scan()
    path.write_text(_bad_files()["unsorted across a boundary"])
    with pytest.raises(LogError, match=r"column t, line 63: .* is before line 62"):
        LogStream(path, chunk_rows=61).scan()


def test_parquet_stream_errors(tmp_path: Path) -> None:
    cols = _columns()
    cols["t"][70] = cols["t"][69]
    path = _write_parquet(tmp_path / "dup.parquet", cols)
    with pytest.raises(LogError, match=r"column t, row 71: .*duplicate"):
        LogStream(path, chunk_rows=70).scan()
    import pyarrow as pa
    import pyarrow.parquet as pq

    pq.write_table(pa.table({"t": [0.0, 0.001], "ft": ["a", "b"], "fn": [1.0, 1.0]}), tmp_path / "s.parquet")
    with pytest.raises(LogError, match="column ft has type string"):
        LogStream(tmp_path / "s.parquet").scan()


def test_stream_option_checks(tmp_path: Path) -> None:
    path = tmp_path / "log.csv"
    write_log_csv(path, *(_columns()[k] for k in ("t", "ft", "fn")))
    with pytest.raises(LogError, match="chunk_rows"):
        LogStream(path, chunk_rows=0)
    with pytest.raises(LogError, match="time_unit = 'min'"):
        LogStream(path, time_unit="min")
    with pytest.raises(LogError, match="scan"):
        next(LogStream(path).chunks())
    (tmp_path / "bag").mkdir()
    (tmp_path / "bag" / "metadata.yaml").write_text("rosbag2_bagfile_information: {}\n")
    with pytest.raises(LogError, match="a ROS 2 bag is read whole"):
        LogStream(tmp_path / "bag")


def test_stream_notices_a_file_changed_between_passes(tmp_path: Path) -> None:
    path = tmp_path / "log.csv"
    cols = _columns()
    write_log_csv(path, cols["t"], cols["ft"], cols["fn"])
    stream = LogStream(path, chunk_rows=50).scan()
    write_log_csv(path, cols["t"][:80], cols["ft"][:80], cols["fn"][:80])
    with pytest.raises(LogError, match="changed while it was read"):
        list(stream.chunks())


# ---------------------------------------------------------------- output written as it goes


@pytest.mark.parametrize("suffix", [".csv", ".parquet"])
def test_table_writer_equals_write_table_and_leaves_nothing_on_error(tmp_path: Path, suffix: str) -> None:
    cols = {"t": np.arange(10) / 1e3, "x": np.where(np.arange(10) == 4, np.nan, 0.5), "a": np.arange(10) % 2 == 0}
    whole = tmp_path / f"whole{suffix}"
    (write_csv if suffix == ".csv" else __import__("slipguard.io.tables", fromlist=["x"]).write_parquet)(whole, cols)
    parts = tmp_path / f"parts{suffix}"
    with TableWriter(parts) as out:
        for a, b in ((0, 3), (3, 4), (4, 10)):
            out.write({k: v[a:b] for k, v in cols.items()})
    assert out.rows == 10
    if suffix == ".csv":
        assert parts.read_text() == whole.read_text()
        assert parts.read_text().splitlines()[:2] == ["t,x,a", "0,0.5,1"]
    else:
        import pyarrow.parquet as pq

        assert pq.read_table(parts).to_pydict().keys() == pq.read_table(whole).to_pydict().keys()
        np.testing.assert_array_equal(pq.read_table(parts).column("x").to_numpy(), cols["x"])
    bad = tmp_path / f"bad{suffix}"
    with pytest.raises(RuntimeError), TableWriter(bad) as out:
        out.write({k: v[:3] for k, v in cols.items()})
        raise RuntimeError("the detector failed half way")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted([whole.name, parts.name])


# ---------------------------------------------------------------- the bounded subsample


@pytest.mark.parametrize("n", [5, MAX_SAMPLES, MAX_SAMPLES + 1, 21 * BLOCK + 3, 1_234_567])
def test_block_sampler_keeps_the_blocks_of_the_whole_column(n: int) -> None:
    x = np.arange(n, dtype=float)
    want = blocks_of(x)
    assert sum(b.size for b in want) <= MAX_SAMPLES
    if n > MAX_SAMPLES:
        assert sum(b.size for b in want) >= MAX_SAMPLES // 2 - BLOCK and want[-1][-1] >= n - 2 * n // len(want)
    for rows in (9_999, 100_000, n):
        sampler = BlockSampler(["x"])
        for a in range(0, n, rows):
            sampler.add({"x": x[a : a + rows]})
        got = sampler.blocks("x")
        assert len(got) == len(want)
        for g, w in zip(got, want, strict=True):
            np.testing.assert_array_equal(g, w)


def test_block_ranges_whole_log_when_short() -> None:
    assert block_ranges(MAX_SAMPLES) == [(0, MAX_SAMPLES)]
    ranges = block_ranges(10_000_000)
    assert len(ranges) <= MAX_SAMPLES // BLOCK and all(b - a == BLOCK for a, b in ranges)
    assert ranges[0][0] == 0 and ranges[-1][0] > 9_000_000


def _long_force(n: int, sigma: float) -> np.ndarray:
    """A slow load cycle, steps, and white noise of std ``sigma``; 1 % lost."""
    rng = np.random.default_rng(12)
    t = np.arange(n) / 1000.0
    f = 1.0 + 0.5 * np.sin(2 * np.pi * t / 60.0) + 0.2 * (np.floor(t / 97.0) % 2) + sigma * rng.standard_normal(n)
    f[rng.random(n) < 0.01] = np.nan
    return f


def test_noise_estimate_on_the_subsample_agrees_with_the_whole_log() -> None:
    """Within 2 % on 3 M samples (the subsample holds about 150 k of them; the spread is about 0.3 %)."""
    sigma = 0.004
    f = _long_force(3_000_000, sigma)
    x = f[np.isfinite(f)]
    full = float(np.median(np.abs(np.diff(x, 2)))) / (0.6744897501960817 * np.sqrt(6.0))
    sub = estimate_noise(f)
    assert abs(sub / full - 1.0) < 0.02
    assert abs(sub / sigma - 1.0) < 0.03


def test_negative_fn_tolerance_on_the_subsample_agrees_with_the_whole_log() -> None:
    from slipguard.noise import white_noise_std_blocks as _noise_std

    f = _long_force(3_000_000, 0.02)
    sub = _noise_std(blocks_of(f))
    full = _noise_std([f])
    assert abs(sub / full - 1.0) < 0.02


def test_ordinary_files_take_the_pyarrow_path(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """Python's csv module is the fallback only: a well-formed file never reaches it (it is 50x slower)."""
    import slipguard.io.csv_log as logs

    def refuse(*args: object, **kwargs: object) -> None:
        raise AssertionError("the Python CSV reader was used for a well-formed file")

    path = tmp_path / "log.csv"
    write_csv(path, _columns(30_000))  # several pyarrow blocks
    monkeypatch.setattr(logs, "_python_csv_chunks", refuse)
    assert len(read_log(path)) == 30_000
    _, got = _stream(path, 4096)
    assert got["t"].size == 30_000
