"""The linear stick model against the LuGre simulator in stick, its equilibrium and sampling."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.linalg import expm

from slipguard.errors import ScenarioError
from slipguard.estimation.stick_model import discretise, stick_model
from slipguard.scenario import Contact, load_scenario
from slipguard.scenario.signals import Component, Signal
from slipguard.sim import simulate


@pytest.mark.parametrize("contact", [Contact(), Contact(M="fixed"), Contact(pad="rigid")])
def test_equilibrium_reads_the_force_and_is_at_rest(contact: Contact) -> None:
    model = stick_model(contact)
    x = model.equilibrium(0.7, 0.002)
    u = np.array([0.002, 0.0])
    assert model.C @ x + model.D @ u == pytest.approx(0.7)
    np.testing.assert_allclose(model.A @ x + model.B @ u, 0.0, atol=1e-9)


def test_rigid_pad_on_a_fixed_object_is_refused() -> None:
    # refused where the contact is built (slipguard.scenario.rules), before any model could be asked of it
    with pytest.raises(ScenarioError, match="nothing could move"):
        stick_model(Contact(pad="rigid", M="fixed"))


def test_sampling_is_exact_for_the_state_and_the_noise() -> None:
    model = stick_model(Contact())
    dm = discretise(model, 1e-3, np.array([2.0, 3.0]))
    np.testing.assert_allclose(dm.F, expm(model.A * 1e-3), rtol=1e-12, atol=1e-14)
    # two half steps make one step, noise included (Van Loan is exact)
    half = discretise(model, 5e-4, np.array([2.0, 3.0]))
    np.testing.assert_allclose(half.F @ half.F, dm.F, rtol=1e-10, atol=1e-13)
    np.testing.assert_allclose(half.F @ half.Q @ half.F.T + half.Q, dm.Q, rtol=1e-8, atol=1e-16)
    assert np.linalg.eigvalsh(dm.Q).min() > -1e-18


def _open_loop_ft(scenario, model) -> np.ndarray:
    """The stick model driven by the true load and base, from rest."""
    t = np.arange(scenario.n_samples) / scenario.sensor.rate
    dm = discretise(model, t[1] - t[0], np.zeros(2))
    load, base = scenario.load(t), scenario.base(t)
    x = np.zeros(model.n)
    out = np.empty(len(t))
    for i in range(len(t)):
        vb = 0.0 if i == 0 else (base[i] - base[i - 1]) / (t[1] - t[0])
        if i:
            x = dm.F @ x + dm.B @ np.array([base[i - 1], vb])
        x[model.load_index] = load[i]
        out[i] = model.C @ x + model.D @ np.array([base[i], vb])
    return out


def _light(name: str, **changes: object):
    """A built-in scenario, noise-free, with a firm grip: the contact stays far from its limit."""
    doc = load_scenario(name)
    grip = Signal((Component("constant", {"value": 5.0}),))
    return doc.replace(sensor=doc.sensor.__class__(rate=1000.0), grip=grip, **changes)


def test_stick_model_predicts_the_ringing_after_a_load_step() -> None:
    # far from the limit (rho < 0.2) the LuGre contact is nearly the linear stick model
    load = Signal((Component("step", {"time": 0.2, "value": 0.3}),))
    scenario = _light("load-steps-noslip", load=load, duration=0.6)
    run = simulate(scenario)
    assert run.rho.max() < 0.2
    pred = _open_loop_ft(scenario, stick_model(scenario.contact))
    assert np.abs(pred - run.ft_true).max() < 0.03 * 0.3


def test_stick_model_predicts_the_inertial_force_of_a_shaken_object() -> None:
    base = Signal((Component("sine", {"amplitude": 0.004, "frequency": 3.0}),))
    scenario = _light("hold-shake-noslip", load=Signal(), base=base, duration=1.6)
    run = simulate(scenario)
    pred = _open_loop_ft(scenario, stick_model(scenario.contact))
    inertia = 0.102 * 0.004 * (2 * np.pi * 3.0) ** 2  # (M + m) times the base's peak acceleration
    late = run.t > 1.0  # the start-up ringing (base velocity jump at t = 0) has died out
    true = run.ft_true[late] - run.ft_true[late].mean()
    model = pred[late] - pred[late].mean()  # the start-up creep leaves a constant offset in LuGre
    assert 0.5 * np.ptp(true) == pytest.approx(inertia, rel=0.05)  # measured 2.2 %
    assert np.abs(model - true).max() < 0.03 * inertia  # measured 1.1 %
