"""Figures of slipguard.plotting: every built-in scenario, closed-loop columns, dropouts, files."""

from __future__ import annotations

import re
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt
import numpy as np
import pytest
from matplotlib.figure import Figure
from matplotlib.patches import Polygon, Rectangle

import slipguard
from slipguard import plot as plotting
from slipguard.plot import new_figure, plot_detection, plot_run, save, shade_events
from slipguard.sim import Run, SlipEvent

NAMES = slipguard.builtin_names()
PNG_MAGIC = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def runs() -> dict[str, Run]:
    """Every built-in scenario, simulated once."""
    return dict(zip(NAMES, slipguard.simulate_many(NAMES), strict=True))


@pytest.fixture(autouse=True)
def _no_figures_left():
    """Every test closes the figures it opens."""
    plt.close("all")
    yield
    plt.close("all")


def _panels(fig: Figure) -> tuple[list, object]:
    """The three stacked panels (by their "(a)".."(c)" titles) and the twin axis."""
    titled = [ax for ax in fig.axes if ax.get_title(loc="left")]
    twins = [ax for ax in fig.axes if ax not in titled]
    return titled, twins[0] if twins else None


def _band_count(ax) -> int:
    """Number of shaded slip-event bands (axvspan patches other than alarm spans) on an axis."""
    return sum(isinstance(p, (Rectangle, Polygon)) and p.get_gid() != "alarm" for p in ax.patches)


def _alarm_spans(ax) -> list:
    """The alarm spans (gid "alarm") shaded on an axis."""
    return [p for p in ax.patches if p.get_gid() == "alarm"]


def _legend_labels(ax) -> list[str]:
    return [t.get_text() for t in ax.get_legend().get_texts()]


def _closed_loop(run: Run) -> Run:
    """The run with the columns a closed-loop run adds (made up, for drawing)."""
    n = len(run)
    alarm = np.zeros(n)
    alarm[n // 2 : n // 2 + 50] = 1.0
    extra = {"fn_cmd": run.data["fn_true"] + 0.2, "residual": np.zeros(n), "alarm": alarm, "mu_hat": np.full(n, 0.6)}
    return Run(run.scenario, {**run.data, **extra})


@pytest.mark.parametrize("name", NAMES)
def test_plot_run_draws_every_builtin_scenario(runs: dict[str, Run], name: str) -> None:
    run = runs[name]
    fig = plot_run(run)
    panels, twin = _panels(fig)
    assert [ax.get_title(loc="left")[:3] for ax in panels] == ["(a)", "(b)", "(c)"]
    forces, util, vel = panels
    assert forces.get_ylabel() == "force (N)"
    assert "rho" in util.get_ylabel() or r"\rho" in util.get_ylabel()
    assert vel.get_ylabel() == "velocity (m/s)"
    assert vel.get_yscale() == "log"
    assert vel.get_xlabel() == "time t (s)"
    assert twin is not None and twin.get_ylabel() == "slip (mm)"
    # shared time axis over the whole run
    assert forces.get_shared_x_axes().joined(forces, vel)
    assert vel.get_xlim() == pytest.approx((0.0, run.scenario.duration), abs=1.5 / run.scenario.sensor.rate)
    # title: label and name
    title = fig.get_suptitle()
    assert run.scenario.label in title and run.scenario.name in title
    # every slip event shaded in every panel
    events = run.events()
    for ax in panels:
        assert _band_count(ax) == len(events)
    labels = _legend_labels(forces)
    for expected in ("ft measured", "fn measured", "ft true", "load on object"):
        assert expected in labels
    assert any("kinetic limit" in lab for lab in labels)
    assert ("slip event (truth)" in labels) == bool(events)
    assert any("threshold" in lab for lab in _legend_labels(util))
    assert any("gross slip" in lab for lab in _legend_labels(vel))
    # the truth threshold drawn at the scenario's value
    thresholds = [ln for ln in util.get_lines() if "threshold" in ln.get_label()]
    assert thresholds[0].get_ydata()[0] == pytest.approx(run.scenario.truth.utilisation)


def test_friction_limits_follow_mu_scale(runs: dict[str, Run]) -> None:
    run = runs["wet-surface"]
    fig = plot_run(run)
    forces = _panels(fig)[0][0]
    (limit,) = [ln for ln in forces.get_lines() if "kinetic limit" in ln.get_label()]
    sc = run.scenario
    expected = sc.contact.mu_d * run.fn_true * sc.mu_scale(run.t)
    np.testing.assert_allclose(limit.get_ydata(), expected)
    assert limit.get_ydata()[-1] < 0.5 * limit.get_ydata()[0]  # the surface got slippery
    assert limit.get_linestyle() == "--"


def test_closed_loop_run_draws_the_grip_command(runs: dict[str, Run]) -> None:
    fig = plot_run(_closed_loop(runs["payload-bump"]))
    panels = _panels(fig)[0]
    assert "fn command" in _legend_labels(panels[0])
    assert "alarm (detector)" in _legend_labels(panels[0])
    # the one alarm of 50 samples is one span in every panel, over the alarmed samples
    t = runs["payload-bump"].t
    n = len(t)
    for ax in panels:
        (span,) = _alarm_spans(ax)
        x0, x1 = span.get_x(), span.get_x() + span.get_width()
        assert x0 <= t[n // 2] and x1 >= t[n // 2 + 49]
        assert span.get_hatch()  # hatched: distinct from the plain slip-event bands


def test_a_one_sample_alarm_stays_visible(runs: dict[str, Run]) -> None:
    run = runs["payload-bump"]
    alarm = np.zeros(len(run))
    alarm[[100, 2000, 2001]] = 1.0
    _, (ax,) = new_figure(1)
    spans = plotting.shade_alarms(ax, run.t, alarm)
    assert len(spans) == 2
    least = plotting.ALARM_MIN_WIDTH * (run.t[-1] - run.t[0])
    assert all(s.get_width() >= least * (1 - 1e-9) for s in spans)
    assert plotting.shade_alarms(ax, run.t, np.zeros(len(run))) == []
    # spans closer than the minimum width are one span, from the first alarm to the last
    alarm = np.zeros(len(run))
    alarm[[1000, 1003, 1006]] = 1.0
    alarm[2000:2100] = 1.0
    (near, far) = plotting.shade_alarms(ax, run.t, alarm)
    assert near.get_x() <= run.t[1000] and near.get_x() + near.get_width() >= run.t[1006]
    assert far.get_x() <= run.t[2000] and far.get_x() + far.get_width() >= run.t[2099]


def _texts(fig: Figure) -> list[str]:
    return [t.get_text() for ax in fig.axes for t in ax.texts]


def test_a_lost_object_is_marked(runs: dict[str, Run]) -> None:
    lost = runs["ramp-to-slip"]
    assert 1e3 * lost.data["gross_slip"][-1] > 5.0
    texts = _texts(plot_run(lost))
    assert any(t.startswith("OBJECT LOST") and " m " in t for t in texts)
    held = runs["hold-shake-slip"]  # slips, but less than 1 mm
    assert 0.0 < 1e3 * abs(held.data["gross_slip"][-1]) <= 5.0
    assert not any("LOST" in t for t in _texts(plot_run(held)))
    fixed = runs["canon-stick-slip"]  # a pad sliding over a fixed surface: slid metres, lost nothing
    assert fixed.scenario.contact.fixed_object and 1e3 * abs(fixed.data["gross_slip"][-1]) > 5.0
    assert not any("LOST" in t for t in _texts(plot_run(fixed)))


def test_the_title_follows_a_change_of_friction(runs: dict[str, Run]) -> None:
    run = runs["wet-surface"]
    end = run.scenario.mu_scale(run.t)[-1]
    title = plot_run(run).get_suptitle()
    assert "friction changes" in title
    assert f"$\\mu_d$ = {run.scenario.contact.mu_d * end:.3g} at the end" in title
    assert "friction changes" not in plot_run(runs["ramp-to-slip"]).get_suptitle()


def test_measured_ft_is_a_halo_under_a_distinct_true_line(runs: dict[str, Run]) -> None:
    forces = _panels(plot_run(runs["ramp-to-slip"]))[0][0]
    lines = {ln.get_label(): (i, ln) for i, ln in enumerate(forces.get_lines())}
    (i_meas, meas), (i_true, true) = lines["ft measured"], lines["ft true"]
    assert i_meas < i_true  # the true line is drawn on top
    assert meas.get_linewidth() > 2 * true.get_linewidth()
    assert meas.get_color() != true.get_color() and meas.get_alpha() < 1.0


class _ProportionalGrip:
    """A toy grip law with the attributes a closed-loop run records."""

    def __init__(self) -> None:
        self.residual, self.alarm, self.mu_hat = 0.0, False, 0.6

    def update(self, ft: float, fn: float, base: float = 0.0) -> float:
        if np.isnan(ft):
            return 2.0
        self.residual = ft - 0.8
        self.alarm = abs(ft) > 1.1
        return max(2.0, 1.3 * abs(ft) / self.mu_hat)


def test_simulated_closed_loop_run_is_drawn(tmp_path: Path) -> None:
    run = slipguard.simulate("lift-and-shake", controller=_ProportionalGrip())
    assert {"fn_cmd", "alarm"} <= set(run.columns)
    path = tmp_path / "closed.png"
    fig = plot_run(run, path)
    assert path.read_bytes()[:8] == PNG_MAGIC
    forces, util, _ = _panels(fig)[0]
    assert "fn command" in _legend_labels(forces)
    alarmed = bool((np.nan_to_num(run.data["alarm"]) > 0).any())
    assert ("alarm (detector)" in _legend_labels(forces)) == alarmed
    assert bool(_alarm_spans(util)) == alarmed


def test_open_loop_run_has_no_grip_command(runs: dict[str, Run]) -> None:
    forces = _panels(plot_run(runs["payload-bump"]))[0][0]
    assert "fn command" not in _legend_labels(forces)


def test_run_with_dropouts_is_drawn(tmp_path: Path) -> None:
    sc = slipguard.load_scenario("ramp-to-slip")
    run = slipguard.simulate(sc.replace(sensor=replace(sc.sensor, dropout=0.3)))
    assert np.isnan(run.ft).any()
    path = tmp_path / "dropout.png"
    plot_run(run, path)
    assert path.read_bytes()[:8] == PNG_MAGIC


def test_path_writes_the_file_and_closes_the_figure(runs: dict[str, Run], tmp_path: Path) -> None:
    path = tmp_path / "run.png"
    fig = runs["ramp-to-slip"].plot(path)
    assert path.read_bytes()[:8] == PNG_MAGIC
    assert fig.number not in plt.get_fignums()
    assert isinstance(fig, Figure)


def test_without_path_the_figure_stays_open(runs: dict[str, Run], tmp_path: Path) -> None:
    fig = plot_run(runs["ramp-to-slip"])
    assert fig.number in plt.get_fignums()
    assert list(tmp_path.iterdir()) == []


def test_no_file_when_drawing_fails(runs: dict[str, Run], tmp_path: Path) -> None:
    run = runs["ramp-to-slip"]
    broken = Run(run.scenario, {k: v for k, v in run.data.items() if k != "rho"})
    path = tmp_path / "broken.png"
    with pytest.raises(KeyError):
        plot_run(broken, path)
    assert not path.exists()
    assert plt.get_fignums() == []


def test_no_file_when_rendering_fails(runs: dict[str, Run], tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    def fail(self, fname, **kwargs):
        fname.write(b"partial")
        raise RuntimeError("renderer failed")

    monkeypatch.setattr(Figure, "savefig", fail)
    path = tmp_path / "half.png"
    with pytest.raises(RuntimeError, match="renderer failed"):
        plot_run(runs["ramp-to-slip"], path)
    assert not path.exists()
    assert plt.get_fignums() == []


def test_new_figure_stacks_panels_in_the_style() -> None:
    fig, axes = new_figure(2, title="two panels")
    assert len(axes) == 2 and axes[0].get_shared_x_axes().joined(axes[0], axes[1])
    assert fig.get_figwidth() == pytest.approx(plotting.STYLE.width)
    assert fig.get_suptitle() == "two panels"
    _, (one,) = new_figure(1)
    assert one is not None
    with pytest.raises(ValueError, match="nrows"):
        new_figure(0)


def test_shade_events_labels_only_the_first_band() -> None:
    _, (ax,) = new_figure(1)
    bands = shade_events(ax, [SlipEvent(0.1, 0.2), SlipEvent(0.5, 0.7)])
    assert len(bands) == 2
    assert [b.get_label() for b in bands][0] == "slip event (truth)"
    assert not bands[1].get_label() or bands[1].get_label().startswith("_")
    assert shade_events(ax, []) == []


@pytest.mark.parametrize("suffix", [".png", ".svg", ".pdf"])
def test_save_writes_the_format_of_the_suffix(tmp_path: Path, suffix: str) -> None:
    fig, (ax,) = new_figure(1)
    ax.plot([0, 1], [0, 1])
    path = save(fig, tmp_path / f"line{suffix}")
    magic = {".png": PNG_MAGIC, ".svg": b"<?xml", ".pdf": b"%PDF"}[suffix]
    assert path.read_bytes().startswith(magic)
    assert fig.number not in plt.get_fignums()


def test_import_slipguard_does_not_import_matplotlib() -> None:
    code = "import sys, slipguard, slipguard.plot, slipguard.demo; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "False"


@pytest.mark.parametrize("name", [n for n in NAMES if n.startswith(("ramp", "hold-shake-slip", "canon-stick"))])
def test_plot_detection_draws_forces_residual_and_alarms(runs: dict[str, Run], name: str, tmp_path: Path) -> None:
    run = runs[name]
    residual = np.abs(np.gradient(run.ft_true))
    alarm = run.sliding > 0
    path = tmp_path / "det.png"
    fig = plot_detection(run, residual, alarm, mu=0.98 * run.scenario.contact.mu_d, threshold=0.01, path=path)
    assert path.read_bytes()[:8] == PNG_MAGIC
    (forces, res), _ = _panels(fig)
    assert [forces.get_title(loc="left")[:3], res.get_title(loc="left")[:3]] == ["(a)", "(b)"]
    assert res.get_xlabel() == "time t (s)" and res.get_ylabel() == "residual (N)"
    assert {"ft measured", "ft true", "fn measured"} <= set(_legend_labels(forces))
    assert {"residual", "threshold 0.01", "alarm"} <= set(_legend_labels(res))
    assert _alarm_spans(forces)  # the alarms shaded over the forces too
    # every alarmed sample under a span (spans closer than the minimum width merge), no more spans than alarms
    spans = _alarm_spans(res)
    assert 1 <= len(spans) <= int(np.count_nonzero(np.diff(np.concatenate(([0], alarm.astype(int)))) == 1))
    covered = np.zeros(len(run), dtype=bool)
    for span in spans:
        covered |= (run.t >= span.get_x()) & (run.t <= span.get_x() + span.get_width())
    assert covered[alarm].all()
    assert not any("may rise" in lab for lab in _legend_labels(forces))  # no hysteresis given, none drawn
    assert _band_count(forces) == _band_count(res) == len(run.events())


def test_plot_detection_draws_the_hysteresis_when_given(runs: dict[str, Run]) -> None:
    run = runs["ramp-to-slip"]
    n, mu = len(run), 0.58
    fig = plot_detection(run, np.zeros(n), np.zeros(n), mu=mu, near=0.95, release=0.9)
    forces = _panels(fig)[0][0]
    fn = np.maximum(run.fn_true, 0.0)
    (rise,) = [ln for ln in forces.get_lines() if "may rise" in ln.get_label()]
    np.testing.assert_allclose(rise.get_ydata(), 0.95 * mu * fn)
    (release,) = [ln for ln in forces.get_lines() if "may release" in ln.get_label()]
    np.testing.assert_allclose(release.get_ydata(), 0.9 * mu * fn)


def test_plot_detection_with_a_statistic_has_a_third_panel(runs: dict[str, Run]) -> None:
    run = runs["hold-shake-slip"]
    n = len(run)
    fig = plot_detection(run, np.zeros(n), np.zeros(n), statistic=np.linspace(0, 2, n), threshold=1.0)
    panels, _ = _panels(fig)
    assert [ax.get_title(loc="left")[:3] for ax in panels] == ["(a)", "(b)", "(c)"]
    assert "threshold 1" in _legend_labels(panels[2])
    assert not any("threshold" in lab for lab in _legend_labels(panels[1]))
    assert panels[2].get_xlabel() == "time t (s)"


def test_plot_detection_refuses_misaligned_arrays(runs: dict[str, Run], tmp_path: Path) -> None:
    run = runs["ramp-to-slip"]
    path = tmp_path / "det.png"
    with pytest.raises(ValueError, match="one value per sample"):
        plot_detection(run, np.zeros(3), np.zeros(len(run)), path=path)
    with pytest.raises(ValueError, match="statistic"):
        plot_detection(run, np.zeros(len(run)), np.zeros(len(run)), statistic=np.zeros(2), path=path)
    assert not path.exists()
    assert plt.get_fignums() == []


def test_detection_result_figure_draws_the_limit_and_the_hysteresis(runs: dict[str, Run], tmp_path: Path) -> None:
    from slipguard.estimation.detector import DetectorSettings, detect

    run = runs["ramp-to-slip"]
    mu = 0.98 * run.scenario.contact.mu_d
    result = detect(run, run.scenario.contact, mu=mu, method="kf")
    assert result.alarm.any()
    fig = result.plot()
    forces = fig.axes[0]
    lines = {ln.get_label(): ln for ln in forces.get_lines()}
    settings = DetectorSettings()
    fn = np.maximum(run.fn, 0.0)
    (limit,) = [ln for lab, ln in lines.items() if "friction limit" in lab]
    np.testing.assert_allclose(limit.get_ydata(), mu * fn)  # ft stays positive here: the + side
    (rise,) = [ln for lab, ln in lines.items() if "may rise" in lab]
    np.testing.assert_allclose(rise.get_ydata(), settings.near * mu * fn)
    (release,) = [ln for lab, ln in lines.items() if "may release" in lab]
    np.testing.assert_allclose(release.get_ydata(), settings.release * mu * fn)
    for ax in fig.axes[:3]:
        assert len(_alarm_spans(ax)) >= 1
    assert "alarm" in _legend_labels(forces)
    plt.close(fig)
    # without mu: no limit drawn, and the title says so
    fig = detect(run, run.scenario.contact, method="kf").plot(tmp_path / "nomu.png")
    assert not any("limit" in ln.get_label() for ln in fig.axes[0].get_lines())
    assert "no friction estimate" in fig.get_suptitle()
    assert (tmp_path / "nomu.png").read_bytes()[:8] == PNG_MAGIC


def test_exploration_figure_prints_enough_digits_and_separates_the_fits(runs: dict[str, Run]) -> None:
    from slipguard.estimation.exploration import explore
    from slipguard.plot.exploration import _pm

    assert _pm(0.60105, 0.00047) == "0.60105 ± 0.00047"
    assert _pm(0.6, 0.012) == "0.600 ± 0.012"
    assert _pm(0.6, float("nan")) == "0.600"
    est = explore([runs[n] for n in ("explore-fn1.5", "explore-fn3", "explore-fn4.5")])
    assert 0 < est.mu_std < 5e-4  # small: the case that printed "± 0.000"
    fig = est.plot()
    forces, fits, ratios = _panels(fig)[0]
    labels = " ".join(_legend_labels(fits))
    assert not re.search(r"± 0\.000(?!\d)", labels) and _pm(est.mu, est.mu_std) in labels
    # the per-run ratios are drawn where 0.1 % differences show
    (peaks, plateaus) = [ln for ln in ratios.get_lines() if ln.get_marker() in ("o", "s")]
    np.testing.assert_allclose(peaks.get_ydata(), [p.ratio for p in est.points])
    np.testing.assert_allclose(plateaus.get_ydata(), [p.ratio_d for p in est.points])
    lo, hi = ratios.get_ylim()
    assert hi - lo < 0.05  # zoomed on the coefficients, not on the forces
    # every announcement sits on its run's curve, before the largest ratio
    announced = [ln for ln in forces.get_lines() if ln.get_marker() == "v"]
    assert len(announced) == len(est.points)
    for ln, p in zip(announced, est.points, strict=True):
        assert ln.get_xdata()[0] == pytest.approx(p.t_alarm) and p.t_alarm < p.t
    # each "0.600 = plateau" label clears every run's grip line and sliding plateau (both flat, known
    # levels): its box, in force units, holds none of them
    fig.draw_without_rendering()
    renderer = fig.canvas.get_renderer()
    texts = [a for a in forces.texts if a.get_text().endswith("= plateau")]
    assert len(texts) == sum(not p.peak_resolved for p in est.points) > 0
    levels = [p.fn for p in est.points] + [p.ft_d for p in est.points]
    for text in texts:
        box = text.get_window_extent(renderer).transformed(forces.transData.inverted())
        assert not any(box.y0 <= level <= box.y1 for level in levels), (text.get_text(), box, levels)


def test_dither_figure_shows_a_slow_slides_speed_and_no_nan_text() -> None:
    import slipguard as sg
    from slipguard.evaluation.dither_scores import dithered

    # a slow slide (explore-fn3, 4 mm/s): the dither tells its speed but not its friction
    d = dithered(sg.load_scenario("explore-fn3"), 0.06, None)
    res = sg.detect(sg.simulate(d), d.contact, method="dither")
    fig = res.plot()
    assert len([ax for ax in fig.axes if ax.get_title(loc="left")]) == 4
    labels = [h.get_label() for ax in fig.axes for h in ax.get_legend_handles_labels()[0]]
    assert any("unknown (too slow)" in lab for lab in labels)
    # a fast slide's speed is not told throughout: its displacement is said unknown, never printed as nan
    d = dithered(sg.load_scenario("ramp-to-slip"), 0.06, None)
    res = sg.detect(sg.simulate(d), d.contact, method="dither")
    titles = [ax.get_title(loc="left") for ax in res.plot().axes]
    assert not any("nan" in text for text in titles)
    plt.close("all")


def test_a_grasp_without_a_dither_is_not_drawn_as_a_lock_in() -> None:
    import slipguard as sg
    from slipguard.scenario.signals import Component, Signal

    # a held object whose grip is let go at 1 N/s (no periodic component): the aperiodic coupling fit
    grip = Signal(
        (
            Component("constant", {"value": 2.5}),
            Component("ramp", {"rate": -1.0, "start": 1.0, "stop": 2.9}),
        ),
        0.0,
    )
    sc = sg.load_scenario("ramp-to-slip").replace(duration=3.3, grip=grip)
    res = sg.detect(sg.simulate(sc), sc.contact, method="dither")
    fig = res.plot()
    titles = [ax.get_title(loc="left") for ax in fig.axes]
    assert any("no dither in fn" in text for text in titles)
    assert not any("lock-in" in text for text in titles)
    assert "no dither in fn" in fig.get_suptitle()
    plt.close("all")
