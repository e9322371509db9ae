"""The compiled integrator against a tight-tolerance reference (scipy Radau).

Issue 2's accuracy contract, on every built-in scenario: max |delta ft_true|
<= 1e-3 N, slip-event onsets within 2 ms, ``sliding`` equal on >= 99.5 % of
the samples.  The reference (``solve_ivp`` Radau, rtol 1e-9, atol 1e-12) has
its own right-hand side and output formulas, written from the equations in
numpy (it imports neither ``slipguard.model.lugre`` nor the simulator's output
columns).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from slipguard.scenario import builtin_names, load_scenario
from slipguard.sim.reference import simulate_reference
from slipguard.sim.simulate import simulate

#: the stick-slip run is cut to its first two slips to keep the reference short
SHORTER = {"canon-stick-slip": 15.0}


def _pair(name: str):  # type: ignore[no-untyped-def]
    scenario = load_scenario(name)
    if name in SHORTER:
        scenario = scenario.replace(duration=SHORTER[name])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # scipy's numerical Jacobian overflows harmlessly
        ref = simulate_reference(scenario)
    return simulate(scenario), ref


#: max |delta ft_true| measured against the reference (its own formulas), N; each scenario is held to three
#: times its figure, under the contract's 1e-3 N.  grip-release is the reference's own floor: Radau moves by
#: about as much between rtol 1e-9 and 1e-11 there (docs/model.md)
MEASURED_FT = {
    "canon-presliding": 4.4e-8,
    "canon-stick-slip": 3.7e-7,
    "explore-fn1.5": 5.5e-7,
    "explore-fn3": 9.0e-7,
    "explore-fn4.5": 1.2e-6,
    "grip-release": 3.9e-4,
    "hold-shake-noslip": 3.0e-6,
    "hold-shake-slip": 6.5e-6,
    "lift-and-shake": 5.8e-6,
    "load-steps-noslip": 1.7e-6,
    "payload-bump": 8.3e-7,
    "ramp-to-slip": 3.2e-7,
    "wet-surface": 7.5e-5,
}


def test_every_builtin_has_a_measured_accuracy() -> None:
    assert set(MEASURED_FT) == set(builtin_names())


@pytest.mark.slow
@pytest.mark.parametrize("name", builtin_names())
def test_matches_radau_reference(name: str) -> None:
    """The contract (1e-3 N, onsets within 2 ms, sliding equal on 99.5 %), and three times what was measured.

    Measured: every onset on the reference's sample and sliding equal on 100 % of the samples of every
    scenario; those are held to half a sample and 99.9 %.
    """
    run, ref = _pair(name)
    np.testing.assert_allclose(run.ft_true, ref.ft_true, rtol=0, atol=min(1e-3, 3.0 * MEASURED_FT.get(name, 1e-3)))
    assert np.mean(run.sliding == ref.sliding) >= 0.999
    onsets = np.array([e.onset for e in run.events()])
    ref_onsets = np.array([e.onset for e in ref.events()])
    assert len(onsets) == len(ref_onsets)
    np.testing.assert_allclose(onsets, ref_onsets, rtol=0, atol=0.5 / run.scenario.sensor.rate)


def test_short_run_matches_reference_closely() -> None:
    """A fast check for every test run: ramp to slip, 1.6 s, past the break-away.

    Measured: max |delta ft_true| 3.2e-7 N, max |delta x5| 3.0e-11 m, the onset on the same sample;
    tolerances 1e-6 N, 1e-10 m and half a sample.  The reference's own error is far below: Radau and
    LSODA at the same tolerances agree to 6.5e-9 N and 6.6e-13 m.
    """
    scenario = load_scenario("ramp-to-slip").replace(duration=1.6)
    ref = simulate_reference(scenario)
    run = simulate(scenario)
    np.testing.assert_allclose(run.ft_true, ref.ft_true, rtol=0, atol=1e-6)
    np.testing.assert_allclose(run.x5, ref.x5, rtol=0, atol=1e-10)
    onsets = [e.onset for e in run.events()]
    assert len(onsets) == 1
    assert onsets == pytest.approx([e.onset for e in ref.events()], abs=0.5 / scenario.sensor.rate)
    np.testing.assert_array_equal(run.sliding, ref.sliding)


def test_reference_solvers_agree() -> None:
    """Radau and LSODA on the reference's right-hand side: its error is well below what it is used to check."""
    scenario = load_scenario("ramp-to-slip").replace(duration=1.6)
    radau = simulate_reference(scenario)
    lsoda = simulate_reference(scenario, method="LSODA")
    np.testing.assert_allclose(lsoda.ft_true, radau.ft_true, rtol=0, atol=3e-8)
    np.testing.assert_allclose(lsoda.x5, radau.x5, rtol=0, atol=3e-12)


def test_tighter_tolerance_converges() -> None:
    """Halving nothing but the tolerance moves the result towards the reference."""
    from slipguard.sim.simulate import Tolerance

    scenario = load_scenario("load-steps-noslip").replace(duration=1.0)
    ref = simulate_reference(scenario)
    loose = simulate(scenario, tol=Tolerance(rtol=1e-3, position=1e-6, velocity=1e-9, bristle=1e-9))
    tight = simulate(scenario, tol=Tolerance(rtol=1e-7))
    err_loose = np.max(np.abs(loose.ft_true - ref.ft_true))
    err_tight = np.max(np.abs(tight.ft_true - ref.ft_true))
    assert err_tight < err_loose / 10
