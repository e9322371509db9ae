"""The library's parameter names as the command line spells them, for its error messages.

The library's messages name what to change by the parameter's own name
(``pass time_unit='ms'``), never by a command-line flag; the command line
prints them with its own flags (``pass --time-unit ms``).
"""

from __future__ import annotations

import re

__all__ = ["FLAGS", "BARE", "as_flags"]

#: parameter -> the option of the command line that sets it
FLAGS = {
    "time_unit": "--time-unit",
    "force_unit": "--force-unit",
    "topic": "--topic",
    "base_column": "--base-column",
    "free": "--free",
    "mu": "--mu",
}

#: parameters a library message may name bare ("give dither_frequency"), spelled as their option
BARE = {"dither_frequency": "--dither-frequency"}

_VALUE = re.compile(r"\b(" + "|".join(FLAGS) + r")='([^']*)'")
_BARE = re.compile(r"\b(" + "|".join(BARE) + r")\b")
_TUPLE = re.compile(r"\b(" + "|".join(FLAGS) + r")=\(([^)]*)\)")


def as_flags(message: str) -> str:
    """A library message with each ``name='value'`` or ``name=('a', 'b')`` spelled as its option.

    Parameters
    ----------
    message : str
        The message of a :class:`~slipguard.errors.SlipguardError`.

    Returns
    -------
    str
        ``time_unit='ms'`` as ``--time-unit ms``, ``free=('mu_d', 'sigma2')``
        as ``--free mu_d,sigma2``, a bare ``dither_frequency`` as
        ``--dither-frequency``; the rest unchanged.
    """

    def listed(m: re.Match[str]) -> str:
        items = [x.strip().strip("'\"") for x in m.group(2).split(",") if x.strip()]
        return f"{FLAGS[m.group(1)]} {','.join(items)}"

    message = _TUPLE.sub(listed, message)
    message = _VALUE.sub(lambda m: f"{FLAGS[m.group(1)]} {m.group(2)}", message)
    return _BARE.sub(lambda m: BARE[m.group(1)], message)
