"""Signal components of scenario format v1: the inputs as functions of time.

A signal (``[[load]]``, ``[[grip]]``, ``[[base]]``, ``[[mu_scale]]``) is the sum
of its components.  Besides evaluating a signal and its time derivative with
numpy, this module packs a signal into flat float arrays that the compiled
integrator evaluates without Python (see :func:`pack`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from numpy.typing import ArrayLike, NDArray

from slipguard._slots import CODE_CONSTANT, CODE_RAMP, CODE_SINE, CODE_STEP, CODE_TABLE

__all__ = ["Component", "Signal", "KINDS", "pack", "KIND_CODES"]

#: keys of each kind: (required, optional with defaults)
KINDS: dict[str, tuple[tuple[str, ...], dict[str, float]]] = {
    "constant": (("value",), {}),
    "step": (("time", "value"), {}),
    "ramp": (("rate",), {"start": 0.0, "stop": float("inf")}),
    "sine": (("amplitude", "frequency"), {"phase": 0.0, "start": 0.0}),
    "table": (("t", "value"), {}),
}

#: integer code of each kind in the packed form
KIND_CODES = {
    "constant": CODE_CONSTANT,
    "step": CODE_STEP,
    "ramp": CODE_RAMP,
    "sine": CODE_SINE,
    "table": CODE_TABLE,
}


@dataclass(frozen=True)
class Component:
    """One component of a signal.

    Parameters
    ----------
    kind : str
        ``"constant"``, ``"step"``, ``"ramp"``, ``"sine"`` or ``"table"``.
    params : dict
        The kind's numbers (see scenario format v1); a table's ``t`` and
        ``value`` are tuples of floats.
    """

    kind: str
    params: dict[str, float | tuple[float, ...]] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.kind not in KINDS:
            msg = f"unknown signal kind {self.kind!r}; expected one of {', '.join(KINDS)}"
            raise ValueError(msg)
        required, optional = KINDS[self.kind]
        full: dict[str, float | tuple[float, ...]] = dict(optional)
        full.update(self.params)
        missing = [key for key in required if key not in full]
        if missing:
            msg = f"signal kind {self.kind!r} needs {', '.join(missing)}"
            raise ValueError(msg)
        object.__setattr__(self, "params", full)

    def number(self, key: str) -> float:
        """Scalar parameter ``key`` (in the signal's unit, or s for a time).

        Parameters
        ----------
        key : str
            The parameter's name (``"value"``, ``"start"``, ...).

        Returns
        -------
        float
            Its value.
        """
        value = self.params[key]
        if not isinstance(value, (int, float)):
            msg = f"signal kind {self.kind!r}: {key} is a table; expected a number"
            raise ValueError(msg)
        return float(value)

    def series(self, key: str) -> tuple[float, ...]:
        """Table parameter ``key`` of a ``table`` component (``t`` in s, or ``value``).

        Parameters
        ----------
        key : str
            ``"t"`` or ``"value"``.

        Returns
        -------
        tuple of float
            Its values.
        """
        value = self.params[key]
        if isinstance(value, (int, float)):
            msg = f"signal kind {self.kind!r}: {key} is a number; expected a table"
            raise ValueError(msg)
        return tuple(float(x) for x in value)

    def value(self, t: ArrayLike) -> NDArray[np.float64]:
        """The component's value at times ``t`` (s)."""
        t = np.asarray(t, dtype=np.float64)
        if self.kind == "constant":
            return np.full_like(t, self.number("value"))
        if self.kind == "step":
            return np.where(t >= self.number("time"), self.number("value"), 0.0)
        if self.kind == "ramp":
            start, stop = self.number("start"), self.number("stop")
            ramp: NDArray[np.float64] = self.number("rate") * (np.clip(t, start, stop) - start)
            return ramp
        if self.kind == "sine":
            start = self.number("start")
            phase = 2.0 * np.pi * self.number("frequency") * (t - start) + self.number("phase")
            return np.where(t >= start, self.number("amplitude") * np.sin(phase), 0.0)
        tt, vv = np.asarray(self.params["t"]), np.asarray(self.params["value"])
        table: NDArray[np.float64] = np.interp(t, tt, vv)
        return table

    def derivative(self, t: ArrayLike) -> NDArray[np.float64]:
        """The component's time derivative at ``t`` (right-hand side at kinks)."""
        t = np.asarray(t, dtype=np.float64)
        if self.kind in ("constant", "step"):
            return np.zeros_like(t)
        if self.kind == "ramp":
            start, stop = self.number("start"), self.number("stop")
            return np.where((t >= start) & (t < stop), self.number("rate"), 0.0)
        if self.kind == "sine":
            start, omega = self.number("start"), 2.0 * np.pi * self.number("frequency")
            phase = omega * (t - start) + self.number("phase")
            return np.where(t >= start, self.number("amplitude") * omega * np.cos(phase), 0.0)
        tt, vv = np.asarray(self.params["t"]), np.asarray(self.params["value"])
        if len(tt) < 2:  # a one-point table is a constant
            return np.zeros_like(t)
        slopes = np.diff(vv) / np.diff(tt)
        idx = np.searchsorted(tt, t, side="right") - 1
        inside = (idx >= 0) & (idx < len(slopes))
        return np.where(inside, slopes[np.clip(idx, 0, len(slopes) - 1)], 0.0)

    def breakpoints(self) -> tuple[float, ...]:
        """Times where the component or its derivative jumps."""
        if self.kind == "step":
            return (self.number("time"),)
        if self.kind == "ramp":
            return tuple(x for x in (self.number("start"), self.number("stop")) if np.isfinite(x))
        if self.kind == "sine":
            return (self.number("start"),)
        if self.kind == "table":
            return self.series("t")
        return ()


@dataclass(frozen=True)
class Signal:
    """A signal: the sum of its components (zero, or ``default``, when empty).

    Parameters
    ----------
    components : tuple of Component
        The summed components.
    default : float
        The value of a signal with no components (1 for ``mu_scale``).
    """

    components: tuple[Component, ...] = ()
    default: float = 0.0

    def __call__(self, t: ArrayLike) -> NDArray[np.float64]:
        """Value of the signal at ``t`` (s): the sum of its components, or ``default`` if it has none."""
        t = np.asarray(t, dtype=np.float64)
        if not self.components:
            return np.full_like(t, self.default)
        total: NDArray[np.float64] = np.sum([c.value(t) for c in self.components], axis=0)
        return total

    def derivative(self, t: ArrayLike) -> NDArray[np.float64]:
        """Time derivative of the signal at ``t``."""
        t = np.asarray(t, dtype=np.float64)
        if not self.components:
            return np.zeros_like(t)
        total: NDArray[np.float64] = np.sum([c.derivative(t) for c in self.components], axis=0)
        return total

    def breakpoints(self) -> tuple[float, ...]:
        """Sorted times where the signal or its derivative jumps."""
        return tuple(sorted({b for c in self.components for b in c.breakpoints()}))

    def check_times(self, t0: float, t1: float) -> NDArray[np.float64]:
        """The times in ``[t0, t1]`` at which :meth:`minimum` evaluates the signal.

        They are ``t0``, ``t1``, every breakpoint between them and every
        extremum of every sine component (its peaks and troughs).  Between
        them the signal is a sum of linear pieces and sines, so its extremes
        are there exactly when at most one sine is active and nothing else
        changes, and within the slope of the rest times a quarter period of
        the sine otherwise.

        Parameters
        ----------
        t0, t1 : float
            The interval, s, ``t0 <= t1``.

        Returns
        -------
        ndarray
            Sorted times, s.
        """
        times = [np.array([t0, t1]), np.array([b for b in self.breakpoints() if t0 <= b <= t1])]
        for c in self.components:
            if c.kind != "sine" or c.number("frequency") <= 0:
                continue
            start, f, phase = c.number("start"), c.number("frequency"), c.number("phase")
            # peaks and troughs: 2 pi f (t - start) + phase = pi/2 + k pi
            lo = max(t0, start)
            offset = (phase - math.pi / 2.0) / math.pi
            k0 = math.floor(2.0 * f * (lo - start) + offset) - 1
            k1 = math.ceil(2.0 * f * (t1 - start) + offset) + 1
            k = np.arange(k0, k1 + 1, dtype=float)
            tk = start + (math.pi / 2.0 + k * math.pi - phase) / (2.0 * math.pi * f)
            times.append(tk[(tk >= lo) & (tk <= t1)])
        return np.unique(np.concatenate(times))

    def minimum(self, t0: float, t1: float, chunk: int = 1 << 20) -> tuple[float, float]:
        """The smallest value of the signal over ``[t0, t1]`` and when it is reached.

        The signal is evaluated at :meth:`check_times` (its breakpoints and the
        extrema of its sines), ``chunk`` times at a time.

        Parameters
        ----------
        t0, t1 : float
            The interval, s, ``t0 <= t1``.
        chunk : int
            Times evaluated at once (bounds the memory used).

        Returns
        -------
        value : float
            The smallest value, in the signal's unit.
        t : float
            The first time it is reached, s.
        """
        times = self.check_times(t0, t1)
        best, at = math.inf, t0
        for i in range(0, len(times), chunk):
            tt = times[i : i + chunk]
            values = self(tt)
            j = int(np.argmin(values))
            if values[j] < best:
                best, at = float(values[j]), float(tt[j])
        return best, at

    @property
    def is_constant(self) -> bool:
        """True when the signal does not change with time."""
        return all(c.kind == "constant" for c in self.components)


def pack(signal: Signal) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Pack a signal for the compiled evaluator.

    Returns
    -------
    comps : ndarray, shape (n, 6)
        One row per component: ``[code, p1, p2, p3, p4, p5]``.  An empty signal
        is packed as one constant component of value ``default``.
    table : ndarray
        The tables' ``t`` and ``value`` arrays, concatenated; a table row holds
        ``[CODE_TABLE, offset, length, 0, 0, 0]`` (codes: :mod:`slipguard._slots`).
    """
    rows: list[list[float]] = []
    table: list[float] = []
    components = signal.components or (Component("constant", {"value": signal.default}),)
    for c in components:
        p = c.number
        code = float(KIND_CODES[c.kind])
        if c.kind == "constant":
            rows.append([code, p("value"), 0, 0, 0, 0])
        elif c.kind == "step":
            rows.append([code, p("time"), p("value"), 0, 0, 0])
        elif c.kind == "ramp":
            rows.append([code, p("rate"), p("start"), p("stop"), 0, 0])
        elif c.kind == "sine":
            rows.append([code, p("amplitude"), p("frequency"), p("phase"), p("start"), 0])
        else:
            tt, vv = c.series("t"), c.series("value")
            rows.append([code, float(len(table)), float(len(tt)), 0, 0, 0])
            table.extend(tt)
            table.extend(vv)
    return np.asarray(rows, dtype=np.float64), np.asarray(table or [0.0], dtype=np.float64)
