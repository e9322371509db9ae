"""The evaluation's settings and exploration scenarios (a module light enough for the command line's parsers)."""

from __future__ import annotations

__all__ = ["EXPLORATION", "SETTINGS"]

#: the evaluation settings: with the stand-in friction estimate (mu_d lowered by 2 %), and force only
SETTINGS = ("mu", "force")
#: the public exploration scenarios that give mu_hat by default
EXPLORATION = ("explore-fn1.5", "explore-fn3", "explore-fn4.5")
