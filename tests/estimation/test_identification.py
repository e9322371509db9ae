"""Tests of slipguard.estimation.identification: fitting the contact to a log.

The logs are simulated here (1 kHz, 0.004 N noise, the default contact):
the exploration ``explore-fn3`` (finger slid at 3 mm/s over a fixed surface,
base known) and the load ramp ``ramp-to-slip`` (load known), both 2 s.  The
starting points are 20-30 % off (seeded).  What each log excites was measured
with these fits (docs/identification.md): the exploration determines sigma0,
mu_s, mu_d and nu0 (errors under 1 %) but not sigma1; the load ramp
determines mu_d (and sigma2, the object sliding away fast) and nothing of the
break-away's transient.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path

import numpy as np
import pytest

from slipguard import FitResult, fit
from slipguard.bench.identification import perturbed
from slipguard.errors import EstimationError
from slipguard.estimation.identification import (
    DEFAULT_FREE,
    MISFIT_REFUSE,
    FitRefusedError,
    _covariance,
    scenario_toml,
)
from slipguard.io.logs import Log
from slipguard.scenario import builtin_names, load_scenario, parse_scenario
from slipguard.scenario.schema import Contact, Truth
from slipguard.sim import simulate


def _log(name: str, duration: float = 2.0, *, base: bool = True, load: bool = True) -> tuple[Log, Contact]:
    scenario = load_scenario(name).replace(duration=duration)
    r = simulate(scenario)
    keep_base = base and bool(scenario.base.components)
    keep_load = load and bool(scenario.load.components)
    log = Log.from_arrays(
        r.t, r.ft, r.fn, r.base if keep_base else None, load=r.load if keep_load else None, source=name
    )
    return log, scenario.contact


@pytest.fixture(scope="module")
def explore() -> tuple[Log, Contact]:
    return _log("explore-fn3")


@pytest.fixture(scope="module")
def ramp() -> tuple[Log, Contact]:
    return _log("ramp-to-slip")


@pytest.fixture(scope="module")
def explore_fit(explore: tuple[Log, Contact]) -> FitResult:
    log, truth = explore
    return fit(log, perturbed(truth, DEFAULT_FREE, seed=1), free=DEFAULT_FREE)


def _error(result: FitResult, truth: Contact, name: str) -> float:
    return abs(result.estimates[name] / getattr(truth, name) - 1.0)


#: relative standard errors of the exploration fit, three times what was measured (before: 5 % for each)
EXPLORE_PRECISION = {"sigma0": 0.011, "mu_s": 0.04, "mu_d": 2e-4, "nu0": 0.03}


def test_exploration_recovers_what_it_excites(explore: tuple[Log, Contact], explore_fit: FitResult) -> None:
    """Each determined parameter within three of its standard errors of the truth, and that precise.

    Measured: errors 0.34 % (sigma0), 0.93 % (mu_s), 0.009 % (mu_d), 0.82 % (nu0), that is 0.94, 0.75, 1.5
    and 0.81 standard errors; relative standard errors 0.36 %, 1.2 %, 0.006 %, 1.0 %.
    """
    _, truth = explore
    for name, precision in EXPLORE_PRECISION.items():
        assert explore_fit.well_determined[name], explore_fit.reasons[name]
        assert _error(explore_fit, truth, name) * getattr(truth, name) < 3.0 * explore_fit.std_errors[name], name
        assert explore_fit.std_errors[name] < precision * explore_fit.estimates[name], name
    assert not explore_fit.well_determined["sigma1"]
    assert "relative standard error" in explore_fit.reasons["sigma1"]


def test_exploration_residual_is_the_noise(explore_fit: FitResult) -> None:
    # the RMS of 2001 samples of N(0, 0.004^2) has a relative spread of 1 / sqrt(2 N) = 1.6 %: 3 of it, 5 %
    # (measured -1.3 %)
    assert explore_fit.rms == pytest.approx(0.004, rel=0.05)
    assert explore_fit.n_samples == 2001 and explore_fit.simulated.shape == explore_fit.t.shape
    assert not explore_fit.warnings
    assert explore_fit.contact.mu_d <= explore_fit.contact.mu_s
    assert explore_fit.contact.M == "fixed" and explore_fit.contact.k == 2000.0  # fixed ones kept


def test_summary_names_every_parameter_and_verdict(explore_fit: FitResult) -> None:
    text = explore_fit.summary()
    for name in DEFAULT_FREE:
        assert name in text
    assert "POORLY DETERMINED" in text and "residual RMS" in text


@pytest.mark.slow
@pytest.mark.parametrize("seed", [0, 1])
def test_load_ramp_determines_only_mu_d(ramp: tuple[Log, Contact], seed: int) -> None:
    """Seed 1: a single start at the noise called mu_s determined, 26 % off; the extra starts flag it."""
    log, truth = ramp
    result = fit(log, perturbed(truth, DEFAULT_FREE, seed=seed), free=DEFAULT_FREE, keep="all")
    assert result.well_determined["mu_d"] and _error(result, truth, "mu_d") < 0.05
    for name in ("sigma0", "sigma1", "mu_s", "nu0"):
        assert not result.well_determined[name], (name, result.estimates[name], result.reasons[name])
    if seed == 0:  # the four set the break-away together: mu_d alone, with them back at this start, misfits
        with pytest.raises(FitRefusedError, match="the log needs what it cannot pin down"):
            fit(log, perturbed(truth, DEFAULT_FREE, seed=0), free=DEFAULT_FREE)


def test_load_ramp_sliding_parameters(ramp: tuple[Log, Contact]) -> None:
    log, truth = ramp
    result = fit(log, perturbed(truth, ("mu_d", "sigma2"), seed=2), free=("mu_d", "sigma2"), starts=1)
    # measured: errors 0.0097 % (mu_d) and 0.13 % (sigma2), 0.46 and 0.65 standard errors; relative standard
    # errors 0.021 % and 0.20 % (before: 5 % each)
    for name, precision in (("mu_d", 6e-4), ("sigma2", 6e-3)):
        assert result.well_determined[name], result.reasons[name]
        assert _error(result, truth, name) * getattr(truth, name) < 3.0 * result.std_errors[name], name
        assert result.std_errors[name] < precision * result.estimates[name], name


def test_load_ramp_needs_the_load(ramp: tuple[Log, Contact]) -> None:
    log, truth = ramp
    bare = Log.from_arrays(log.t, log.ft, log.fn, source="bare.csv")
    with pytest.raises(EstimationError, match="neither a base nor a load"):
        fit(bare, truth, free=("mu_d",))


def test_lost_samples_are_skipped(explore: tuple[Log, Contact]) -> None:
    log, truth = explore
    rng = np.random.default_rng(3)
    ft, fn = np.array(log.ft), np.array(log.fn)
    lost = rng.random(ft.size) < 0.05
    ft[lost] = fn[lost] = np.nan
    holey = Log.from_arrays(log.t, ft, fn, log.base, source="holey")
    result = fit(holey, truth.replace(mu_d=0.5), free=("mu_d",), starts=1)
    assert result.n_samples == int((~lost).sum())
    assert _error(result, truth, "mu_d") < 0.01 and math.isfinite(result.rms)


@pytest.mark.parametrize(
    ("free", "needle"),
    [
        ("", "no free parameter"),
        ("sigma0,bogus", "unknown parameter 'bogus'"),
        (("M",), "M cannot be fitted"),
        ("mu_d,mu_d", "twice"),
    ],
)
def test_bad_free_sets(explore: tuple[Log, Contact], free: object, needle: str) -> None:
    log, truth = explore
    with pytest.raises(EstimationError, match=needle):
        fit(log, truth, free=free)  # type: ignore[arg-type]


def test_pad_parameters_refused_with_a_rigid_pad(explore: tuple[Log, Contact]) -> None:
    log, _ = explore
    with pytest.raises(EstimationError, match="rigid pad"):
        fit(log, Contact(pad="rigid"), free=("k",))


def test_fixed_object_needs_the_base(explore: tuple[Log, Contact]) -> None:
    log, truth = explore
    with pytest.raises(EstimationError, match="no base column"):
        fit(Log.from_arrays(log.t, log.ft, log.fn, source="nobase"), truth, free=("mu_d",))


def test_zero_start_refused(explore: tuple[Log, Contact]) -> None:
    log, truth = explore
    with pytest.raises(EstimationError, match="positive first guess"):
        fit(log, truth.replace(sigma2=0.0), free=("sigma2",))


def test_mu_d_alone_stays_below_a_fixed_mu_s(explore: tuple[Log, Contact]) -> None:
    """The log's mu_d (0.6) is above the fixed mu_s (0.55): mu_d runs to that bound and misfits: refused."""
    log, truth = explore
    with pytest.raises(FitRefusedError, match="does not reproduce the log|none of the free parameters") as info:
        fit(log, truth.replace(mu_s=0.55, mu_d=0.5), free=("mu_d",), starts=1)
    result = info.value.result
    assert result is not None and result.estimates["mu_d"] <= 0.55 + 1e-12
    assert "ran to its bound mu_d <= mu_s" in result.reasons["mu_d"]


def test_null_jacobian_column_is_infinite_error() -> None:
    rng = np.random.default_rng(0)
    jac = np.column_stack([rng.normal(size=50), np.zeros(50), rng.normal(size=50)])
    cov = _covariance(jac, 1.0)
    assert np.isinf(cov[1, 1]) and np.isfinite(cov[0, 0]) and np.isfinite(cov[2, 2])
    twins = np.column_stack([jac[:, 0], jac[:, 0], jac[:, 2]])
    assert np.isinf(_covariance(twins, 1.0)[0, 0])


def test_scenario_toml_keeps_the_template(explore_fit: FitResult) -> None:
    template = load_scenario("explore-fn3")
    back = parse_scenario(tomllib.loads(explore_fit.to_scenario_toml(template)), "fitted.toml")
    assert back.contact == explore_fit.contact
    assert back.base == template.base and back.sensor == template.sensor


def test_replay_scenario_reproduces_the_fit(explore_fit: FitResult, tmp_path: Path) -> None:
    path = explore_fit.write_scenario(tmp_path / "replay.toml")
    back = load_scenario(path)
    run = simulate(back)
    np.testing.assert_allclose(run.ft_true, explore_fit.simulated, atol=1e-6)
    # fit -> write -> load: the same parameters, and a sensor like the log's (simulated with 4 mN on both
    # forces at 1 kHz): the noise measured in the log, not 0, and the rate 1000 Hz, not 1/median(dt)
    assert back.contact == explore_fit.contact
    assert back.sensor.rate == 1000.0
    assert back.sensor.noise_t == explore_fit.noise and back.sensor.noise_n == explore_fit.noise_n
    assert explore_fit.noise == pytest.approx(0.004, rel=0.1) and explore_fit.noise_n == pytest.approx(0.004, rel=0.1)
    assert "[truth]" not in path.read_text()  # the defaults: nothing to say
    # and a scenario whose labelling is not the default keeps it
    odd = back.replace(truth=Truth(utilisation=0.9))
    assert parse_scenario(tomllib.loads(scenario_toml(odd)), "odd.toml").truth == odd.truth


@pytest.mark.parametrize("name", builtin_names())
def test_scenario_toml_round_trips_builtins(name: str) -> None:
    scenario = load_scenario(name)
    back = parse_scenario(tomllib.loads(scenario_toml(scenario)), name)
    assert back.replace(source=scenario.source) == scenario


def test_plot_writes_a_report(explore_fit: FitResult, tmp_path: Path) -> None:
    path = tmp_path / "fit.png"
    fig = explore_fit.plot(path)
    assert path.stat().st_size > 10_000
    ax, twin = fig.axes[0], fig.axes[-1]
    assert twin.get_ylabel() == "fn (N)"
    # fn's axis runs from 0 to a little above its largest value, not around its noise
    lo, hi = twin.get_ylim()
    assert lo == 0.0 and float(np.max(explore_fit.fn)) < hi < 1.2 * float(np.max(explore_fit.fn))
    (meas,) = [ln for ln in ax.get_lines() if ln.get_label() == "ft measured"]
    (sim,) = [ln for ln in ax.get_lines() if ln.get_label() == "ft simulated (fit)"]
    assert meas.get_color() != sim.get_color() and meas.get_linewidth() > 2 * sim.get_linewidth()


# ----------------------------------------------------------------------------
# what is handed over


def test_keep_determined_writes_only_the_determined(explore_fit: FitResult) -> None:
    """sigma1 is poorly determined: it stays at its start; the others are written as refitted."""
    assert explore_fit.keep == "determined"
    assert "sigma1" not in explore_fit.written and not explore_fit.well_determined["sigma1"]
    assert explore_fit.contact.sigma1 == explore_fit.start.sigma1
    for name in ("sigma0", "mu_s", "mu_d", "nu0"):
        assert name in explore_fit.written
        assert getattr(explore_fit.contact, name) == explore_fit.estimates[name]
    assert "NOT written: kept at its start" in explore_fit.summary()


def test_keep_all_writes_every_estimate(explore: tuple[Log, Contact]) -> None:
    log, truth = explore
    result = fit(log, perturbed(truth, DEFAULT_FREE, seed=1), free=DEFAULT_FREE, keep="all", starts=1)
    assert result.written == DEFAULT_FREE
    for name in DEFAULT_FREE:
        assert getattr(result.contact, name) == result.estimates[name]


def test_the_written_model_builds_a_detector(explore: tuple[Log, Contact], explore_fit: FitResult) -> None:
    from slipguard.estimation.detector import detect

    log, _ = explore
    assert "the model written builds a slip detector (checked)" in explore_fit.notes
    detect(log, explore_fit.contact, mu=explore_fit.contact.mu_d, method="kf")  # does not raise


def test_a_model_without_a_detector_is_refused(explore: tuple[Log, Contact], monkeypatch: pytest.MonkeyPatch) -> None:
    """The check before handing over: a design that fails refuses the fit with the design's reason."""
    import slipguard.estimation.detector as detector

    def no_design(*args: object) -> None:
        msg = "the Riccati equation of the filter has no stabilising solution (test)"
        raise EstimationError(msg)

    monkeypatch.setattr(detector, "_design", no_design)
    log, truth = explore
    with pytest.raises(FitRefusedError, match="builds no slip detector .the Riccati equation"):
        fit(log, truth.replace(mu_d=0.5), free=("mu_d",), starts=1)


def test_wrong_model_family_is_refused(explore: tuple[Log, Contact]) -> None:
    """A held-object exploration fitted from a free-object contact (M = 0.1 kg): refused, with the hint."""
    log, _ = explore
    with pytest.raises(FitRefusedError, match="does not reproduce the log") as info:
        fit(log, load_scenario("ramp-to-slip").contact, free=DEFAULT_FREE)
    text = str(info.value)
    assert 'M = "fixed"' in text and "free object" in text
    result = info.value.result
    assert result is not None and result.rms_all > MISFIT_REFUSE * result.noise  # measured: 390 x


def test_wrong_family_flagged_without_refusal(explore: tuple[Log, Contact]) -> None:
    log, _ = explore
    result = fit(log, load_scenario("ramp-to-slip").contact, free=("mu_d",), starts=1, refuse=False)
    assert any("does not reproduce the log" in w for w in result.warnings)


def test_object_mass_for_detection(explore: tuple[Log, Contact]) -> None:
    """The contact fitted on a held object, handed over for a free one (M = 0.1 kg)."""
    log, truth = explore
    result = fit(log, truth.replace(mu_d=0.5), free=("mu_d",), starts=1, object_mass=0.1)
    assert result.contact.M == 0.1 and result.start.M == "fixed"
    assert result.contact.mu_d == pytest.approx(0.6, rel=0.005)
    assert any("object set for detection" in n for n in result.notes)


def test_mu_starts_from_the_plateau(explore: tuple[Log, Contact]) -> None:
    log, truth = explore
    result = fit(log, truth.replace(mu_d=0.4), free=("mu_d",), starts=1)
    assert result.start.mu_d == pytest.approx(0.6, rel=0.01)  # the exploration's plateau, not the 0.4 given
    assert any("from the log's sliding plateau" in n for n in result.notes)


def test_unknown_keep_is_an_error(explore: tuple[Log, Contact]) -> None:
    log, truth = explore
    with pytest.raises(EstimationError, match="keep = 'some'"):
        fit(log, truth, free=("mu_d",), keep="some")


def _at_a_bound(result: FitResult) -> list[str]:
    """Free parameters written within a relative 1 % of the fit's box bounds (1e-3, 1e3 times the start)."""
    out = []
    for name in result.written:
        ratio = getattr(result.contact, name) / getattr(result.start, name)
        if not 1.01e-3 < ratio < 0.99e3:
            out.append(name)
    return out


def test_foreign_coulomb_log() -> None:
    """Coulomb + viscous (no bristles, no Stribeck): what it cannot determine is flagged, not written."""
    from foreign_logs import coulomb_exploration

    log, _ = coulomb_exploration(3.0)
    result = fit(log, load_scenario("explore-fn3").contact, free=DEFAULT_FREE)
    assert result.estimates["mu_d"] == pytest.approx(0.5 + 0.5 * 0.003 / 3.0, rel=0.002)
    assert result.well_determined["mu_d"]
    assert not result.well_determined["sigma1"] and not result.well_determined["nu0"]  # measured: 270 %, 23 %
    for name in DEFAULT_FREE:
        if name not in result.written:
            assert getattr(result.contact, name) == getattr(result.start, name)
    assert not _at_a_bound(result)
    assert result.rms < 1.2 * result.noise


@pytest.mark.slow
def test_foreign_mujoco_log_the_users_case() -> None:
    """MuJoCo's explore-fn3: the fit drives sigma0 to its bound (1e7, a contact stiffer than LuGre's bristles).

    Kept at its start the model misfits (0.13 N): refused, with the reason. With keep="all" sigma0 is moved
    off the bound to the first decade that fits (1e6), and the model written builds a detector.
    """
    pytest.importorskip("mujoco")
    run = simulate(load_scenario("explore-fn3"), engine="mujoco")
    log = Log.from_arrays(run.t, run.ft, run.fn, run.base, source="mujoco explore-fn3")
    start = load_scenario("explore-fn3").contact
    with pytest.raises(FitRefusedError, match="the log needs what it cannot pin down") as info:
        fit(log, start, free=DEFAULT_FREE)
    assert "sigma0: ran to its upper bound" in str(info.value)
    result = fit(log, start, free=DEFAULT_FREE, keep="all")
    assert not _at_a_bound(result) and result.contact.sigma0 < 0.99e3 * start.sigma0
    assert result.rms < 1.2 * max(result.rms_all, result.noise)
    assert "the model written builds a slip detector (checked)" in result.notes
    if not 0.05 <= result.contact.mu_s <= 2.5:  # measured 3.2-11: a Stribeck spike too narrow to matter (nu0 1e-5)
        assert any("mu_s =" in w and "far outside plausible friction" in w for w in result.warnings)
