"""Reading and writing tables and logs (CSV, Parquet, ROS 2 bags).

The submodules (``logs``, ``tables``, ``bags``, ...) are imported on first
use: ``slipguard.io.logs.read_log`` works after ``import slipguard``.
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
