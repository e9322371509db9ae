"""Closed-loop simulation: the actuator's closed form, the sensor seen online, the loop itself."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from slipguard.errors import SlipguardError
from slipguard.scenario import Actuator, load_scenario
from slipguard.sim.closed_loop import actuator_force
from slipguard.sim.simulate import simulate


class Constant:
    """A controller that always commands the same force."""

    def __init__(self, value: float) -> None:
        self.value = value
        self.calls: list[tuple[float, float, float]] = []

    def update(self, ft: float, fn: float, base: float = 0.0) -> float:
        self.calls.append((ft, fn, base))
        return self.value


def _lag_ode(fn0: float, command: float, dt: float, act: Actuator) -> float:
    """The actuator ODE dfn/dt = clip((c - fn) / tau, -R, R), integrated numerically."""

    def rhs(_t: float, y: np.ndarray) -> list[float]:
        return [float(np.clip((command - y[0]) / act.tau, -act.rate_limit, act.rate_limit))]

    sol = solve_ivp(rhs, (0.0, dt), [fn0], rtol=1e-11, atol=1e-12, max_step=dt / 200)
    return float(sol.y[0, -1])


@pytest.mark.parametrize(
    ("fn0", "command", "dt", "tau", "rate"),
    [
        (2.0, 6.0, 0.001, 0.02, 200.0),  # rate-limited
        (2.0, 6.0, 0.05, 0.02, 200.0),  # rate-limited, then the lag
        (2.0, 2.5, 0.01, 0.02, 200.0),  # within the rate limit: pure lag
        (6.0, 1.0, 0.03, 0.02, 100.0),  # falling
        (3.0, 3.0, 0.01, 0.02, 200.0),  # at rest
        (2.0, 6.0, 0.01, 0.02, math.inf),  # no rate limit
    ],
)
def test_actuator_closed_form_matches_ode(fn0: float, command: float, dt: float, tau: float, rate: float) -> None:
    act = Actuator(tau=tau, rate_limit=rate, fn_min=0.0, fn_max=20.0)
    assert actuator_force(fn0, command, dt, act) == pytest.approx(_lag_ode(fn0, command, dt, act), abs=1e-8)


def test_actuator_without_lag() -> None:
    ideal = Actuator(tau=0.0)
    assert actuator_force(1.0, 4.0, 1e-6, ideal) == 4.0
    ramped = Actuator(tau=0.0, rate_limit=100.0)
    assert actuator_force(1.0, 4.0, 0.01, ramped) == pytest.approx(2.0, abs=1e-12)
    assert actuator_force(1.0, 4.0, 0.1, ramped) == 4.0


@pytest.mark.parametrize("name", ["hold-shake-slip", "wet-surface", "canon-presliding"])
def test_constant_command_reproduces_open_loop(name: str) -> None:
    """Commanding the open-loop grip gives the open-loop run and the same sensor noise."""
    scenario = load_scenario(name)
    grip = float(scenario.grip(0.0))
    closed = simulate(scenario, controller=Constant(grip))
    opened = simulate(scenario)
    np.testing.assert_allclose(closed.ft_true, opened.ft_true, rtol=0, atol=1e-4)
    np.testing.assert_array_equal(closed.fn_true, opened.fn_true)
    np.testing.assert_allclose(closed.ft - closed.ft_true, opened.ft - opened.ft_true, rtol=0, atol=1e-12)
    assert [e.onset for e in closed.events()] == [e.onset for e in opened.events()]
    np.testing.assert_array_equal(closed.fn_cmd, grip)


def test_controller_sees_the_measured_forces_and_base() -> None:
    scenario = load_scenario("lift-and-shake").replace(duration=1.5)
    ctrl = Constant(2.5)
    run = simulate(scenario, controller=ctrl)
    seen = np.array(ctrl.calls)
    assert len(seen) == len(run)
    np.testing.assert_array_equal(seen[:, 0], run.ft)
    np.testing.assert_array_equal(seen[:, 1], run.fn)
    np.testing.assert_array_equal(seen[:, 2], run.base)


def test_actuator_follows_command_within_bounds() -> None:
    scenario = load_scenario("payload-bump")
    act = scenario.actuator
    run = simulate(scenario, controller=Constant(100.0))  # far above fn_max
    assert run.fn_true.max() <= act.fn_max + 1e-12
    np.testing.assert_array_equal(run.fn_cmd, act.fn_max)
    rate = np.diff(run.fn_true) * scenario.sensor.rate
    assert rate.max() <= act.rate_limit * (1 + 1e-9)
    assert run.fn_true[-1] == pytest.approx(act.fn_max, abs=1e-6)


def test_closed_loop_columns() -> None:
    run = simulate(load_scenario("payload-bump").replace(duration=0.2), controller=Constant(3.0))
    assert run.columns[-4:] == ("fn_cmd", "residual", "alarm", "mu_hat")


def test_nan_command_is_an_error() -> None:
    with pytest.raises(SlipguardError, match="finite"):
        simulate(load_scenario("payload-bump").replace(duration=0.1), controller=Constant(math.nan))
