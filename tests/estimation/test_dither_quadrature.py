"""The dither's complex coupling (docs/dither.md, sections 1 and 3): its closed form, its inverse, slow slides."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

import slipguard as sg
from slipguard.estimation.dither import (
    DitherEngine,
    DitherSettings,
    coupling_gain,
    coupling_model,
    detect_dither,
    invert_coupling,
    lockin,
    pad_gain,
    two_component_factor,
)
from slipguard.evaluation.dither_scores import dithered
from slipguard.evaluation.scores import score_detection
from slipguard.model.contact import tangential_force_at
from slipguard.scenario import Contact, Scenario
from slipguard.scenario.signals import Component, Signal
from slipguard.sim.reference import _rhs

RATE = 1000.0
CONTACTS = {
    "free object": Contact(),
    "fixed object": Contact(M="fixed"),
    "rigid pad": Contact(pad="rigid", M=0.5),
    "viscous": Contact(sigma2=2.0, sigma1=30.0),
}


@pytest.mark.parametrize("name", sorted(CONTACTS))
def test_the_inverse_undoes_the_closed_form(name: str) -> None:
    contact = CONTACTS[name]
    mu = np.array([0.1, 0.35, 0.6, 1.2, 2.5])[:, None, None]
    speed = np.array([1e-3, 4e-3, 0.03, 0.3, 3.0])[None, :, None]
    fn = np.array([0.5, 2.0, 6.0])[None, None, :]
    for f in (19.9, 40.3, 71.0):
        c = coupling_model(mu, speed, fn, contact, f)
        mu_back, speed_back = invert_coupling(c, fn, contact, f)
        np.testing.assert_allclose(mu_back, np.broadcast_to(mu, c.shape), rtol=1e-10)
        np.testing.assert_allclose(speed_back, np.broadcast_to(speed, c.shape), rtol=1e-10)
    # stuck (speed 0): no coupling; a reading with no in-phase friction part says no mu
    assert coupling_model(0.6, 0.0, 2.0, contact, 40.0) == 0
    q = np.array([-0.05 - 0.05j, 0.05 + 0.02j])  # (q = c K: Re(1/q) < 0, and Im(1/q) < 0)
    m, v = invert_coupling(q / coupling_gain(contact, 40.0), 2.0, contact, 40.0)
    assert math.isnan(m[0]) and m[1] > 0 and v[1] == math.inf


def _linearised(contact: Contact, speed: float, fn: float, f: float) -> complex:
    """ft / fn at f of the reference solution's equations, linearised by central differences about a steady slide."""
    s = fn * (contact.mu_d + (contact.mu_s - contact.mu_d) * math.exp(-((speed / contact.nu0) ** 2)))
    g = s + contact.sigma2 * speed  # the friction force of the steady slide, N
    z = s / contact.sigma0
    if contact.fixed_object:  # the base drags the pad over the fixed object
        base = Signal((Component("ramp", {"rate": speed}),))
        xb, dxb, y = 0.0, speed, np.array([-g / contact.k if not contact.rigid_pad else 0.0, speed, 0.0, 0.0, z])
    else:  # the object slides off the still pad (v = x2 - x4 > 0)
        base = Signal()
        xb, dxb, y = 0.0, 0.0, np.array([-g / contact.k if not contact.rigid_pad else 0.0, 0.0, 0.0, -speed, z])

    def rhs(grip: float, state: np.ndarray) -> np.ndarray:
        sc = Scenario(duration=1.0, contact=contact, grip=Signal((Component("constant", {"value": grip}),)), base=base)
        return _rhs(sc, 0.5)(0.0, state)

    def ft(grip: float, state: np.ndarray) -> float:
        return tangential_force_at(contact, state, xb, dxb, grip)

    n, eps = len(y), 1e-6
    scale = (1e-3, speed, 1e-3, speed, z)  # (m, m/s, m, m/s, m)
    a, c_out = np.zeros((n, n)), np.zeros(n)
    for i in range(n):
        d = np.zeros(n)
        d[i] = eps * scale[i]
        a[:, i] = (rhs(fn, y + d) - rhs(fn, y - d)) / (2 * d[i])
        c_out[i] = (ft(fn, y + d) - ft(fn, y - d)) / (2 * d[i])
    h = eps * fn
    b_in = (rhs(fn + h, y) - rhs(fn - h, y)) / (2 * h)
    d_out = (ft(fn + h, y) - ft(fn - h, y)) / (2 * h)
    w = 2 * math.pi * f
    x = np.linalg.solve(1j * w * np.eye(n) - a, b_in)
    return complex(c_out @ x + d_out) * (-1.0 if ft(fn, y) < 0 else 1.0)


@pytest.mark.parametrize("name", sorted(CONTACTS))
def test_the_closed_form_is_the_linearised_contact(name: str) -> None:
    # independent of the derivation: the reference solution's own equations, linearised numerically; ft sees the
    # friction through the pad (G_pad).  Fast enough (v >= 10 nu0) that the Stribeck slope, left out, is nil
    contact = CONTACTS[name]
    for speed in (0.01, 0.03, 0.3):
        for f in (19.9, 40.3):
            want = _linearised(contact, speed, 2.0, f) / pad_gain(contact, f)
            got = complex(coupling_model(contact.mu_d, speed, 2.0, contact, f))
            assert abs(got - want) < 1e-5 * abs(want), (speed, f, got, want)
    # the sliding pad's and object's mobility matters: without it (K's numerator) the viscous contact is off
    if name == "viscous":
        bare = contact.mu_d / (1 + 2j * math.pi * 40.3 * contact.mu_d * 2.0 / (contact.sigma0 * 0.03))
        bare *= 1 + 2j * math.pi * 40.3 * contact.sigma1 / contact.sigma0
        assert abs(bare - _linearised(contact, 0.03, 2.0, 40.3) / pad_gain(contact, 40.3)) > 0.05 * abs(bare)


def _steady_slide(speed: float, frequency: float) -> sg.sim.Run:
    """A finger dragged at ``speed`` (m/s) over a fixed surface, 3 N, a 60 mN grip dither, no sensor noise."""
    sc = sg.load_scenario("explore-fn3")
    sc = sc.replace(
        duration=2.5,
        sensor=dataclasses.replace(sc.sensor, noise_t=0.0, noise_n=0.0),
        base=Signal((Component("ramp", {"rate": speed}),)),
    )
    return sg.simulate(dithered(sc, 0.06, frequency))


@pytest.mark.parametrize("speed", [0.003, 0.01, 0.03, 0.1])
def test_the_simulated_lockin_reads_the_closed_form(speed: float) -> None:
    f = 19.9
    run = _steady_slide(speed, f)
    contact = run.scenario.contact
    zt, zn = lockin(run.t, run.ft, run.fn, f, RATE, DitherSettings(bandwidth=2.0))
    late = run.t > 1.8
    c = complex(np.mean(zt[late] * np.conj(zn[late]) / np.abs(zn[late]) ** 2)) / pad_gain(contact, f)
    c *= -1.0 if np.mean(run.ft[late]) < 0 else 1.0
    want = complex(coupling_model(contact.mu_d, speed, 3.0, contact, f))
    assert abs(c - want) < 0.005 * abs(want)  # (the 2 % dither's own nonlinearity)
    mu, v = invert_coupling(c, 3.0, contact, f)
    assert float(v) == pytest.approx(speed, rel=0.01)
    assert float(mu) == pytest.approx(contact.mu_d, rel=0.03)
    # and the in-phase part alone, the method before, is far below mu_d once w T > 1
    if speed <= 0.01:
        assert c.real < 0.25 * contact.mu_d


def test_two_components_are_as_rare_as_one() -> None:
    from scipy.stats import norm

    for h in (2.0, 4.0, 6.0):
        assert math.exp(-(two_component_factor(h) ** 2) / 2) == pytest.approx(norm.sf(h), rel=1e-9)
    # and on simulated noise: |complex Gaussian| beyond h2 sigma as often as one component beyond h sigma
    rng = np.random.default_rng(14)
    z = rng.standard_normal(2_000_000) + 1j * rng.standard_normal(2_000_000)
    assert np.mean(np.abs(z) > two_component_factor(2.0)) == pytest.approx(norm.sf(2.0), rel=0.02)


@pytest.mark.parametrize("name", ["explore-fn1.5", "explore-fn3", "explore-fn4.5"])
def test_slow_slides_are_found_and_their_speed_read(name: str) -> None:
    run = sg.simulate(dithered(sg.load_scenario(name)))
    res = sg.detect(run, run.scenario.contact, method="dither")
    (event,) = run.events()
    assert score_detection(run.t, res.alarm, [event]).detected == 1
    # the in-phase coupling alone, the rule before, misses it: the slide couples in quadrature
    off = sg.detect(run, run.scenario.contact, method="dither", settings=DitherSettings(quadrature=False))
    assert not off.alarm.any()
    # the speed the coupling says, where it says one, against the truth (2.9-3.0 mm/s)
    both = res.sliding & run.sliding.astype(bool) & np.isfinite(res.slip_velocity)
    assert both.sum() > 0.5 * run.sliding.sum()
    err = np.abs(res.slip_velocity[both] / run.v_rel[both] - 1.0)
    assert np.median(err) < 0.15  # (the window lags the ramp up to 3 mm/s; a steady slide reads within 1 %)
    # mu_hat: a slow slide says its speed, not its friction coefficient: NaN, not a wrong number
    assert np.all(np.isnan(res.mu_hat[both]) | (np.abs(res.mu_hat[both] / 0.6 - 1) < 4 * res.mu_std[both]))


@pytest.mark.parametrize("name", ["hold-shake-noslip", "load-steps-noslip", "canon-presliding"])
def test_stuck_contacts_raise_no_alarm(name: str) -> None:
    run = sg.simulate(dithered(sg.load_scenario(name)))
    assert not run.sliding.any()
    res = sg.detect(run, run.scenario.contact, method="dither")
    assert not res.alarm.any()
    assert np.all(res.slip_velocity[np.isfinite(res.slip_velocity)] == 0.0)


def test_the_stream_reads_as_the_batch() -> None:
    run = sg.simulate(dithered(sg.load_scenario("explore-fn3")))
    contact, f = run.scenario.contact, 19.94
    batch = detect_dither(run.t, run.ft, run.fn, contact, RATE, 0.004, f)
    eng = DitherEngine(contact, RATE, 0.004, f)
    n = len(run.t)
    mu, v, d, std, on = np.empty(n), np.empty(n), np.empty(n), np.empty(n), np.zeros(n, dtype=bool)
    for i, (t, ft, fn) in enumerate(zip(run.t, run.ft, run.fn, strict=True)):
        on[i] = eng.update(float(ft), float(fn), 0.0, float(t))[2]
        mu[i], v[i], d[i], std[i] = eng.mu_hat, eng.slip_velocity, eng.slip_displacement, eng.mu_std
    np.testing.assert_array_equal(on, batch.sliding)
    np.testing.assert_allclose(v, batch.slip_velocity, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(mu, batch.mu_hat, rtol=1e-9, atol=1e-12)
    assert on.any()
    # and the one-shot result's columns, the displacement integrated alike (finite: the slide's speed is read)
    res = sg.detect(run, contact, method="dither", dither_frequency=f, noise=0.004)
    np.testing.assert_allclose(d, res.slip_displacement, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(std, res.mu_std, rtol=1e-9, atol=1e-12)
    true_slip = float(np.sum(np.abs(run.v_rel[on])) / RATE)
    assert res.slip_displacement[-1] == pytest.approx(true_slip, rel=0.15)


def test_the_coupling_gain_is_one_for_a_bare_contact() -> None:
    # no damping, no viscous term, a rigid pad on a fixed... : K = 1 exactly when sigma1 = sigma2 = 0
    c = Contact(pad="rigid", M=0.3, sigma1=0.0, sigma2=0.0)
    assert coupling_gain(c, 40.0) == 1.0
    with pytest.raises(sg.errors.EstimationError, match="v_off and v_on"):
        detect_dither(np.arange(10) / RATE, np.zeros(10), np.ones(10), c, RATE, 0.004, 40.0, DitherSettings(v_off=2e-3))


@pytest.mark.parametrize(
    ("coupling", "slides"),
    [(-0.08j, True), (0.08j, False), (0.05 + 0j, False), (-0.08 + 0j, False), (0.3 - 0.05j, True)],
)
def test_only_a_coupling_a_slide_can_make_is_read_as_one(coupling: complex, slides: bool) -> None:
    # a bare contact (rigid pad, no sigma1, no sigma2: K = G_pad = 1), the coupling imposed: ft = 1 + Re(q A e^(jwt))
    # for fn = 2 + Re(A e^(jwt)), 4 mN of noise.  -0.08j lags: a slow slide at w fn / (sigma0 12.5) = 2.0 mm/s.
    # +0.08j leads fn (no slide does), 0.05 in phase is half b_on, -0.08 is no friction: none is a slide
    contact = Contact(pad="rigid", M=0.5, sigma1=0.0, sigma2=0.0)
    f, a = 40.0, 0.06
    rng = np.random.default_rng(7)
    t = np.arange(3000) / RATE
    phasor = a * np.exp(2j * np.pi * f * t)
    fn = 2.0 + phasor.real + 0.004 * rng.standard_normal(t.size)
    ft = 1.0 + (coupling * phasor).real + 0.004 * rng.standard_normal(t.size)
    res = detect_dither(t, ft, fn, contact, RATE, 0.004, f)
    late = t > 0.5
    assert res.tellable[late].mean() > 0.9
    if slides:
        assert res.sliding[late].mean() > 0.95
        if coupling.real == 0:
            speed = 2 * np.pi * f * 2.0 / (contact.sigma0 * abs(1 / coupling))
            assert np.nanmedian(-res.slip_velocity[late]) == pytest.approx(speed, rel=0.1)
            assert np.isnan(res.mu_hat[late]).all()  # its mu is not known to b_on / h
        else:
            assert np.nanmedian(res.mu_hat[late]) == pytest.approx(abs(coupling) ** 2 / coupling.real, rel=0.05)
    else:
        assert not res.sliding.any()
