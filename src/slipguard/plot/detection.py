"""The figures of a detection: a detector's output over a log, and over a simulated run with its ground truth.

:func:`plot_detection_result` draws what :func:`slipguard.detect` returned
(``DetectionResult.plot``, ``slipguard detect --plot``): the measured forces
with the friction limit the detector was given, residual, statistic and
alarms.  :func:`plot_detection` draws a detector's output on a simulated run,
with the true forces and the ground-truth slip events (the demo's figures).
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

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

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from slipguard.plot.kinds import DetectionLike as DetectionResult
    from slipguard.plot.kinds import RunLike as Run

__all__ = ["plot_detection", "plot_detection_result"]


# --------------------------------------------------------------------------- a detector's output over a log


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
    if result.mu is None or not len(result.fn):
        return
    mu = float(result.mu)
    fn = np.maximum(np.asarray(result.fn, dtype=float), 0.0)
    red = STYLE.color("limit")
    lines = [(1.0, "--", 1.1, rf"$\pm\hat\mu\,f_n$ friction limit, $\hat\mu$ = {mu:.3g}")]
    if result.near is not None:
        lines.append((result.near, ":", 1.1, rf"alarm may rise: $|f_t|$ = {result.near:g} $\hat\mu\,f_n$"))
    if result.release is not None:
        lines.append(
            (result.release, "-.", 0.9, rf"latched alarm may release: $|f_t|$ < {result.release:g} $\hat\mu\,f_n$")
        )
    for level, ls, lw, label in lines:
        for k, sign in enumerate(_sides(np.asarray(result.ft, dtype=float))):
            ax.plot(
                result.t,
                sign * level * mu * fn,
                color=red,
                ls=ls,
                lw=lw,
                alpha=0.9 if level == 1.0 else 0.7,
                label=label if k == 0 else None,
            )


def _spans(
    ax: Axes,
    t: NDArray[np.float64],
    on: NDArray[np.bool_],
    lo: float,
    hi: float,
    color: str,
    label: str,
    hatch: str | None = None,
) -> None:
    """Shade the spans where ``on`` holds, between the axis fractions ``lo`` and ``hi`` of the panel's height."""
    if on.any():
        ax.fill_between(
            t,
            lo,
            hi,
            where=on,
            transform=ax.get_xaxis_transform(),
            color=color,
            alpha=0.3,
            lw=0,
            hatch=hatch,
            label=label,
            step="mid",
            zorder=0,
        )


def _draw_sliding(
    ax: Axes,
    t: NDArray[np.float64],
    sliding: NDArray[np.bool_],
    velocity: NDArray[np.float64],
    true_sliding: NDArray[Any] | None = None,
    v_rel: NDArray[Any] | None = None,
) -> None:
    """|slip velocity| on a log axis, the estimated sliding shaded (upper half) beside the true one (lower half)."""
    c = STYLE.color
    floor = 1e-4
    if v_rel is not None:
        vt = np.abs(np.asarray(v_rel, dtype=float))
        ax.plot(t, np.where(vt >= floor, vt, np.nan), color=c("v_rel"), lw=3.0, alpha=0.55, label="|v_rel| (truth)")
    v = np.abs(np.asarray(velocity, dtype=float))
    ax.plot(
        t,
        np.where(v >= floor, v, np.nan),
        color=c("sliding"),
        lw=1.1,
        ls="--",
        zorder=3,
        label="|slip velocity| (estimated)",
    )
    ax.set_yscale("log")
    top = max(
        float(np.nanmax(v, initial=0.0)),
        float(np.nanmax(np.abs(v_rel), initial=0.0)) if v_rel is not None else 0.0,
        1e-2,
    )
    ax.set_ylim(floor, 2.0 * top)
    if true_sliding is not None:
        _spans(ax, t, np.asarray(true_sliding).astype(bool), 0.0, 0.5, c("slip"), "sliding (truth): lower half")
        _spans(ax, t, sliding.astype(bool), 0.5, 1.0, c("sliding"), "sliding (estimated): upper half", "//")
    else:
        _spans(ax, t, sliding.astype(bool), 0.0, 1.0, c("sliding"), "sliding (estimated)", "//")
    ax.set_ylabel("slip velocity (m/s)")


def _draw_result(result: DetectionResult) -> Figure:
    c = STYLE.color
    edges = np.flatnonzero(np.diff(np.concatenate(([0], np.asarray(result.alarm, dtype=np.int8)))) == 1)
    alarms = f"{edges.size} alarm(s)" + (f", first at t = {result.t[edges[0]]:.3f} s" if edges.size else "")
    mu = "no friction estimate" if result.mu is None else rf"$\hat\mu$ = {result.mu:.3g}"
    title = f"slip detection, method {result.method}: {alarms}\nnoise {1e3 * result.noise:.2f} mN, {mu}"
    frequency = getattr(result, "dither_frequency", None)
    if result.method == "dither" and frequency is not None and np.isfinite(float(frequency)):
        title += (
            f", dither at {float(frequency):.4g} Hz, "
            f"{1e3 * float(getattr(result, 'dither_amplitude', 0.0) or 0.0):.3g} mN in fn"
        )
    elif result.method == "dither":
        title += ", no dither in fn: the grip's own variation"
    sliding = np.asarray(result.sliding, dtype=bool)
    # the dither's sliding is its alarm, shaded; its velocity panel only where the coupling's phase told a speed
    velocity = np.asarray(getattr(result, "slip_velocity", ()), dtype=np.float64)
    slides = len(sliding) == len(result.t) and len(sliding) > 0
    if result.method == "dither":
        slides = slides and len(velocity) == len(sliding) and bool(np.isfinite(velocity).any())
    fig, axes = new_figure(4 if slides else 3, title=title)
    ax_f, ax_r, ax_s = axes[:3]
    t = result.t
    if len(result.ft):
        ax_f.plot(t, result.ft, color=c("ft"), lw=1.0, label="ft measured")
        ax_f.plot(t, result.fn, color=c("fn"), lw=1.0, alpha=0.85, label="fn measured")
        _draw_limits(ax_f, result)
    ax_f.set_ylabel("force (N)")
    texts = ["forces and the friction limit", "residual", "detection statistic"]
    mu_hat = np.asarray(getattr(result, "mu_hat", ()), dtype=float)
    if result.method == "dither" and len(mu_hat) == len(t):
        _draw_dither(ax_r, result, mu_hat)
        periodic = frequency is not None and bool(np.isfinite(float(frequency)))
        texts[1] = (
            r"$\hat\mu$ from the dither's lock-in (the coupling of ft to fn while sliding)"
            if periodic
            else r"$\hat\mu$ from the coupling of ft to fn over sliding windows (no dither in fn)"
        )
    else:
        ax_r.plot(t, result.residual, color=c("residual"), lw=0.7, label="residual")
        ax_r.axhline(0.0, color=c("threshold"), lw=0.6)
        ax_r.set_ylabel("residual (N)")
    ax_s.plot(t, result.statistic, color=c("residual"), lw=0.8, label="statistic")
    ax_s.axhline(result.threshold, color=c("threshold"), ls="--", lw=1.0, label=f"threshold {result.threshold:g}")
    ax_s.set_ylabel("statistic (–)")
    axes[-1].set_xlabel("time t (s)")
    for i, (ax, text) in enumerate(zip((ax_f, ax_r, ax_s), texts, strict=True)):
        shade_alarms(ax, t, result.alarm, label="alarm" if i == 0 else None)
        label_panel(ax, i, text)
        legend_right(ax)
    if slides:
        _draw_sliding(axes[3], t, sliding, velocity)
        disp = float(np.asarray(result.slip_displacement, dtype=np.float64)[-1])
        told = f"slip displacement {1e3 * disp:.3g} mm" if np.isfinite(disp) else "slip displacement not known"
        label_panel(axes[3], 3, f"sliding and its velocity ({told})")
        legend_right(axes[3])
    if len(t):
        axes[-1].set_xlim(float(t[0]), float(t[-1]))
    return fig


def _draw_dither(ax: Axes, result: Any, mu_hat: NDArray[np.float64]) -> None:
    """mu_hat with its +-sigma band, and the spans where the grip's variation could not tell (method dither)."""
    c, t = STYLE.color, result.t
    std = np.asarray(result.mu_std, dtype=float)
    ax.plot(t, mu_hat, color=c("residual"), lw=1.0, label=r"$\hat\mu$ = b while sliding")
    ok = np.isfinite(mu_hat) & np.isfinite(std)
    ax.fill_between(
        t, mu_hat - std, mu_hat + std, where=ok, color=c("residual"), alpha=0.3, lw=0, label=r"$\pm\sigma_b$"
    )
    untold = ~np.asarray(result.tellable, dtype=bool)
    speed_only = np.asarray(result.sliding, dtype=bool) & ~np.isfinite(mu_hat) & ~untold
    if speed_only.any():  # a slow slide: the coupling's phase gives its speed, not the friction
        ax.fill_between(
            t,
            0.0,
            1.0,
            where=speed_only,
            transform=ax.get_xaxis_transform(),
            color=c("residual"),
            alpha=0.12,
            lw=0,
            label=r"sliding, $\hat\mu$ unknown (too slow)",
        )
    if untold.any():
        ax.fill_between(
            t,
            0.0,
            1.0,
            where=untold,
            transform=ax.get_xaxis_transform(),
            color="0.8",
            alpha=0.5,
            lw=0,
            label="not tellable",
        )
    finite = mu_hat[np.isfinite(mu_hat)]
    ax.set_ylim(0.0, max(1.2 * float(finite.max()), 0.2) if finite.size else 1.0)
    ax.set_ylabel("friction coefficient (–)")


def plot_detection_result(result: DetectionResult, path: str | Path | None = None) -> Figure:
    """Draw a :class:`~slipguard.estimation.detector.DetectionResult`; save it when ``path`` is given.

    Three panels share the time axis (s): (a) the measured ft and fn, N,
    and given a friction estimate the limits ±mu_hat·fn with, for ``kf``,
    the utilisations at which the alarm may rise (``near``) and a latched
    alarm may release (``release``): the hysteresis that holds it; (b) the
    residual, N (method ``dither``: mu_hat with its standard deviation, and
    the spans where the grip's variation could not tell); (c) the statistic
    with its threshold; (d) when the result holds them, the estimated slip
    velocity's magnitude (m/s, log axis) with the estimated sliding shaded
    (for ``dither`` only where the coupling told a speed; there panel (b)
    also shades the sliding whose friction could not be read, a slide too
    slow for the dither).  Alarm spans are shaded (hatched red) in the
    first three panels.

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
    return drawn(lambda: _draw_result(result), path)


# --------------------------------------------------------------------------- a detector's output on a run


def _draw_alarms(ax: Axes, t: NDArray[np.float64], alarm: NDArray[Any]) -> None:
    """Alarm spans shaded across a panel (:func:`shade_alarms`)."""
    shade_alarms(ax, t, alarm)


def _draw_detection_forces(
    ax: Axes, run: Run, mu: float | None, near: float | None = None, release: float | None = None
) -> None:
    """Forces of a detection figure: measured and true ft, fn, the friction limit mu*fn and the hysteresis, N."""
    t, d, c = run.data["t"], run.data, STYLE.color
    draw_measured(ax, t, d["ft"], d["ft_true"])
    ax.plot(t, d["fn"], color=c("fn"), lw=1.0, alpha=0.7, label="fn measured")
    if mu is not None:
        fn = np.maximum(np.asarray(d["fn_true"], dtype=float), 0.0)
        ax.plot(t, mu * fn, color=c("limit"), lw=1.0, ls="--", label=rf"$\pm\mu\,f_n$, $\mu$ = {mu:.3g}")
        ax.plot(t, -mu * fn, color=c("limit"), lw=1.0, ls="--")
        for level, ls, text in (
            (near, ":", "alarm may rise: $|f_t|$ = {:g} $\\mu\\,f_n$"),
            (release, "-.", "latched alarm may release: $|f_t|$ < {:g} $\\mu\\,f_n$"),
        ):
            if level is not None:
                ax.plot(t, level * mu * fn, color=c("limit"), lw=0.9, ls=ls, alpha=0.7, label=text.format(level))
                ax.plot(t, -level * mu * fn, color=c("limit"), lw=0.9, ls=ls, alpha=0.7)
    ax.set_ylabel("force (N)")


def _draw_signal(
    ax: Axes,
    t: NDArray[np.float64],
    values: NDArray[Any],
    alarm: NDArray[Any],
    *,
    label: str,
    ylabel: str,
    threshold: float | None,
) -> None:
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


def _draw_detection(
    run: Run,
    residual: NDArray[Any],
    alarm: NDArray[Any],
    statistic: NDArray[Any] | None,
    mu: float | None,
    threshold: float | None,
    unit: str,
    title: str | None,
    near: float | None = None,
    release: float | None = None,
    sliding: NDArray[Any] | None = None,
    slip_velocity: NDArray[Any] | None = None,
) -> Figure:
    t = run.data["t"]
    _check_lengths(
        len(t), residual=residual, alarm=alarm, statistic=statistic, sliding=sliding, slip_velocity=slip_velocity
    )
    if (sliding is None) != (slip_velocity is None):
        msg = "give sliding and slip_velocity together"
        raise ValueError(msg)
    n = (2 if statistic is None else 3) + (0 if sliding is None else 1)
    fig, axes = new_figure(n, title=title or f"{run.scenario.label}: slip detection")
    _draw_detection_forces(axes[0], run, mu, near, release)
    texts = ["forces", "residual and alarms"]
    _draw_signal(
        axes[1],
        t,
        residual,
        alarm,
        label="residual",
        ylabel=f"residual ({unit})",
        threshold=threshold if statistic is None else None,
    )
    if statistic is not None:
        _draw_signal(axes[2], t, statistic, alarm, label="statistic", ylabel="statistic (–)", threshold=threshold)
        texts.append("detection statistic and alarms")
    if sliding is not None and slip_velocity is not None:
        _draw_sliding(
            axes[-1], t, np.asarray(sliding).astype(bool), slip_velocity, run.data["sliding"], run.data["v_rel"]
        )
        texts.append("sliding, estimated beside the truth, and its velocity")
    events = run.events()
    shade_alarms(axes[0], t, alarm)  # where the eye goes first, as in the residual and statistic panels
    for i, (ax, text) in enumerate(zip(axes, texts, strict=True)):
        if sliding is None or i < len(axes) - 1:
            shade_events(ax, events, label="slip event (truth)" if i == 0 else None)
        label_panel(ax, i, text)
        legend_right(ax)
    axes[-1].set_xlabel("time t (s)")
    axes[-1].set_xlim(float(t[0]), float(t[-1]))
    return fig


def plot_detection(
    run: Run,
    residual: ArrayLike,
    alarm: ArrayLike,
    *,
    statistic: ArrayLike | None = None,
    threshold: float | None = None,
    mu: float | None = None,
    unit: str = "N",
    title: str | None = None,
    path: str | Path | None = None,
    near: float | None = None,
    release: float | None = None,
    sliding: ArrayLike | None = None,
    slip_velocity: ArrayLike | None = None,
) -> Figure:
    """Draw a detector's output on a run, the ground-truth slip events shaded.

    Panels sharing the time axis (s): (a) the measured and true tangential
    force, the normal force and, given ``mu``, the limits ±mu·fn_true (N);
    (b) the residual with the alarm spans hatched red; (c), given a
    ``statistic``, the detection statistic with its threshold and the alarms;
    (d), given ``sliding`` and ``slip_velocity``, the magnitude of the
    estimated slip velocity beside the true ``|v_rel|`` (m/s, log axis),
    the estimated sliding shaded in the panel's upper half beside the true
    sliding (the run's ``sliding``) in its lower half.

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
    sliding : array_like, optional
        The estimated sliding state, one 0/1 value per sample
        (``DetectionResult.sliding``).
    slip_velocity : array_like, optional
        The estimated relative sliding velocity, m/s, one per sample
        (``DetectionResult.slip_velocity``); with ``sliding``.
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
        If an array does not have one value per sample of the run, or only
        one of ``sliding`` and ``slip_velocity`` is given.
    """
    res = np.asarray(residual, dtype=float)
    on = np.asarray(alarm, dtype=float)
    stat = None if statistic is None else np.asarray(statistic, dtype=float)
    slide = None if sliding is None else np.asarray(sliding, dtype=float)
    vel = None if slip_velocity is None else np.asarray(slip_velocity, dtype=float)
    return drawn(
        lambda: _draw_detection(run, res, on, stat, mu, threshold, unit, title, near, release, slide, vel), path
    )
