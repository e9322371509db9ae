"""The rules of format v1 on single fields and between two fields, stated once.

The loader (:mod:`slipguard.scenario.loader`), the dataclasses of
:mod:`slipguard.scenario.schema` (on construction) and the sweep
(:mod:`slipguard.evaluation.sweep`) all check a value against these rules;
each context words its message (a file's key, a sweep's range), the rule
itself is here.

- :data:`FIELDS`: the range of every number of the format, by dotted name.
- :data:`CROSS_RULES`: the rules between two fields, ``mu_d <= mu_s`` and
  ``fn_min < fn_max``.
"""

from __future__ import annotations

import math
import operator
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

__all__ = ["Range", "FIELDS", "CrossRule", "CROSS_RULES", "field_failure", "cross_failures"]


@dataclass(frozen=True)
class Range:
    """An interval of allowed values, its ends open or closed, whole numbers or not.

    Parameters
    ----------
    lo, hi : float
        The ends, in the field's SI unit (``hi`` may be ``inf``).
    lo_closed, hi_closed : bool
        Whether an end itself is allowed.
    integer : bool
        Whether only whole numbers are allowed.
    """

    lo: float
    hi: float
    lo_closed: bool
    hi_closed: bool
    integer: bool = False

    def contains(self, value: float) -> bool:
        """Whether ``value`` obeys the rule.

        Parameters
        ----------
        value : float
            The value, in the field's unit.

        Returns
        -------
        bool
            True inside the interval (and whole, for a whole-number field).
        """
        lo_ok = value >= self.lo if self.lo_closed else value > self.lo
        hi_ok = value <= self.hi if self.hi_closed else value < self.hi
        return bool(lo_ok and hi_ok and (not self.integer or float(value).is_integer()))

    def interval(self) -> str:
        """The rule as an interval: ``"(0, inf)"``, ``"[0, 1)"``, ``"a whole number in [0, inf)"``.

        Returns
        -------
        str
            The interval, as the sweep's messages write it.
        """
        left = "[" if self.lo_closed else "("
        right = "]" if self.hi_closed and math.isfinite(self.hi) else ")"
        hi = "inf" if math.isinf(self.hi) else f"{self.hi:g}"
        kind = "a whole number in " if self.integer else ""
        return f"{kind}{left}{self.lo:g}, {hi}{right}"

    def requirement(self) -> str:
        """The rule as a requirement: ``"> 0"``, ``">= 0"``, ``"in [0, 1)"``.

        Returns
        -------
        str
            The requirement, as a scenario file's messages write it.
        """
        if math.isinf(self.hi):
            return f"{'>=' if self.lo_closed else '>'} {self.lo:g}"
        return f"in {self.interval()}"

    def as_dict(self) -> dict[str, Any]:
        """The rule as the mapping :data:`slipguard.evaluation.sweep.PARAMETERS` has always held.

        Returns
        -------
        dict
            ``lo``, ``hi``, ``lo_closed``, ``hi_closed``, ``integer``.
        """
        return {
            "lo": self.lo,
            "hi": self.hi,
            "lo_closed": self.lo_closed,
            "hi_closed": self.hi_closed,
            "integer": self.integer,
        }


_POSITIVE = Range(0.0, math.inf, False, True)
_NONNEG = Range(0.0, math.inf, True, True)
_COUNT = Range(0.0, math.inf, True, True, integer=True)

#: the range of every number of format v1, by dotted name (the object mass M may also be "fixed")
FIELDS: dict[str, Range] = {
    "duration": _POSITIVE,
    **{f"contact.{k}": _POSITIVE for k in ("m", "k", "M", "sigma0", "mu_s", "mu_d", "nu0")},
    **{f"contact.{k}": _NONNEG for k in ("beta", "sigma1", "sigma2")},
    "sensor.rate": _POSITIVE,
    **{f"sensor.{k}": _NONNEG for k in ("noise_t", "noise_n", "resolution")},
    "sensor.dropout": Range(0.0, 1.0, True, False),
    "sensor.seed": _COUNT,
    "sensor.delay": _COUNT,
    "actuator.tau": _NONNEG,
    "actuator.rate_limit": Range(0.0, math.inf, False, True),
    "actuator.fn_min": _NONNEG,
    "actuator.fn_max": _POSITIVE,
    "truth.utilisation": Range(0.0, 1.0, False, True),
    **{f"truth.{k}": _NONNEG for k in ("min_sliding_velocity", "min_event", "merge_gap")},
}


@dataclass(frozen=True)
class CrossRule:
    """A rule between two fields of one section: ``key <relation> other``.

    Parameters
    ----------
    key : str
        The dotted name of the field the rule is reported on.
    relation : {"<=", ">"}
        How ``key`` must compare to ``other``.
    other : str
        The dotted name of the other field.
    """

    key: str
    relation: str
    other: str

    @property
    def holds(self) -> Callable[[float, float], bool]:
        """``holds(value, other_value)``: whether the rule holds."""
        return {"<=": operator.le, ">": operator.gt}[self.relation]

    def text(self, value: str, other_value: str) -> str:
        """The broken rule in words, with the values as the caller writes them.

        Parameters
        ----------
        value, other_value : str
            The two values, formatted.

        Returns
        -------
        str
            ``"contact.mu_d = 0.7 must be <= contact.mu_s = 0.6"``.
        """
        return f"{self.key} = {value} must be {self.relation} {self.other} = {other_value}"


#: the rules between two fields of format v1
CROSS_RULES = (CrossRule("contact.mu_d", "<=", "contact.mu_s"), CrossRule("actuator.fn_max", ">", "actuator.fn_min"))


def field_failure(name: str, value: float) -> str | None:
    """What is wrong with one value of a field (``None`` when it obeys :data:`FIELDS`).

    Parameters
    ----------
    name : str
        The dotted name, e.g. ``"contact.mu_s"``.
    value : float
        The value, SI.

    Returns
    -------
    str or None
        ``"= 0.0 must be > 0"`` (the file loader's wording), or None.
    """
    rule = FIELDS[name]
    if rule.contains(value):
        return None
    return f"= {value!r} must be {rule.requirement()}"


def cross_failures(section: str, values: dict[str, float]) -> list[CrossRule]:
    """The rules of :data:`CROSS_RULES` on one section that its values break.

    Parameters
    ----------
    section : str
        ``"contact"`` or ``"actuator"``.
    values : dict of str to float
        The section's fields, by bare name.

    Returns
    -------
    list of CrossRule
        The broken rules, in the order of :data:`CROSS_RULES`.
    """
    out = []
    for rule in CROSS_RULES:
        sec, _, key = rule.key.partition(".")
        other = rule.other.partition(".")[2]
        if sec == section and not rule.holds(values[key], values[other]):
            out.append(rule)
    return out
