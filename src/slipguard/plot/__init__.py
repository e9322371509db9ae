"""Every figure of slipguard, in one style (:data:`STYLE`).

One layer draws them all: each result's ``plot()`` (``Run.plot``,
``DetectionResult.plot``, ``FrictionEstimate.plot``, ``FitResult.plot``) is a
thin call into a function here, and the command line's ``--plot`` options and
the demo draw through the same functions.

- :func:`plot_run`: a run's forces, utilisation, sliding velocity and slip;
- :func:`plot_detection_result`: a detector's output over a log;
- :func:`plot_detection`: a detector's output on a simulated run, the truth shaded;
- :func:`plot_exploration`: an exploration's break-aways and fitted lines;
- :func:`plot_fit`: a fit's measured and simulated ft and its residual;
- :mod:`slipguard.plot.style`: the style and the helpers a new figure is drawn with.

matplotlib is imported only when a figure is drawn, and no backend is
selected here: that is the application's choice.
"""

from __future__ import annotations

from slipguard.plot.detection import plot_detection, plot_detection_result
from slipguard.plot.exploration import plot_exploration
from slipguard.plot.identification import plot_fit
from slipguard.plot.run import plot_run
from slipguard.plot.style import (
    ALARM_MIN_WIDTH,
    STYLE,
    Style,
    draw_measured,
    drawn,
    label_panel,
    legend_right,
    new_figure,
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
    "drawn",
    "label_panel",
    "legend_right",
    "new_figure",
    "plot_detection",
    "plot_detection_result",
    "plot_exploration",
    "plot_fit",
    "plot_run",
    "save",
    "shade_alarms",
    "shade_events",
    "style",
    "styled",
]
