"""The classical LuGre experiments of Canudas de Wit et al. (1995), and closed forms of the model.

sigma0 = 1e5 N/m, sigma1 = sqrt(1e5) N s/m, sigma2 = 0.4 N s/m, Fc = 1 N,
Fs = 1.5 N, nu0 = 1e-3 m/s (the built-in scenarios canon-presliding and
canon-stick-slip).

Where each figure comes from:

- **Closed forms** (independent of any integrator): the presliding
  displacement with the mass neglected; the linear step response of a stuck
  contact under a load far below its limit (a damped oscillator of
  sigma0, sigma1 + sigma2 and the mass: the test that sees sigma1); the
  steady-state friction ``Fss(v) = s(v) + sigma2 v`` of a contact sliding at
  constant speed.
- **Reference values** (4.53e-5 m, -1.00e-5 m, 1.508 N, 6.36 s, 7.54 s,
  7.44 s): no closed form exists and they are not read from the 1995 paper's
  figures.  They are this project's regression values, established by the
  independent reference of :mod:`slipguard.sim.reference` (its own
  right-hand side, scipy Radau at rtol 1e-9): ``test_reference_gives_the_same_figures``
  (slow) recomputes every one of them from the reference alone, and the fast
  tests hold the compiled simulator to them.
"""

from __future__ import annotations

import math
import tomllib
import warnings

import numpy as np
import pytest
from scipy.signal import find_peaks

from slipguard.scenario import load_scenario
from slipguard.scenario.loader import parse_scenario, resolve
from slipguard.sim.reference import simulate_reference
from slipguard.sim.simulate import simulate

#: reference values (see the module docstring), established by the Radau reference and held as regression
#: values, each to half a unit of its last digit (times: to one sample, 1 ms, as both runs are sampled)
PRESLIDING_AFTER_RAMP = 4.5312e-5  # m, x3 at 15 s (reference 4.531186e-5)
PRESLIDING_AFTER_REVERSAL = -1.0017e-5  # m, x3 at 40 s (reference -1.001744e-5)
STICK_SLIP_PEAK = 1.50799  # N, the spring force at each break-away (reference 1.507988)
STICK_SLIP_PERIOD = 6.363  # s, between break-aways
STICK_SLIP_HALF_SPEED = 7.541  # s, the mass first past half the drive speed, 0.05 m/s
STICK_SLIP_ONSET = 7.437  # s, the first ground-truth slip event
#: one sample of canon-stick-slip (1 kHz), and a margin for rounding
SAMPLE = 1.5e-3


@pytest.fixture(scope="module")
def presliding():  # type: ignore[no-untyped-def]
    return simulate("canon-presliding")


@pytest.fixture(scope="module")
def stick_slip():  # type: ignore[no-untyped-def]
    return simulate("canon-stick-slip")


def _at(run, t: float) -> float:  # type: ignore[no-untyped-def]
    return float(run.x3[np.searchsorted(run.t, t)])


def test_presliding_first_ramp_closed_form(presliding) -> None:  # type: ignore[no-untyped-def]
    """With the mass neglected the bristle equation integrates in closed form.

    Along the ramp F = sigma0 z (1 - ...) with dz/dx = 1 - sigma0 z / Fs, so at
    F = 0.95 Fs the displacement is (Fs / sigma0) ln(1 / 0.05).
    """
    closed = 1.5 / 1e5 * math.log(1 / 0.05)
    assert closed == pytest.approx(4.49e-5, rel=1e-3)
    assert _at(presliding, 10.0) == pytest.approx(closed, rel=3e-3)


def test_presliding_with_unit_mass(presliding) -> None:  # type: ignore[no-untyped-def]
    """The reference values with the mass: 4.5312e-5 m after the ramp, -1.0017e-5 m after the reversal."""
    assert _at(presliding, 15.0) == pytest.approx(PRESLIDING_AFTER_RAMP, abs=5e-10)
    assert _at(presliding, 40.0) == pytest.approx(PRESLIDING_AFTER_REVERSAL, abs=5e-10)


def test_presliding_loop_repeats_exactly(presliding) -> None:  # type: ignore[no-untyped-def]
    """The second forward ramp retraces the first from the same reversal point."""
    first = presliding.x3[(presliding.t >= 10.0) & (presliding.t <= 15.0)]
    second = presliding.x3[(presliding.t >= 60.0) & (presliding.t <= 65.0)]
    np.testing.assert_allclose(second, first, rtol=0, atol=1e-11)


def test_presliding_never_slides(presliding) -> None:  # type: ignore[no-untyped-def]
    assert presliding.sliding.sum() == 0
    assert presliding.rho.max() < 1.0


def test_stick_slip_peak_force_and_period(stick_slip) -> None:  # type: ignore[no-untyped-def]
    force = np.abs(stick_slip.ft_true)  # the spring force k (x1 - xb)
    peaks, _ = find_peaks(force, height=1.0)
    assert len(peaks) == 4
    np.testing.assert_allclose(force[peaks], STICK_SLIP_PEAK, atol=5e-6)
    np.testing.assert_allclose(np.diff(stick_slip.t[peaks]), STICK_SLIP_PERIOD, atol=SAMPLE)


def test_stick_slip_first_slip(stick_slip) -> None:  # type: ignore[no-untyped-def]
    """The mass first lunges past half the drive speed (0.05 m/s) at 7.541 s; the first event starts at 7.437 s."""
    t_half = stick_slip.t[np.argmax(stick_slip.x2 > 0.05)]
    assert t_half == pytest.approx(STICK_SLIP_HALF_SPEED, abs=SAMPLE)
    events = stick_slip.events()
    assert len(events) == 4
    assert events[0].onset == pytest.approx(STICK_SLIP_ONSET, abs=SAMPLE)
    np.testing.assert_allclose(np.diff([e.onset for e in events]), STICK_SLIP_PERIOD, atol=SAMPLE)


def test_stick_slip_spring_force_is_sensor_force(stick_slip) -> None:  # type: ignore[no-untyped-def]
    """A finger dragged in +x over a fixed object reads negative (docs/format.md sign rule)."""
    assert stick_slip.ft_true[stick_slip.t < 7.0].max() <= 1e-12
    assert stick_slip.ft_true.min() < -1.5


# --------------------------------------------------------------------------- closed forms


def _from(name: str, **changes: object):  # type: ignore[no-untyped-def]
    doc = tomllib.loads(resolve(name)[0])
    doc.pop("name", None)
    for key, value in changes.items():
        if key == "contact":
            doc["contact"].update(value)  # type: ignore[arg-type]
        else:
            doc[key] = value
    return parse_scenario(doc, f"<{name} changed>")


def test_small_load_step_is_the_damped_oscillator_of_sigma0_and_sigma1() -> None:
    """A rigid pad holding a free unit mass, a constant load F = 1e-4 N from t = 0 (far below Fs = 1.5 N).

    Then rho = sigma0 |z| / s stays below 1e-4, the LuGre term sigma0 |v| z / s is
    that fraction of v, and (1)-(6) are the linear oscillator
    M x3'' + (sigma1 + sigma2) x3' + sigma0 x3 = F, whose force on the object,
    ft = sigma0 x3 + (sigma1 + sigma2) x3', has the closed form below, with
    zeta = (sigma1 + sigma2) / (2 sqrt(sigma0 M)) = 0.5006 (sigma1 = sqrt(sigma0 M) here).
    Measured: max |ft - closed form| = 1.9e-5 F (the neglected term, of order rho); tolerance 6e-5 F.
    """
    F = 1e-4
    scenario = _from(
        "canon-presliding", duration=0.05, sensor={"rate": 20000.0}, load=[{"kind": "constant", "value": F}]
    )
    run = simulate(scenario)
    c = scenario.contact
    damping = c.sigma1 + c.sigma2
    wn = math.sqrt(c.sigma0 / c.object_mass)
    zeta = damping / (2.0 * math.sqrt(c.sigma0 * c.object_mass))
    wd = wn * math.sqrt(1.0 - zeta**2)
    decay = np.exp(-zeta * wn * run.t)
    x = F / c.sigma0 * (1.0 - decay * (np.cos(wd * run.t) + zeta / math.sqrt(1.0 - zeta**2) * np.sin(wd * run.t)))
    dx = F / c.sigma0 * decay * wn / math.sqrt(1.0 - zeta**2) * np.sin(wd * run.t)
    np.testing.assert_allclose(run.ft_true, c.sigma0 * x + damping * dx, rtol=0, atol=6e-5 * F)
    assert run.ft_true.max() > 1.1 * F  # an overshoot: the oscillator is underdamped, as zeta < 1 says


@pytest.mark.parametrize("speed", [3e-4, 5e-3, 0.1])
def test_steady_sliding_force_is_the_stribeck_curve_plus_viscous(speed: float) -> None:
    """A stiff pad dragged over a fixed object at constant speed v settles on Fss(v) = s(v) + sigma2 v.

    In steady sliding x2 = v and z' = 0, so z = s(v) / sigma0, g = sigma0 z + sigma2 v and the pad passes
    ft = -g to the base: ft = -(fn (mu_d + (mu_s - mu_d) exp(-(v / nu0)^2)) + sigma2 v).  At 0.3 mm/s
    that is on the Stribeck drop (0.78 fn); at 5 mm/s and 0.1 m/s on mu_d, with sigma2 v = 1e-2 N at the
    last.  (At 1 mm/s this contact stick-slips: no steady state.)  Measured: 5e-15 to 4e-13 relative over the
    last 0.2 s; tolerance 2e-12.
    """
    fn = 3.0
    scenario = _from(
        "explore-fn3",
        duration=3.0 if speed < 1e-2 else 1.0,
        sensor={"rate": 1000.0},
        base=[{"kind": "ramp", "rate": speed}],
        grip=[{"kind": "constant", "value": fn}],
        contact={"k": 2.0e4, "beta": 5.0, "sigma0": 1.0e5},
    )
    c = scenario.contact
    fss = fn * (c.mu_d + (c.mu_s - c.mu_d) * math.exp(-((speed / c.nu0) ** 2))) + c.sigma2 * speed
    run = simulate(scenario)
    np.testing.assert_allclose(-run.ft_true[-200:], fss, rtol=2e-12, atol=0)
    np.testing.assert_allclose(run.x2[-200:], speed, rtol=1e-9)


# --------------------------------------------------------------------------- the reference values' source


@pytest.mark.slow
def test_reference_gives_the_same_figures() -> None:
    """Every reference value above, from the independent reference alone (its own equations, Radau rtol 1e-9).

    The stick-slip run is cut to 21 s (three break-aways, two periods).  Measured: the same figures to the
    digits held (x3 4.531186e-5 and -1.001744e-5 m, peaks 1.507988 N, period 6.363 s, 7.541 s, 7.437 s).
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # scipy's numerical Jacobian overflows harmlessly
        pre = simulate_reference(load_scenario("canon-presliding"))
        ss = simulate_reference(load_scenario("canon-stick-slip").replace(duration=21.0))
    assert _at(pre, 15.0) == pytest.approx(PRESLIDING_AFTER_RAMP, abs=5e-10)
    assert _at(pre, 40.0) == pytest.approx(PRESLIDING_AFTER_REVERSAL, abs=5e-10)
    assert _at(pre, 10.0) == pytest.approx(1.5 / 1e5 * math.log(1 / 0.05), rel=3e-3)
    force = np.abs(ss.ft_true)
    peaks, _ = find_peaks(force, height=1.0)
    assert len(peaks) == 3
    np.testing.assert_allclose(force[peaks], STICK_SLIP_PEAK, atol=5e-6)
    np.testing.assert_allclose(np.diff(ss.t[peaks]), STICK_SLIP_PERIOD, atol=SAMPLE)
    assert ss.t[np.argmax(ss.x2 > 0.05)] == pytest.approx(STICK_SLIP_HALF_SPEED, abs=SAMPLE)
    assert ss.events()[0].onset == pytest.approx(STICK_SLIP_ONSET, abs=SAMPLE)
