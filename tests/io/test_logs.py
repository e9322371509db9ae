"""Tests of slipguard.io.logs: reading CSV, Parquet and ROS 2 bag logs.

Every log is built here, in tmp_path (CSV by hand or with write_log_csv,
Parquet with pyarrow, bags with rosbags' own Writer in both sqlite3 and MCAP
storage): no binary fixture is committed.
"""

from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slipguard.errors import LogError, SlipguardError
from slipguard.io.logs import (
    NEG_FN_FLOOR,
    Log,
    add_log_arguments,
    log_from_args,
    read_log,
    write_log_csv,
)
from slipguard.io.tables import write_csv

RATE = 1000.0
N = 50


def _t(n: int = N) -> np.ndarray:
    return np.arange(n) / RATE


def _ft(n: int = N) -> np.ndarray:
    return np.linspace(0.0, 1.0, n)


def _fn(n: int = N) -> np.ndarray:
    return np.full(n, 2.0)


def _write(path: Path, text: str) -> Path:
    path.write_text(text, encoding="utf-8")
    return path


def _csv_text(rows: list[tuple[object, ...]], header: str = "t,ft,fn") -> str:
    return header + "\n" + "".join(",".join(str(v) for v in row) + "\n" for row in rows)


def _rows(n: int = N) -> list[tuple[object, ...]]:
    return [(repr(float(t)), repr(float(ft)), repr(float(fn))) for t, ft, fn in zip(_t(n), _ft(n), _fn(n), strict=True)]


def _raises(path: Path | str, *needles: str, **kwargs: object) -> str:
    """read_log raises LogError whose message names the file and every needle."""
    with pytest.raises(LogError) as info:
        read_log(path, **kwargs)  # type: ignore[arg-type]
    text = str(info.value)
    assert Path(path).name in text, text
    for needle in needles:
        assert needle in text, f"{needle!r} not in {text!r}"
    assert "\n" not in text
    return text


# ---------------------------------------------------------------- CSV: reading


def test_csv_round_trip(tmp_path: Path) -> None:
    path = tmp_path / "log.csv"
    base = np.linspace(0.0, 1e-3, N)
    write_log_csv(path, _t(), _ft(), _fn(), base)
    log = read_log(path)
    np.testing.assert_array_equal(log.t, _t())
    np.testing.assert_array_equal(log.ft, _ft())
    np.testing.assert_array_equal(log.fn, _fn())
    np.testing.assert_array_equal(log.base, base)
    assert log.has_base and log.source == str(path) and len(log) == N
    assert log.rate == pytest.approx(RATE)


def test_csv_without_base_gives_zeros(tmp_path: Path) -> None:
    log = read_log(_write(tmp_path / "log.csv", _csv_text(_rows())))
    assert not log.has_base
    np.testing.assert_array_equal(log.base, np.zeros(N))


def test_csv_lost_sample_is_nan_in_both_forces(tmp_path: Path) -> None:
    rows = _rows()
    rows[3] = (rows[3][0], "", rows[3][2])  # ft lost only
    rows[7] = (rows[7][0], "", "")
    log = read_log(_write(tmp_path / "log.csv", _csv_text(rows)))
    assert np.isnan(log.ft[3]) and np.isnan(log.fn[3])
    assert np.isnan(log.ft[7]) and np.isnan(log.fn[7])
    assert log.lost.sum() == 2


def test_csv_simulate_table_extra_columns_ignored(tmp_path: Path) -> None:
    path = tmp_path / "run.csv"
    data = {
        "t": _t(),
        "ft": _ft(),
        "fn": _fn(),
        "ft_true": _ft(),
        "load": _ft(),
        "base": np.zeros(N),
        "sliding": np.zeros(N, dtype=int),
    }
    write_csv(path, data)
    log = read_log(path)
    assert log.has_base
    np.testing.assert_array_equal(log.ft, _ft())


def test_csv_hand_written_with_bom_spaces_reordered_columns(tmp_path: Path) -> None:
    text = "\ufefffn, note , t ,ft\n 2.0 ,a,0.0, 0.1\n2.5,b,0.001,0.2\n\n3.0,c,0.0025,0.3\n"
    log = read_log(_write(tmp_path / "log.csv", text))
    np.testing.assert_array_equal(log.t, [0.0, 0.001, 0.0025])  # irregular sampling kept
    np.testing.assert_array_equal(log.fn, [2.0, 2.5, 3.0])
    np.testing.assert_array_equal(log.ft, [0.1, 0.2, 0.3])


def test_csv_units_converted(tmp_path: Path) -> None:
    rows = [(i, 100.0 * i, 2000.0) for i in range(N)]  # t in ms, forces in mN
    log = read_log(_write(tmp_path / "log.csv", _csv_text(rows)), force_unit="mN", time_unit="ms")
    np.testing.assert_allclose(log.t, _t())
    np.testing.assert_allclose(log.ft, 0.1 * np.arange(N))
    np.testing.assert_allclose(log.fn, 2.0)


def test_csv_time_in_ns(tmp_path: Path) -> None:
    rows = [(1_000_000 * i, 0.1, 2.0) for i in range(N)]
    log = read_log(_write(tmp_path / "log.csv", _csv_text(rows)), time_unit="ns")
    np.testing.assert_allclose(log.t, _t())


def test_csv_custom_base_column(tmp_path: Path) -> None:
    rows = [(*r, 0.001 * i) for i, r in enumerate(_rows())]
    log = read_log(_write(tmp_path / "log.csv", _csv_text(rows, "t,ft,fn,xb")), base_column="xb")
    assert log.has_base
    np.testing.assert_allclose(log.base, 0.001 * np.arange(N))


def test_small_negative_fn_within_noise_is_kept(tmp_path: Path) -> None:
    rng = np.random.default_rng(0)
    fn = rng.normal(0.0, 0.02, N * 20)  # no contact, noise 20 mN: dips to about -0.06 N
    fn[0] = -0.09  # inside 5 sigma = 0.1 N
    t = np.arange(fn.size) / RATE
    path = tmp_path / "noise.csv"
    write_log_csv(path, t, np.zeros_like(fn), fn)
    log = read_log(path)
    assert log.fn[0] == -0.09


@settings(max_examples=25, deadline=None)
@given(
    steps=st.lists(st.floats(1e-4, 1e-2), min_size=2, max_size=30),
    lost=st.lists(st.booleans(), min_size=31, max_size=31),
)
def test_csv_round_trip_irregular(
    tmp_path_factory: pytest.TempPathFactory, steps: list[float], lost: list[bool]
) -> None:
    t = np.concatenate([[0.0], np.cumsum(steps)])
    n = t.size
    ft = np.sin(t)
    fn = 1.0 + t
    mask = np.array(lost[:n])
    mask[0] = False
    ft[mask] = np.nan
    path = tmp_path_factory.mktemp("rt") / "log.csv"
    write_log_csv(path, t, ft, fn)
    log = read_log(path)
    np.testing.assert_array_equal(log.t, t)
    np.testing.assert_array_equal(np.isnan(log.fn), mask)
    np.testing.assert_array_equal(log.ft[~mask], ft[~mask])


# ---------------------------------------------------------------- CSV: errors


def test_csv_empty_file(tmp_path: Path) -> None:
    _raises(_write(tmp_path / "empty.csv", ""), "empty file", "t, ft, fn")


def test_csv_header_only(tmp_path: Path) -> None:
    _raises(_write(tmp_path / "hdr.csv", "t,ft,fn\n"), "no data rows")


def test_csv_missing_column(tmp_path: Path) -> None:
    text = _raises(_write(tmp_path / "cols.csv", "t,ft,force\n0,0,1\n"), "missing column(s) fn", "'force'")
    assert "expected" in text


def test_csv_without_header(tmp_path: Path) -> None:
    _raises(_write(tmp_path / "nohdr.csv", "0.0,0.1,2.0\n0.001,0.1,2.0\n"), "missing column(s) t, ft, fn")


def test_csv_duplicate_column(tmp_path: Path) -> None:
    _raises(_write(tmp_path / "dup.csv", "t,ft,fn,ft\n0,0,1,0\n"), "column 'ft' appears twice")


@pytest.mark.parametrize(("column", "cell"), [("t", "abc"), ("ft", "0.1N"), ("fn", "two")])
def test_csv_non_numeric_cell(tmp_path: Path, column: str, cell: str) -> None:
    rows = _rows()
    index = ("t", "ft", "fn").index(column)
    row = list(rows[4])
    row[index] = cell
    rows[4] = tuple(row)
    _raises(_write(tmp_path / "text.csv", _csv_text(rows)), f"column {column}, line 6", repr(cell), "not a number")


def test_csv_empty_time_field(tmp_path: Path) -> None:
    rows = _rows()
    rows[2] = ("", rows[2][1], rows[2][2])
    _raises(_write(tmp_path / "t.csv", _csv_text(rows)), "column t, line 4", "empty field")


@pytest.mark.parametrize("value", ["nan", "inf", "-inf"])
def test_csv_non_finite_time(tmp_path: Path, value: str) -> None:
    rows = _rows()
    rows[9] = (value, rows[9][1], rows[9][2])
    _raises(_write(tmp_path / "t.csv", _csv_text(rows)), "column t, line 11", "finite")


@pytest.mark.parametrize(("column", "value"), [("ft", "inf"), ("fn", "-inf"), ("fn", "inf")])
def test_csv_infinite_force_is_an_error(tmp_path: Path, column: str, value: str) -> None:
    rows = _rows()
    row = list(rows[5])
    row[("t", "ft", "fn").index(column)] = value
    rows[5] = tuple(row)
    _raises(_write(tmp_path / "inf.csv", _csv_text(rows)), f"column {column}, line 7", "must be finite")


def test_csv_unsorted_times(tmp_path: Path) -> None:
    rows = _rows()
    rows[10], rows[11] = rows[11], rows[10]
    path = _write(tmp_path / "order.csv", _csv_text(rows))
    _raises(path, "column t, line 13", "is before line 12", "strictly increasing")


def test_csv_duplicate_times(tmp_path: Path) -> None:
    rows = _rows()
    rows[21] = (rows[20][0], *rows[21][1:])
    _raises(_write(tmp_path / "dup.csv", _csv_text(rows)), "column t, line 23", "duplicate timestamp", "line 22")


def test_csv_negative_fn(tmp_path: Path) -> None:
    fn = _fn()
    fn[30] = -0.5
    path = tmp_path / "neg.csv"
    write_log_csv(path, _t(), _ft(), fn)
    _raises(path, "column fn, line 32", "-0.5 N", f"max({NEG_FN_FLOOR:g} N", "cannot be negative")


def test_csv_forces_1000x_too_large(tmp_path: Path) -> None:
    path = tmp_path / "mN.csv"
    write_log_csv(path, _t(), 1000 * _ft(), 1000 * _fn())  # recorded in mN
    _raises(path, "column fn", "too large", "force_unit='mN'")
    assert read_log(path, force_unit="mN").fn[0] == pytest.approx(2.0)


def test_csv_forces_1000x_too_small(tmp_path: Path) -> None:
    path = tmp_path / "N.csv"
    write_log_csv(path, _t(), _ft(), _fn())
    _raises(path, "column fn", "too small", "force_unit='N'", force_unit="mN")


def test_csv_time_unit_implausible(tmp_path: Path) -> None:
    rows = [(i, 0.1, 2.0) for i in range(N)]  # 1 kHz stamped in ms
    _raises(_write(tmp_path / "ms.csv", _csv_text(rows)), "column t", "1 Hz", "time_unit='ms'")


def test_csv_time_unit_too_fast(tmp_path: Path) -> None:
    path = tmp_path / "s.csv"
    write_log_csv(path, _t(), _ft(), _fn())
    _raises(path, "column t", "outside", "time_unit='s'", time_unit="ns")


@pytest.mark.parametrize("cut", ["0.049,0.5", "0.049,0.5,", "0.04"])
def test_csv_truncated(tmp_path: Path, cut: str) -> None:
    text = _csv_text(_rows(N - 1)) + cut  # the last line was cut while writing
    _raises(_write(tmp_path / "cut.csv", text), f"line {N + 1}", "truncated")


def test_csv_short_row_in_the_middle(tmp_path: Path) -> None:
    rows = _rows()
    rows[5] = rows[5][:2]
    _raises(_write(tmp_path / "short.csv", _csv_text(rows)), "line 7", "2 field(s), expected 3")


def test_csv_every_sample_lost(tmp_path: Path) -> None:
    _raises(_write(tmp_path / "lost.csv", "t,ft,fn\n0,,\n0.001,,\n"), "every sample is lost")


def test_csv_single_sample(tmp_path: Path) -> None:
    _raises(_write(tmp_path / "one.csv", "t,ft,fn\n0,0.1,2\n"), "1 sample(s)", "at least 2")


def test_csv_base_must_be_finite(tmp_path: Path) -> None:
    rows = [(*r, "0.0") for r in _rows()]
    rows[3] = (*rows[3][:3], "")
    _raises(_write(tmp_path / "base.csv", _csv_text(rows, "t,ft,fn,base")), "column base, line 5", "empty field")
    rows[3] = (*rows[3][:3], "inf")
    _raises(_write(tmp_path / "base.csv", _csv_text(rows, "t,ft,fn,base")), "column base, line 5", "finite")


def test_csv_binary_garbage(tmp_path: Path) -> None:
    path = tmp_path / "bin.csv"
    path.write_bytes(b"\xff\xfe\x00\x81garbage")
    _raises(path, "not a text CSV file")


@pytest.mark.parametrize("option", [{"topic": "/ft"}, {"normal": "z"}, {"base_topic": "/pose"}])
def test_csv_refuses_bag_options(tmp_path: Path, option: dict[str, str]) -> None:
    path = tmp_path / "log.csv"
    write_log_csv(path, _t(), _ft(), _fn())
    _raises(path, next(iter(option)), "applies only to ROS 2 bags", **option)


def test_unknown_units(tmp_path: Path) -> None:
    path = tmp_path / "log.csv"
    write_log_csv(path, _t(), _ft(), _fn())
    _raises(path, "force_unit = 'kN'", "N, mN", force_unit="kN")
    _raises(path, "time_unit = 'min'", force_unit="N", time_unit="min")


def test_missing_file_unknown_format_and_plain_directory(tmp_path: Path) -> None:
    _raises(tmp_path / "nope.csv", "no such file")
    _raises(_write(tmp_path / "log.txt", "t,ft,fn\n"), "unknown log format '.txt'")
    (tmp_path / "folder").mkdir()
    _raises(tmp_path / "folder", "without metadata.yaml")


def test_log_error_is_a_slipguard_error(tmp_path: Path) -> None:
    with pytest.raises(SlipguardError):
        read_log(tmp_path / "nope.csv")


# ---------------------------------------------------------------- Parquet


def _write_parquet(path: Path, **columns: object) -> Path:
    pa = pytest.importorskip("pyarrow")
    pq = pytest.importorskip("pyarrow.parquet")
    pq.write_table(pa.table(columns), path)
    return path


def test_parquet_round_trip_with_nulls_and_integers(tmp_path: Path) -> None:
    ft = [float(v) for v in _ft()]
    ft[4] = None  # type: ignore[call-overload]
    path = _write_parquet(
        tmp_path / "log.parquet", t=list(range(N)), ft=ft, fn=[2] * N, base=[0.5] * N, other=["x"] * N
    )
    log = read_log(path, time_unit="ms")
    np.testing.assert_allclose(log.t, _t())
    assert np.isnan(log.ft[4]) and np.isnan(log.fn[4])
    np.testing.assert_array_equal(log.fn[5:], 2.0)
    assert log.has_base and log.base[0] == 0.5


def test_parquet_missing_column(tmp_path: Path) -> None:
    path = _write_parquet(tmp_path / "cols.parquet", t=[0.0, 0.001], ft=[0.0, 0.0])
    _raises(path, "missing column(s) fn")


def test_parquet_string_column(tmp_path: Path) -> None:
    path = _write_parquet(tmp_path / "str.parquet", t=[0.0, 0.001], ft=["a", "b"], fn=[1.0, 1.0])
    _raises(path, "column ft", "type string", "expected numbers")


def test_parquet_null_time(tmp_path: Path) -> None:
    t = [float(v) for v in _t()]
    t[6] = None  # type: ignore[call-overload]
    path = _write_parquet(tmp_path / "t.parquet", t=t, ft=list(_ft()), fn=list(_fn()))
    _raises(path, "column t, row 7", "finite")


def test_parquet_truncated_and_empty(tmp_path: Path) -> None:
    path = _write_parquet(tmp_path / "log.parquet", t=list(_t()), ft=list(_ft()), fn=list(_fn()))
    data = path.read_bytes()
    cut = tmp_path / "cut.parquet"
    cut.write_bytes(data[: len(data) // 2])
    _raises(cut, "cannot read the Parquet file", "truncated")
    empty = tmp_path / "empty.parquet"
    empty.write_bytes(b"")
    _raises(empty, "empty file")


def test_parquet_no_rows(tmp_path: Path) -> None:
    path = _write_parquet(tmp_path / "none.parquet", t=np.zeros(0), ft=np.zeros(0), fn=np.zeros(0))
    _raises(path, "0 sample(s)")


# ---------------------------------------------------------------- ROS 2 bags

WRENCH = "geometry_msgs/msg/WrenchStamped"
STORAGES = ["sqlite3", "mcap"]


def _typestore():  # type: ignore[no-untyped-def]
    typesys = pytest.importorskip("rosbags.typesys")
    return typesys.get_typestore(typesys.Stores.ROS2_HUMBLE)


def _message(ts, msgtype: str, stamp: int, xyz: tuple[float, float, float]):  # type: ignore[no-untyped-def]
    """A message of msgtype at header stamp ``stamp`` (ns) carrying vector xyz."""
    types = ts.types
    time = types["builtin_interfaces/msg/Time"](sec=stamp // 10**9, nanosec=stamp % 10**9)
    header = types["std_msgs/msg/Header"](stamp=time, frame_id="sensor")
    vector = types["geometry_msgs/msg/Vector3"](x=xyz[0], y=xyz[1], z=xyz[2])
    point = types["geometry_msgs/msg/Point"](x=xyz[0], y=xyz[1], z=xyz[2])
    if msgtype == WRENCH:
        torque = types["geometry_msgs/msg/Vector3"](x=0.0, y=0.0, z=0.0)
        wrench = types["geometry_msgs/msg/Wrench"](force=vector, torque=torque)
        return types[msgtype](header=header, wrench=wrench)
    if msgtype == "geometry_msgs/msg/PointStamped":
        return types[msgtype](header=header, point=point)
    if msgtype == "geometry_msgs/msg/PoseStamped":
        quat = types["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=0.0, w=1.0)
        return types[msgtype](header=header, pose=types["geometry_msgs/msg/Pose"](position=point, orientation=quat))
    if msgtype == "std_msgs/msg/Float64":
        return types[msgtype](data=xyz[0])
    raise ValueError(msgtype)


Samples = list[tuple[int, tuple[float, float, float]]]


def write_bag(path: Path, storage: str, topics: dict[str, tuple[str, Samples]]) -> Path:
    """A bag at ``path`` with ``{topic: (msgtype, [(stamp_ns, xyz), ...])}``.

    The bag's own receive timestamps are shifted 7 ms past the header stamps,
    so a reader that used them instead of the header would be caught.
    """
    rosbag2 = pytest.importorskip("rosbags.rosbag2")
    ts = _typestore()
    plugin = rosbag2.StoragePlugin.MCAP if storage == "mcap" else rosbag2.StoragePlugin.SQLITE3
    with rosbag2.Writer(path, version=8, storage_plugin=plugin) as writer:
        for topic, (msgtype, samples) in topics.items():
            conn = writer.add_connection(topic, msgtype, typestore=ts)
            for k, (stamp, xyz) in enumerate(samples):
                raw = ts.serialize_cdr(_message(ts, msgtype, stamp, xyz), msgtype)
                writer.write(conn, 5_000_000_000 + 7_000_000 + k * 1_000_000, raw)
    return path


T0 = 1_700_000_000_123_456_789  # an epoch-like first stamp, ns


def _wrench_samples(n: int = N, step_ns: int = 1_000_000) -> Samples:
    """Force x = 0.01 k, y = 0.5, z = -(2 + 0.001 k): pressing reads as -z."""
    return [(T0 + k * step_ns, (0.01 * k, 0.5, -(2.0 + 0.001 * k))) for k in range(n)]


def _storage_file(bag: Path) -> Path:
    return next(p for p in bag.iterdir() if p.suffix in (".db3", ".mcap"))


@pytest.fixture(params=STORAGES)
def storage(request: pytest.FixtureRequest) -> str:
    return str(request.param)


def test_bag_reads_forces_axes_and_header_stamps(tmp_path: Path, storage: str) -> None:
    bag = write_bag(tmp_path / "bag", storage, {"/ft": (WRENCH, _wrench_samples())})
    log = read_log(bag)
    k = np.arange(N)
    np.testing.assert_allclose(log.t, k * 1e-3, atol=1e-12)  # header stamps, from 0
    np.testing.assert_allclose(log.ft, 0.01 * k)
    np.testing.assert_allclose(log.fn, 2.0 + 0.001 * k)
    assert not log.has_base and log.source == str(bag)


def test_bag_custom_axes_and_signs(tmp_path: Path, storage: str) -> None:
    bag = write_bag(tmp_path / "bag", storage, {"/ft": (WRENCH, _wrench_samples())})
    log = read_log(bag, topic="/ft", normal="+y", tangential="-x")
    np.testing.assert_allclose(log.fn, 0.5)
    np.testing.assert_allclose(log.ft, -0.01 * np.arange(N))


def test_bag_single_storage_file(tmp_path: Path, storage: str) -> None:
    bag = write_bag(tmp_path / "bag", storage, {"/ft": (WRENCH, _wrench_samples())})
    log = read_log(_storage_file(bag))
    np.testing.assert_allclose(log.fn, 2.0 + 0.001 * np.arange(N))


def test_bag_irregular_stamps_kept(tmp_path: Path, storage: str) -> None:
    offsets = [0, 900_000, 2_100_000, 3_000_000, 4_200_000]
    samples = [(T0 + o, (0.1, 0.0, -1.0)) for o in offsets]
    log = read_log(write_bag(tmp_path / "bag", storage, {"/ft": (WRENCH, samples)}))
    np.testing.assert_allclose(log.t, np.array(offsets) * 1e-9, atol=1e-12)


def test_bag_force_unit(tmp_path: Path, storage: str) -> None:
    samples = [(T0 + k * 1_000_000, (100.0, 0.0, -2000.0)) for k in range(N)]
    bag = write_bag(tmp_path / "bag", storage, {"/ft": (WRENCH, samples)})
    log = read_log(bag, force_unit="mN")
    np.testing.assert_allclose(log.fn, 2.0)
    np.testing.assert_allclose(log.ft, 0.1)
    _raises(bag, "topic /ft, fn (= -wrench.force.z)", "too large", "force_unit='mN'")


@pytest.mark.parametrize("msgtype", ["geometry_msgs/msg/PointStamped", "geometry_msgs/msg/PoseStamped"])
def test_bag_base_topic_interpolated(tmp_path: Path, storage: str, msgtype: str) -> None:
    base = [(T0 - 2_000_000 + k * 4_000_000, (1e-4 * k, 0.0, 0.0)) for k in range(N // 4 + 2)]
    bag = write_bag(tmp_path / "bag", storage, {"/ft": (WRENCH, _wrench_samples()), "/base": (msgtype, base)})
    log = read_log(bag, base_topic="/base")
    assert log.has_base
    # base x is 1e-4 m per 4 ms, starting 2 ms before the first force stamp
    np.testing.assert_allclose(log.base, 1e-4 * (np.arange(N) + 2.0) / 4.0, rtol=1e-9)


def test_bag_base_axis_and_sign(tmp_path: Path) -> None:
    base = [(T0 + k * 10_000_000, (0.0, -1e-3 * k, 0.0)) for k in range(6)]
    topics = {"/ft": (WRENCH, _wrench_samples()), "/base": ("geometry_msgs/msg/PointStamped", base)}
    bag = write_bag(tmp_path / "bag", "mcap", topics)
    log = read_log(bag, base_topic="/base", base_axis="-y")
    np.testing.assert_allclose(log.base, 1e-4 * np.arange(N), rtol=1e-9, atol=1e-15)


def test_bag_nan_force_is_lost_inf_is_error(tmp_path: Path, storage: str) -> None:
    samples = _wrench_samples()
    samples[3] = (samples[3][0], (math.nan, 0.0, -2.0))
    log = read_log(write_bag(tmp_path / "bag", storage, {"/ft": (WRENCH, samples)}))
    assert np.isnan(log.ft[3]) and np.isnan(log.fn[3])
    samples[5] = (samples[5][0], (0.0, 0.0, -math.inf))
    bag = write_bag(tmp_path / "bag2", storage, {"/ft": (WRENCH, samples)})
    _raises(bag, "topic /ft, fn (= -wrench.force.z), message 6", "must be finite")


def test_bag_picks_its_only_wrench_topic(tmp_path: Path) -> None:
    other = [(T0, (1.0, 0.0, 0.0))]
    topics = {"/other": ("std_msgs/msg/Float64", other), "/ft": (WRENCH, _wrench_samples())}
    bag = write_bag(tmp_path / "bag", "sqlite3", topics)
    assert len(read_log(bag)) == N


def test_bag_several_wrench_topics_need_topic(tmp_path: Path, storage: str) -> None:
    bag = write_bag(tmp_path / "bag", storage, {"/a": (WRENCH, _wrench_samples()), "/b": (WRENCH, _wrench_samples())})
    _raises(bag, "several", "/a, /b", "topic=")
    assert len(read_log(bag, topic="/b")) == N


def test_bag_missing_topic(tmp_path: Path, storage: str) -> None:
    bag = write_bag(tmp_path / "bag", storage, {"/ft": (WRENCH, _wrench_samples())})
    _raises(bag, "no topic /force", f"/ft ({WRENCH})", topic="/force")


def test_bag_without_wrench_topic(tmp_path: Path, storage: str) -> None:
    bag = write_bag(tmp_path / "bag", storage, {"/x": ("std_msgs/msg/Float64", [(T0, (1.0, 0.0, 0.0))])})
    _raises(bag, f"no {WRENCH} topic", "/x (std_msgs/msg/Float64)")


def test_bag_wrong_message_type(tmp_path: Path, storage: str) -> None:
    bag = write_bag(tmp_path / "bag", storage, {"/ft": ("std_msgs/msg/Float64", [(T0, (1.0, 0.0, 0.0))])})
    _raises(bag, "topic /ft has message type std_msgs/msg/Float64", f"expected {WRENCH}", topic="/ft")


def test_bag_wrong_base_message_type(tmp_path: Path, storage: str) -> None:
    topics = {"/ft": (WRENCH, _wrench_samples()), "/base": (WRENCH, _wrench_samples())}
    bag = write_bag(tmp_path / "bag", storage, topics)
    _raises(bag, "topic /base has message type", "PointStamped", base_topic="/base")


def test_bag_empty_topic(tmp_path: Path, storage: str) -> None:
    bag = write_bag(tmp_path / "bag", storage, {"/ft": (WRENCH, [])})
    _raises(bag, "topic /ft has no messages", topic="/ft")


def test_bag_unsorted_stamps(tmp_path: Path, storage: str) -> None:
    samples = _wrench_samples()
    samples[10], samples[11] = samples[11], samples[10]
    bag = write_bag(tmp_path / "bag", storage, {"/ft": (WRENCH, samples)})
    _raises(bag, "topic /ft, header.stamp, message 12", "is before message 11", "strictly increasing")


def test_bag_duplicate_stamps(tmp_path: Path, storage: str) -> None:
    samples = _wrench_samples()
    samples[8] = (samples[7][0], samples[8][1])
    bag = write_bag(tmp_path / "bag", storage, {"/ft": (WRENCH, samples)})
    _raises(bag, "topic /ft, header.stamp, message 9", "duplicate timestamp")


def test_bag_negative_fn_suggests_normal_axis(tmp_path: Path, storage: str) -> None:
    bag = write_bag(tmp_path / "bag", storage, {"/ft": (WRENCH, _wrench_samples())})
    _raises(bag, "fn (= wrench.force.z), message 1", "cannot be negative", "--normal", normal="z")


def test_bag_truncated(tmp_path: Path, storage: str) -> None:
    bag = write_bag(tmp_path / "bag", storage, {"/ft": (WRENCH, _wrench_samples(200))})
    file = _storage_file(bag)
    data = file.read_bytes()
    for cut in (len(data) // 2, len(data) - 20):
        file.write_bytes(data[:cut])
        _raises(bag, "truncated")
        _raises(file, "truncated")
    file.write_bytes(b"")
    _raises(file, "cannot read the ROS 2 bag")


def test_bag_base_topic_checks(tmp_path: Path) -> None:
    point = "geometry_msgs/msg/PointStamped"
    late = [(T0 + 20_000_000 + k * 10_000_000, (0.0, 0.0, 0.0)) for k in range(5)]
    bag = write_bag(tmp_path / "late", "mcap", {"/ft": (WRENCH, _wrench_samples()), "/base": (point, late)})
    _raises(bag, "topic /base", "do not cover the force stamps", base_topic="/base")
    one = [(T0, (0.0, 0.0, 0.0))]
    bag = write_bag(tmp_path / "one", "mcap", {"/ft": (WRENCH, _wrench_samples()), "/base": (point, one)})
    _raises(bag, "topic /base has 1 message", base_topic="/base")
    back = [(T0 + k * 10_000_000, (0.0, 0.0, 0.0)) for k in (0, 2, 1, 3, 4, 5)]
    bag = write_bag(tmp_path / "back", "mcap", {"/ft": (WRENCH, _wrench_samples()), "/base": (point, back)})
    _raises(bag, "topic /base, header.stamp, message 3", "is before message 2", base_topic="/base")
    _raises(bag, "no topic /pose", base_topic="/pose")


def test_bag_option_checks(tmp_path: Path) -> None:
    bag = write_bag(tmp_path / "bag", "mcap", {"/ft": (WRENCH, _wrench_samples())})
    _raises(bag, "same axis", normal="-x", tangential="x")
    _raises(bag, "normal = 'w'", "x, y or z", normal="w")
    _raises(bag, "normal = '--z'", normal="--z")
    _raises(bag, "time_unit", "header stamps", time_unit="ms")
    _raises(bag, "base_column", "CSV and Parquet", base_column="base")


def test_bag_without_rosbags(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    bag = write_bag(tmp_path / "bag", "mcap", {"/ft": (WRENCH, _wrench_samples())})
    monkeypatch.setitem(sys.modules, "rosbags", None)
    _raises(bag, "needs rosbags", "slipguard[ros]")


# ---------------------------------------------------------------- arrays


def test_from_arrays_converts_and_freezes() -> None:
    t = np.arange(N, dtype=float)  # ms
    log = Log.from_arrays(t, 1000 * _ft(), 1000 * _fn(), force_unit="mN", time_unit="ms")
    np.testing.assert_allclose(log.t, _t())
    np.testing.assert_allclose(log.fn, _fn())
    assert not log.t.flags.writeable
    with pytest.raises(ValueError):
        log.fn[0] = 1.0
    t[0] = -5.0
    assert log.t[0] == 0.0  # a copy, not a view of the caller's array


def test_from_arrays_validates() -> None:
    t = _t()
    t[3] = t[2]
    with pytest.raises(LogError, match=r"<arrays>: t, index 3: .*duplicate"):
        Log.from_arrays(t, _ft(), _fn())
    with pytest.raises(LogError, match=r"mine: ft: 49 values, but t has 50"):
        Log.from_arrays(_t(), _ft()[:-1], _fn(), source="mine")
    with pytest.raises(LogError, match=r"fn: expected a 1-D array"):
        Log.from_arrays(_t(), _ft(), _fn().reshape(5, 10))
    with pytest.raises(LogError, match=r"base, index 0: base = nan"):
        Log.from_arrays(_t(), _ft(), _fn(), np.full(N, np.nan))


def test_log_constructor_checks_shapes() -> None:
    with pytest.raises(LogError, match="base: 3 values"):
        Log(_t(), _ft(), _fn(), np.zeros(3))


# ---------------------------------------------------------------- command line


def test_add_log_arguments_and_log_from_args(tmp_path: Path) -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("log")
    add_log_arguments(parser)
    rows = [(i, 100.0 * i, 2000.0) for i in range(N)]
    path = _write(tmp_path / "log.csv", _csv_text(rows))
    args = parser.parse_args([str(path), "--force-unit", "mN", "--time-unit", "ms"])
    log = log_from_args(args.log, args)
    np.testing.assert_allclose(log.fn, 2.0)
    args = parser.parse_args([str(path)])
    flags = (args.topic, args.normal, args.tangential, args.base_topic, args.force_unit, args.time_unit)
    assert flags == (None, None, None, None, "N", "s")
    with pytest.raises(SystemExit):
        parser.parse_args([str(path), "--force-unit", "kN"])


def test_bag_flags_through_log_from_args(tmp_path: Path) -> None:
    parser = argparse.ArgumentParser()
    add_log_arguments(parser)
    bag = write_bag(tmp_path / "bag", "sqlite3", {"/ft": (WRENCH, _wrench_samples())})
    args = parser.parse_args(["--topic", "/ft", "--normal", "+y", "--tangential=-x"])
    np.testing.assert_allclose(log_from_args(bag, args).fn, 0.5)


def test_log_from_args_defaults_for_missing_flags(tmp_path: Path) -> None:
    path = tmp_path / "log.csv"
    write_log_csv(path, _t(), _ft(), _fn())
    assert len(log_from_args(path, argparse.Namespace())) == N


def test_bag_fewer_messages_than_listed(tmp_path: Path, storage: str) -> None:
    bag = write_bag(tmp_path / "bag", storage, {"/ft": (WRENCH, _wrench_samples())})
    meta = bag / "metadata.yaml"
    meta.write_text(meta.read_text().replace(f"message_count: {N}", f"message_count: {N + 10}"))
    _raises(bag, f"read {N} messages, but the bag lists {N + 10}", "truncated")


def test_bag_corrupt_message(tmp_path: Path, storage: str) -> None:
    rosbag2 = pytest.importorskip("rosbags.rosbag2")
    plugin = rosbag2.StoragePlugin.MCAP if storage == "mcap" else rosbag2.StoragePlugin.SQLITE3
    bag = tmp_path / "bag"
    with rosbag2.Writer(bag, version=8, storage_plugin=plugin) as writer:
        conn = writer.add_connection("/ft", WRENCH, typestore=_typestore())
        writer.write(conn, 1, b"\x00\x01\x00\x00\x05")
    _raises(bag, "cannot read the ROS 2 bag")


def test_normal_flag_with_a_sign_needs_equals() -> None:
    parser = argparse.ArgumentParser()
    add_log_arguments(parser)
    args = parser.parse_args(["--normal=-z", "--base-axis=-y"])
    assert (args.normal, args.base_axis) == ("-z", "-y")
