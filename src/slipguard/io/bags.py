"""Reading stamped vectors out of ROS 2 bags (sqlite3 or MCAP storage).

This module knows about rosbags and ROS message types, and nothing about
forces, units or what a valid log is: it returns the header stamps and the
(x, y, z) vector of every message on a topic, in the order they are stored.
:mod:`slipguard.io.bag_log` turns that into a :class:`~slipguard.io.log_model.Log`.

rosbags is an optional dependency (``pip install 'slipguard[ros]'``), imported
only when a bag is read.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from slipguard.errors import LogError

__all__ = ["WRENCH", "VECTOR_FIELDS", "StampedSeries", "is_bag", "read_bag"]

#: the message type a force topic must have
WRENCH = "geometry_msgs/msg/WrenchStamped"

#: the vector read from each message type (dotted path inside the message)
VECTOR_FIELDS: dict[str, str] = {
    WRENCH: "wrench.force",
    "geometry_msgs/msg/PointStamped": "point",
    "geometry_msgs/msg/PoseStamped": "pose.position",
    "geometry_msgs/msg/Vector3Stamped": "vector",
    "geometry_msgs/msg/TransformStamped": "transform.translation",
}

_BAG_SUFFIXES = (".db3", ".mcap")


@dataclass(frozen=True)
class StampedSeries:
    """The messages of one topic, in storage order.

    Attributes
    ----------
    topic : str
        The topic's name.
    msgtype : str
        Its ROS message type.
    field : str
        Which vector of the message ``xyz`` holds (e.g. ``"wrench.force"``).
    stamps : ndarray of int64, shape (n,)
        ``header.stamp`` of every message, ns since the epoch.
    xyz : ndarray of float, shape (n, 3)
        The vector's x, y, z of every message, in the message's own unit.
    """

    topic: str
    msgtype: str
    field: str
    stamps: NDArray[np.int64]
    xyz: NDArray[np.float64]


def is_bag(path: Path) -> bool:
    """True when ``path`` is a bag directory (has metadata.yaml) or a .db3/.mcap file."""
    if path.is_dir():
        return (path / "metadata.yaml").is_file()
    return path.suffix.lower() in _BAG_SUFFIXES


def read_bag(
    path: str | Path, *, topic: str | None, base_topic: str | None = None
) -> tuple[StampedSeries, StampedSeries | None]:
    """Read the force topic (and optionally a base-position topic) of a bag.

    Parameters
    ----------
    path : str or Path
        A bag directory (with metadata.yaml), or one .db3 or .mcap file.
    topic : str or None
        The ``geometry_msgs/msg/WrenchStamped`` topic; None picks the bag's only
        topic of that type.
    base_topic : str or None
        A topic of a type in :data:`VECTOR_FIELDS` giving the base position.

    Returns
    -------
    forces : StampedSeries
        The force vectors (``wrench.force``).
    base : StampedSeries or None
        The base topic's vectors, or None without ``base_topic``.

    Raises
    ------
    LogError
        rosbags missing, an unreadable or truncated bag, a missing or empty
        topic, or a topic of the wrong message type.
    """
    rosbag2, typestore = _import_rosbags(path)
    _check_sqlite_sizes(Path(path))
    with _reader_errors(path), rosbag2.Reader(Path(path)) as reader:
        conns = _connections_by_topic(reader)
        force_topic = _choose_force_topic(path, conns, topic, base_topic)
        forces = _read_topic(path, reader, typestore, conns, force_topic, (WRENCH,))
        base = None
        if base_topic is not None:
            allowed = tuple(t for t in VECTOR_FIELDS if t != WRENCH)
            base = _read_topic(path, reader, typestore, conns, base_topic, allowed)
    return forces, base


def _check_sqlite_sizes(path: Path) -> None:
    """A .db3 file is a whole number of sqlite pages; anything else was cut short.

    sqlite itself may read a file whose last page is cut without complaint, so
    this catches a truncation it would miss.
    """
    files = sorted(path.glob("*.db3")) if path.is_dir() else [path] if path.suffix.lower() == ".db3" else []
    for file in files:
        size = file.stat().st_size
        with open(file, "rb") as fh:
            header = fh.read(100)
        if len(header) < 100 or not header.startswith(b"SQLite format 3\0"):
            continue  # not sqlite at all: rosbags gives the error
        page = int.from_bytes(header[16:18], "big")
        page = 65536 if page == 1 else page
        if page and size % page:
            msg = f"{file}: {size} bytes is not a whole number of {page}-byte sqlite pages; the file looks truncated"
            raise LogError(msg)


def _check_counts(path: str | Path, series: StampedSeries, group: list[Any]) -> None:
    """As many messages read as the bag's index lists (fewer: truncated)."""
    listed = sum(int(conn.msgcount) for conn in group)
    if series.stamps.size < listed:
        msg = (
            f"{path}: topic {series.topic}: read {series.stamps.size} messages, but the bag lists {listed}; "
            f"the bag looks truncated"
        )
        raise LogError(msg)


def _import_rosbags(path: str | Path) -> tuple[Any, Any]:
    """rosbags' rosbag2 module and a ROS 2 Humble typestore, or a LogError."""
    try:
        from rosbags import rosbag2
        from rosbags.typesys import Stores, get_typestore
    except ImportError as exc:
        msg = f"{path}: reading ROS 2 bags needs rosbags (pip install 'slipguard[ros]')"
        raise LogError(msg) from exc
    return rosbag2, get_typestore(Stores.ROS2_HUMBLE)


@contextmanager
def _reader_errors(path: str | Path) -> Iterator[None]:
    """Turn whatever rosbags or its storage backends raise into one LogError.

    A truncated or corrupt file surfaces from deep inside sqlite, apsw or the
    MCAP parser under many exception types, so everything but our own
    LogError is caught here, at the boundary with the third-party reader.
    """
    try:
        yield
    except LogError:
        raise
    except Exception as exc:
        msg = f"{path}: cannot read the ROS 2 bag ({type(exc).__name__}: {exc}); is the file truncated or not a bag?"
        raise LogError(msg) from exc


def _connections_by_topic(reader: Any) -> dict[str, list[Any]]:
    """The bag's connections grouped by topic."""
    conns: dict[str, list[Any]] = {}
    for conn in reader.connections:
        conns.setdefault(conn.topic, []).append(conn)
    return conns


def _describe_topics(conns: dict[str, list[Any]]) -> str:
    """``/a (type), /b (type)`` for error messages."""
    if not conns:
        return "the bag has no topics"
    items = ", ".join(f"{name} ({group[0].msgtype})" for name, group in sorted(conns.items()))
    return f"its topics: {items}"


def _choose_force_topic(
    path: str | Path, conns: dict[str, list[Any]], topic: str | None, base_topic: str | None
) -> str:
    """The requested topic, or the bag's only WrenchStamped topic (the base topic aside)."""
    if topic is not None:
        return topic
    wrenches = sorted(name for name, group in conns.items() if group[0].msgtype == WRENCH and name != base_topic)
    if len(wrenches) == 1:
        return wrenches[0]
    if not wrenches:
        msg = f"{path}: no {WRENCH} topic in the bag; {_describe_topics(conns)}"
    else:
        msg = f"{path}: several {WRENCH} topics ({', '.join(wrenches)}); choose one, topic='NAME'"
    raise LogError(msg)


def _read_topic(
    path: str | Path,
    reader: Any,
    typestore: Any,
    conns: dict[str, list[Any]],
    topic: str,
    allowed: tuple[str, ...],
) -> StampedSeries:
    """Every message of ``topic``: header stamps and vectors."""
    group = _topic_connections(path, conns, topic, allowed)
    msgtype = group[0].msgtype
    field = VECTOR_FIELDS[msgtype]
    getter = _vector_getter(field)
    stamps: list[int] = []
    xyz: list[tuple[float, float, float]] = []
    for conn, _, raw in reader.messages(connections=group):
        message = typestore.deserialize_cdr(raw, conn.msgtype)
        stamps.append(int(message.header.stamp.sec) * 1_000_000_000 + int(message.header.stamp.nanosec))
        vector = getter(message)
        xyz.append((float(vector.x), float(vector.y), float(vector.z)))
    if not stamps:
        msg = f"{path}: topic {topic} has no messages"
        raise LogError(msg)
    series = StampedSeries(topic, msgtype, field, np.array(stamps, dtype=np.int64), np.array(xyz, dtype=float))
    _check_counts(path, series, group)
    return series


def _topic_connections(
    path: str | Path, conns: dict[str, list[Any]], topic: str, allowed: tuple[str, ...]
) -> list[Any]:
    """The connections of ``topic``, checked to exist and to carry an allowed type."""
    if topic not in conns:
        msg = f"{path}: no topic {topic} in the bag; {_describe_topics(conns)}"
        raise LogError(msg)
    group = conns[topic]
    for conn in group:
        if conn.msgtype not in allowed:
            msg = f"{path}: topic {topic} has message type {conn.msgtype}, expected {' or '.join(allowed)}"
            raise LogError(msg)
    return group


def _vector_getter(field: str) -> Callable[[Any], Any]:
    """A function returning the vector at dotted path ``field`` of a message."""
    parts = field.split(".")

    def get(message: Any) -> Any:
        for part in parts:
            message = getattr(message, part)
        return message

    return get
