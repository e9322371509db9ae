"""The one reader: :func:`read_log` picks the format from the path and refuses options that do not apply."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path
from typing import Any

from slipguard.errors import LogError
from slipguard.io.bag_log import _DEFAULT_BASE_AXIS, _DEFAULT_NORMAL, _DEFAULT_TANGENTIAL, _log_from_bag
from slipguard.io.bags import is_bag
from slipguard.io.csv_log import _log_from_csv
from slipguard.io.log_model import (
    _DEFAULT_BASE_COLUMN,
    _REQUIRED,
    Log,
)
from slipguard.io.parquet_log import _log_from_parquet

__all__ = ["read_log"]

_KIND_NAMES = {"csv": "CSV file", "parquet": "Parquet file", "bag": "ROS 2 bag"}


def _format_of(path: Path) -> str:
    """``"csv"``, ``"parquet"`` or ``"bag"``, from the path; checks it exists."""
    if not path.exists():
        msg = f"{path}: no such file or directory"
        raise LogError(msg)
    if is_bag(path):
        return "bag"
    if path.is_dir():
        msg = f"{path}: a directory without metadata.yaml; expected a ROS 2 bag directory or a log file"
        raise LogError(msg)
    suffix = path.suffix.lower()
    if suffix in (".csv", ".parquet"):
        if path.stat().st_size == 0:
            msg = f"{path}: empty file; expected a header row with columns {', '.join(_REQUIRED)}"
            raise LogError(msg)
        return suffix[1:]
    msg = (
        f"{path}: unknown log format {suffix or '(no extension)'!r}; expected .csv, .parquet, "
        f"a .db3 or .mcap file, or a ROS 2 bag directory"
    )
    raise LogError(msg)


def _check_options(path: Path, kind: str, options: Mapping[str, Any]) -> None:
    """Refuse options that do not apply to this format (a silent no-op would mislead)."""
    bag_only = ("topic", "normal", "tangential", "base_topic", "base_axis")
    table_only = ("base_column",)
    ignored = table_only if kind == "bag" else bag_only
    for name in ignored:
        if options[name] is not None:
            what = "CSV and Parquet logs" if kind == "bag" else "ROS 2 bags"
            flag = "--" + name.replace("_", "-")
            msg = f"{path}: {name} ({flag}) applies only to {what}, and this is a {_KIND_NAMES[kind]}"
            raise LogError(msg)
    if kind == "bag" and options["time_unit"] != "s":
        msg = f"{path}: time_unit does not apply to a ROS 2 bag (header stamps are s + ns)"
        raise LogError(msg)


def read_log(
    path: str | Path,
    *,
    topic: str | None = None,
    normal: str | None = None,
    tangential: str | None = None,
    base_topic: str | None = None,
    base_axis: str | None = None,
    base_column: str | None = None,
    force_unit: str = "N",
    time_unit: str = "s",
) -> Log:
    """Read and validate a force log: CSV, Parquet or ROS 2 bag.

    Parameters
    ----------
    path : str or Path
        ``.csv``, ``.parquet``, a ``.db3`` or ``.mcap`` file, or a bag directory.
    topic : str, optional
        Bags: the ``geometry_msgs/msg/WrenchStamped`` topic; default the bag's only one.
    normal : str, optional
        Bags: force axis giving fn and its sign, e.g. ``"-z"`` (the default:
        a sensor whose z axis points out of the pad reads pressing as -z).
    tangential : str, optional
        Bags: force axis giving ft, default ``"x"``.
    base_topic : str, optional
        Bags: topic of the base position, m (PointStamped, PoseStamped,
        Vector3Stamped or TransformStamped), interpolated onto the force stamps.
    base_axis : str, optional
        Bags: component of the base message that is the base position, default ``"x"``.
    base_column : str, optional
        CSV and Parquet: column of the base position, m; default ``"base"`` (optional column).
    force_unit : {"N", "mN"}
        Unit of the forces in the file.
    time_unit : {"s", "ms", "us", "ns"}
        CSV and Parquet: unit of ``t``. Bags use their header stamps (must stay ``"s"``).

    Returns
    -------
    Log
        The validated log, SI units; bag times start at 0 at the first message.

    Raises
    ------
    LogError
        Any rule of :mod:`slipguard.io.log_model` broken, an unreadable file, or an
        option that does not apply to the file's format.
    """
    p = Path(path)
    kind = _format_of(p)
    options = {
        "topic": topic,
        "normal": normal,
        "tangential": tangential,
        "base_topic": base_topic,
        "base_axis": base_axis,
        "base_column": base_column,
        "time_unit": time_unit,
    }
    _check_options(p, kind, options)
    if kind == "bag":
        return _log_from_bag(
            p,
            topic=topic,
            normal=normal or _DEFAULT_NORMAL,
            tangential=tangential or _DEFAULT_TANGENTIAL,
            base_topic=base_topic,
            base_axis=base_axis or _DEFAULT_BASE_AXIS,
            force_unit=force_unit,
        )
    reader = _log_from_csv if kind == "csv" else _log_from_parquet
    return reader(p, base_column or _DEFAULT_BASE_COLUMN, force_unit, time_unit)
