"""The one style of every slipguard figure, and the helpers every figure is drawn with.

The style is one small set of choices (:data:`STYLE`): figure width and
height per panel, font sizes, and one colour per quantity, so that the
tangential force is the same blue, and a ground-truth slip event the same
shaded band, in every figure of the project.

- :func:`drawn` makes a figure in the style, closes it if drawing fails and
  saves it when asked: every figure function ends with it;
- :func:`styled` (a decorator) or :func:`style` (a context manager) apply the
  style while a figure is drawn;
- :func:`new_figure` makes a figure of stacked panels sharing the time axis;
- :func:`label_panel` titles a panel "(a) ...", "(b) ...";
- :func:`shade_events` shades ground-truth slip events, :func:`shade_alarms`
  a detector's alarm spans;
- :func:`draw_measured` draws a measured signal under its true one;
- :func:`legend_right` puts a panel's legend beside it, outside the data;
- :func:`save` writes a figure and closes it, leaving no file if drawing fails.

matplotlib is imported only inside the functions, so that importing this
module stays light; no function selects a matplotlib backend.
"""

from __future__ import annotations

import functools
import io
from collections.abc import Callable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, ParamSpec, TypeVar

import numpy as np
from numpy.typing import ArrayLike

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure
    from matplotlib.typing import RcKeyType

    from slipguard.sim.truth import SlipEvent

__all__ = [
    "ALARM_MIN_WIDTH",
    "STYLE",
    "Style",
    "draw_measured",
    "drawn",
    "label_panel",
    "legend_right",
    "new_figure",
    "save",
    "shade_alarms",
    "shade_events",
    "style",
    "styled",
]

P = ParamSpec("P")
R = TypeVar("R")


@dataclass(frozen=True)
class Style:
    """The one style of every slipguard figure.

    Parameters
    ----------
    width : float
        Figure width, inches.
    row_height : float
        Height of one panel, inches (plus ``title_height`` for the title).
    title_height : float
        Extra height for the figure's title, inches.
    font_size, title_size, label_size, legend_size : float
        Font sizes of ticks, titles, axis labels and legends, points.
    legend_gap : float
        Gap between a panel and its legend on the right, inches (room for
        the tick labels and label of a twin axis).
    dpi : int
        Resolution of saved figures, dots per inch.
    colors : dict of str to str
        One colour per quantity (``"ft"``, ``"fn"``, ``"load"``, ``"limit"``,
        ``"slip"``, ...).
    """

    width: float = 10.0
    row_height: float = 2.5
    title_height: float = 0.6
    font_size: float = 8.5
    title_size: float = 10.0
    label_size: float = 9.0
    legend_size: float = 7.5
    legend_gap: float = 0.75
    dpi: int = 120
    colors: dict[str, str] = field(
        default_factory=lambda: {
            "ft": "#1f77b4",  # tangential force: blue
            "ft_true": "#0b2a5b",  # true (noise-free) tangential force: navy, over the measured halo
            "fn": "#ff7f0e",  # normal force: orange
            "load": "#2ca02c",  # external load: green
            "fn_cmd": "#8c564b",  # grip command: brown
            "limit": "#d62728",  # friction limits: red
            "threshold": "#555555",  # truth thresholds: grey
            "rho": "#9467bd",  # utilisation: purple
            "v_rel": "#17becf",  # relative velocity: cyan
            "w": "#1f3b73",  # gross sliding velocity: dark blue
            "gross_slip": "#e377c2",  # gross slip: pink
            "slip_disp": "#7f7f7f",  # creep: grey
            "residual": "#9467bd",  # detector residual: purple
            "alarm": "#d62728",  # alarms: red
            "slip": "#f4a261",  # ground-truth slip events: sand
            "sliding": "#1b6f66",  # estimated sliding and its velocity: dark teal
        }
    )

    def color(self, quantity: str) -> str:
        """The colour of a quantity (black for one without its own)."""
        return self.colors.get(quantity, "#000000")

    def rc(self) -> dict[RcKeyType, Any]:
        """The matplotlib rc parameters of the style."""
        return {
            "font.size": self.font_size,
            "axes.titlesize": self.title_size,
            "axes.labelsize": self.label_size,
            "xtick.labelsize": self.font_size,
            "ytick.labelsize": self.font_size,
            "legend.fontsize": self.legend_size,
            "legend.framealpha": 0.85,
            "figure.titlesize": self.title_size + 1,
            "axes.grid": True,
            "grid.alpha": 0.3,
            "grid.linewidth": 0.6,
            "lines.linewidth": 1.2,
            "savefig.dpi": self.dpi,
        }


#: the style of every slipguard figure
STYLE = Style()

#: alpha of the shading of slip events
_SLIP_ALPHA = 0.3

#: narrowest alarm span drawn, as a fraction of the time axis (a one-sample alarm stays visible)
ALARM_MIN_WIDTH = 0.006

#: the measured signal is a wide translucent halo under the thin true line, so both stay visible
_MEASURED_LW, _MEASURED_ALPHA = 2.6, 0.35


@contextmanager
def style() -> Iterator[None]:
    """Apply :data:`STYLE` to the figures drawn inside the ``with`` block."""
    import matplotlib as mpl

    with mpl.rc_context(STYLE.rc()):
        yield


def styled(func: Callable[P, R]) -> Callable[P, R]:
    """Decorate a figure function so that it draws in :data:`STYLE`."""

    @functools.wraps(func)
    def wrapper(*args: P.args, **kwargs: P.kwargs) -> R:
        with style():
            return func(*args, **kwargs)

    return wrapper


@styled
def new_figure(
    nrows: int = 1, *, title: str | None = None, sharex: bool = True, height: float | None = None
) -> tuple[Figure, list[Axes]]:
    """A figure of ``nrows`` stacked panels in the slipguard style.

    Parameters
    ----------
    nrows : int
        Number of panels, stacked vertically.
    title : str, optional
        The figure's title.
    sharex : bool
        Whether the panels share the x (time) axis; only the bottom one then
        labels it.
    height : float, optional
        Figure height, inches (default: ``STYLE.row_height`` per panel plus
        room for the title).

    Returns
    -------
    fig : Figure
    axes : list of Axes
        One per panel, top to bottom (a list even for one panel).
    """
    import matplotlib.pyplot as plt

    if nrows < 1:
        msg = f"nrows = {nrows} must be >= 1"
        raise ValueError(msg)
    if height is None:
        height = STYLE.row_height * nrows + (STYLE.title_height if title else 0.0)
    fig, axes = plt.subplots(
        nrows, 1, sharex=sharex, squeeze=False, figsize=(STYLE.width, height), layout="constrained"
    )
    if title:
        fig.suptitle(title)
    return fig, list(axes[:, 0])


def label_panel(ax: Axes, index: int, text: str) -> None:
    """Title a panel "(a) text", "(b) text", ... on its left.

    Parameters
    ----------
    ax : Axes
        The panel.
    index : int
        Its position, 0 for "(a)".
    text : str
        What the panel shows.
    """
    ax.set_title(f"({chr(ord('a') + index)}) {text}", loc="left", fontsize=STYLE.title_size)


def shade_events(ax: Axes, events: Iterable[SlipEvent], *, label: str | None = "slip event (truth)") -> list[Any]:
    """Shade ground-truth slip events on an axis with a time x axis.

    Parameters
    ----------
    ax : Axes
        The axis; its x axis is time, s.
    events : iterable of SlipEvent
        The events (``Run.events()``), onset to end, s.
    label : str or None
        Legend label, given to the first band only (None: no legend entry).

    Returns
    -------
    list
        The shaded bands, one per event.
    """
    bands = []
    for i, event in enumerate(events):
        # an event of one sample would have no width: give it at least a hairline
        band = ax.axvspan(
            event.onset,
            event.end,
            color=STYLE.color("slip"),
            alpha=_SLIP_ALPHA,
            lw=0.8,
            label=label if i == 0 else None,
            zorder=0,
        )
        bands.append(band)
    return bands


def shade_alarms(ax: Axes, t: ArrayLike, alarm: ArrayLike, *, label: str | None = "alarm") -> list[Any]:
    """Shade the spans where an alarm is on: hatched red bands, each at least :data:`ALARM_MIN_WIDTH` wide.

    Hatched red, they stay distinct from the plain sand bands of the
    ground-truth slip events (:func:`shade_events`) where the two overlap.
    Spans less than that minimum width apart are drawn as one.

    Parameters
    ----------
    ax : Axes
        The axis; its x axis is time, s.
    t : array_like
        Sample times, s.
    alarm : array_like
        The alarm, one 0/1 (or bool) value per sample (NaN: off).
    label : str or None
        Legend label, given to the first span only (None: no legend entry).

    Returns
    -------
    list
        The bands (``Rectangle``, gid ``"alarm"``), one per span of
        consecutive alarmed samples.
    """
    import matplotlib.colors as mcolors

    t = np.asarray(t, dtype=float)
    on = np.nan_to_num(np.asarray(alarm, dtype=float)) > 0
    if not on.any():
        return []
    edges = np.diff(np.concatenate(([0], on.astype(np.int8), [0])))
    starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1) - 1
    dt = float(np.median(np.diff(t))) if len(t) > 1 else 0.0
    span = float(t[-1] - t[0]) if len(t) > 1 else 1.0
    least = ALARM_MIN_WIDTH * span
    # spans closer than the narrowest one drawn would overlap: draw them as one
    if len(starts) > 1:
        keep = np.concatenate(([True], t[starts[1:]] - t[stops[:-1]] > least))
        first = np.flatnonzero(keep)  # the first span of each merged group
        starts, stops = starts[first], np.concatenate((stops[first[1:] - 1], stops[-1:]))
    red = mcolors.to_rgb(STYLE.color("alarm"))
    bands = []
    for i, (a, b) in enumerate(zip(starts, stops, strict=True)):
        lo, hi = float(t[a]) - 0.5 * dt, float(t[b]) + 0.5 * dt
        if hi - lo < least:
            mid = 0.5 * (lo + hi)
            lo, hi = mid - 0.5 * least, mid + 0.5 * least
        band = ax.axvspan(
            lo,
            hi,
            facecolor=(*red, 0.12),
            edgecolor=(*red, 0.6),
            hatch="//",
            lw=0.8,
            label=label if i == 0 else None,
            zorder=0.5,
            gid="alarm",
        )
        band.set_hatch_linewidth(0.6)
        bands.append(band)
    return bands


def draw_measured(
    ax: Axes,
    t: ArrayLike,
    measured: ArrayLike,
    true: ArrayLike | None,
    *,
    quantity: str = "ft",
    name: str = "ft",
    true_label: str | None = None,
) -> None:
    """A measured signal as a translucent halo, and the true one as a thin solid line on top.

    Parameters
    ----------
    ax : Axes
        The axis.
    t : array_like
        Sample times, s.
    measured : array_like
        The measured signal (NaN: lost sample), in the axis's unit.
    true : array_like or None
        The true (or simulated) signal, or None.
    quantity : str
        Colour key of the measured halo in ``STYLE.colors``.
    name : str
        Name of the signal in the legend ("ft measured", "ft true").
    true_label : str, optional
        Legend label of the true line (default ``"<name> true"``).
    """
    ax.plot(
        t,
        measured,
        color=STYLE.color(quantity),
        lw=_MEASURED_LW,
        alpha=_MEASURED_ALPHA,
        solid_capstyle="butt",
        label=f"{name} measured",
    )
    if true is not None:
        ax.plot(t, true, color=STYLE.color(f"{quantity}_true"), lw=1.0, label=true_label or f"{name} true")


def legend_right(ax: Axes, *, extra: Sequence[Axes] = ()) -> Any:
    """A legend to the right of a panel, outside the data.

    Every panel's legend starts at the same distance from its right edge
    (``STYLE.legend_gap``), which leaves room for a twin axis's tick labels.

    Parameters
    ----------
    ax : Axes
        The panel.
    extra : sequence of Axes
        Twin axes whose entries join the legend.

    Returns
    -------
    Legend
    """
    from matplotlib.transforms import ScaledTranslation

    handles, labels = ax.get_legend_handles_labels()
    for other in extra:
        h, lab = other.get_legend_handles_labels()
        handles += h
        labels += lab
    shift = ScaledTranslation(STYLE.legend_gap, 0.0, ax.figure.dpi_scale_trans)
    return ax.legend(
        handles,
        labels,
        loc="upper left",
        bbox_to_anchor=(1.0, 1.0),
        bbox_transform=ax.transAxes + shift,
        borderaxespad=0.0,
    )


def save(fig: Figure, path: str | Path, *, dpi: int | None = None) -> Path:
    """Write a figure to a file and close it.

    The figure is rendered in memory first, so a failure while rendering
    leaves no file (and no truncated one) behind.

    Parameters
    ----------
    fig : Figure
        The figure.
    path : str or Path
        Output file; its suffix gives the format (``.png``, ``.pdf``, ``.svg``;
        none: PNG).
    dpi : int, optional
        Resolution, dots per inch (default ``STYLE.dpi``).

    Returns
    -------
    Path
        The file written.
    """
    path = Path(path)
    fmt = path.suffix.lstrip(".").lower() or "png"
    buffer = io.BytesIO()
    try:
        fig.savefig(buffer, format=fmt, dpi=dpi or STYLE.dpi)
    finally:
        _close(fig)
    path.write_bytes(buffer.getvalue())
    return path


def _close(fig: Figure) -> None:
    import matplotlib.pyplot as plt

    plt.close(fig)


def _finish(fig: Figure, path: str | Path | None) -> Figure:
    """Save the figure if a path is given (closing it), and return it."""
    if path is not None:
        save(fig, path)
    return fig


def drawn(draw: Callable[[], Figure], path: str | Path | None = None) -> Figure:
    """Run a drawing function in :data:`STYLE`; close its figure if it fails, save it if asked.

    Every figure of slipguard is made through this: the style applied, no
    figure left open by a failure, and the file written whole or not at all.

    Parameters
    ----------
    draw : callable
        Makes and returns the figure (no arguments).
    path : str or Path, optional
        Where to save the figure (:func:`save`; the figure is then closed).

    Returns
    -------
    Figure
    """
    import matplotlib.pyplot as plt

    before = set(plt.get_fignums())
    try:
        with style():
            fig = draw()
    except Exception:
        for num in set(plt.get_fignums()) - before:
            plt.close(num)
        raise
    return _finish(fig, path)
