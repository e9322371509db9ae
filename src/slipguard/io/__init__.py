"""Reading and writing tables and logs (CSV, Parquet, ROS 2 bags).

The submodules (``logs``, ``tables``, ``bags``, ...) are imported on first
use: ``slipguard.io.logs.read_log`` works after ``import slipguard``.
``logs`` gathers the log reader's public names; the pieces are one module per
job: ``log_model`` (the :class:`Log` and the rules every format is checked
by), ``csv_log``, ``parquet_log``, ``bag_log`` (one per format, ``bags`` the
ROS 2 layer beneath), ``reader`` (``read_log``) and ``stream`` (logs read in
chunks).
"""

from __future__ import annotations

import importlib
from typing import Any


def __getattr__(name: str) -> Any:
    """Import a submodule on first use (PEP 562)."""
    if not name.startswith("_"):
        try:
            return importlib.import_module(f"slipguard.io.{name}")
        except ModuleNotFoundError as exc:
            if exc.name != f"slipguard.io.{name}":
                raise
    msg = f"module 'slipguard.io' has no attribute {name!r}"
    raise AttributeError(msg)
