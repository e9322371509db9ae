"""The figure of a run: forces and load, friction utilisation, sliding velocity and slip, truth shaded."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from slipguard.plot.style import (
    STYLE,
    draw_measured,
    drawn,
    label_panel,
    legend_right,
    new_figure,
    shade_alarms,
    shade_events,
)
from slipguard.sim.truth import LOST_MM

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from slipguard.plot.kinds import RunLike as Run

__all__ = ["plot_run"]


def _limit(run: Run) -> NDArray[np.float64]:
    """The kinetic friction limit mu_d * fn_true * mu_scale(t), N (0 without contact)."""
    sc = run.scenario
    fn = np.maximum(np.asarray(run.data["fn_true"], dtype=np.float64), 0.0)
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
    return (
        f"{text} at start\nfriction changes: from t = {start:.2f} s mu_scale {scale[0]:.3g} → {end:.3g}, "
        f"so $\\mu_s$ = {c.mu_s * end:.3g}, $\\mu_d$ = {c.mu_d * end:.3g} at the end"
    )


def _mark_lost(ax: Axes, run: Run) -> Any:
    """Say "object lost" on a panel when a held object's final gross slip exceeds the lost limit, else None.

    A fixed object (a pad sliding over a surface, as in an exploration) is never lost: its gross slip is
    the distance slid.
    """
    if run.scenario.contact.fixed_object:
        return None
    slip = np.asarray(run.data["gross_slip"], dtype=float)
    finite = slip[np.isfinite(slip)]
    final_mm = 1e3 * abs(float(finite[-1])) if finite.size else 0.0
    if not final_mm > LOST_MM:
        return None
    amount = f"{final_mm / 1e3:.3g} m" if final_mm >= 1e3 else f"{final_mm:.3g} mm"
    return ax.text(
        0.5,
        0.96,
        f"OBJECT LOST: final gross slip {amount} (> {LOST_MM:g} mm)",
        transform=ax.transAxes,
        ha="center",
        va="top",
        color="white",
        fontsize=STYLE.label_size,
        fontweight="bold",
        bbox={"boxstyle": "round,pad=0.3", "fc": STYLE.color("alarm"), "ec": "none"},
        zorder=5,
        gid="object-lost",
    )


def _draw_run(run: Run) -> Figure:
    title = _title(run)
    fig, (forces, util, vel) = new_figure(
        3, title=title, height=STYLE.row_height * 3 + STYLE.title_height * (1.0 + 0.5 * max(title.count("\n") - 1, 0))
    )
    events = run.events()
    _draw_forces(forces, run)
    _draw_utilisation(util, run)
    twin = _draw_velocity(vel, run)
    for i, (ax, text) in enumerate(
        ((forces, "forces"), (util, "friction utilisation"), (vel, "sliding velocity and slip"))
    ):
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
    return drawn(lambda: _draw_run(run), path)
