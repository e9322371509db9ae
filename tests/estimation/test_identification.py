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
from slipguard.estimation.identification import DEFAULT_FREE, _covariance, scenario_toml
from slipguard.io.logs import Log
from slipguard.scenario import builtin_names, load_scenario, parse_scenario
from slipguard.scenario.schema import Contact
from slipguard.sim import simulate


def _log(name: str, duration: float = 2.0, *, base: bool = True, load: bool = True) -> tuple[Log, Contact]:
    scenario = load_scenario(name).replace(duration=duration)
    r = simulate(scenario)
    keep_base = base and bool(scenario.base.components)
    keep_load = load and bool(scenario.load.components)
    log = Log.from_arrays(r.t, r.ft, r.fn, r.base if keep_base else None, load=r.load if keep_load else None,
                          source=name)  # fmt: skip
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
    return fit(log, perturbed(truth, DEFAULT_FREE, seed=1), DEFAULT_FREE)


def _error(result: FitResult, truth: Contact, name: str) -> float:
    return abs(result.estimates[name] / getattr(truth, name) - 1.0)


def test_exploration_recovers_what_it_excites(explore: tuple[Log, Contact], explore_fit: FitResult) -> None:
    _, truth = explore
    for name in ("sigma0", "mu_s", "mu_d", "nu0"):
        assert explore_fit.well_determined[name], explore_fit.reasons[name]
        assert _error(explore_fit, truth, name) < 0.05, name
        assert explore_fit.std_errors[name] < 0.05 * explore_fit.estimates[name]
    assert not explore_fit.well_determined["sigma1"]
    assert "relative standard error" in explore_fit.reasons["sigma1"]


def test_exploration_residual_is_the_noise(explore_fit: FitResult) -> None:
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
def test_load_ramp_determines_only_mu_d(ramp: tuple[Log, Contact]) -> None:
    log, truth = ramp
    result = fit(log, perturbed(truth, DEFAULT_FREE, seed=0), DEFAULT_FREE)
    assert result.well_determined["mu_d"] and _error(result, truth, "mu_d") < 0.05
    for name in ("sigma0", "sigma1", "mu_s", "nu0"):
        assert not result.well_determined[name], (name, result.estimates[name], result.reasons[name])


def test_load_ramp_sliding_parameters(ramp: tuple[Log, Contact]) -> None:
    log, truth = ramp
    result = fit(log, perturbed(truth, ("mu_d", "sigma2"), seed=2), ("mu_d", "sigma2"), starts=1)
    for name in ("mu_d", "sigma2"):
        assert result.well_determined[name], result.reasons[name]
        assert _error(result, truth, name) < 0.05, name


def test_load_ramp_needs_the_load(ramp: tuple[Log, Contact]) -> None:
    log, truth = ramp
    bare = Log.from_arrays(log.t, log.ft, log.fn, source="bare.csv")
    with pytest.raises(EstimationError, match="neither a base nor a load"):
        fit(bare, truth, ("mu_d",))


def test_lost_samples_are_skipped(explore: tuple[Log, Contact]) -> None:
    log, truth = explore
    rng = np.random.default_rng(3)
    ft, fn = np.array(log.ft), np.array(log.fn)
    lost = rng.random(ft.size) < 0.05
    ft[lost] = fn[lost] = np.nan
    holey = Log.from_arrays(log.t, ft, fn, log.base, source="holey")
    result = fit(holey, truth.replace(mu_d=0.5), ("mu_d",), starts=1)
    assert result.n_samples == int((~lost).sum())
    assert _error(result, truth, "mu_d") < 0.01 and math.isfinite(result.rms)


@pytest.mark.parametrize(
    ("free", "needle"),
    [("", "no free parameter"), ("sigma0,bogus", "unknown parameter 'bogus'"), (("M",), "M cannot be fitted"),
     ("mu_d,mu_d", "twice")],
)  # fmt: skip
def test_bad_free_sets(explore: tuple[Log, Contact], free: object, needle: str) -> None:
    log, truth = explore
    with pytest.raises(EstimationError, match=needle):
        fit(log, truth, free)  # type: ignore[arg-type]


def test_pad_parameters_refused_with_a_rigid_pad(explore: tuple[Log, Contact]) -> None:
    log, _ = explore
    with pytest.raises(EstimationError, match="rigid pad"):
        fit(log, Contact(pad="rigid"), ("k",))


def test_fixed_object_needs_the_base(explore: tuple[Log, Contact]) -> None:
    log, truth = explore
    with pytest.raises(EstimationError, match="no base column"):
        fit(Log.from_arrays(log.t, log.ft, log.fn, source="nobase"), truth, ("mu_d",))


def test_zero_start_refused(explore: tuple[Log, Contact]) -> None:
    log, truth = explore
    with pytest.raises(EstimationError, match="positive first guess"):
        fit(log, truth.replace(sigma2=0.0), ("sigma2",))


def test_mu_d_alone_stays_below_a_fixed_mu_s(explore: tuple[Log, Contact]) -> None:
    log, truth = explore
    result = fit(log, truth.replace(mu_s=0.55, mu_d=0.5), ("mu_d",), starts=1)
    assert result.contact.mu_d <= 0.55 + 1e-12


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
    run = simulate(load_scenario(path))
    np.testing.assert_allclose(run.ft_true, explore_fit.simulated, atol=1e-6)


@pytest.mark.parametrize("name", builtin_names())
def test_scenario_toml_round_trips_builtins(name: str) -> None:
    scenario = load_scenario(name)
    back = parse_scenario(tomllib.loads(scenario_toml(scenario)), name)
    assert back.replace(source=scenario.source) == scenario


def test_plot_writes_a_report(explore_fit: FitResult, tmp_path: Path) -> None:
    path = tmp_path / "fit.png"
    explore_fit.plot(path)
    assert path.stat().st_size > 10_000
