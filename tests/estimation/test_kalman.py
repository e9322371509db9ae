"""The Kalman filter steps against filterpy, and the steady-state gain against the time-varying limit."""

from __future__ import annotations

import numpy as np
import pytest

from slipguard.errors import EstimationError
from slipguard.estimation.kalman import predict, steady_state, update_joseph
from slipguard.estimation.stick_model import discretise, stick_model
from slipguard.scenario import Contact


@pytest.fixture(scope="module")
def sampled():
    model = stick_model(Contact())
    return discretise(model, 1e-3, np.array([10.0, 10.0]))


def test_joseph_filter_matches_filterpy(sampled) -> None:
    from filterpy.kalman import KalmanFilter

    rng = np.random.default_rng(3)
    n, R = sampled.F.shape[0], 0.004**2
    kf = KalmanFilter(dim_x=n, dim_z=1, dim_u=2)
    kf.F, kf.B, kf.Q, kf.H, kf.R = sampled.F, sampled.B, sampled.Q, sampled.C[None, :], np.array([[R]])
    kf.x = np.zeros((n, 1))
    kf.P = np.eye(n) * 1e-6
    x, P = np.zeros(n), np.eye(n) * 1e-6
    for _ in range(300):
        u = rng.normal(size=2) * np.array([1e-3, 1e-2])
        y = float(rng.normal(0.5, 0.01))
        kf.predict(u=u[:, None])
        predict(x, P, sampled.F, sampled.B @ u, sampled.Q)
        # filterpy's measurement has no feed-through: give it y - D u
        kf.update(np.array([[y - sampled.D @ u]]))
        update_joseph(x, P, y, float(sampled.C @ x + sampled.D @ u), sampled.C, R)
    np.testing.assert_allclose(x, kf.x[:, 0], rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(P, kf.P, rtol=1e-9, atol=1e-9 * np.abs(kf.P).max())


def test_steady_gain_is_the_limit_of_the_time_varying_filter(sampled) -> None:
    Pss, Kss, Sss = steady_state(sampled.F, sampled.C, sampled.Q, 0.004**2)
    n = sampled.F.shape[0]
    x, P = np.zeros(n), np.eye(n)
    for _ in range(20000):
        predict(x, P, sampled.F, np.zeros(n), sampled.Q)
        prior = P.copy()
        update_joseph(x, P, 0.0, 0.0, sampled.C, 0.004**2)
    np.testing.assert_allclose(prior, Pss, rtol=1e-6, atol=1e-9 * np.abs(Pss).max())
    K = prior @ sampled.C / (sampled.C @ prior @ sampled.C + 0.004**2)
    np.testing.assert_allclose(K, Kss, rtol=1e-6, atol=1e-9 * np.abs(Kss).max())
    assert Sss == pytest.approx(sampled.C @ Pss @ sampled.C + 0.004**2)


def test_zero_measurement_noise_is_refused(sampled) -> None:
    with pytest.raises(EstimationError, match="> 0"):
        steady_state(sampled.F, sampled.C, sampled.Q, 0.0)


def test_the_steps_compile_without_copies_inside_the_products(sampled) -> None:
    """``discretise`` returns F as a block of a larger exponential (a view, numba layout 'A').

    The steps copy it to a contiguous array once, before their products; had
    they not, numba would warn at compile time that ``@`` is faster on
    contiguous arrays (and copy inside each product).  Compiled afresh here
    (the cached dispatchers would not warn again), with the same numbers as a
    contiguous F, to the bit.
    """
    import warnings

    import numba
    from numba.core.errors import NumbaPerformanceWarning

    from slipguard.estimation import kalman

    assert not sampled.F.flags.c_contiguous  # the case that warned
    n = sampled.F.shape[0]
    with warnings.catch_warnings():
        warnings.simplefilter("error", NumbaPerformanceWarning)
        fresh_predict = numba.njit(kalman.predict.py_func)
        fresh_update = numba.njit(kalman.update_joseph.py_func)
        out = []
        for F in (sampled.F, np.ascontiguousarray(sampled.F)):
            x, P = np.linspace(0.0, 1e-4, n), np.eye(n) * 1e-6
            fresh_predict(x, P, F, sampled.B @ np.array([1e-3, 1e-2]), sampled.Q)
            fresh_update(x, P, 0.5, float(sampled.C @ x), sampled.C, 0.004**2)
            out.append((x, P))
    np.testing.assert_array_equal(out[0][0], out[1][0])
    np.testing.assert_array_equal(out[0][1], out[1][1])
