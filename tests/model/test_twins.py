"""Each formula of the contact once, in model/: the numpy form and its twin give the same numbers.

The tangential force (arrays and one sample), the actuator law (Python and
the compiled input the integrator evaluates), the sensor law (a whole run and
one sample at a time), and the Stribeck curve with the contact floor.
"""

from __future__ import annotations

import numpy as np
import pytest

from slipguard.errors import SlipguardError
from slipguard.model.actuator import actuator_force, clip_command
from slipguard.model.contact import contact_stribeck, tangential_force, tangential_force_at
from slipguard.model.lugre import CONTACT_FORCE_MIN, stribeck
from slipguard.model.sensor import OnlineSensor, apply_sensor
from slipguard.scenario.schema import Actuator, Contact, Sensor


@pytest.mark.parametrize("pad", ["rigid", "compliant"])
def test_the_tangential_force_of_one_sample_is_that_of_the_run(pad: str) -> None:
    rng = np.random.default_rng(3)
    c = Contact(pad=pad)
    n = 400
    x = rng.normal(size=(n, 5)) * np.array([1e-3, 1e-2, 1e-3, 1e-2, 1e-5])
    base, dbase = rng.normal(size=n) * 1e-3, rng.normal(size=n) * 1e-2
    f_lim = np.abs(rng.normal(size=n)) * 3.0
    f_lim[::7] = 0.0  # no contact
    f_lim[::11] = 0.5 * CONTACT_FORCE_MIN  # below the floor: no contact either
    batch = tangential_force(c, x, base, dbase, f_lim)
    one = np.array([tangential_force_at(c, x[i], base[i], dbase[i], f_lim[i]) for i in range(n)])
    np.testing.assert_allclose(one, batch, rtol=1e-12, atol=1e-15)
    if c.rigid_pad:
        assert np.all(batch[::7] == 0.0) and np.all(batch[::11] == 0.0)
        # away from the floor: minus the LuGre force, sigma0 z + sigma1 dz/dt + sigma2 v (eq. 4), written out here
        i = np.flatnonzero(f_lim > 1.0)[0]
        v, z = dbase[i] - x[i, 3], x[i, 4]
        s = f_lim[i] * (c.mu_d + (c.mu_s - c.mu_d) * np.exp(-((v / c.nu0) ** 2)))
        g = c.sigma0 * z + c.sigma1 * (v - c.sigma0 * abs(v) * z / s) + c.sigma2 * v
        assert batch[i] == pytest.approx(-g, rel=1e-12)
    else:
        np.testing.assert_allclose(batch, c.k * (x[:, 0] - base) + c.beta * (x[:, 1] - dbase), rtol=1e-14)


def test_the_contact_stribeck_is_zero_without_contact_and_the_curve_with() -> None:
    c = Contact()
    v = np.array([0.0, 1e-3, -2e-3, 0.0])
    f_lim = np.array([2.0, 2.0, 2.0, 0.0])
    s = contact_stribeck(c, v, f_lim)
    np.testing.assert_array_equal(s[:3], stribeck(v[:3], f_lim[:3], c.mu_s, c.mu_d, c.nu0))
    assert s[0] == pytest.approx(c.mu_s * 2.0) and s[3] == 0.0


def test_the_actuator_law_is_the_compiled_one() -> None:
    from slipguard.sim.integrator import _actuator_row

    rng = np.random.default_rng(5)
    for _ in range(300):
        act = Actuator(
            tau=float(rng.choice([0.0, rng.uniform(1e-3, 0.05)])),
            rate_limit=float(rng.choice([np.inf, rng.uniform(5.0, 200.0)])),
        )
        fn0, cmd, dt = rng.uniform(0, 10), rng.uniform(0, 10), rng.uniform(0, 0.2)
        row = np.array([5.0, 0.0, fn0, cmd, act.tau, act.rate_limit])
        compiled, _, _ = _actuator_row(row, dt)
        assert actuator_force(fn0, cmd, dt, act) == pytest.approx(compiled, rel=1e-12, abs=1e-12)


def test_a_command_is_clipped_to_the_bounds_and_refused_unless_finite() -> None:
    act = Actuator(fn_min=0.5, fn_max=8.0)
    assert clip_command(12.0, 0, act) == 8.0 and clip_command(0.1, 0, act) == 0.5 and clip_command(3.0, 0, act) == 3.0
    with pytest.raises(SlipguardError, match="sample 4"):
        clip_command(float("nan"), 4, act)


@pytest.mark.parametrize(
    "sensor",
    [
        Sensor(rate=1000.0, noise_t=0.004, noise_n=0.01, seed=2),
        Sensor(rate=1000.0, noise_t=0.004, delay=3, resolution=0.005, dropout=0.05, seed=9),
        Sensor(rate=500.0),
    ],
)
def test_the_sensor_one_sample_at_a_time_is_the_sensor_of_the_run(sensor: Sensor) -> None:
    rng = np.random.default_rng(1)
    n = 500
    ft_true, fn_true = np.cumsum(rng.normal(size=n)) * 0.01, 2.0 + np.cumsum(rng.normal(size=n)) * 0.01
    ft, fn = apply_sensor(ft_true, fn_true, sensor)
    online = OnlineSensor(sensor, n)
    got = np.array([online.read(i, ft_true, fn_true) for i in range(n)])
    np.testing.assert_allclose(got[:, 0], ft, rtol=0, atol=1e-12)
    np.testing.assert_allclose(got[:, 1], fn, rtol=0, atol=1e-12)
    assert np.isnan(ft).any() == (sensor.dropout > 0)
    if not (sensor.noise_t or sensor.resolution or sensor.dropout):
        delayed = np.concatenate((ft_true[:1].repeat(sensor.delay), ft_true[: n - sensor.delay]))
        np.testing.assert_array_equal(ft, delayed)
