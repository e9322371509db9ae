"""The figure of a detection: forces with the friction limit, residual, statistic with its threshold, alarms."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from slipguard.estimation.detector import DetectionResult

__all__ = ["plot_detection"]


def _sides(ft: np.ndarray) -> list[float]:
    """The signs of ft the log reaches (+1, -1 or both), for the limits drawn."""
    finite = ft[np.isfinite(ft)]
    if not finite.size:
        return [1.0]
    top, bottom = float(finite.max()), float(-finite.min())
    sides = [1.0] if top >= bottom else [-1.0]
    if min(top, bottom) > 0.2 * max(top, bottom):
        sides = [1.0, -1.0]
    return sides


def _draw_limits(ax: Axes, result: DetectionResult) -> None:
    """±mu_hat·fn and, for ``kf``, the utilisations at which the alarm may rise and release, N."""
    from slipguard.plotting import STYLE

    if result.mu is None or not len(result.fn):
        return
    mu = float(result.mu)
    fn = np.maximum(np.asarray(result.fn, dtype=float), 0.0)
    red = STYLE.color("limit")
    lines = [(1.0, "--", 1.1, rf"$\pm\hat\mu\,f_n$ friction limit, $\hat\mu$ = {mu:.3g}")]
    if result.near is not None:
        lines.append((result.near, ":", 1.1, rf"alarm may rise: $|f_t|$ = {result.near:g} $\hat\mu\,f_n$"))
    if result.release is not None:
        lines.append((result.release, "-.", 0.9,
                      rf"latched alarm may release: $|f_t|$ < {result.release:g} $\hat\mu\,f_n$"))  # fmt: skip
    for level, ls, lw, label in lines:
        for k, sign in enumerate(_sides(np.asarray(result.ft, dtype=float))):
            ax.plot(result.t, sign * level * mu * fn, color=red, ls=ls, lw=lw, alpha=0.9 if level == 1.0 else 0.7,
                    label=label if k == 0 else None)  # fmt: skip


def _draw(result: DetectionResult) -> Figure:
    from slipguard.plotting import STYLE, label_panel, legend_right, new_figure, shade_alarms

    c = STYLE.color
    edges = np.flatnonzero(np.diff(np.concatenate(([0], np.asarray(result.alarm, dtype=np.int8)))) == 1)
    alarms = f"{edges.size} alarm(s)" + (f", first at t = {result.t[edges[0]]:.3f} s" if edges.size else "")
    mu = "no friction estimate" if result.mu is None else rf"$\hat\mu$ = {result.mu:.3g}"
    title = f"slip detection, method {result.method}: {alarms}\nnoise {1e3 * result.noise:.2f} mN, {mu}"
    fig, (ax_f, ax_r, ax_s) = new_figure(3, title=title)
    t = result.t
    if len(result.ft):
        ax_f.plot(t, result.ft, color=c("ft"), lw=1.0, label="ft measured")
        ax_f.plot(t, result.fn, color=c("fn"), lw=1.0, alpha=0.85, label="fn measured")
        _draw_limits(ax_f, result)
    ax_f.set_ylabel("force (N)")
    ax_r.plot(t, result.residual, color=c("residual"), lw=0.7, label="residual")
    ax_r.axhline(0.0, color=c("threshold"), lw=0.6)
    ax_r.set_ylabel("residual (N)")
    ax_s.plot(t, result.statistic, color=c("residual"), lw=0.8, label="statistic")
    ax_s.axhline(result.threshold, color=c("threshold"), ls="--", lw=1.0, label=f"threshold {result.threshold:g}")
    ax_s.set_ylabel("statistic (–)")
    ax_s.set_xlabel("time t (s)")
    texts = ("forces and the friction limit", "residual", "detection statistic")
    for i, (ax, text) in enumerate(zip((ax_f, ax_r, ax_s), texts)):
        shade_alarms(ax, t, result.alarm, label="alarm" if i == 0 else None)
        label_panel(ax, i, text)
        legend_right(ax)
    if len(t):
        ax_s.set_xlim(float(t[0]), float(t[-1]))
    return fig


def plot_detection(result: DetectionResult, path: str | Path | None = None) -> Figure:
    """Draw a :class:`~slipguard.estimation.detector.DetectionResult`; save it when ``path`` is given.

    Three panels share the time axis (s): (a) the measured ft and fn, N,
    and given a friction estimate the limits ±mu_hat·fn with, for ``kf``,
    the utilisations at which the alarm may rise (``near``) and a latched
    alarm may release (``release``): the hysteresis that holds it; (b) the
    residual, N; (c) the statistic with its threshold.  Alarm spans are
    shaded (hatched red) in every panel.

    Parameters
    ----------
    result : DetectionResult
        What :func:`~slipguard.estimation.detector.detect` returned.
    path : str or Path, optional
        Where to save the figure (closed afterwards; no file if drawing fails).

    Returns
    -------
    Figure
    """
    from slipguard.plotting import _drawn, styled

    return _drawn(styled(lambda: _draw(result)), path)
