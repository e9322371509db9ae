"""LuGre friction: steady-state friction of a simulated drag, and the compiled right-hand side,
Jacobian and time derivative against numpy formulas and finite differences."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from slipguard.model.lugre import bristle_rate, friction_force, steady_state_friction, stribeck
from slipguard.scenario import Component, Contact, Scenario, Sensor, Signal
from slipguard.sim import simulate
from slipguard.sim.integrator import pack_contact, rhs_jac

# --- closed forms ----------------------------------------------------------------------------


def test_stribeck_and_steady_state_by_hand():
    fn, mus, mud, nu0, s2 = 2.0, 0.8, 0.6, 1e-3, 0.1
    assert_allclose(stribeck(0.0, fn, mus, mud, nu0), 1.6, rtol=1e-15)
    assert_allclose(stribeck([nu0, -nu0], fn, mus, mud, nu0), 1.2 + 0.4 / math.e, rtol=1e-15)
    assert_allclose(stribeck(1.0, fn, mus, mud, nu0), 1.2, rtol=1e-15)
    assert steady_state_friction(0.0, fn, mus, mud, nu0, s2) == 0.0
    assert_allclose(steady_state_friction(nu0, fn, mus, mud, nu0, s2), 1.2 + 0.4 / math.e + s2 * nu0, rtol=1e-15)
    assert_allclose(steady_state_friction(-0.5, fn, mus, mud, nu0, s2), -1.2 - 0.05, rtol=1e-15)


def test_steady_state_is_the_fixed_point_of_the_bristles():
    """At z = sign(v) s / sigma0 the bristles stop (n = 0) and g = Fss(v)."""
    s0, s1, s2 = 1e4, 10.0, 0.1
    v = np.array([-0.1, -1e-3, -1e-5, 1e-5, 1e-3, 0.1])
    s = stribeck(v, 2.0, 0.8, 0.6, 1e-3)
    z = np.sign(v) * s / s0
    assert_allclose(bristle_rate(v, z, s, s0), 0.0, atol=1e-18)
    assert_allclose(friction_force(v, z, s, s0, s1, s2), steady_state_friction(v, 2.0, 0.8, 0.6, 1e-3, s2), rtol=1e-13)


# --- steady-state friction of a simulated drag ---------------------------------------------------

#: a stiff, well-damped pad: the steady drag is stable (beta exceeds the Stribeck
#: slope) and reached quickly (compliance 2e-5 m/N in series)
DRAG_CONTACT = Contact(
    m=0.002, k=1e5, beta=50.0, M="fixed", sigma0=1e5, sigma1=10.0, sigma2=0.1, mu_s=0.8, mu_d=0.6, nu0=1e-3
)


@pytest.mark.parametrize(
    ("v", "duration"),
    [(1e-5, 3.0), (-1e-5, 3.0), (1e-4, 1.0), (7e-4, 1.0), (1e-3, 1.0), (-1e-3, 1.0), (3e-3, 1.0), (0.05, 0.5)],
)
@pytest.mark.parametrize("mu_scale", [1.0, 0.5])
def test_drag_over_fixed_object_reaches_steady_state_friction(v, duration, mu_scale):
    """Base dragged at v over a fixed object, compliant pad.

    At steady state x2 = xb' = v and dx5/dt = 0, so x5 = sign(v) s(v) / sigma0 and
    g = sigma0 x5 + sigma2 v = Fss(v); the pad's balance k (x1 - xb) + beta (x2 - xb') + g = 0
    gives ft = -Fss(v), with s computed from fn * mu_scale.
    """
    fn = 0.1
    s = Scenario(
        duration=duration,
        contact=DRAG_CONTACT,
        sensor=Sensor(rate=200.0),
        grip=Signal((Component("constant", {"value": fn}),)),
        base=Signal((Component("ramp", {"rate": v}),)),
        mu_scale=Signal((Component("constant", {"value": mu_scale}),)),
    )
    r = simulate(s)
    c = DRAG_CONTACT
    fss = steady_state_friction(v, fn * mu_scale, c.mu_s, c.mu_d, c.nu0, c.sigma2)
    assert_allclose(r.ft_true[-1], -fss, rtol=1e-6)
    assert_allclose(r.x2[-1], v, rtol=1e-6)
    assert_allclose(r.x5[-1], np.sign(v) * stribeck(v, fn * mu_scale, c.mu_s, c.mu_d, c.nu0) / c.sigma0, rtol=1e-6)
    assert_allclose(r.rho[-1], 1.0, rtol=1e-6)  # saturated bristles
    assert_allclose(r.w[-1], v, rtol=1e-6)  # all the relative velocity is gross sliding


def test_steady_state_low_and_high_velocity_limits():
    """v << nu0: Fss -> mu_s fn; v >> nu0: Fss -> mu_d fn + sigma2 v (the two ends of the Stribeck curve)."""
    c, fn = DRAG_CONTACT, 0.1
    lo = steady_state_friction(1e-5, fn, c.mu_s, c.mu_d, c.nu0, c.sigma2)
    hi = steady_state_friction(0.05, fn, c.mu_s, c.mu_d, c.nu0, c.sigma2)
    assert_allclose(lo, c.mu_s * fn, rtol=2e-4)
    assert_allclose(hi, c.mu_d * fn + c.sigma2 * 0.05, rtol=1e-12)


# --- compiled right-hand side against numpy --------------------------------------------------------


def rhs_numpy(y, contact: Contact, u):
    """Right-hand side of docs/format.md's equations with numpy's LuGre formulas."""
    xb, dxb, _, load, _, fn, _, scale, _ = u
    x1, x2, x3, x4, z = y
    if contact.rigid_pad:
        x1, x2 = xb, dxb
    if contact.fixed_object:
        x4 = 0.0  # the object (x3, x4) does not move
    v = x2 - x4
    F = fn * scale
    if F > 0:
        s = float(stribeck(v, F, contact.mu_s, contact.mu_d, contact.nu0))
        g = float(friction_force(v, z, s, contact.sigma0, contact.sigma1, contact.sigma2))
        n = float(bristle_rate(v, z, s, contact.sigma0))
    else:
        g, n = 0.0, math.nan  # no contact: checked separately
    f = np.zeros(5)
    if not contact.rigid_pad:
        f[0] = x2
        f[1] = (-contact.k * (x1 - xb) - contact.beta * (x2 - dxb) - g) / contact.m
    if not contact.fixed_object:
        f[2] = x4
        f[3] = (g + load) / contact.object_mass
    f[4] = n
    return f


def call(contact: Contact, y, u, t: float = 0.3):
    f, jac, ft = np.zeros(5), np.zeros((5, 5)), np.zeros(5)
    rhs_jac(t, np.asarray(y, dtype=float), pack_contact(contact), np.asarray(u, dtype=float), f, jac, ft, True)
    return f, jac, ft


CONTACTS = {
    "compliant-free": Contact(),
    "compliant-fixed": Contact(M="fixed"),
    "rigid-free": Contact(pad="rigid"),
    "stiff-canudas": Contact(
        m=1.0, k=2.0, beta=0.0, M=1.0, sigma0=1e5, sigma1=math.sqrt(1e5), sigma2=0.4, mu_s=1.5, mu_d=1.0, nu0=1e-3
    ),
}


def random_state(rng: np.random.Generator, contact: Contact, regime: str):
    """A state and inputs: 'stuck' (|v| << nu0, bristles inside their limit) or 'sliding'."""
    fn = rng.uniform(0.5, 5.0)
    scale = rng.uniform(0.5, 1.5)
    xb, dxb = rng.normal(0, 1e-3), rng.normal(0, 1e-2)
    x4 = rng.normal(0, 1e-2)
    if regime == "stuck":
        v = rng.choice([-1, 1]) * 10 ** rng.uniform(-7, -4.5)
    else:
        v = rng.choice([-1, 1]) * 10 ** rng.uniform(-3.5, -1)
    if contact.fixed_object:
        x2, x4 = v, 0.0
    elif contact.rigid_pad:
        x2, x4 = dxb, dxb - v
    else:
        x2 = x4 + v
    vrel = x2 - x4
    s = float(stribeck(vrel, fn * scale, contact.mu_s, contact.mu_d, contact.nu0))
    rho = rng.uniform(-0.9, 0.9) if regime == "stuck" else np.sign(vrel) * rng.uniform(0.97, 1.02)
    z = rho * s / contact.sigma0
    x1 = xb + rng.normal(0, 1e-4)
    x3 = rng.normal(0, 1e-2)
    y = np.array([x1, x2, x3, x4, z])
    u = np.array(
        [
            xb,
            dxb,
            rng.normal(0, 1.0),
            rng.normal(0, 2.0),
            rng.normal(0, 5.0),
            fn,
            rng.normal(0, 3.0),
            scale,
            rng.normal(0, 1.0),
        ]
    )
    return y, u, vrel, s


@pytest.mark.parametrize("name", CONTACTS)
@pytest.mark.parametrize("regime", ["stuck", "sliding"])
@pytest.mark.parametrize("seed", range(6))
def test_rhs_equals_numpy_formulas(name, regime, seed):
    contact = CONTACTS[name]
    y, u, _, _ = random_state(np.random.default_rng(seed), contact, regime)
    f, _, _ = call(contact, y, u)
    expected = rhs_numpy(y, contact, u)
    scale = np.maximum(np.abs(expected), 1e-300)
    assert_allclose(f, expected, rtol=1e-11, atol=1e-11 * float(np.max(scale)))


def _fd_steps(contact: Contact, y, vrel: float, s: float) -> np.ndarray:
    hv = 1e-6 * min(abs(vrel), contact.nu0)  # far inside the kink of |v| at 0
    return np.array([1e-10, hv, 1e-10, hv, 1e-6 * s / contact.sigma0])


@pytest.mark.parametrize("name", CONTACTS)
@pytest.mark.parametrize("regime", ["stuck", "sliding"])
@pytest.mark.parametrize("seed", range(6))
def test_jacobian_equals_finite_differences(name, regime, seed):
    contact = CONTACTS[name]
    y, u, vrel, s = random_state(np.random.default_rng(100 + seed), contact, regime)
    f, jac, _ = call(contact, y, u)
    steps = _fd_steps(contact, y, vrel, s)
    fd = np.zeros((5, 5))
    for j in range(5):
        e = np.zeros(5)
        e[j] = steps[j]
        fd[:, j] = (call(contact, y + e, u)[0] - call(contact, y - e, u)[0]) / (2 * steps[j])
    for i in range(5):
        row_scale = max(float(np.max(np.abs(fd[i]))), 1e-300)
        assert_allclose(jac[i], fd[i], rtol=1e-6, atol=1e-6 * row_scale, err_msg=f"row {i}")
    # prescribed states have zero rows and columns
    if contact.rigid_pad:
        assert np.all(jac[:2] == 0) and np.all(jac[:, :2] == 0)
    if contact.fixed_object:
        assert np.all(jac[2:4] == 0) and np.all(jac[:, 2:4] == 0)


def inputs_at(t: float) -> np.ndarray:
    """Smooth inputs with hand-written derivatives: u = [xb, xb', xb'', load, load', fn, fn', scale, scale']."""
    w1, w2, w3, w4 = 2 * math.pi * 3.0, 2 * math.pi * 1.3, 2 * math.pi * 2.0, 2 * math.pi * 0.7
    a = 1e-3
    return np.array(
        [
            a * math.sin(w1 * t),
            a * w1 * math.cos(w1 * t),
            -a * w1 * w1 * math.sin(w1 * t),
            0.5 * math.sin(w2 * t),
            0.5 * w2 * math.cos(w2 * t),
            2.0 + math.sin(w3 * t),
            w3 * math.cos(w3 * t),
            1.0 + 0.3 * math.sin(w4 * t),
            0.3 * w4 * math.cos(w4 * t),
        ]
    )


@pytest.mark.parametrize("name", CONTACTS)
@pytest.mark.parametrize("regime", ["stuck", "sliding"])
@pytest.mark.parametrize("t", [0.05, 0.21, 0.37, 0.81])
def test_time_derivative_equals_finite_difference(name, regime, t):
    contact = CONTACTS[name]
    rng = np.random.default_rng(round(1000 * t))
    u = inputs_at(t)
    y, _, _, _ = random_state(rng, contact, regime)
    # keep the relative velocity away from 0 over t +- h, including the rigid pad's x2 = xb'(t)
    vt = 1e-5 if regime == "stuck" else 3e-3
    if contact.rigid_pad:
        y[3] = u[1] - vt
    elif contact.fixed_object:
        y[1] = vt
    else:
        y[1] = y[3] + vt
    _, _, ft = call(contact, y, u, t)
    h = 1e-7
    fd = (call(contact, y, inputs_at(t + h), t + h)[0] - call(contact, y, inputs_at(t - h), t - h)[0]) / (2 * h)
    scale = max(float(np.max(np.abs(fd))), 1e-300)
    assert_allclose(ft, fd, rtol=1e-5, atol=1e-6 * scale)


@pytest.mark.parametrize("fn", [0.0, -1.0])
@pytest.mark.parametrize("name", CONTACTS)
def test_no_contact(name, fn):
    """fn <= 0: g = 0 and the bristles relax to 0 (dz/dt = -c z, c > 0)."""
    contact = CONTACTS[name]
    y = np.array([1e-4, 0.01, 2e-3, -0.02, 5e-5])
    u = np.array([0.0, 0.0, 0.0, 0.5, 0.0, fn, 0.0, 1.0, 0.0])
    f, jac, ft = call(contact, y, u)
    rate = -f[4] / y[4]
    assert rate > 0
    assert_allclose(call(contact, np.r_[y[:4], -2 * y[4]], u)[0][4], 2 * rate * y[4], rtol=1e-12)  # linear in z
    assert_allclose(jac[4, 4], -rate, rtol=1e-12)
    expected = rhs_numpy(y, contact, u)  # g = 0 there
    assert_allclose(f[:4], expected[:4], rtol=1e-12, atol=1e-12)
    assert_allclose(ft, 0.0, atol=1e-12 * max(1.0, float(np.max(np.abs(f)))))
