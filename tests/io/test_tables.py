"""Output files: the user's umask, paths checked before any work, and the tables of Python values."""

from __future__ import annotations

import csv
import json
import os
import stat
from pathlib import Path

import numpy as np
import pytest

from slipguard.errors import SlipguardError
from slipguard.io.tables import (
    TableWriter,
    atomic_path,
    check_outputs,
    temp_beside,
    write_csv,
    write_parquet,
    write_rows,
)


@pytest.fixture
def umask_027():
    """Run with umask 027 (group may read, others nothing), restored afterwards."""
    old = os.umask(0o027)
    try:
        yield 0o027
    finally:
        os.umask(old)


def _mode(path: Path) -> int:
    return stat.S_IMODE(path.stat().st_mode)


@pytest.mark.parametrize("mask", [0o022, 0o027, 0o002])
def test_outputs_honour_the_umask(tmp_path, mask):
    """CSV, Parquet, TOML/JSON via atomic_path and chunked tables get 0666 & ~umask, as open() gives."""
    old = os.umask(mask)
    try:
        data = {"t": np.arange(3.0), "ft": np.array([0.1, np.nan, 0.3])}
        write_csv(tmp_path / "a.csv", data)
        write_parquet(tmp_path / "a.parquet", data)
        with atomic_path(tmp_path / "a.json") as tmp:
            Path(tmp).write_text(json.dumps({"x": 1}))
        with TableWriter(tmp_path / "b.csv") as out:
            out.write(data)
        write_rows(tmp_path / "c.csv", ["a"], [{"a": 1.0}])
        with open(tmp_path / "plain.txt", "w") as fh:  # the reference: a file the user creates
            fh.write("x")
    finally:
        os.umask(old)
    expected = 0o666 & ~mask
    assert _mode(tmp_path / "plain.txt") == expected
    for name in ("a.csv", "a.parquet", "a.json", "b.csv", "c.csv"):
        assert _mode(tmp_path / name) == expected, name


def test_temp_beside_is_hidden_and_has_the_new_file_mode(tmp_path, umask_027):
    tmp = temp_beside(tmp_path / "fig.png", suffix=".png")
    assert tmp.parent == tmp_path and tmp.name.startswith(".fig.png.") and tmp.suffix == ".png"
    assert _mode(tmp) == 0o640


def test_cli_outputs_honour_the_umask(tmp_path, umask_027, capsys):
    from slipguard.cli.main import main

    out, png = tmp_path / "run.csv", tmp_path / "run.png"
    assert main(["simulate", "ramp-to-slip", "-o", str(out), "--plot", str(png)]) == 0
    assert _mode(out) == _mode(png) == 0o640


@pytest.mark.parametrize(
    ("outputs", "expected"),
    [
        ((("-o", "{d}/missing/out.csv"),), "{d}/missing/out.csv: folder {d}/missing does not exist (-o)"),
        (
            (("-o", "{d}/out.csv"), ("--plot", "{d}/nope/fig.png")),
            "{d}/nope/fig.png: folder {d}/nope does not exist (--plot)",
        ),
        ((("--json", "{d}"),), "{d}: is a folder; expected a file name (--json)"),
        ((("-o", "{d}/out.png"), ("--plot", "{d}/out.png")), "{d}/out.png: the same file as -o (--plot)"),
    ],
)
def test_check_outputs_refuses_with_the_path_and_flag(tmp_path, outputs, expected):
    d = str(tmp_path)
    with pytest.raises(SlipguardError) as info:
        check_outputs(*[(flag, value.format(d=d)) for flag, value in outputs])
    assert str(info.value) == expected.format(d=d)
    assert list(tmp_path.iterdir()) == []


def test_check_outputs_refuses_an_unknown_figure_format(tmp_path):
    with pytest.raises(SlipguardError, match=r"fig\.pgn: \.pgn is not a figure format; expected one of .*\.png"):
        check_outputs(("--plot", str(tmp_path / "fig.pgn")))


def test_check_outputs_accepts_new_files_and_none(tmp_path):
    check_outputs(("-o", str(tmp_path / "a.csv")), ("--plot", None), ("--report", str(tmp_path / "r.svg")))
    check_outputs(("-o", "relative.csv"))  # a bare name: the current folder
    assert list(tmp_path.iterdir()) == []


def test_write_rows_writes_text_and_full_precision_floats_byte_for_byte(tmp_path):
    rows = [
        {"scenario": "lift-and-shake", "n": 3, "x": 12.0, "y": np.float64(0.1) + 0.2, "first": None},
        {"scenario": 'a "b", c', "n": np.int64(0), "x": float("nan"), "y": -float("inf"), "lost": True},
    ]
    write_rows(tmp_path / "t.csv", ["scenario", "n", "x", "y", "first"], rows)
    assert (tmp_path / "t.csv").read_bytes() == (
        b'scenario,n,x,y,first\r\nlift-and-shake,3,12.0,0.30000000000000004,\r\n"a ""b"", c",0,nan,-inf,\r\n'
    )
    with (tmp_path / "t.csv").open(newline="") as fh:
        back = list(csv.DictReader(fh))
    assert back[1]["scenario"] == 'a "b", c' and float(back[0]["y"]) == 0.1 + 0.2


def test_write_rows_leaves_no_file_when_a_row_fails(tmp_path):
    def rows():
        yield {"a": 1.0}
        msg = "the second row cannot be made"
        raise RuntimeError(msg)

    with pytest.raises(RuntimeError, match="second row"):
        write_rows(tmp_path / "t.csv", ["a"], rows())
    assert list(tmp_path.iterdir()) == []
