"""Reading recorded fingertip force logs: the one reader behind every command.

``detect``, ``explore --log`` and ``fit`` all read a log through
:func:`read_log` (with the command-line flags of
:func:`slipguard.cli.log_args.add_log_arguments`), which returns a validated
:class:`Log` in SI units.

Formats, chosen by the path:

- **CSV** (``.csv``): a header row, then one row per sample. Columns ``t``,
  ``ft``, ``fn`` are required, ``base`` is optional, any other column is
  ignored (so a ``slipguard simulate`` table is a valid log). An empty ``ft``
  or ``fn`` field is a lost sample. An optional ``load`` column (the external
  tangential force on the object, in the force unit; finite everywhere) is
  kept for ``fit``.
- **Parquet** (``.parquet``): the same columns (``load`` too); a null ``ft``
  or ``fn`` is a lost sample.
- **ROS 2 bag** (a directory with ``metadata.yaml``, or one ``.db3`` or
  ``.mcap`` file; sqlite3 or MCAP storage): a ``geometry_msgs/msg/WrenchStamped``
  topic. Time is the header stamp (relative to the first message, so ``t``
  starts at 0); ``normal`` and ``tangential`` name the force axes and signs.
  An optional base topic (``PointStamped``, ``PoseStamped``,
  ``Vector3Stamped`` or ``TransformStamped``) is interpolated linearly onto the
  force stamps. Needs rosbags (``pip install 'slipguard[ros]'``).

The validation rules, the same for every format, are listed in
:mod:`slipguard.io.log_model`.

This module gathers the public names of the pieces, one module per job:
:mod:`~slipguard.io.log_model` (:class:`Log` and the rules),
:mod:`~slipguard.io.csv_log`, :mod:`~slipguard.io.parquet_log`,
:mod:`~slipguard.io.bag_log` (one per format), :mod:`~slipguard.io.reader`
(:func:`read_log`), :mod:`~slipguard.io.stream` (:class:`LogStream`, logs
read in chunks) and, for the command line, :mod:`slipguard.cli.log_args`
(``add_log_arguments``, ``log_from_args``, ``stream_from_args``, still
importable from here).
"""

from __future__ import annotations

from typing import Any

from slipguard.io.csv_log import write_log_csv
from slipguard.io.log_model import (
    EPOCH_MIN,
    FORCE_UNITS,
    MAX_PEAK_FN,
    MAX_RATE,
    MIN_PEAK_FN_MILLI,
    MIN_RATE,
    MIN_SAMPLES,
    NEG_FN_FLOOR,
    NEG_FN_SIGMAS,
    TIME_UNITS,
    Log,
    as_log,
    log_notes,
    shift_note,
)
from slipguard.io.reader import read_log
from slipguard.io.stream import CHUNK_ROWS, LogChunk, LogStream, estimated_rows

__all__ = [
    "Log",
    "as_log",
    "read_log",
    "log_notes",
    "shift_note",
    "EPOCH_MIN",
    "write_log_csv",
    "FORCE_UNITS",
    "TIME_UNITS",
    "MIN_SAMPLES",
    "MIN_RATE",
    "MAX_RATE",
    "MAX_PEAK_FN",
    "MIN_PEAK_FN_MILLI",
    "NEG_FN_FLOOR",
    "NEG_FN_SIGMAS",
    "LogStream",
    "LogChunk",
    "estimated_rows",
    "CHUNK_ROWS",
]

#: the command-line helpers that moved to :mod:`slipguard.cli.log_args`, still importable from here
_CLI_NAMES = ("add_log_arguments", "log_from_args", "stream_from_args")


def __getattr__(name: str) -> Any:
    """The command-line helpers of :mod:`slipguard.cli.log_args`, imported on first use (no import cycle).

    Parameters
    ----------
    name : str
        The attribute asked for.

    Returns
    -------
    object
        The helper.

    Raises
    ------
    AttributeError
        For any other name.
    """
    if name in _CLI_NAMES:
        from slipguard.cli import log_args

        return getattr(log_args, name)
    msg = f"module {__name__!r} has no attribute {name!r}"
    raise AttributeError(msg)
