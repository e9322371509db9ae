"""ROS 2 bag logs: the force and base series of :mod:`slipguard.io.bags` as a :class:`~slipguard.io.log_model.Log`.

Time is the header stamp (relative to the first message); ``normal`` and
``tangential`` name the force axes and signs; a base topic is interpolated
linearly onto the force stamps.  The rules are those of
:mod:`slipguard.io.log_model`.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from slipguard.errors import LogError
from slipguard.io.bags import StampedSeries, read_bag
from slipguard.io.log_model import (
    Log,
    _build,
    _Context,
)

__all__: list[str] = []

_DEFAULT_NORMAL = "-z"
_DEFAULT_TANGENTIAL = "x"
_DEFAULT_BASE_AXIS = "x"
_AXES = "xyz"


def _parse_axis(path: Path, name: str, spec: str) -> tuple[int, float, str]:
    """``"-z"`` -> (2, -1.0, "-z"): axis index, sign and a canonical spelling."""
    text = spec.strip().lower()
    sign = -1.0 if text.startswith("-") else 1.0
    letter = text.lstrip("+-")
    if len(text) - len(letter) > 1 or letter not in tuple(_AXES):
        msg = f"{path}: {name} = {spec!r} is not an axis; expected x, y or z with an optional sign, e.g. -z"
        raise LogError(msg)
    return _AXES.index(letter), sign, ("-" if sign < 0 else "") + letter


def _axis_values(series: StampedSeries, axis: tuple[int, float, str]) -> NDArray[np.float64]:
    """The signed component of a series' vectors."""
    return axis[1] * series.xyz[:, axis[0]]


def _axis_label(series: StampedSeries, name: str, axis: tuple[int, float, str]) -> str:
    sign = "-" if axis[1] < 0 else ""
    return f"topic {series.topic}, {name} (= {sign}{series.field}.{axis[2].lstrip('-')})"


def _stamp_text(stamp: int) -> str:
    return f"stamp {stamp // 1_000_000_000}.{stamp % 1_000_000_000:09d} s"


def _check_base_stamps(path: Path, base: StampedSeries) -> None:
    """Base stamps: at least two, strictly increasing."""
    if base.stamps.size < 2:
        msg = f"{path}: topic {base.topic} has {base.stamps.size} message; expected at least 2 to interpolate the base"
        raise LogError(msg)
    bad = np.diff(base.stamps) <= 0
    if bad.any():
        i = int(np.argmax(bad)) + 1
        kind = "repeats" if base.stamps[i] == base.stamps[i - 1] else "is before"
        msg = (
            f"{path}: topic {base.topic}, header.stamp, message {i + 1}: {_stamp_text(int(base.stamps[i]))} {kind} "
            f"message {i}; stamps must be strictly increasing"
        )
        raise LogError(msg)


def _check_base_coverage(path: Path, base: StampedSeries, forces: StampedSeries) -> None:
    """The base stamps span the force stamps, give or take one base step."""
    slack = int(np.median(np.diff(base.stamps)))
    lo, hi = int(base.stamps[0]) - slack, int(base.stamps[-1]) + slack
    f_lo, f_hi = int(forces.stamps.min()), int(forces.stamps.max())
    if f_lo < lo or f_hi > hi:
        msg = (
            f"{path}: topic {base.topic}: the base stamps ({_stamp_text(int(base.stamps[0]))} to "
            f"{_stamp_text(int(base.stamps[-1]))}) do not cover the force stamps of {forces.topic} "
            f"({_stamp_text(f_lo)} to {_stamp_text(f_hi)}); expected the base recorded over the whole log"
        )
        raise LogError(msg)


def _interpolate_base(
    path: Path, base: StampedSeries, forces: StampedSeries, axis: tuple[int, float, str]
) -> NDArray[np.float64]:
    """The base position, m, linearly interpolated onto the force stamps."""
    _check_base_stamps(path, base)
    _check_base_coverage(path, base, forces)
    values = _axis_values(base, axis)
    bad = ~np.isfinite(values)
    if bad.any():
        i = int(np.argmax(bad))
        label = _axis_label(base, "base", axis)
        msg = f"{path}: {label}, message {i + 1}: {float(values[i])}; the base position must be finite, m"
        raise LogError(msg)
    origin = forces.stamps[0]
    at, stamps = (forces.stamps - origin).astype(float), (base.stamps - origin).astype(float)
    on_forces: NDArray[np.float64] = np.interp(at, stamps, values)
    return on_forces


def _log_from_bag(
    path: Path,
    *,
    topic: str | None,
    normal: str,
    tangential: str,
    base_topic: str | None,
    base_axis: str,
    force_unit: str,
) -> Log:
    n_axis = _parse_axis(path, "normal", normal)
    t_axis = _parse_axis(path, "tangential", tangential)
    b_axis = _parse_axis(path, "base_axis", base_axis)
    if n_axis[0] == t_axis[0]:
        msg = f"{path}: normal = {normal!r} and tangential = {tangential!r} are the same axis; expected two axes"
        raise LogError(msg)
    forces, base_series = read_bag(path, topic=topic, base_topic=base_topic)
    base = None if base_series is None else _interpolate_base(path, base_series, forces, b_axis)
    stamps = forces.stamps
    labels = {
        "t": f"topic {forces.topic}, header.stamp",
        "fn": _axis_label(forces, "fn", n_axis),
        "ft": _axis_label(forces, "ft", t_axis),
    }
    if base_series is not None:
        labels["base"] = _axis_label(base_series, "base", b_axis) + " interpolated"
    hint = "is the normal axis or its sign wrong (--normal), or the sensor not tared?"
    ctx = _Context(str(path), lambda i: f"message {i + 1} ({_stamp_text(int(stamps[i]))})", labels, hint)
    t = (stamps - stamps[0]).astype(float) * 1e-9
    return _build(
        t,
        _axis_values(forces, t_axis),
        _axis_values(forces, n_axis),
        base,
        ctx,
        force_unit,
        "s",
        t_start=float(stamps[0]) * 1e-9,
    )
