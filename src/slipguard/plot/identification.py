"""The figure of a fit: measured and simulated ft with the fn input, and the residual below."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from slipguard.plot.style import STYLE, draw_measured, drawn, label_panel, legend_right, new_figure

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from slipguard.plot.kinds import FitLike as FitResult

__all__ = ["plot_fit"]


def _draw_fit(fit: FitResult) -> Figure:
    fig, (ax, ax_r) = new_figure(2, title=f"fit of {Path(fit.source).name}: {', '.join(fit.free)}")
    draw_measured(ax, fit.t, fit.measured, fit.simulated, true_label="ft simulated (fit)")
    ax.set_ylabel("ft (N)")
    twin = ax.twinx()
    twin.plot(fit.t, fit.fn, color=STYLE.color("fn"), lw=1.0, alpha=0.8, label="fn (model input, right)")
    twin.set_ylabel("fn (N)")
    twin.grid(False)
    # fn from 0 to a little above its largest value: its noise stays noise, not the panel's main curve
    fn = np.asarray(fit.fn, dtype=float)
    fn = fn[np.isfinite(fn)]
    lo = min(0.0, float(fn.min())) if fn.size else 0.0
    hi = max(0.0, float(fn.max())) if fn.size else 1.0
    pad = 0.1 * (hi - lo) if hi > lo else 1.0
    twin.set_ylim(lo - (pad if lo < 0 else 0.0), hi + pad)
    label_panel(ax, 0, "tangential force, measured and simulated")
    legend_right(ax, extra=[twin])
    ax_r.plot(
        fit.t,
        fit.measured - fit.simulated,
        color=STYLE.color("residual"),
        lw=0.8,
        label=f"residual, RMS {1e3 * fit.rms:.3g} mN",
    )
    ax_r.axhline(0.0, color=STYLE.color("threshold"), lw=0.6)
    ax_r.set_ylabel("measured − simulated (N)")
    ax_r.set_xlabel("time t (s)")
    label_panel(ax_r, 1, "residual")
    legend_right(ax_r)
    return fig


def plot_fit(fit: FitResult, path: str | Path | None = None) -> Figure:
    """Draw a fit: measured and simulated ft with fn (the model's input) on a twin axis, and the residual.

    Parameters
    ----------
    fit : FitResult
        What :func:`slipguard.fit` returned.
    path : str or Path, optional
        Where to save the figure (closed afterwards; no file if drawing fails).

    Returns
    -------
    Figure
    """
    return drawn(lambda: _draw_fit(fit), path)
