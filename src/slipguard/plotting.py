"""Deprecated: the figures moved to :mod:`slipguard.plot` (one plotting layer, one style).

``slipguard.plotting`` re-exports the names it had; import them from
``slipguard.plot`` instead.  This module will be removed in a later release.
"""

from __future__ import annotations

import warnings

from slipguard.plot import (
    ALARM_MIN_WIDTH,
    STYLE,
    Style,
    draw_measured,
    label_panel,
    legend_right,
    new_figure,
    plot_detection,
    plot_run,
    save,
    shade_alarms,
    shade_events,
    style,
    styled,
)

__all__ = [
    "ALARM_MIN_WIDTH",
    "STYLE",
    "Style",
    "draw_measured",
    "label_panel",
    "legend_right",
    "new_figure",
    "plot_detection",
    "plot_run",
    "save",
    "shade_alarms",
    "shade_events",
    "style",
    "styled",
]

warnings.warn(
    "slipguard.plotting is deprecated; import the figures from slipguard.plot", DeprecationWarning, stacklevel=2
)
