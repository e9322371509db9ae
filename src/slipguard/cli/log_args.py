"""The command-line flags that say how to read a log, shared by every command taking one."""

from __future__ import annotations

import argparse
from pathlib import Path

from slipguard.io.log_model import FORCE_UNITS, TIME_UNITS, Log
from slipguard.io.reader import _check_options, _format_of, read_log
from slipguard.io.stream import CHUNK_ROWS, LogStream

__all__ = ["add_log_arguments", "log_from_args", "stream_from_args"]


def add_log_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the flags that say how to read a log (shared by every command taking one).

    Adds ``--topic``, ``--normal``, ``--tangential``, ``--base-topic``,
    ``--base-axis`` (bags), ``--base-column`` (CSV/Parquet), ``--force-unit``
    and ``--time-unit``; :func:`log_from_args` reads them back.
    """
    group = parser.add_argument_group("reading the log", "CSV, Parquet or ROS 2 bag (see slipguard.io.logs)")
    add = group.add_argument
    add("--topic", help="bag: the geometry_msgs/msg/WrenchStamped topic (default: the bag's only one)")
    add(
        "--normal",
        metavar="AXIS",
        help="bag: force axis and sign giving fn, e.g. --normal=-z (the default; a value starting with - needs =)",
    )
    add("--tangential", metavar="AXIS", help="bag: force axis and sign giving ft, e.g. --tangential=-x (default x)")
    add(
        "--base-topic",
        metavar="TOPIC",
        help="bag: base position topic (PointStamped, PoseStamped, ...), m (default: none, the log has no base column)",
    )
    add("--base-axis", metavar="AXIS", help="bag: component of the base message, e.g. --base-axis=-y (default x)")
    add("--base-column", metavar="NAME", help="CSV/Parquet: base position column, m (default base, optional)")
    add("--force-unit", choices=tuple(FORCE_UNITS), default="N", help="unit of the forces (default N)")
    add("--time-unit", choices=tuple(TIME_UNITS), default="s", help="CSV/Parquet: unit of t (default s)")


def log_from_args(path: str | Path, args: argparse.Namespace) -> Log:
    """:func:`read_log` with the flags of :func:`add_log_arguments` (missing ones take their defaults)."""
    return read_log(
        path,
        topic=getattr(args, "topic", None),
        normal=getattr(args, "normal", None),
        tangential=getattr(args, "tangential", None),
        base_topic=getattr(args, "base_topic", None),
        base_axis=getattr(args, "base_axis", None),
        base_column=getattr(args, "base_column", None),
        force_unit=getattr(args, "force_unit", "N"),
        time_unit=getattr(args, "time_unit", "s"),
    )


def stream_from_args(path: str | Path, args: argparse.Namespace, chunk_rows: int = CHUNK_ROWS) -> LogStream:
    """A :class:`LogStream` with the flags of :func:`add_log_arguments` (bag-only flags refused).

    Parameters
    ----------
    path : str or Path
        The CSV or Parquet log.
    args : argparse.Namespace
        Parsed flags (missing ones take their defaults).
    chunk_rows : int
        Samples per chunk.

    Returns
    -------
    LogStream
        Not yet scanned.
    """
    p = Path(path)
    options = {
        name: getattr(args, name, None)
        for name in ("topic", "normal", "tangential", "base_topic", "base_axis", "base_column")
    }
    time_unit: str = getattr(args, "time_unit", "s")
    options["time_unit"] = time_unit
    kind = _format_of(p)
    _check_options(p, kind, options)
    return LogStream(
        p,
        chunk_rows=chunk_rows,
        base_column=options["base_column"],
        force_unit=getattr(args, "force_unit", "N"),
        time_unit=time_unit,
    )
