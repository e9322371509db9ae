"""Every figure of slipguard, in one style.

The style is one small set of choices (:data:`STYLE`): figure width and
height per panel, font sizes, and one colour per quantity, so that the
tangential force is the same blue, and a ground-truth slip event the same
shaded band, in every figure of the project.  Helpers for new figures:

- :func:`styled` (a decorator) or :func:`style` (a context manager) apply the
  style while a figure is drawn;
- :func:`new_figure` makes a figure of stacked panels sharing the time axis;
- :func:`label_panel` titles a panel "(a) ...", "(b) ...";
- :func:`shade_events` shades ground-truth slip events (``Run.events()``);
- :func:`legend_right` puts a panel's legend beside it, outside the data;
- :func:`save` writes a figure and closes it, leaving no file if drawing fails.

Figures of a run: :func:`plot_run`; of a detector on a run:
:func:`plot_detection`.  matplotlib is imported only inside the functions, so that ``import slipguard`` stays light.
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
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from slipguard.sim.run import Run
    from slipguard.sim.truth import SlipEvent

__all__ = [
    "STYLE",
    "Style",
    "style",
    "styled",
    "new_figure",
    "label_panel",
    "shade_events",
    "save",
    "legend_right",
    "shade_alarms",
    "draw_measured",
    "plot_run",
    "plot_detection",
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
        }
    )

    def color(self, quantity: str) -> str:
        """The colour of a quantity (black for one without its own)."""
        return self.colors.get(quantity, "#000000")

    def rc(self) -> dict[str, Any]:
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
    fig, axes = plt.subplots(nrows, 1, sharex=sharex, squeeze=False, figsize=(STYLE.width, height),
                             layout="constrained")  # fmt: skip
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
        band = ax.axvspan(event.onset, event.end, color=STYLE.color("slip"), alpha=_SLIP_ALPHA, lw=0.8,
                          label=label if i == 0 else None, zorder=0)  # fmt: skip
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
        band = ax.axvspan(lo, hi, facecolor=(*red, 0.12), edgecolor=(*red, 0.6), hatch="//", lw=0.8,
                          label=label if i == 0 else None, zorder=0.5, gid="alarm")  # fmt: skip
        band.set_hatch_linewidth(0.6)
        bands.append(band)
    return bands


def draw_measured(ax: Axes, t: ArrayLike, measured: ArrayLike, true: ArrayLike | None, *, quantity: str = "ft",
                  name: str = "ft", true_label: str | None = None) -> None:  # fmt: skip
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
    ax.plot(t, measured, color=STYLE.color(quantity), lw=_MEASURED_LW, alpha=_MEASURED_ALPHA,
            solid_capstyle="butt", label=f"{name} measured")  # fmt: skip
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
    return ax.legend(handles, labels, loc="upper left", bbox_to_anchor=(1.0, 1.0),
                     bbox_transform=ax.transAxes + shift, borderaxespad=0.0)  # fmt: skip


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


def _drawn(draw: Callable[[], Figure], path: str | Path | None) -> Figure:
    """Run a drawing function; close its figure if it fails, save it if asked."""
    import matplotlib.pyplot as plt

    before = set(plt.get_fignums())
    try:
        fig = draw()
    except Exception:
        for num in set(plt.get_fignums()) - before:
            plt.close(num)
        raise
    return _finish(fig, path)


# --------------------------------------------------------------------------- plot_run


def _limit(run: Run) -> NDArray[np.float64]:
    """The kinetic friction limit mu_d * fn_true * mu_scale(t), N (0 without contact)."""
    sc = run.scenario
    fn = np.maximum(np.asarray(run.data["fn_true"], dtype=float), 0.0)
    return sc.contact.mu_d * fn * sc.mu_scale(run.data["t"])


def _draw_forces(ax: Axes, run: Run) -> None:
    """Panel (a): measured and true forces, the load and the friction limits, N."""
    t, d, c = run.data["t"], run.data, STYLE.color
    ax.plot(t, d["load"], color=c("load"), lw=1.2, ls=(0, (6, 2)), label="load on object")
    draw_measured(ax, t, d["ft"], d["ft_true"])
    ax.plot(t, d["fn"], color=c("fn"), lw=1.0, alpha=0.7, label="fn measured")
    if "fn_cmd" in d:
        ax.plot(t, d["fn_cmd"], color=c("fn_cmd"), lw=1.2, ls="-.", label="fn command")
    kinetic = _limit(run)
    static = kinetic * (run.scenario.contact.mu_s / run.scenario.contact.mu_d)
    ax.plot(t, kinetic, color=c("limit"), lw=1.0, ls="--", label=r"$\pm\mu_d\,f_n$ kinetic limit")
    ax.plot(t, -kinetic, color=c("limit"), lw=1.0, ls="--")
    ax.plot(t, static, color=c("limit"), lw=0.9, ls=":", alpha=0.7, label=r"$\pm\mu_s\,f_n$ static limit")
    ax.plot(t, -static, color=c("limit"), lw=0.9, ls=":", alpha=0.7)
    ax.set_ylabel("force (N)")


def _draw_utilisation(ax: Axes, run: Run) -> None:
    """Panel (b): friction utilisation rho and the truth threshold."""
    t, d, c = run.data["t"], run.data, STYLE.color
    threshold = run.scenario.truth.utilisation
    ax.plot(t, d["rho"], color=c("rho"), lw=1.2, label=r"$\rho$ utilisation")
    ax.axhline(threshold, color=c("threshold"), lw=1.0, ls="--", label=rf"threshold $\rho$ = {threshold:g}")
    top = float(np.nanmax(d["rho"])) if np.isfinite(d["rho"]).any() else 1.0
    ax.set_ylim(0.0, max(1.1, 1.05 * top))
    ax.set_ylabel(r"$\rho$ (–)")


def _log_floor(run: Run) -> float:
    """The lowest velocity shown on the log axis, m/s."""
    return 1e-4 * run.scenario.truth.min_sliding_velocity


def _draw_velocity(ax: Axes, run: Run) -> Axes:
    """Panel (c): |v_rel| and |w| on a log axis, gross slip and creep on a twin axis."""
    t, d, c = run.data["t"], run.data, STYLE.color
    floor = _log_floor(run)
    threshold = run.scenario.truth.min_sliding_velocity
    v, w = np.abs(d["v_rel"]), np.abs(d["w"])
    ax.plot(t, np.maximum(v, floor), color=c("v_rel"), lw=1.0, label=r"$|v_{rel}|$ relative velocity")
    ax.plot(t, np.maximum(w, floor), color=c("w"), lw=1.0, label=r"$|w|$ gross sliding velocity")
    ax.axhline(threshold, color=c("threshold"), lw=1.0, ls="--", label=f"min sliding velocity {threshold:g} m/s")
    ax.set_yscale("log")
    top = max(float(np.nanmax(v)), float(np.nanmax(w)), threshold)
    ax.set_ylim(floor, 3.0 * top)
    ax.set_ylabel("velocity (m/s)")
    twin = ax.twinx()
    twin.grid(False)
    twin.plot(t, 1e3 * d["gross_slip"], color=c("gross_slip"), lw=1.6, label="gross slip (right)")
    twin.plot(t, 1e3 * d["slip_disp"], color=c("slip_disp"), lw=1.2, ls=":", label="creep slip_disp (right)")
    twin.set_ylabel("slip (mm)")
    twin.set_ylim(bottom=0.0)
    return twin


def _title(run: Run) -> str:
    """The scenario's label and name, and what kind of contact it is."""
    sc = run.scenario
    c = sc.contact
    pad = "rigid pad" if c.rigid_pad else "compliant pad"
    obj = "fixed object" if c.fixed_object else f"object {c.object_mass:g} kg"
    head = f"{sc.label}: {sc.name}" if sc.name and sc.name != sc.label else sc.label
    return f"{head}\n{pad}, {obj}, {_friction_text(run)}, sensor {sc.sensor.rate:g} Hz"


def _friction_text(run: Run) -> str:
    """mu_s and mu_d, and how they change over the run when ``mu_scale`` does."""
    c = run.scenario.contact
    t = np.asarray(run.data["t"], dtype=float)
    scale = np.asarray(run.scenario.mu_scale(t), dtype=float) * np.ones_like(t)
    text = f"$\\mu_s$ = {c.mu_s:g}, $\\mu_d$ = {c.mu_d:g}"
    if len(t) == 0 or np.ptp(scale) <= 1e-6 * max(float(np.max(np.abs(scale))), 1e-300):
        return text if len(t) == 0 or abs(scale[0] - 1.0) <= 1e-9 else f"{text} (× mu_scale {scale[0]:.3g})"
    moved = np.flatnonzero(np.abs(scale - scale[0]) > 0.01 * abs(scale[0]))
    start, end = float(t[moved[0]]), float(scale[-1])
    return (f"{text} at start\nfriction changes: from t = {start:.2f} s mu_scale {scale[0]:.3g} → {end:.3g}, "
            f"so $\\mu_s$ = {c.mu_s * end:.3g}, $\\mu_d$ = {c.mu_d * end:.3g} at the end")


def _mark_lost(ax: Axes, run: Run) -> Any:
    """Say "object lost" on a panel when a held object's final gross slip exceeds the lost limit, else None.

    A fixed object (a pad sliding over a surface, as in an exploration) is never lost: its gross slip is
    the distance slid.
    """
    from slipguard.sim.truth import LOST_MM

    if run.scenario.contact.fixed_object:
        return None
    slip = np.asarray(run.data["gross_slip"], dtype=float)
    finite = slip[np.isfinite(slip)]
    final_mm = 1e3 * abs(float(finite[-1])) if finite.size else 0.0
    if not final_mm > LOST_MM:
        return None
    amount = f"{final_mm / 1e3:.3g} m" if final_mm >= 1e3 else f"{final_mm:.3g} mm"
    return ax.text(0.5, 0.96, f"OBJECT LOST: final gross slip {amount} (> {LOST_MM:g} mm)", transform=ax.transAxes,
                   ha="center", va="top", color="white", fontsize=STYLE.label_size, fontweight="bold",
                   bbox={"boxstyle": "round,pad=0.3", "fc": STYLE.color("alarm"), "ec": "none"}, zorder=5,
                   gid="object-lost")  # fmt: skip


@styled
def _draw_run(run: Run) -> Figure:
    title = _title(run)
    fig, (forces, util, vel) = new_figure(3, title=title, height=STYLE.row_height * 3 + STYLE.title_height
                                          * (1.0 + 0.5 * max(title.count("\n") - 1, 0)))  # fmt: skip
    events = run.events()
    _draw_forces(forces, run)
    _draw_utilisation(util, run)
    twin = _draw_velocity(vel, run)
    for i, (ax, text) in enumerate(((forces, "forces"), (util, "friction utilisation"),
                                    (vel, "sliding velocity and slip"))):  # fmt: skip
        shade_events(ax, events, label="slip event (truth)" if i == 0 else None)
        if "alarm" in run.data:
            shade_alarms(ax, run.data["t"], run.data["alarm"], label="alarm (detector)" if i == 0 else None)
        label_panel(ax, i, text)
    _mark_lost(forces, run)
    legend_right(forces)
    legend_right(util)
    legend_right(vel, extra=[twin])
    vel.set_xlabel("time t (s)")
    vel.set_xlim(float(run.data["t"][0]), float(run.data["t"][-1]))
    return fig


def plot_run(run: Run, path: str | Path | None = None) -> Figure:
    """Draw a run: forces, friction utilisation, sliding velocity and slip.

    Three stacked panels share the time axis (s):

    (a) forces, N: the measured ft as a wide translucent band under the
        thin true ft_true (gaps at lost samples), the measured fn, the load
        on the object, the grip command ``fn_cmd`` of a closed-loop run, and
        the kinetic friction limits ±μd·fn_true·mu_scale(t) dashed; an
        "OBJECT LOST" label when the final gross slip exceeds
        ``LOST_MM`` (5 mm);
    (b) the friction utilisation rho with the truth threshold
        (``scenario.truth.utilisation``);
    (c) |v_rel| and |w| on a log axis (m/s; values below 1e-4 of the
        threshold are drawn at that floor) with ``min_sliding_velocity``, and
        on a twin axis the gross slip and the creep ``slip_disp`` (mm).

    Ground-truth slip events (``run.events()``) are shaded in every panel
    (sand), and so are a closed-loop run's alarm spans (hatched red, at
    least :data:`ALARM_MIN_WIDTH` of the time axis wide).  The title gives
    μs and μd, and how ``mu_scale`` changes them over the run.

    Parameters
    ----------
    run : Run
        The run (open or closed loop).
    path : str or Path, optional
        Where to save the figure (dpi ``STYLE.dpi``); the figure is then
        closed.  If drawing fails, no file is created.

    Returns
    -------
    Figure
        The figure (closed when saved).
    """
    return _drawn(lambda: _draw_run(run), path)


# --------------------------------------------------------------------------- plot_detection


def _draw_alarms(ax: Axes, t: NDArray[np.float64], alarm: NDArray[Any]) -> None:
    """Alarm spans shaded across a panel (:func:`shade_alarms`)."""
    shade_alarms(ax, t, alarm)


def _draw_detection_forces(ax: Axes, run: Run, mu: float | None, near: float | None = None,
                           release: float | None = None) -> None:  # fmt: skip
    """Forces of a detection figure: measured and true ft, fn, the friction limit mu*fn and the hysteresis, N."""
    t, d, c = run.data["t"], run.data, STYLE.color
    draw_measured(ax, t, d["ft"], d["ft_true"])
    ax.plot(t, d["fn"], color=c("fn"), lw=1.0, alpha=0.7, label="fn measured")
    if mu is not None:
        fn = np.maximum(np.asarray(d["fn_true"], dtype=float), 0.0)
        ax.plot(t, mu * fn, color=c("limit"), lw=1.0, ls="--", label=rf"$\pm\mu\,f_n$, $\mu$ = {mu:.3g}")
        ax.plot(t, -mu * fn, color=c("limit"), lw=1.0, ls="--")
        for level, ls, text in ((near, ":", "alarm may rise: $|f_t|$ = {:g} $\\mu\\,f_n$"),
                                (release, "-.", "latched alarm may release: $|f_t|$ < {:g} $\\mu\\,f_n$")):
            if level is not None:
                ax.plot(t, level * mu * fn, color=c("limit"), lw=0.9, ls=ls, alpha=0.7, label=text.format(level))
                ax.plot(t, -level * mu * fn, color=c("limit"), lw=0.9, ls=ls, alpha=0.7)
    ax.set_ylabel("force (N)")


def _draw_signal(ax: Axes, t: NDArray[np.float64], values: NDArray[Any], alarm: NDArray[Any], *, label: str,
                 ylabel: str, threshold: float | None) -> None:  # fmt: skip
    """A detector's residual or statistic, its threshold, and the alarm strip."""
    ax.plot(t, values, color=STYLE.color("residual"), lw=1.0, label=label)
    if threshold is not None:
        ax.axhline(threshold, color=STYLE.color("threshold"), lw=1.0, ls="--", label=f"threshold {threshold:g}")
    _draw_alarms(ax, t, alarm)
    ax.set_ylabel(ylabel)


def _check_lengths(n: int, **arrays: NDArray[Any] | None) -> None:
    """Every array given has one value per sample."""
    for name, values in arrays.items():
        if values is not None and len(values) != n:
            msg = f"{name} has {len(values)} values; it needs one value per sample ({n})"
            raise ValueError(msg)


@styled
def _draw_detection(run: Run, residual: NDArray[Any], alarm: NDArray[Any], statistic: NDArray[Any] | None,
                    mu: float | None, threshold: float | None, unit: str, title: str | None,
                    near: float | None = None, release: float | None = None) -> Figure:  # fmt: skip
    t = run.data["t"]
    _check_lengths(len(t), residual=residual, alarm=alarm, statistic=statistic)
    fig, axes = new_figure(2 if statistic is None else 3, title=title or f"{run.scenario.label}: slip detection")
    _draw_detection_forces(axes[0], run, mu, near, release)
    texts = ["forces", "residual and alarms"]
    _draw_signal(axes[1], t, residual, alarm, label="residual", ylabel=f"residual ({unit})",
                 threshold=threshold if statistic is None else None)  # fmt: skip
    if statistic is not None:
        _draw_signal(axes[2], t, statistic, alarm, label="statistic", ylabel="statistic (–)", threshold=threshold)
        texts.append("detection statistic and alarms")
    events = run.events()
    shade_alarms(axes[0], t, alarm)  # where the eye goes first, as in the residual and statistic panels
    for i, (ax, text) in enumerate(zip(axes, texts)):
        shade_events(ax, events, label="slip event (truth)" if i == 0 else None)
        label_panel(ax, i, text)
        legend_right(ax)
    axes[-1].set_xlabel("time t (s)")
    axes[-1].set_xlim(float(t[0]), float(t[-1]))
    return fig


def plot_detection(
    run: Run, residual: ArrayLike, alarm: ArrayLike, *, statistic: ArrayLike | None = None,
    threshold: float | None = None, mu: float | None = None, unit: str = "N", title: str | None = None,
    path: str | Path | None = None, near: float | None = None, release: float | None = None,
) -> Figure:
    """Draw a detector's output on a run, the ground-truth slip events shaded.

    Panels sharing the time axis (s): (a) the measured and true tangential
    force, the normal force and, given ``mu``, the limits ±mu·fn_true (N);
    (b) the residual with the alarm spans hatched red; (c), given a
    ``statistic``, the detection statistic with its threshold and the alarms.

    Parameters
    ----------
    run : Run
        The run the detector saw.
    residual : array_like
        The residual, one value per sample, in ``unit`` (NaN: lost sample).
    alarm : array_like
        The alarm, one 0/1 (or bool) value per sample.
    statistic : array_like, optional
        The detection statistic, one value per sample.
    threshold : float, optional
        The alarm level: of the statistic when one is given, else of the
        residual (in ``unit``).
    mu : float, optional
        The friction coefficient the detector was given.
    near, release : float, optional
        With ``mu``: the utilisations ``|ft| / (mu fn)`` at which the alarm
        may rise and below which a latched alarm may release (the
        hysteresis; ``DetectionResult.near`` and ``.release``), drawn as
        ±near·mu·fn_true and ±release·mu·fn_true.
    unit : str
        Unit of the residual, for its axis label.
    title : str, optional
        Title (default: the scenario's label).
    path : str or Path, optional
        Where to save the figure (closed afterwards; no file if drawing fails).

    Returns
    -------
    Figure

    Raises
    ------
    ValueError
        If an array does not have one value per sample of the run.
    """
    res = np.asarray(residual, dtype=float)
    on = np.asarray(alarm, dtype=float)
    stat = None if statistic is None else np.asarray(statistic, dtype=float)
    return _drawn(lambda: _draw_detection(run, res, on, stat, mu, threshold, unit, title, near, release), path)
