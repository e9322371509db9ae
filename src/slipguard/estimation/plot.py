"""The figure of a detection: forces, residual, statistic with its threshold, alarms."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from slipguard.estimation.detector import DetectionResult

__all__ = ["plot_detection"]


def _shade(ax, t, alarm) -> None:  # type: ignore[no-untyped-def]
    a = np.asarray(alarm, dtype=bool)
    if a.any():
        ax.fill_between(t, 0, 1, where=a, transform=ax.get_xaxis_transform(), color="tab:red", alpha=0.2,
                        step="mid", linewidth=0, label="alarm")  # fmt: skip


def plot_detection(result: DetectionResult, path: str | Path | None = None) -> Figure:
    """Draw a :class:`~slipguard.estimation.detector.DetectionResult`; save it when ``path`` is given."""
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(3, 1, sharex=True, figsize=(9, 7))
    t = result.t
    if len(result.ft):
        axes[0].plot(t, result.ft, lw=0.7, label="ft")
        axes[0].plot(t, result.fn, lw=0.7, label="fn")
    axes[0].set_ylabel("force (N)")
    axes[1].plot(t, result.residual, lw=0.7, color="k", label="residual")
    axes[1].set_ylabel("residual (N)")
    axes[2].plot(t, result.statistic, lw=0.7, color="tab:purple", label="statistic")
    axes[2].axhline(result.threshold, color="tab:red", ls="--", lw=0.8, label="threshold")
    axes[2].set_ylabel("statistic")
    axes[2].set_xlabel("t (s)")
    for ax in axes:
        _shade(ax, t, result.alarm)
        ax.legend(loc="upper left", fontsize=7)
    axes[0].set_title(f"slip detection, method {result.method} (noise {1e3 * result.noise:.2f} mN)")
    fig.tight_layout()
    if path is not None:
        fig.savefig(path, dpi=120)
        plt.close(fig)
    return fig
