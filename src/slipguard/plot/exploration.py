"""The figure of an exploration: each run's forces with its break-away, the fitted lines, each run's coefficient."""

from __future__ import annotations

import math
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from slipguard.plot.style import STYLE, drawn, label_panel, legend_right, new_figure

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from matplotlib.text import Annotation

    from slipguard.plot.kinds import ExplorationLike as FrictionEstimate

__all__ = ["plot_exploration"]


def _pm(value: float, std: float) -> str:
    """``value ± std`` with enough decimals that std shows two significant digits (at least three)."""
    if not math.isfinite(std):
        return f"{value:.3f}"
    decimals = 3 if std <= 0 else max(3, 1 - math.floor(math.log10(std)))
    return f"{value:.{decimals}f} ± {std:.{decimals}f}"


#: where a break-away's label may go, offset from its marker (points): below, above, then further out
LABEL_OFFSETS = ((6.0, -11.0), (6.0, 5.0), (6.0, -20.0), (6.0, 14.0))


def _crossings(ax: Axes, ann: Annotation, margin: float) -> int:
    """How many drawn points of ``ax``'s lines (markers with their size) fall within ``margin`` points of ``ann``."""
    fig = ax.figure
    box = ann.get_window_extent(fig.canvas.get_renderer())  # type: ignore[attr-defined]  # Agg's canvas
    hits = 0
    for line in ax.get_lines():
        xy = line.get_transform().transform(np.column_stack([np.asarray(v, dtype=float) for v in line.get_data()]))
        pad = margin + (0.5 * line.get_markersize() if line.get_marker() not in (None, "", "None") else 0.0)
        pad *= fig.dpi / 72.0
        inside = (
            (xy[:, 0] >= box.x0 - pad)
            & (xy[:, 0] <= box.x1 + pad)
            & (xy[:, 1] >= box.y0 - pad)
            & (xy[:, 1] <= box.y1 + pad)
        )
        hits += int(np.count_nonzero(inside))
    return hits


def _place_clear(ax: Axes, labels: list[Annotation], margin: float = 1.5) -> None:
    """Move each label to the first of :data:`LABEL_OFFSETS` where no line or marker of ``ax`` touches it.

    The lines are drawn sample by sample (1 ms apart), so their points are
    dense enough to stand for them.  Where every offset is touched, the
    least touched one is kept.
    """
    if not labels:
        return
    ax.figure.draw_without_rendering()  # type: ignore[union-attr]  # the constrained layout: the panel's final place
    for ann in labels:
        counts = []
        for offset in LABEL_OFFSETS:
            ann.xyann = offset
            counts.append(_crossings(ax, ann, margin))
            if counts[-1] == 0:
                break
        ann.xyann = LABEL_OFFSETS[int(np.argmin(counts))]


def _draw_exploration(est: FrictionEstimate) -> Figure:
    fig, (ax_t, ax_fit, ax_r) = new_figure(3, title="Friction by exploration", sharex=False)
    c = STYLE.color
    flat = []
    plateau_labels = []
    for k, (tr, p) in enumerate(zip(est.traces, est.points, strict=True)):
        t, ft, fn = np.asarray(tr["t"]), np.abs(np.asarray(tr["ft"])), np.asarray(tr["fn"])
        ax_t.plot(t, ft, color=c("ft"), lw=1.0, alpha=0.85, label="|ft| measured" if k == 0 else None)
        ax_t.plot(t, fn, color=c("fn"), lw=1.0, alpha=0.7, label="fn measured" if k == 0 else None)
        # the announcement on the curve (the knee, where the contact lets go) and the sliding plateau
        i = int(np.clip(np.searchsorted(t, p.t_alarm), 0, len(t) - 1))
        ax_t.plot(
            [p.t_alarm],
            [p.ratio_alarm * fn[i]],
            "v",
            color=c("alarm"),
            ms=6,
            label="slip announced" if k == 0 else None,
        )
        on = (t >= 0.5 * (p.t_alarm + p.t_end)) & (t <= p.t_end)
        if on.any():
            ax_t.plot(
                t[on],
                np.full(on.sum(), p.ft_d),
                color=c("ft_true"),
                lw=1.0,
                ls="--",
                label="sliding plateau (mean)" if k == 0 else None,
            )
        no_peak = not p.peak_resolved
        first_of_kind = no_peak not in flat
        flat.append(no_peak)
        ax_t.plot(
            [p.t],
            [p.ft],
            "s" if no_peak else "o",
            color=c("limit"),
            mfc="none",
            mew=1.3,
            ms=6,
            label=("break-away: onset of sliding (no static peak)" if no_peak else "break-away: static peak")
            if first_of_kind
            else None,
        )
        if no_peak:
            plateau_labels.append(
                ax_t.annotate(
                    f"{p.ratio:.3f} = plateau",
                    (p.t, p.ft),
                    textcoords="offset points",
                    xytext=LABEL_OFFSETS[0],
                    ha="left",
                    fontsize=7,
                )
            )
        else:
            ax_t.annotate(
                f"peak {p.ratio:.3f}, plateau {p.ratio_d:.3f}",
                (p.t, p.ft),
                textcoords="offset points",
                xytext=(-4, 5),
                ha="right",
                fontsize=7,
            )
    ax_t.set_xlabel("time (s)")
    ax_t.set_ylabel("force (N)")
    label_panel(ax_t, 0, "each run's forces, the slip announced, the sliding plateau")
    legend_right(ax_t)
    fn = np.array([p.fn for p in est.points])
    x = np.linspace(0.0, 1.15 * float(fn.max()), 50)
    ax_fit.plot([p.fn for p in est.points], [p.ft for p in est.points], "o", color=c("limit"), label="break-away")
    ax_fit.plot(
        [p.fn_d for p in est.points],
        [p.ft_d for p in est.points],
        "s",
        color=c("ft"),
        mfc="none",
        label="sliding plateau",
    )
    mu_text = rf"$\hat\mu$ = {_pm(est.mu, est.mu_std)}"
    mu_d_text = rf"$\hat\mu_d$ = {_pm(est.mu_d, est.mu_d_std)}"
    ax_fit.plot(x, est.mu * x, color=c("limit"), lw=1.0, label=mu_text)
    ax_fit.plot(x, est.mu_d * x, color=c("ft"), lw=1.0, ls="--", label=mu_d_text)
    gap = (est.mu - est.mu_d) / est.mu_d if est.mu_d else math.inf
    if flat and all(flat):
        ax_fit.annotate(
            "no run shows a static peak above its plateau beyond the noise:\neach break-away is read "
            r"at the onset of sliding, at the plateau's ratio ($\hat\mu = \hat\mu_d$)",
            (0.02, 0.95),
            xycoords="axes fraction",
            va="top",
            fontsize=STYLE.legend_size,
        )
    elif abs(gap) < 0.02:
        ax_fit.annotate(
            f"the two lines differ by {100 * gap:+.2f} %: see (c)",
            (0.02, 0.95),
            xycoords="axes fraction",
            va="top",
            fontsize=STYLE.legend_size,
        )
    ax_fit.set_xlabel("normal force fn (N)")
    ax_fit.set_ylabel("|ft| (N)")
    ax_fit.set_xlim(left=0.0)
    ax_fit.set_ylim(bottom=0.0)
    label_panel(ax_fit, 1, "least squares through the origin")
    legend_right(ax_fit)
    # the ratios themselves, where 0.1 % differences show
    for mu, std, color, ls in ((est.mu, est.mu_std, c("limit"), "-"), (est.mu_d, est.mu_d_std, c("ft"), "--")):
        ax_r.axhline(mu, color=color, lw=1.0, ls=ls)
        if math.isfinite(std) and std > 0:
            ax_r.axhspan(mu - std, mu + std, color=color, alpha=0.12, lw=0)
    ax_r.plot(fn, [p.ratio for p in est.points], "o", color=c("limit"), label=r"break-away, $\hat\mu$ ± 1σ")
    ax_r.plot(
        [p.fn_d for p in est.points],
        [p.ratio_d for p in est.points],
        "s",
        color=c("ft"),
        mfc="none",
        label=r"sliding plateau, $\hat\mu_d$ ± 1σ",
    )
    ax_r.set_xlim(ax_fit.get_xlim())
    ax_r.set_xlabel("normal force fn (N)")
    ax_r.set_ylabel("|ft| / fn (–)")
    label_panel(ax_r, 2, "friction coefficient of each run")
    legend_right(ax_r)
    _place_clear(ax_t, plateau_labels)  # off the fn lines and the other runs' curves
    return fig


def plot_exploration(estimate: FrictionEstimate, path: str | Path | None = None) -> Figure:
    """Draw an exploration: each run's forces with its break-away; the fitted lines.

    Parameters
    ----------
    estimate : FrictionEstimate
        What :func:`explore` returned (with its traces).
    path : str or Path, optional
        Write the figure there (and close it).
    """
    return drawn(lambda: _draw_exploration(estimate), path)
