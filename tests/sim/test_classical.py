"""The classical LuGre experiments of Canudas de Wit et al. (1995).

sigma0 = 1e5 N/m, sigma1 = sqrt(1e5) N s/m, sigma2 = 0.4 N s/m, Fc = 1 N,
Fs = 1.5 N, nu0 = 1e-3 m/s (the built-in scenarios canon-presliding and
canon-stick-slip).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.signal import find_peaks

from slipguard.sim.simulate import simulate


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
    """The reference values with the mass: 4.53e-5 m after the ramp, -1.00e-5 m after the reversal."""
    assert _at(presliding, 15.0) == pytest.approx(4.53e-5, rel=2e-3)
    assert _at(presliding, 40.0) == pytest.approx(-1.00e-5, rel=5e-3)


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
    np.testing.assert_allclose(force[peaks], 1.508, atol=1e-3)
    np.testing.assert_allclose(np.diff(stick_slip.t[peaks]), 6.36, atol=0.01)


def test_stick_slip_first_slip(stick_slip) -> None:  # type: ignore[no-untyped-def]
    """The mass first lunges past half the drive speed (0.05 m/s) at about 7.54 s."""
    t_half = stick_slip.t[np.argmax(stick_slip.x2 > 0.05)]
    assert t_half == pytest.approx(7.54, abs=0.01)
    events = stick_slip.events()
    assert len(events) == 4
    assert events[0].onset == pytest.approx(7.44, abs=0.01)
    np.testing.assert_allclose(np.diff([e.onset for e in events]), 6.36, atol=0.01)


def test_stick_slip_spring_force_is_sensor_force(stick_slip) -> None:  # type: ignore[no-untyped-def]
    """A finger dragged in +x over a fixed object reads negative (docs/format.md sign rule)."""
    assert stick_slip.ft_true[stick_slip.t < 7.0].max() <= 1e-12
    assert stick_slip.ft_true.min() < -1.5
