"""Reading recorded fingertip force logs: the one reader behind every command.

``detect``, ``explore --log`` and ``fit`` all read a log through
:func:`read_log` (with the command-line flags of :func:`add_log_arguments`),
which returns a validated :class:`Log` in SI units.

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

Validation rules (each broken rule raises :class:`~slipguard.errors.LogError`
with one message naming the file, the field, the row where there is one, and
what was expected). Rows, lines and messages are counted from 1 (CSV: the
header is line 1); in-memory arrays are named by their 0-based index.

- At least :data:`MIN_SAMPLES` samples; every time finite and strictly
  increasing (no duplicates). Irregular sampling is kept as it is.
- A lost sample is NaN in both ``ft`` and ``fn``: NaN in either makes both
  NaN. Not every sample may be lost. An infinite force is an error, not a
  lost sample. ``base`` must be finite everywhere.
- **Negative normal force**: a real sensor's noise makes fn slightly negative
  near zero, so fn is refused only below ``-tolerance`` with
  ``tolerance = max(NEG_FN_FLOOR, NEG_FN_SIGMAS * noise)``, i.e.
  ``max(0.05 N, 5 σ)``, where σ is fn's white-noise std estimated robustly
  from the log itself (the median absolute deviation of successive
  differences, ÷ 0.6745 √2; insensitive to steps and slow changes). Values
  within the tolerance are kept unchanged.
- **Force unit plausibility**: the peak normal force (99th percentile of
  |fn|, in N after conversion) must not exceed :data:`MAX_PEAK_FN` (1000 N,
  far above any fingertip; the usual sign of a mN log read as N), and, with
  ``force_unit="mN"``, must reach :data:`MIN_PEAK_FN_MILLI` (0.01 N: a whole
  log below 10 mN is sensor noise; the usual sign of a N log read as mN).
  The message suggests ``--force-unit``.
- **Clock epoch**: a CSV or Parquet log whose first time is at least
  :data:`EPOCH_MIN` (1e6 s, about 11.6 days, in SI after the time unit) is
  stamped from a clock's epoch (Unix time in s or ns): its first time is
  subtracted so that ``t`` starts at 0, as a bag's does, and kept as
  :attr:`Log.t_start`. The subtraction is exact on the values as read (the
  epoch itself is rounded to a float, about 0.2 us in s and 0.13 us in ns).
- **Time unit plausibility**: the median time step must give a sampling rate
  in [:data:`MIN_RATE`, :data:`MAX_RATE`] = [10 Hz, 1 MHz]. The lower bound
  is 10 Hz, not 1 Hz, because the commonest mistake, a 1 kHz log stamped in
  ms read as s, lands exactly on 1 Hz; nothing slower than 10 Hz can resolve
  a slip event. The message suggests ``--time-unit``.
"""

from __future__ import annotations

import argparse
import codecs
import csv
import math
from collections.abc import Callable, Iterator, Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from slipguard.errors import LogError
from slipguard.io.bags import StampedSeries, is_bag, read_bag
from slipguard.io.subsample import BlockSampler, blocks_of
from slipguard.io.tables import write_csv

__all__ = [
    "Log",
    "read_log",
    "log_notes",
    "shift_note",
    "EPOCH_MIN",
    "write_log_csv",
    "add_log_arguments",
    "log_from_args",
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
    "stream_from_args",
    "estimated_rows",
    "CHUNK_ROWS",
]

#: factor to N of each accepted force unit
FORCE_UNITS: dict[str, float] = {"N": 1.0, "mN": 1e-3}
#: factor to s of each accepted time unit (CSV, Parquet and arrays; bag stamps are always s + ns)
TIME_UNITS: dict[str, float] = {"s": 1.0, "ms": 1e-3, "us": 1e-6, "ns": 1e-9}
#: fewest samples a log may have
MIN_SAMPLES = 2
#: a log whose first time (s) is at least this is stamped from an epoch: its times are shifted to start at 0
EPOCH_MIN = 1.0e6
#: plausible sampling rates, Hz (from the median time step)
MIN_RATE = 10.0
MAX_RATE = 1.0e6
#: the 99th percentile of |fn| may not exceed this, N
MAX_PEAK_FN = 1000.0
#: with force_unit="mN", the 99th percentile of |fn| must reach this, N
MIN_PEAK_FN_MILLI = 0.01
#: fn may dip below zero by max(NEG_FN_FLOOR, NEG_FN_SIGMAS * noise std), N
NEG_FN_FLOOR = 0.05
NEG_FN_SIGMAS = 5.0

_DEFAULT_NORMAL = "-z"
_DEFAULT_TANGENTIAL = "x"
_DEFAULT_BASE_AXIS = "x"
_DEFAULT_BASE_COLUMN = "base"
_LOAD_COLUMN = "load"
_REQUIRED = ("t", "ft", "fn")
_AXES = "xyz"
_KIND_NAMES = {"csv": "CSV file", "parquet": "Parquet file", "bag": "ROS 2 bag"}


@dataclass(frozen=True, eq=False)
class Log:
    """A recorded force log in SI units, validated.

    Build one with :func:`read_log` or :meth:`Log.from_arrays`, which check
    every rule of the module docstring; the constructor itself only checks
    shapes and makes read-only float copies.

    Attributes
    ----------
    t : ndarray, shape (n,)
        Sample times, s, strictly increasing (irregular sampling allowed).
    ft : ndarray, shape (n,)
        Tangential force, N; NaN at a lost sample.
    fn : ndarray, shape (n,)
        Normal force, N; NaN at a lost sample (exactly where ``ft`` is NaN).
    base : ndarray, shape (n,)
        Base position, m; zeros when the log has none.
    source : str
        Where the log came from (the path), for messages.
    has_base : bool
        Whether ``base`` was recorded (False: it is all zeros).
    load : ndarray, shape (n,), or None
        External tangential load on the object, N, when the log has a ``load``
        column (CSV, Parquet); None otherwise.
    t_start : float
        The time, s, on the file's own clock, that was subtracted from ``t``
        so that it starts at 0: a bag's first stamp, a CSV or Parquet log's
        first time when it is an epoch time (>= :data:`EPOCH_MIN`); else 0.
    """

    t: NDArray[np.float64]
    ft: NDArray[np.float64]
    fn: NDArray[np.float64]
    base: NDArray[np.float64]
    source: str = "<arrays>"
    has_base: bool = False
    load: NDArray[np.float64] | None = None
    t_start: float = 0.0

    def __post_init__(self) -> None:
        names = ("t", "ft", "fn", "base") + (() if self.load is None else ("load",))
        for name in names:
            arr = np.array(getattr(self, name), dtype=float)
            arr.setflags(write=False)
            object.__setattr__(self, name, arr)
        _check_shapes(self.t, self.ft, self.fn, self.base, _Context.arrays(self.source))
        if self.load is not None and self.load.shape != self.t.shape:
            msg = f"{self.source}: load: {self.load.shape} values, but t has {self.t.size}; expected one per sample"
            raise LogError(msg)

    @classmethod
    def _owned(cls, t: NDArray[np.float64], ft: NDArray[np.float64], fn: NDArray[np.float64],
               base: NDArray[np.float64], source: str, has_base: bool,
               load: NDArray[np.float64] | None, t_start: float = 0.0) -> Log:  # fmt: skip
        """A log of float arrays the caller hands over (made read-only, not copied)."""
        log = object.__new__(cls)
        for name, value in (("t", t), ("ft", ft), ("fn", fn), ("base", base), ("load", load)):
            if value is not None:
                value.setflags(write=False)
            object.__setattr__(log, name, value)
        object.__setattr__(log, "source", source)
        object.__setattr__(log, "has_base", has_base)
        object.__setattr__(log, "t_start", float(t_start))
        return log

    @classmethod
    def from_arrays(
        cls,
        t: ArrayLike,
        ft: ArrayLike,
        fn: ArrayLike,
        base: ArrayLike | None = None,
        *,
        source: str = "<arrays>",
        force_unit: str = "N",
        time_unit: str = "s",
        load: ArrayLike | None = None,
    ) -> Log:
        """A validated log from in-memory arrays.

        Parameters
        ----------
        t : array_like, shape (n,)
            Sample times, in ``time_unit``.
        ft, fn : array_like, shape (n,)
            Tangential and normal force, in ``force_unit``; NaN marks a lost sample.
        base : array_like, shape (n,), optional
            Base position, m. Omitted: zeros, and ``has_base`` is False.
        source : str
            Name used in error messages and kept as :attr:`source`.
        force_unit : {"N", "mN"}
            Unit of ``ft`` and ``fn``.
        time_unit : {"s", "ms", "us", "ns"}
            Unit of ``t``.
        load : array_like, shape (n,), optional
            External tangential load on the object, in ``force_unit``; finite.

        Raises
        ------
        LogError
            When any rule of the module docstring is broken.
        """
        return _build(t, ft, fn, base, _Context.arrays(source), force_unit, time_unit, load)

    def __len__(self) -> int:
        return int(self.t.size)

    @property
    def has_load(self) -> bool:
        """Whether the log carries the external load (a ``load`` column)."""
        return self.load is not None

    @property
    def lost(self) -> NDArray[np.bool_]:
        """True at every lost sample (NaN forces)."""
        return np.isnan(self.fn)

    @property
    def rate(self) -> float:
        """Nominal sampling rate, Hz: 1 / the median time step."""
        return float(1.0 / np.median(np.diff(self.t)))


# ----------------------------------------------------------------------------
# naming fields and rows in messages


@dataclass(frozen=True)
class _Context:
    """How one source names itself, its fields and its rows in error messages."""

    source: str
    row_name: Callable[[int], str]
    labels: Mapping[str, str] = field(default_factory=dict)
    fn_hint: str = "check the sign of fn and that the sensor was tared"

    @classmethod
    def arrays(cls, source: str) -> _Context:
        return cls(source, lambda i: f"index {i}")

    def shifted(self, offset: int) -> _Context:
        """The same context for a chunk whose row 0 is row ``offset`` of the log."""
        name = self.row_name
        return replace(self, row_name=lambda i: name(i + offset))

    def label(self, name: str) -> str:
        return self.labels.get(name, name)

    def fail(self, name: str, what: str, row: int | None = None) -> LogError:
        where = f"{self.label(name)}" if row is None else f"{self.label(name)}, {self.row_name(row)}"
        return LogError(f"{self.source}: {where}: {what}")


# ----------------------------------------------------------------------------
# validation (SI arrays)


def _build(
    t: ArrayLike,
    ft: ArrayLike,
    fn: ArrayLike,
    base: ArrayLike | None,
    ctx: _Context,
    force_unit: str,
    time_unit: str,
    load: ArrayLike | None = None,
    owned: bool = False,
    t_start: float = 0.0,
) -> Log:
    """Convert to SI, check every rule, and make the :class:`Log`.

    With ``owned`` the float arrays are the caller's to give away (a reader's
    fresh columns): they are converted in place instead of copied.
    """
    force_scale = _unit_factor(ctx, "force_unit", force_unit, FORCE_UNITS)
    time_scale = _unit_factor(ctx, "time_unit", time_unit, TIME_UNITS)
    t_in = np.asarray(t)
    t_raw = t_in if t_in.dtype.kind in "iu" else np.asarray(t_in, dtype=float)
    origin = _epoch_origin(t_raw, time_scale)
    if origin:  # subtracted in the file's unit: exact on integers, and on the close floats of an epoch
        t_si = _si(t_raw - t_raw[0], time_scale, True)
        t_start = origin * time_scale
    else:
        t_si = _si(t, time_scale, owned)
    ft_si = _si(ft, force_scale, owned)
    fn_si = _si(fn, force_scale, owned)
    has_base = base is not None
    base_si = _si(base, 1.0, owned) if has_base else np.zeros_like(t_si)
    _check_shapes(t_si, ft_si, fn_si, base_si, ctx)
    _check_times(t_si, ctx)
    _check_forces_finite(ft_si, fn_si, ctx)
    _mark_lost(ft_si, fn_si, ctx)
    t_blocks, fn_blocks = blocks_of(t_si), blocks_of(fn_si)
    _check_rate(_median_step(t_blocks), ctx, time_unit)
    _check_force_scale(_peak_fn(fn_blocks), ctx, force_unit)
    _check_negative_fn(fn_si, _noise_std(fn_blocks), ctx)
    if has_base:
        _check_finite(base_si, "base", ctx, "the base position must be a finite number, m")
    load_si = None if load is None else _si(load, force_scale, owned)
    if load_si is not None:
        if load_si.shape != t_si.shape:
            raise ctx.fail("load", f"{load_si.size} values, but t has {t_si.size}; expected one value per sample")
        _check_finite(load_si, "load", ctx, "the load must be a finite number")
    return Log._owned(t_si, ft_si, fn_si, base_si, ctx.source, has_base, load_si, t_start)


def _epoch_origin(t_raw: NDArray[np.float64], scale: float) -> float:
    """The first time, in the file's unit, when it is an epoch time (>= :data:`EPOCH_MIN` s); else 0."""
    if t_raw.size and math.isfinite(float(t_raw[0])) and float(t_raw[0]) * scale >= EPOCH_MIN:
        return float(t_raw[0])
    return 0.0


def log_notes(log: Log) -> list[str]:
    """What a command should tell the user about a log it read: lost samples, a shifted clock.

    Parameters
    ----------
    log : Log
        The log.

    Returns
    -------
    list of str
        ``"warning: LOG: 12 lost samples (NaN) of 3500"`` when some are
        lost, and ``"note: LOG: times shifted to start at 0 (first time
        stamp 1765000000.000 s)"`` when its epoch times were shifted (LOG the
        log's source); empty when neither.
    """
    notes = []
    lost = int(np.count_nonzero(np.isnan(log.fn)))
    if lost:
        notes.append(f"warning: {log.source}: {lost} lost sample{'s' if lost != 1 else ''} (NaN) of {len(log)}")
    if log.t_start >= EPOCH_MIN:
        notes.append(shift_note(log.source, log.t_start))
    return notes


def shift_note(source: str, t_start: float) -> str:
    """The note that a log's epoch times were shifted to start at 0 (``t_start`` in s)."""
    return f"note: {source}: times shifted to start at 0 (first time stamp {t_start:.3f} s)"


def _si(values: ArrayLike, scale: float, owned: bool) -> NDArray[np.float64]:
    """A float array in SI units: a fresh copy, or ``values`` itself scaled in place when ``owned``."""
    arr = np.asarray(values, dtype=float) if owned else np.array(values, dtype=float)
    if not arr.flags.writeable:
        arr = np.array(arr)
    if scale != 1.0:
        arr *= scale
    return arr


def _unit_factor(ctx: _Context, name: str, unit: str, units: Mapping[str, float]) -> float:
    """The factor to SI of ``unit``, or a LogError naming the accepted units."""
    if unit not in units:
        msg = f"{ctx.source}: {name} = {unit!r} is not a unit slipguard reads; expected one of {', '.join(units)}"
        raise LogError(msg)
    return units[unit]


def _check_shapes(t: NDArray[Any], ft: NDArray[Any], fn: NDArray[Any], base: NDArray[Any], ctx: _Context) -> None:
    """1-D arrays of one length, at least MIN_SAMPLES long."""
    for name, arr in (("t", t), ("ft", ft), ("fn", fn), ("base", base)):
        if arr.ndim != 1:
            raise ctx.fail(name, f"expected a 1-D array, got shape {arr.shape}")
        if arr.size != t.size:
            raise ctx.fail(name, f"{arr.size} values, but t has {t.size}; expected one value per sample")
    if t.size < MIN_SAMPLES:
        msg = f"{ctx.source}: the log has {t.size} sample(s); expected at least {MIN_SAMPLES}"
        raise LogError(msg)


def _check_finite(values: NDArray[np.float64], name: str, ctx: _Context, expected: str) -> None:
    """Every value finite, else an error at the first bad row."""
    bad = ~np.isfinite(values)
    if bad.any():
        i = int(np.argmax(bad))
        raise ctx.fail(name, f"{name} = {float(values[i])}; {expected}", i)


def _check_times(t: NDArray[np.float64], ctx: _Context) -> None:
    """Finite and strictly increasing; a duplicate and a step back are told apart."""
    _check_finite(t, "t", ctx, "every time must be a finite number")
    steps = np.diff(t)
    bad = steps <= 0
    if not bad.any():
        return
    i = int(np.argmax(bad)) + 1
    before = f"{ctx.row_name(i - 1)} (t = {float(t[i - 1])!r} s)"
    if steps[i - 1] == 0:
        what = f"t = {float(t[i])!r} s repeats {before}: duplicate timestamp; times must be strictly increasing"
    else:
        what = f"t = {float(t[i])!r} s is before {before}; times must be strictly increasing (sort the log by time)"
    raise ctx.fail("t", what, i)


def _check_forces_finite(ft: NDArray[np.float64], fn: NDArray[np.float64], ctx: _Context) -> None:
    """No infinite force (NaN is a lost sample and allowed)."""
    for name, values in (("ft", ft), ("fn", fn)):
        bad = np.isinf(values)
        if bad.any():
            i = int(np.argmax(bad))
            what = f"{name} = {float(values[i])}; a force must be finite (a lost sample is an empty field or NaN)"
            raise ctx.fail(name, what, i)


def _mark_lost(ft: NDArray[np.float64], fn: NDArray[np.float64], ctx: _Context) -> None:
    """Make a sample lost in both forces when it is lost in either (in place)."""
    lost = np.isnan(ft) | np.isnan(fn)
    if lost.all():
        msg = f"{ctx.source}: every sample is lost (ft or fn is empty or NaN in all {ft.size} rows); expected forces"
        raise LogError(msg)
    ft[lost] = np.nan
    fn[lost] = np.nan


def _median_step(t_blocks: Sequence[NDArray[np.float64]]) -> float:
    """The median time step, s, of a log's subsample (steps within each block)."""
    return float(np.median(np.concatenate([np.diff(b) for b in t_blocks])))


def _check_rate(step: float, ctx: _Context, time_unit: str) -> None:
    """The median step gives a sampling rate in [MIN_RATE, MAX_RATE]."""
    rate = 1.0 / step
    if MIN_RATE <= rate <= MAX_RATE:
        return
    what = (
        f"the median time step {step:.6g} s means a sampling rate of {rate:.6g} Hz, outside "
        f"[{MIN_RATE:.0f} Hz, {MAX_RATE:.0f} Hz], with time unit {time_unit}"
    )
    hint = _suggest_time_unit(step / TIME_UNITS.get(time_unit, 1.0), time_unit)
    raise ctx.fail("t", what + hint)


def _suggest_time_unit(raw_step: float, current: str) -> str:
    """``; if the times are in ms, pass --time-unit ms`` for the unit giving the most usual rate."""
    candidates = {u: 1.0 / (raw_step * f) for u, f in TIME_UNITS.items() if u != current}
    plausible = {u: r for u, r in candidates.items() if MIN_RATE <= r <= MAX_RATE}
    if not plausible:
        return ""
    best = min(plausible, key=lambda u: abs(math.log10(plausible[u] / 1000.0)))
    return f"; if the times are in {best}, pass --time-unit {best}"


def _peak_fn(fn_blocks: Sequence[NDArray[np.float64]]) -> float:
    """The 99th percentile of |fn|, N, over a log's subsample (lost samples left out)."""
    values = np.abs(np.concatenate(fn_blocks))
    values = values[np.isfinite(values)]
    return float(np.percentile(values, 99)) if values.size else 0.0


def _check_force_scale(peak: float, ctx: _Context, force_unit: str) -> None:
    """The peak |fn| is plausible for a fingertip, else the unit is likely 1000x off."""
    if peak > MAX_PEAK_FN:
        what = (
            f"forces look too large: 99th percentile of |fn| = {peak:.6g} N > {MAX_PEAK_FN:g} N "
            f"with force unit {force_unit}"
        )
        hint = "; if the log is in mN, pass --force-unit mN" if force_unit == "N" else ""
        raise ctx.fail("fn", what + hint)
    if force_unit == "mN" and peak < MIN_PEAK_FN_MILLI:
        what = (
            f"forces look too small: 99th percentile of |fn| = {peak:.6g} N < {MIN_PEAK_FN_MILLI:g} N "
            f"with force unit mN (sensor noise level); if the log is in N, pass --force-unit N"
        )
        raise ctx.fail("fn", what)


def _noise_std(blocks: Sequence[NDArray[np.float64]]) -> float:
    """Robust white-noise std of a signal: MAD of successive differences / (0.6745 √2).

    Taken over a log's subsample (:mod:`slipguard.io.subsample`): differences
    within each block.
    """
    steps = np.concatenate([np.diff(b) for b in blocks])
    steps = steps[np.isfinite(steps)]
    if steps.size < 2:
        return 0.0
    mad = float(np.median(np.abs(steps - np.median(steps))))
    return mad / (0.6745 * math.sqrt(2.0))


def _fn_tolerance(sigma: float) -> float:
    """How far below zero fn may go, N, given its noise std ``sigma``."""
    return max(NEG_FN_FLOOR, NEG_FN_SIGMAS * sigma)


def _negative_fn_error(value: float, i: int, sigma: float, ctx: _Context) -> LogError:
    tolerance = _fn_tolerance(sigma)
    what = (
        f"fn = {value:.6g} N is below -{tolerance:.3g} N (tolerance max({NEG_FN_FLOOR:g} N, "
        f"{NEG_FN_SIGMAS:g} x noise std {sigma:.3g} N)); a normal force cannot be negative: {ctx.fn_hint}"
    )
    return ctx.fail("fn", what, i)


def _check_negative_fn(fn: NDArray[np.float64], sigma: float, ctx: _Context) -> None:
    """fn below -max(NEG_FN_FLOOR, NEG_FN_SIGMAS * noise std) is an error."""
    with np.errstate(invalid="ignore"):
        bad = fn < -_fn_tolerance(sigma)
    if not bad.any():
        return
    i = int(np.argmax(bad))
    raise _negative_fn_error(float(fn[i]), i, sigma, ctx)


# ----------------------------------------------------------------------------
# CSV
#
# pyarrow's CSV reader parses the file (fast, in blocks); whenever it cannot
# take a file as the rules allow (a field it will not parse, a short row, an
# empty time, a cut last line), the file goes through Python's csv module
# instead, which either reads it or finds the precise error.  Rows are
# counted as Python's csv module counts them (blank lines are skipped; the
# line of a row is where it ends), which is what messages quote.

#: bytes pyarrow parses at a time when a CSV log is streamed
_CSV_BLOCK = 1 << 20


class _Fallback(Exception):  # noqa: N818 - a signal, not an error
    """pyarrow cannot read this CSV as the rules allow: use the Python reader."""


def _read_text(path: Path) -> str:
    """The file's text (UTF-8, a BOM allowed)."""
    try:
        return path.read_text(encoding="utf-8-sig")
    except UnicodeDecodeError as exc:
        msg = f"{path}: not a text CSV file ({exc.reason} at byte {exc.start}); expected UTF-8 text"
        raise LogError(msg) from exc


def _check_utf8(path: Path) -> None:
    """The whole file is UTF-8 text, checked block by block (ASCII blocks cost almost nothing)."""
    decoder = codecs.getincrementaldecoder("utf-8")()
    offset = 0
    with path.open("rb") as fh:
        while block := fh.read(1 << 20):
            try:
                if not block.isascii() or decoder.getstate()[0]:
                    decoder.decode(block)
            except UnicodeDecodeError as exc:
                msg = f"{path}: not a text CSV file ({exc.reason} at byte {offset + exc.start}); expected UTF-8 text"
                raise LogError(msg) from exc
            offset += len(block)
        try:
            decoder.decode(b"", final=True)
        except UnicodeDecodeError as exc:
            msg = f"{path}: not a text CSV file ({exc.reason} at byte {offset}); expected UTF-8 text"
            raise LogError(msg) from exc


def _ends_complete(path: Path) -> bool:
    """Whether the file's last line is terminated (else it may have been cut while writing)."""
    with path.open("rb") as fh:
        fh.seek(-1, 2)
        return fh.read(1) in (b"\n", b"\r")


def _csv_header(path: Path, reader: Any, base_column: str) -> tuple[dict[str, int], int]:
    """Column index of t, ft, fn (and base_column when present), and the header's width."""
    header = next(reader, None)
    if header is None:
        msg = f"{path}: empty file; expected a header row with columns {', '.join(_REQUIRED)}"
        raise LogError(msg)
    names = [name.strip() for name in header]
    seen: set[str] = set()
    for name in names:
        if name in seen:
            msg = f"{path}: line 1: column {name!r} appears twice in the header"
            raise LogError(msg)
        seen.add(name)
    _check_required(path, names)
    wanted = (*_REQUIRED, base_column, _LOAD_COLUMN)
    return {name: names.index(name) for name in wanted if name in names}, len(names)


def _csv_header_of(path: Path, base_column: str) -> tuple[dict[str, int], int]:
    """:func:`_csv_header` of a file, reading only its first row."""
    with path.open(encoding="utf-8-sig", newline="") as fh:
        reader = csv.reader(fh)
        try:
            return _csv_header(path, reader, base_column)
        except csv.Error as exc:
            msg = f"{path}: line {reader.line_num}: not valid CSV ({exc})"
            raise LogError(msg) from exc


def _check_required(path: Path, names: Sequence[str]) -> None:
    """Every required column is present."""
    missing = [name for name in _REQUIRED if name not in names]
    if missing:
        found = ", ".join(repr(n) for n in names) or "none"
        msg = (
            f"{path}: missing column(s) {', '.join(missing)}; expected a header row with columns "
            f"{', '.join(_REQUIRED)} (base optional), found {found}"
        )
        raise LogError(msg)


def _csv_cell(path: Path, text: str, column: str, line: int, lost_ok: bool, last: bool) -> float:
    """One field as a float; empty is NaN (a lost sample) where ``lost_ok``.

    On an unterminated last line an empty field is a cut, not a lost sample.
    """
    text = text.strip()
    if not text:
        if lost_ok and not last:
            return math.nan
        cut = "; the file looks truncated (its last line is incomplete)" if last else ""
        msg = f"{path}: column {column}, line {line}: empty field; expected a number{cut}"
        raise LogError(msg)
    try:
        return float(text)
    except ValueError:
        msg = f"{path}: column {column}, line {line}: {text!r} is not a number"
        raise LogError(msg) from None


def _check_row_length(path: Path, row: list[str], width: int, line: int, last: bool) -> None:
    """A data row has as many fields as the header."""
    if len(row) == width:
        return
    cut = "; the file looks truncated (its last line is incomplete)" if last else ""
    msg = f"{path}: line {line}: {len(row)} field(s), expected {width} as in the header{cut}"
    raise LogError(msg)


def _python_group(
    path: Path, index: Mapping[str, int], width: int, records: list[tuple[int, list[str]]], complete: bool
) -> tuple[dict[str, NDArray[np.float64]], list[int]]:
    """Rows (with their lines) as columns: row lengths first, then each column's first bad cell."""
    for k, (line, row) in enumerate(records):
        _check_row_length(path, row, width, line, k == len(records) - 1 and not complete)
    columns = {name: _csv_column(path, records, name, col, complete) for name, col in index.items()}
    return columns, [line for line, _ in records]


def _python_csv_chunks(
    path: Path, base_column: str, rows: int | None
) -> Iterator[tuple[dict[str, NDArray[np.float64]], list[int]]]:
    """The CSV through Python's csv module, ``rows`` rows at a time (None: all at once)."""
    complete = _ends_complete(path)
    with path.open(encoding="utf-8-sig", newline="") as fh:
        reader = csv.reader(fh)
        try:
            index, width = _csv_header(path, reader, base_column)
            pending: list[tuple[int, list[str]]] = []
            seen = False
            for row in reader:
                if not any(cell.strip() for cell in row):
                    continue
                pending.append((reader.line_num, row))
                seen = True
                if rows is not None and len(pending) > rows:  # one row held back: is the group the last?
                    group, pending = pending[:rows], pending[rows:]
                    yield _python_group(path, index, width, group, True)
        except csv.Error as exc:
            msg = f"{path}: line {reader.line_num}: not valid CSV ({exc})"
            raise LogError(msg) from exc
    if not seen:
        msg = f"{path}: no data rows after the header; expected one row per sample"
        raise LogError(msg)
    yield _python_group(path, index, width, pending, complete)


def _csv_column(
    path: Path, records: list[tuple[int, list[str]]], name: str, col: int, complete: bool
) -> NDArray[np.float64]:
    """One column as floats: numpy's conversion at once, else cell by cell for the error."""
    cells = [row[col] for _, row in records]
    try:
        return np.array(cells).astype(float)
    except ValueError:
        pass  # an empty or non-numeric cell somewhere: find it, and say where
    last = len(records) - 1
    lost_ok = name in ("ft", "fn")
    values = [
        _csv_cell(path, cell, name, line, lost_ok, k == last and not complete)
        for k, (cell, (line, _)) in enumerate(zip(cells, records))
    ]
    return np.array(values, dtype=float)


class _CsvLines:
    """The file line of a data row, found (only when a message needs it) as Python's csv module counts."""

    def __init__(self, path: Path) -> None:
        self.path = path

    def __call__(self, i: int) -> int:
        with self.path.open(encoding="utf-8-sig", newline="") as fh:
            reader = csv.reader(fh)
            next(reader, None)
            k = -1
            for row in reader:
                if any(cell.strip() for cell in row):
                    k += 1
                    if k == i:
                        return reader.line_num
        return i + 2  # pragma: no cover - every row a message names was read from the file


def _arrow_options(index: Mapping[str, int], width: int, block_size: int | None) -> tuple[Any, Any, Any]:
    """pyarrow's read, parse and convert options for the wanted columns, as floats, empty fields null."""
    import pyarrow as pa
    import pyarrow.csv as pcsv

    names = [f"c{k}" for k in range(width)]
    read = pcsv.ReadOptions(column_names=names, skip_rows=1, **({} if block_size is None else {"block_size": block_size}))
    parse = pcsv.ParseOptions()
    wanted = [f"c{index[name]}" for name in index]
    convert = pcsv.ConvertOptions(include_columns=wanted, column_types={c: pa.float64() for c in wanted},
                                  null_values=[""], strings_can_be_null=False,
                                  quoted_strings_can_be_null=False)  # fmt: skip
    return read, parse, convert


def _arrow_columns(data: Any, index: Mapping[str, int]) -> dict[str, NDArray[np.float64]]:
    """Float columns of a pyarrow table or batch: nulls NaN in ft and fn, nowhere else (else the Python reader)."""
    return _to_numpy({name: data.column(f"c{col}") for name, col in index.items()})


def _to_numpy(pending: dict[str, Any]) -> dict[str, NDArray[np.float64]]:
    """pyarrow float columns as writable numpy arrays, each released (popped) as soon as it is converted."""
    out = {}
    for name in list(pending):
        column = pending.pop(name)
        if column.null_count and name not in ("ft", "fn"):
            raise _Fallback
        values = column.to_numpy(zero_copy_only=False)  # a null float is NaN
        del column
        out[name] = values if values.flags.writeable else values.copy()
    return out


def _pool() -> Any:
    """The pyarrow memory pool for reading logs: jemalloc returning freed memory at once, else the system's.

    pyarrow's default pool keeps freed memory for reuse by pyarrow, while the
    columns are numpy's: with it, a read would hold the table and its numpy
    copy at once.
    """
    import pyarrow as pa

    try:
        pool = pa.jemalloc_memory_pool()
        pa.jemalloc_set_decay_ms(0)
    except (NotImplementedError, pa.ArrowNotImplementedError):  # pragma: no cover - a build without jemalloc
        return pa.system_memory_pool()
    return pool


def _last_row_has_null(columns: Mapping[str, NDArray[np.float64]]) -> bool:
    return any(math.isnan(values[-1]) for values in columns.values() if values.size)


def _arrow_csv(path: Path, index: Mapping[str, int], width: int) -> dict[str, NDArray[np.float64]]:
    """The wanted columns of the whole CSV through pyarrow (raises :class:`_Fallback`)."""
    import pyarrow as pa
    import pyarrow.csv as pcsv

    read, parse, convert = _arrow_options(index, width, None)
    try:
        table = pcsv.read_csv(path, read_options=read, parse_options=parse, convert_options=convert,
                              memory_pool=_pool())
    except (pa.ArrowException, OSError):
        raise _Fallback from None
    if table.num_rows == 0:
        raise _Fallback
    pending = {name: table.column(f"c{col}") for name, col in index.items()}
    del table  # each column's memory goes as soon as it is converted
    columns = _to_numpy(pending)
    if not _ends_complete(path) and _last_row_has_null(columns):
        raise _Fallback
    return columns


def _arrow_csv_batches(path: Path, index: Mapping[str, int], width: int) -> Iterator[dict[str, NDArray[np.float64]]]:
    """The wanted columns of the CSV through pyarrow's streaming reader, batch by batch (raises :class:`_Fallback`)."""
    import pyarrow as pa
    import pyarrow.csv as pcsv

    read, parse, convert = _arrow_options(index, width, _CSV_BLOCK)
    complete = _ends_complete(path)
    previous: dict[str, NDArray[np.float64]] | None = None
    try:
        reader = pcsv.open_csv(path, read_options=read, parse_options=parse, convert_options=convert,
                                memory_pool=_pool())
        for batch in reader:
            if batch.num_rows == 0:
                continue
            if previous is not None:
                yield previous
            previous = _arrow_columns(batch, index)
    except (pa.ArrowException, OSError):
        raise _Fallback from None
    if previous is None or (not complete and _last_row_has_null(previous)):
        raise _Fallback
    yield previous


def _read_csv(path: Path, base_column: str) -> tuple[dict[str, NDArray[np.float64]], Callable[[int], str]]:
    """Columns t, ft, fn (and base, load when present) and how to name a row (its file line)."""
    _check_utf8(path)
    index, width = _csv_header_of(path, base_column)
    try:
        columns = _arrow_csv(path, index, width)
    except _Fallback:
        columns, lines = next(_python_csv_chunks(path, base_column, None))
        return columns, lambda i: f"line {lines[i]}"
    find = _CsvLines(path)
    return columns, lambda i: f"line {find(i)}"


def _table_labels(base_column: str) -> dict[str, str]:
    return {name: f"column {name}" for name in (*_REQUIRED, _LOAD_COLUMN)} | {"base": f"column {base_column}"}


def _log_from_csv(path: Path, base_column: str, force_unit: str, time_unit: str) -> Log:
    columns, row_name = _read_csv(path, base_column)
    ctx = _Context(str(path), row_name, _table_labels(base_column))
    base = columns.get(base_column)
    load = columns.get(_LOAD_COLUMN)
    return _build(columns["t"], columns["ft"], columns["fn"], base, ctx, force_unit, time_unit, load, owned=True)


# ----------------------------------------------------------------------------
# Parquet


def _parquet_floats(path: Path, column: Any, name: str) -> NDArray[np.float64]:
    """A numeric column as floats, nulls as NaN."""
    import pyarrow as pa
    import pyarrow.compute as pc

    if not (pa.types.is_integer(column.type) or pa.types.is_floating(column.type)):
        msg = f"{path}: column {name} has type {column.type}; expected numbers"
        raise LogError(msg)
    floats = pc.fill_null(column.cast(pa.float64()), math.nan)
    return np.array(floats.to_numpy(), dtype=float)


def _parquet_column(path: Path, table: Any, name: str) -> NDArray[np.float64]:
    """A numeric column of a table as floats, nulls as NaN."""
    return _parquet_floats(path, table.column(name), name)


def _parquet_modules(path: Path) -> tuple[Any, Any]:
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError as exc:  # pragma: no cover - depends on the environment
        msg = f"{path}: reading Parquet needs pyarrow (pip install pyarrow)"
        raise LogError(msg) from exc
    return pa, pq


def _parquet_unreadable(path: Path, exc: Exception) -> LogError:
    return LogError(f"{path}: cannot read the Parquet file ({exc}); is it truncated or not Parquet?")


def _read_parquet(path: Path, base_column: str) -> dict[str, NDArray[np.float64]]:
    """Columns t, ft, fn (and base when present) of a Parquet file."""
    pa, pq = _parquet_modules(path)
    try:
        names = pq.read_schema(path).names
        _check_required(path, names)
        wanted = [name for name in (*_REQUIRED, base_column, _LOAD_COLUMN) if name in names]
        table = pq.read_table(path, columns=wanted)
    except (pa.ArrowException, OSError) as exc:
        raise _parquet_unreadable(path, exc) from exc
    return {name: _parquet_column(path, table, name) for name in wanted}


def _parquet_batches(path: Path, base_column: str, rows: int) -> Iterator[dict[str, NDArray[np.float64]]]:
    """Columns t, ft, fn (and base, load when present) of a Parquet file, ``rows`` rows at a time."""
    pa, pq = _parquet_modules(path)
    try:
        file = pq.ParquetFile(path)
        schema = file.schema_arrow
        _check_required(path, schema.names)
        wanted = [name for name in (*_REQUIRED, base_column, _LOAD_COLUMN) if name in schema.names]
        for name in wanted:
            kind = schema.field(name).type
            if not (pa.types.is_integer(kind) or pa.types.is_floating(kind)):
                msg = f"{path}: column {name} has type {kind}; expected numbers"
                raise LogError(msg)
        for batch in file.iter_batches(batch_size=rows, columns=wanted):
            yield {name: _parquet_floats(path, batch.column(name), name) for name in wanted}
    except (pa.ArrowException, OSError) as exc:
        raise _parquet_unreadable(path, exc) from exc


def _log_from_parquet(path: Path, base_column: str, force_unit: str, time_unit: str) -> Log:
    columns = _read_parquet(path, base_column)
    ctx = _Context(str(path), lambda i: f"row {i + 1}", _table_labels(base_column))
    base = columns.get(base_column)
    load = columns.get(_LOAD_COLUMN)
    return _build(columns["t"], columns["ft"], columns["fn"], base, ctx, force_unit, time_unit, load, owned=True)


# ----------------------------------------------------------------------------
# ROS 2 bags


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
    return np.interp((forces.stamps - origin).astype(float), (base.stamps - origin).astype(float), values)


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
    return _build(t, _axis_values(forces, t_axis), _axis_values(forces, n_axis), base, ctx, force_unit, "s",
                  t_start=float(stamps[0]) * 1e-9)  # fmt: skip


# ----------------------------------------------------------------------------
# the public reader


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
        msg = f"{path}: time_unit (--time-unit) does not apply to a ROS 2 bag (header stamps are s + ns)"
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
        Any rule of the module docstring broken, an unreadable file, or an
        option that does not apply to the file's format.
    """
    p = Path(path)
    kind = _format_of(p)
    options = {
        "topic": topic, "normal": normal, "tangential": tangential, "base_topic": base_topic,
        "base_axis": base_axis, "base_column": base_column, "time_unit": time_unit,
    }  # fmt: skip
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


# ----------------------------------------------------------------------------
# logs read in chunks


#: rows per chunk when a log is read in chunks, by default
CHUNK_ROWS = 250_000
#: intervals from the start of a log that give its nominal rate (as :func:`slipguard.detect` takes it)
_RATE_INTERVALS = 100_000


@dataclass(frozen=True, eq=False)
class LogChunk:
    """Consecutive samples of a log read in chunks, SI units, validated.

    Attributes
    ----------
    start : int
        Index in the whole log of the chunk's first sample.
    t : ndarray, shape (n,)
        Sample times, s.
    ft, fn : ndarray, shape (n,)
        Tangential and normal force, N; NaN at a lost sample (in both).
    base : ndarray, shape (n,), or None
        Base position, m, when the log has one.
    load : ndarray, shape (n,), or None
        External tangential load, N, when the log has a ``load`` column.
    """

    start: int
    t: NDArray[np.float64]
    ft: NDArray[np.float64]
    fn: NDArray[np.float64]
    base: NDArray[np.float64] | None
    load: NDArray[np.float64] | None

    def __len__(self) -> int:
        return int(self.t.size)


class _StreamCheck:
    """Every rule of the module docstring, chunk by chunk, with what the whole log needs carried over.

    Per chunk: finite, strictly increasing times (across chunk boundaries
    too), finite forces, lost samples marked in both forces, finite base and
    load.  At the end: enough samples, not all lost, and the rate, force-unit
    and negative-fn rules on the bounded subsample (:mod:`slipguard.io.subsample`),
    the same one a whole-log read uses, so both accept and refuse the same
    logs.  A negative fn is found exactly: the first sample below the
    tolerance is always a new running minimum, so the running minima below
    ``-NEG_FN_FLOOR`` are all that is kept.
    """

    def __init__(self, ctx: _Context, force_unit: str, time_unit: str) -> None:
        self.ctx, self.force_unit, self.time_unit = ctx, force_unit, time_unit
        self.n = 0
        self.t_last = math.nan
        self.kept = False
        self.low = -NEG_FN_FLOOR
        self.lows: list[tuple[NDArray[np.intp], NDArray[np.float64]]] = []
        self.sampler = BlockSampler(("t", "ft", "fn"))
        self.first_t: list[NDArray[np.float64]] = []
        self._first = 0

    def add(self, chunk: LogChunk) -> None:
        ctx = self.ctx.shifted(self.n)
        t, ft, fn = chunk.t, chunk.ft, chunk.fn
        if self.n == 0:
            _check_times(t, ctx)
        else:
            _check_times(np.concatenate(([self.t_last], t)), self.ctx.shifted(self.n - 1))
        _check_forces_finite(ft, fn, ctx)
        lost = np.isnan(ft) | np.isnan(fn)
        ft[lost] = np.nan
        fn[lost] = np.nan
        self.kept = self.kept or not bool(lost.all())
        if chunk.base is not None:
            _check_finite(chunk.base, "base", ctx, "the base position must be a finite number, m")
        if chunk.load is not None:
            _check_finite(chunk.load, "load", ctx, "the load must be a finite number")
        with np.errstate(invalid="ignore"):
            idx = np.flatnonzero(fn < self.low)
        if idx.size:
            values = fn[idx]
            before = np.minimum.accumulate(np.concatenate(([self.low], values)))[:-1]
            record = values < before
            self.lows.append((idx[record] + self.n, values[record]))
            self.low = float(values.min())
        self.sampler.add({"t": t, "ft": ft, "fn": fn})
        if self._first <= _RATE_INTERVALS:
            head = t[: _RATE_INTERVALS + 1 - self._first]
            self.first_t.append(head.copy())
            self._first += head.size
        self.t_last = float(t[-1])
        self.n += t.size

    def finish(self) -> None:
        if self.n < MIN_SAMPLES:
            msg = f"{self.ctx.source}: the log has {self.n} sample(s); expected at least {MIN_SAMPLES}"
            raise LogError(msg)
        if not self.kept:
            msg = (
                f"{self.ctx.source}: every sample is lost (ft or fn is empty or NaN in all {self.n} rows); "
                f"expected forces"
            )
            raise LogError(msg)
        _check_rate(_median_step(self.sampler.blocks("t")), self.ctx, self.time_unit)
        _check_force_scale(_peak_fn(self.sampler.blocks("fn")), self.ctx, self.force_unit)
        sigma = _noise_std(self.sampler.blocks("fn"))
        tolerance = _fn_tolerance(sigma)
        for idx, values in self.lows:
            bad = values < -tolerance
            if bad.any():
                k = int(np.argmax(bad))
                raise _negative_fn_error(float(values[k]), int(idx[k]), sigma, self.ctx)


class LogStream:
    """A CSV or Parquet log read in chunks, for logs too long to hold in memory.

    :meth:`scan` reads the whole file once and checks every rule of the
    module docstring (the rules that need the whole log with state carried
    from chunk to chunk, or on the bounded subsample of
    :mod:`slipguard.io.subsample`, as :func:`read_log` does), so a bad log is
    refused before any output is written; :meth:`chunks` then reads it again,
    chunk by chunk.  Memory stays a few chunks' worth whatever the length.

    Parameters
    ----------
    path : str or Path
        A ``.csv`` or ``.parquet`` log (a ROS 2 bag is read whole, by :func:`read_log`).
    chunk_rows : int
        Samples per chunk, >= 1.
    base_column : str, optional
        Column of the base position, m; default ``"base"`` (optional column).
    force_unit : {"N", "mN"}
        Unit of the forces in the file.
    time_unit : {"s", "ms", "us", "ns"}
        Unit of ``t``.

    Attributes
    ----------
    n : int
        Samples in the log (after :meth:`scan`).
    has_base, has_load : bool
        Whether the log has a base and a load column.
    t_start : float
        The epoch time, s, subtracted from every ``t`` (see :attr:`Log.t_start`; 0: none).
    first_t : ndarray
        The first ``100 001`` sample times, s (after :meth:`scan`): the
        intervals that give the nominal rate.
    ft_blocks : list of ndarray
        The subsample of ft, N (after :meth:`scan`), for
        :func:`slipguard.estimation.detector.estimate_noise_blocks`.

    Raises
    ------
    LogError
        A bag or unknown format, a missing file, a bad unit or chunk size
        (and, from :meth:`scan` and :meth:`chunks`, any broken rule).
    """

    def __init__(self, path: str | Path, *, chunk_rows: int = CHUNK_ROWS, base_column: str | None = None,
                 force_unit: str = "N", time_unit: str = "s") -> None:  # fmt: skip
        self.path = Path(path)
        self.kind = _format_of(self.path)
        if self.kind == "bag":
            msg = f"{self.path}: reading in chunks applies to CSV and Parquet logs; a ROS 2 bag is read whole"
            raise LogError(msg)
        if not (isinstance(chunk_rows, int) and chunk_rows >= 1):
            msg = f"{self.path}: chunk_rows = {chunk_rows!r}; expected a whole number of rows >= 1"
            raise LogError(msg)
        self.chunk_rows = chunk_rows
        self.base_column = base_column or _DEFAULT_BASE_COLUMN
        self.force_unit, self.time_unit = force_unit, time_unit
        row_name: Callable[[int], str]
        if self.kind == "csv":
            find = _CsvLines(self.path)
            row_name = lambda i: f"line {find(i)}"  # noqa: E731
        else:
            row_name = lambda i: f"row {i + 1}"  # noqa: E731
        self.ctx = _Context(str(self.path), row_name, _table_labels(self.base_column))
        self.force_scale = _unit_factor(self.ctx, "force_unit", force_unit, FORCE_UNITS)
        self.time_scale = _unit_factor(self.ctx, "time_unit", time_unit, TIME_UNITS)
        self._python = False
        self.n = -1
        self.has_base = self.has_load = False
        self.first_t = np.zeros(0)
        self.ft_blocks: list[NDArray[np.float64]] = []
        self.t_start = 0.0
        self._origin = 0.0

    def _raw(self) -> Iterator[dict[str, NDArray[np.float64]]]:
        """The file's columns in chunks of ``chunk_rows`` rows, file units."""
        if self.kind == "parquet":
            yield from _parquet_batches(self.path, self.base_column, self.chunk_rows)
        elif self._python:
            for columns, _ in _python_csv_chunks(self.path, self.base_column, self.chunk_rows):
                yield columns
        else:
            _check_utf8(self.path)
            index, width = _csv_header_of(self.path, self.base_column)
            yield from _rechunk(_arrow_csv_batches(self.path, index, width), self.chunk_rows)

    def _chunks(self, check: _StreamCheck) -> Iterator[LogChunk]:
        for raw in self._raw():
            if check.n == 0:  # the epoch rule of read_log: the same shift for the whole log
                self._origin = _epoch_origin(raw["t"], self.time_scale)
                self.t_start = self._origin * self.time_scale
            t = _si(raw["t"] - self._origin if self._origin else raw["t"], self.time_scale, True)
            ft = _si(raw["ft"], self.force_scale, True)
            fn = _si(raw["fn"], self.force_scale, True)
            base = raw.get(self.base_column)
            load = raw.get(_LOAD_COLUMN)
            load = None if load is None else _si(load, self.force_scale, True)
            chunk = LogChunk(check.n, t, ft, fn, None if base is None else _si(base, 1.0, True), load)
            check.add(chunk)
            yield chunk

    def scan(self, progress: Callable[[int], object] | None = None) -> LogStream:
        """Read the whole log once and check every rule; returns the stream itself.

        Parameters
        ----------
        progress : callable, optional
            Called with the number of rows of each chunk read (e.g. a progress bar's ``update``).

        Returns
        -------
        LogStream
            ``self``, with :attr:`n`, :attr:`first_t` and :attr:`ft_blocks` set.

        Raises
        ------
        LogError
            Any rule of the module docstring broken, or an unreadable file.
        """
        while True:
            check = _StreamCheck(self.ctx, self.force_unit, self.time_unit)
            try:
                for chunk in self._chunks(check):
                    self.has_base, self.has_load = chunk.base is not None, chunk.load is not None
                    if progress is not None:
                        progress(len(chunk))
            except _Fallback:
                self._python = True  # pyarrow cannot take it: Python's csv module reads it or says why
                continue
            break
        check.finish()
        self.n = check.n
        self.first_t = np.concatenate(check.first_t)
        self.ft_blocks = check.sampler.blocks("ft")
        return self

    def chunks(self) -> Iterator[LogChunk]:
        """The validated chunks, in order (after :meth:`scan`), each checked again as it is read.

        Raises
        ------
        LogError
            Before :meth:`scan`, or when the file changed since it was scanned.
        """
        if self.n < 0:
            msg = f"{self.path}: scan() the log before reading its chunks"
            raise LogError(msg)
        check = _StreamCheck(self.ctx, self.force_unit, self.time_unit)
        try:
            yield from self._chunks(check)
        except _Fallback:
            check.n = -1
        if check.n != self.n:
            msg = f"{self.path}: the file changed while it was read ({check.n} rows now, {self.n} when scanned)"
            raise LogError(msg)


def _rechunk(parts: Iterator[dict[str, NDArray[np.float64]]], rows: int) -> Iterator[dict[str, NDArray[np.float64]]]:
    """Batches of any size as chunks of exactly ``rows`` rows (the last one shorter)."""
    buffer: list[dict[str, NDArray[np.float64]]] = []
    count = 0
    for part in parts:
        buffer.append(part)
        count += len(next(iter(part.values())))
        while count >= rows:
            joined = {name: np.concatenate([p[name] for p in buffer]) for name in buffer[0]}
            buffer = [{name: values[rows:] for name, values in joined.items()}]
            yield {name: values[:rows] for name, values in joined.items()}
            del joined
            count -= rows
    if count:
        yield {name: np.concatenate([p[name] for p in buffer]) for name in buffer[0]}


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
    options = {name: getattr(args, name, None) for name in
               ("topic", "normal", "tangential", "base_topic", "base_axis", "base_column")}  # fmt: skip
    options["time_unit"] = getattr(args, "time_unit", "s")
    kind = _format_of(p)
    _check_options(p, kind, options)
    return LogStream(p, chunk_rows=chunk_rows, base_column=options["base_column"],
                     force_unit=getattr(args, "force_unit", "N"), time_unit=options["time_unit"])  # fmt: skip


def estimated_rows(path: str | Path) -> int:
    """About how many samples a CSV or Parquet log holds, without reading it (0 for a bag).

    Parquet: from its metadata.  CSV: the file's size over the mean length of
    its first lines (up to 64 KiB of them).

    Parameters
    ----------
    path : str or Path
        The log.

    Returns
    -------
    int
        The estimate, rows.
    """
    p = Path(path)
    try:
        kind = _format_of(p)
    except LogError:
        return 0
    if kind == "parquet":
        try:
            import pyarrow.parquet as pq

            return int(pq.ParquetFile(p).metadata.num_rows)
        except Exception:  # noqa: BLE001 - an unreadable file is reported by the reader itself
            return 0
    if kind == "bag":
        return 0
    with p.open("rb") as fh:
        head = fh.read(1 << 16)
    lines = head.count(b"\n")
    if lines < 2:
        return 0
    return int(p.stat().st_size / (len(head) / lines))


def write_log_csv(
    path: str | Path,
    t: ArrayLike,
    ft: ArrayLike,
    fn: ArrayLike,
    base: ArrayLike | None = None,
    load: ArrayLike | None = None,
) -> None:
    """Write a log as CSV that :func:`read_log` reads back exactly (atomically).

    Parameters
    ----------
    path : str or Path
        The CSV file to write.
    t : array_like
        Times, s.
    ft, fn : array_like
        Tangential and normal force, N; NaN is written as an empty field (lost sample).
    base : array_like, optional
        Base position, m; the column is left out when None.
    load : array_like, optional
        External tangential load on the object, N; the column is left out when None.
    """
    data = {"t": np.asarray(t, dtype=float), "ft": np.asarray(ft, dtype=float), "fn": np.asarray(fn, dtype=float)}
    if base is not None:
        data["base"] = np.asarray(base, dtype=float)
    if load is not None:
        data["load"] = np.asarray(load, dtype=float)
    write_csv(path, data)


# ----------------------------------------------------------------------------
# command line


def add_log_arguments(parser: argparse.ArgumentParser) -> None:
    """Add the flags that say how to read a log (shared by every command taking one).

    Adds ``--topic``, ``--normal``, ``--tangential``, ``--base-topic``,
    ``--base-axis`` (bags), ``--base-column`` (CSV/Parquet), ``--force-unit``
    and ``--time-unit``; :func:`log_from_args` reads them back.
    """
    group = parser.add_argument_group("reading the log", "CSV, Parquet or ROS 2 bag (see slipguard.io.logs)")
    add = group.add_argument
    add("--topic", help="bag: the geometry_msgs/msg/WrenchStamped topic (default: the bag's only one)")
    add("--normal", metavar="AXIS",
        help="bag: force axis and sign giving fn, e.g. --normal=-z (the default; a value starting with - needs =)")
    add("--tangential", metavar="AXIS", help="bag: force axis and sign giving ft, e.g. --tangential=-x (default x)")
    add("--base-topic", metavar="TOPIC", help="bag: base position topic (PointStamped, PoseStamped, ...), m "
        "(default: none, the log has no base column)")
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
