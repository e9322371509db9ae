"""Reading and writing tables and logs (CSV, Parquet, ROS 2 bags).

The submodules (``logs``, ``tables``, ``bags``, ...) are imported on first
use: ``slipguard.io.logs.read_log`` works after ``import slipguard``.
:class:`Log` (a force log in SI units) and :func:`read_log` (any format,
by its suffix) are the package's own names, imported on first use; ``logs``
gathers the log reader's public names; the pieces are one module per
job: ``log_model`` (the :class:`Log` and the rules every format is checked
by), ``csv_log``, ``parquet_log``, ``bag_log`` (one per format, ``bags`` the
ROS 2 layer beneath), ``reader`` (``read_log``) and ``stream`` (logs read in
chunks).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # pragma: no cover
    from slipguard.io.log_model import Log
    from slipguard.io.reader import read_log
    from slipguard.io.stream import LogStream

__all__ = ["Log", "LogStream", "read_log"]

#: public name -> the module it is imported from on first use
_LAZY = {"Log": "slipguard.io.log_model", "LogStream": "slipguard.io.stream", "read_log": "slipguard.io.reader"}


def __getattr__(name: str) -> Any:
    """Import a public name, or a submodule, on first use (PEP 562)."""
    if name in _LAZY:
        return getattr(importlib.import_module(_LAZY[name]), name)
    if not name.startswith("_"):
        try:
            return importlib.import_module(f"slipguard.io.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"slipguard.io.{name}":
                raise
    msg = f"module 'slipguard.io' has no attribute {name!r}"
    raise AttributeError(msg)


def __dir__() -> list[str]:
    return sorted({*globals(), *__all__})
