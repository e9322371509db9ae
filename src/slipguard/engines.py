"""The names of the simulation engines (a module light enough for the command line's parsers)."""

from __future__ import annotations

__all__ = ["ENGINES"]

#: the simulation engines: slipguard's LuGre integrator, or MuJoCo's contact (``pip install "slipguard[mujoco]"``)
ENGINES = ("lugre", "mujoco")
