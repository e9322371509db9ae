"""The specification of a sweep: the parameters it may vary and their rules, the points, their scenarios.

See :mod:`slipguard.evaluation.sweep` for the naming of parameters, the rules
between two fields and the reproducibility of the points.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, fields, replace
from typing import Any

import numpy as np

from slipguard.errors import ScenarioError
from slipguard.scenario import Actuator, Scenario
from slipguard.scenario.loader import check_simulable
from slipguard.scenario.rules import FIELDS, cross_failures

__all__ = [
    "SweepArgumentError",
    "ARGUMENT_NAMES",
    "Vary",
    "parse_vary",
    "resolve_name",
    "sweep_points",
    "point_scenarios",
    "PARAMETERS",
    "MAX_POINTS",
]

#: how messages name the arguments of :func:`~slipguard.evaluation.sweep.sweep` (markers, worded on raising)
_ARG = {name: f"\x1f{name}\x1f" for name in ("vary", "samples", "workers", "scheduler")}
#: the words of the library: the arguments' own names
ARGUMENT_NAMES = {name: name for name in _ARG}


class SweepArgumentError(ScenarioError):
    """A bad argument of a sweep, in a message that names the argument as its caller knows it.

    ``str()`` names the arguments of :func:`~slipguard.evaluation.sweep.sweep`
    (``vary``, ``samples``, ``workers``, ``scheduler``); :meth:`worded` names
    them as another caller does (the command line: its flags).

    Parameters
    ----------
    template : str
        The message, with the argument names as markers.
    """

    def __init__(self, template: str) -> None:
        self.template = template
        super().__init__(self.worded(ARGUMENT_NAMES))

    def worded(self, names: Mapping[str, str]) -> str:
        """The message with each argument named by ``names`` (those not given by their own name).

        Parameters
        ----------
        names : mapping of str to str
            Argument name -> the word for it, e.g. ``{"vary": "--vary"}``.

        Returns
        -------
        str
            The message.
        """
        text = self.template
        for key, marker in _ARG.items():
            text = text.replace(marker, names.get(key, key))
        return text


#: the largest number of points a sweep may have
MAX_POINTS = 100_000
_SECTIONS = ("contact", "sensor", "actuator", "truth")
#: every parameter a sweep may vary: dotted name -> its rule of the format (an interval, whole or not), as a
#: mapping; the rules themselves are :data:`slipguard.scenario.rules.FIELDS`
PARAMETERS: dict[str, dict[str, Any]] = {name: rule.as_dict() for name, rule in FIELDS.items()}
_NUMBER = r"[-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?|[-+]?inf"


@dataclass(frozen=True)
class Vary:
    """One varied parameter and its range.

    Parameters
    ----------
    name : str
        Dotted name, e.g. ``"contact.mu_s"`` (see :data:`PARAMETERS`).
    lo, hi : float
        The range, in the parameter's unit (SI), ``lo <= hi``.
    n : int
        Grid values, ``numpy.linspace(lo, hi, n)`` (ignored by random draws).
    """

    name: str
    lo: float
    hi: float
    n: int = 1

    def grid(self) -> np.ndarray:
        """The grid values of this parameter."""
        return np.linspace(self.lo, self.hi, self.n)


def resolve_name(name: str, spec: str | None = None) -> str:
    """The dotted name of a parameter given bare (``mu_s``) or dotted (``contact.mu_s``).

    Parameters
    ----------
    name : str
        The name.
    spec : str, optional
        The whole ``vary`` item (``NAME=LO:HI:N``), for the message.

    Raises
    ------
    ScenarioError
        When no parameter of the scenario has that name.
    """
    key = name.strip()
    if key in PARAMETERS:
        return key
    matches = [p for p in PARAMETERS if p.split(".")[-1] == key]
    if len(matches) == 1:
        return matches[0]
    names = ", ".join(sorted(p.split(".")[-1] for p in PARAMETERS))
    msg = (
        f"{_ARG['vary']} {spec or name!r}: {key!r} is no such scenario parameter; expected one of {names} "
        "(or dotted, e.g. contact.mu_s)"
    )
    raise SweepArgumentError(msg)


def _number(text: str, spec: str) -> float:
    if not re.fullmatch(_NUMBER, text.strip()):
        msg = f"{_ARG['vary']} {spec!r}: {text.strip()!r} is not a number; expected NAME=LO:HI:N, e.g. mu_s=0.5:1.0:6"
        raise SweepArgumentError(msg)
    return float(text)


def parse_vary(spec: str, *, samples: bool = False) -> Vary:
    """Parse ``NAME=LO:HI:N`` (grid), ``NAME=LO:HI`` (random draws only) or ``NAME=VALUE``.

    Parameters
    ----------
    spec : str
        The ``vary`` item.
    samples : bool
        Whether the sweep draws random points (then ``N`` may be left out and is ignored).

    Returns
    -------
    Vary
        Checked against the rule of the format of its parameter.
    """
    name, sep, rng = spec.partition("=")
    if not sep or not name.strip():
        msg = f"{_ARG['vary']} {spec!r}: expected NAME=LO:HI:N, e.g. mu_s=0.5:1.0:6"
        raise SweepArgumentError(msg)
    dotted = resolve_name(name, spec)
    parts = rng.split(":")
    if len(parts) == 1:
        v = _number(parts[0], spec)
        return _checked(Vary(dotted, v, v, 1), spec)
    if len(parts) == 2 and not samples:
        msg = (
            f"{_ARG['vary']} {spec!r}: a grid needs the number of values, NAME=LO:HI:N (LO:HI alone only with "
            f"{_ARG['samples']})"
        )
        raise SweepArgumentError(msg)
    if len(parts) not in (2, 3):
        msg = f"{_ARG['vary']} {spec!r}: expected NAME=LO:HI:N, e.g. mu_s=0.5:1.0:6"
        raise SweepArgumentError(msg)
    lo, hi = _number(parts[0], spec), _number(parts[1], spec)
    n = 2 if len(parts) == 2 else _count(parts[2], spec)
    return _checked(Vary(dotted, lo, hi, n), spec)


def _count(text: str, spec: str) -> int:
    if not re.fullmatch(r"\s*\d+\s*", text) or int(text) < 1:
        msg = f"{_ARG['vary']} {spec!r}: N = {text.strip()!r} must be a whole number >= 1"
        raise SweepArgumentError(msg)
    return int(text)


def _checked(v: Vary, spec: str) -> Vary:
    if not (math.isfinite(v.lo) and math.isfinite(v.hi)):
        msg = f"{_ARG['vary']} {spec!r}: the range must be finite"
        raise SweepArgumentError(msg)
    if v.lo > v.hi:
        msg = f"{_ARG['vary']} {spec!r}: LO = {v.lo:g} must be <= HI = {v.hi:g}"
        raise SweepArgumentError(msg)
    if v.n > 1 and v.lo == v.hi:
        msg = f"{_ARG['vary']} {spec!r}: LO = HI gives {v.n} equal values; give one value, NAME={v.lo:g}"
        raise SweepArgumentError(msg)
    rule = FIELDS[v.name]
    for end in (v.lo, v.hi):
        if not rule.contains(end):
            msg = (
                f"{_ARG['vary']} {spec!r}: {v.name} = {end:g} is outside its range; {v.name} must be {rule.interval()}"
            )
            raise SweepArgumentError(msg)
    if rule.integer and v.n > 1 and not np.all(np.linspace(v.lo, v.hi, v.n) % 1 == 0):
        msg = (
            f"{_ARG['vary']} {spec!r}: {v.name} takes whole numbers, but linspace({v.lo:g}, {v.hi:g}, {v.n}) "
            "does not give whole numbers; choose N so that (HI - LO) / (N - 1) is whole"
        )
        raise SweepArgumentError(msg)
    return v


def _as_vary(items: Mapping[str, Any] | Sequence[Vary | str], samples: bool) -> list[Vary]:
    """Normalise the ``vary`` argument of :func:`sweep`."""
    if isinstance(items, Mapping):
        out = [_from_mapping(name, value, samples) for name, value in items.items()]
    else:
        out = [parse_vary(v, samples=samples) if isinstance(v, str) else _checked(v, v.name) for v in items]
    if not out:
        msg = f"a sweep needs at least one {_ARG['vary']} NAME=LO:HI:N"
        raise SweepArgumentError(msg)
    names = [v.name for v in out]
    for name in names:
        if names.count(name) > 1:
            msg = f"{_ARG['vary']}: {name} is given twice; give each parameter once"
            raise SweepArgumentError(msg)
    return out


def _from_mapping(name: str, value: Any, samples: bool) -> Vary:
    dotted = resolve_name(name)
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        return _checked(Vary(dotted, float(value), float(value), 1), name)
    if isinstance(value, str):
        return parse_vary(f"{name}={value}", samples=samples)
    parts = tuple(value)
    if len(parts) == 2 and samples:
        parts = (*parts, 2)
    if len(parts) != 3:
        msg = f"vary[{name!r}] = {value!r}: expected (lo, hi, n), a number, or 'LO:HI:N'"
        raise SweepArgumentError(msg)
    return _checked(Vary(dotted, float(parts[0]), float(parts[1]), int(parts[2])), name)


def sweep_points(vary: Sequence[Vary], samples: int | None = None, seed: int = 0) -> list[dict[str, float]]:
    """The points of a sweep: one dict of dotted name -> value per point, in index order.

    Parameters
    ----------
    vary : sequence of Vary
        The varied parameters.
    samples : int, optional
        Random draws instead of the grid (uniform in each range).
    seed : int
        Seed of :func:`numpy.random.default_rng` for the draws.
    """
    if samples is not None:
        if not (isinstance(samples, int) and samples >= 1):
            msg = f"{_ARG['samples']} = {samples!r} must be a whole number >= 1"
            raise SweepArgumentError(msg)
        rng = np.random.default_rng(seed)
        cols = {v.name: _draws(rng, v, samples) for v in vary}
        return [{name: float(col[i]) for name, col in cols.items()} for i in range(samples)]
    size = math.prod(v.n for v in vary)
    if size > MAX_POINTS:
        msg = f"the grid has {size} points; at most {MAX_POINTS} (use fewer values or {_ARG['samples']})"
        raise SweepArgumentError(msg)
    mesh = np.meshgrid(*(v.grid() for v in vary), indexing="ij")
    flat = [m.ravel() for m in mesh]
    return [{v.name: float(col[i]) for v, col in zip(vary, flat, strict=True)} for i in range(size)]


def _draws(rng: np.random.Generator, v: Vary, n: int) -> np.ndarray:
    if FIELDS[v.name].integer:
        return rng.integers(int(v.lo), int(v.hi), size=n, endpoint=True).astype(float)
    return rng.uniform(v.lo, v.hi, size=n)


def _noise_seed(seed: int, index: int) -> int:
    """The sensor seed of point ``index``: independent streams from ``(seed, index)``."""
    return int(np.random.SeedSequence([int(seed), int(index)]).generate_state(1, np.uint32)[0])


def _section(scenario: Scenario, name: str) -> Any:
    if name == "actuator":
        return scenario.actuator or Actuator()
    return getattr(scenario, name)


def _apply(scenario: Scenario, values: Mapping[str, float], index: int) -> tuple[Scenario, list[str]]:
    """The scenario of one point, with its notes (clamps); the rules between two fields hold before it is built."""
    changes: dict[str, dict[str, Any]] = {s: {} for s in _SECTIONS}
    top: dict[str, Any] = {}
    for name, value in values.items():
        section, _, key = name.rpartition(".")
        target = changes[section] if section else top
        target[key] = int(value) if FIELDS[name].integer else float(value)
    notes: list[str] = []
    for section, ch in changes.items():
        if ch:
            current = _section(scenario, section)
            merged = {f.name: getattr(current, f.name) for f in fields(current)} | ch
            top[section] = type(current)(**_cross_rules(section, merged, values, index, notes))
    out = scenario.replace(**top)
    check_simulable(out, f"sweep point {index} ({_point_text(values)})")  # the rules slipguard adds (format.md)
    return out, notes


def _cross_rules(
    section: str, merged: dict[str, Any], values: Mapping[str, float], index: int, notes: list[str]
) -> dict[str, Any]:
    """A section's fields with the rules between two of them held: mu_d clamped to a varied mu_s, else an error."""
    numbers = {k: v for k, v in merged.items() if isinstance(v, (int, float))}
    for rule in cross_failures(section, numbers):
        key, other = rule.key.partition(".")[2], rule.other.partition(".")[2]
        if rule.key == "contact.mu_d" and rule.key not in values:  # mu_s varied alone: mu_d follows it down
            notes.append(f"point {index}: mu_d clamped from {merged[key]:g} to mu_s = {merged[other]:g}")
            merged = {**merged, key: merged[other]}
            continue
        text = rule.text(f"{merged[key]:g}", f"{merged[other]:g}")
        msg = f"sweep point {index} ({_point_text(values)}): {text}; narrow the ranges"
        raise ScenarioError(msg)
    return merged


def _point_text(values: Mapping[str, float]) -> str:
    return ", ".join(f"{k.split('.')[-1]}={v:g}" for k, v in values.items())


def point_scenarios(
    scenario: Scenario, points: Sequence[Mapping[str, float]], seed: int = 0, common_noise: bool = False
) -> tuple[list[Scenario], list[str]]:
    """The scenario of every point, in index order, and the notes (clamped values).

    Parameters
    ----------
    scenario : Scenario
        The base scenario.
    points : sequence of mapping
        From :func:`sweep_points`.
    seed : int
        Each point's sensor seed is drawn from ``(seed, index)`` (unless
        ``sensor.seed`` is varied, or ``common_noise``).
    common_noise : bool
        Keep the scenario's own sensor seed at every point (the same noise
        realisation everywhere, scaled: common random numbers).
    """
    out: list[Scenario] = []
    notes: list[str] = []
    for i, values in enumerate(points):
        s, n = _apply(scenario, values, i)
        if not common_noise and "sensor.seed" not in values:
            s = s.replace(sensor=replace(s.sensor, seed=_noise_seed(seed, i)))
        out.append(s.replace(name=f"{scenario.label}[{i}]"))
        notes.extend(n)
    return out, notes
