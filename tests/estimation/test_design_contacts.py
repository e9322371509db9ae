"""Any plausible contact builds a detector (issue 11, item 5).

Random contacts in the box m 0.5-10 g, k 300-2e4 N/m, beta 0.2-10 N s/m,
M 20 g-1 kg or fixed, sigma0 2e3-1e7 N/m, sigma1 0-600 N s/m, sigma2 0-1,
mu_s 0.3-1.4, sampled at 100 Hz-10 kHz: the detector builds, finds the slip
of a load ramp (a base ramp on a fixed object) and gives no NaN.  Where the
model is reduced, the reduced model is checked against the full one.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from slipguard.errors import EstimationError
from slipguard.estimation.detector import DetectorSettings, _Design, _design, detect
from slipguard.estimation.kalman import steady_state
from slipguard.estimation.stick_model import FAST_LIMIT, discretise, reduce_fast, stick_model
from slipguard.evaluation.scores import EARLY, rising_edges, score_detection
from slipguard.scenario import Contact, load_scenario
from slipguard.scenario.signals import Component, Signal
from slipguard.sim import simulate


def _log_uniform(rng: np.random.Generator, lo: float, hi: float) -> float:
    return float(np.exp(rng.uniform(np.log(lo), np.log(hi))))


def _draw(rng: np.random.Generator) -> tuple[Contact, float]:
    mu_s = float(rng.uniform(0.3, 1.4))
    contact = Contact(
        m=_log_uniform(rng, 5e-4, 1e-2),
        k=_log_uniform(rng, 300.0, 2e4),
        beta=_log_uniform(rng, 0.2, 10.0),
        M="fixed" if rng.random() < 0.25 else _log_uniform(rng, 0.02, 1.0),
        sigma0=_log_uniform(rng, 2e3, 1e7),
        sigma1=float(rng.uniform(0.0, 600.0)),
        sigma2=float(rng.uniform(0.0, 1.0)),
        mu_s=mu_s,
        mu_d=0.75 * mu_s,
    )
    return contact, _log_uniform(rng, 100.0, 1e4)


def _slip_scenario(contact: Contact, rate: float):  # type: ignore[no-untyped-def]
    """ramp-to-slip on this contact: fn 2 N, the load ramped at 1 N/s, or on a fixed
    object the base, at rest until 0.3 s, ramped (at least 5 mm/s) so that the pad's spring reaches
    the friction limit within ~1 s."""
    doc = load_scenario("ramp-to-slip")
    sensor = dataclasses.replace(doc.sensor, rate=rate)
    if not contact.fixed_object:
        return doc.replace(contact=contact, sensor=sensor)
    k_eff = contact.k * contact.sigma0 / (contact.k + contact.sigma0)
    speed = max(contact.mu_s * 2.0 / k_eff, 0.005)
    return doc.replace(
        contact=contact, sensor=sensor, load=Signal(), base=Signal((Component("ramp", {"rate": speed, "start": 0.3}),))
    )


def _check_contact(contact: Contact, rate: float) -> bool | None:
    """Build, run, check for NaN and false alarms; whether the slip is found (None: the run has no slip event)."""
    run = simulate(_slip_scenario(contact, rate))
    res = detect(run, contact, mu=0.98 * contact.mu_d)
    assert np.isfinite(res.residual).all(), (contact, rate)
    assert np.isfinite(res.statistic).all(), (contact, rate)
    events = run.events()
    if not events:  # a stiff fixed contact can stick-slip in episodes shorter than a slip event
        assert not res.alarm[run.t < 0.3].any(), (contact, rate)
        return None
    # an alarm before the first onset is false unless it announces it: at a low rate the CUSUM can
    # see the pre-sliding that precedes the truth's 1 mm/s threshold by a few samples
    early = events[0].onset - max(EARLY, 20.0 / rate)
    edges = run.t[rising_edges(res.alarm)]
    assert not (edges < early).any(), (contact, rate, edges[:3], events[0])
    return score_detection(run.t, res.alarm, events).detected == len(events)


@pytest.mark.parametrize("seed", range(4))
def test_random_contacts_build_and_find_the_slip(seed: int) -> None:
    contact, rate = _draw(np.random.default_rng(1000 + seed))
    assert _check_contact(contact, rate) is not False, (contact, rate)


@pytest.mark.slow
def test_many_random_contacts_build_and_find_the_slip() -> None:
    # every draw builds, gives no NaN and no false alarm; a heavy object creeping into a slide
    # at the kinetic level (its force on the sensor keeps rising smoothly, see docs/detection.md)
    # can go unseen, so the slip is required in at least 36 of the 40 draws
    rng = np.random.default_rng(2000)
    missed = [draw for draw in (_draw(rng) for _ in range(40)) if _check_contact(*draw) is False]
    assert len(missed) <= 4, missed


@pytest.mark.parametrize(
    ("changes", "rate"),
    [
        ({"sigma1": 100.0}, 1000.0),  # the default contact, a damped pad
        ({"sigma0": 1e6}, 1000.0),
        ({"sigma0": 1e7, "sigma1": 300.0, "m": 5e-4}, 1000.0),  # stiff bristles
        ({}, 250.0),
        ({"M": "fixed", "sigma1": 300.0}, 250.0),
        ({"sigma1": 600.0}, 100.0),
        ({}, 10.0),  # a 10 kHz log read as 10 Hz still builds
    ],
)
def test_contacts_that_used_to_fail_build(changes: dict, rate: float) -> None:
    design = _Design(Contact(**changes), rate, 0.004, 0.5, DetectorSettings())
    assert np.isfinite(design.cst).all()
    assert np.isfinite(design.mats(np.array([1.0 / rate, 1.7 / rate, 30.0]))).all()


def test_the_default_contact_at_1khz_is_not_reduced() -> None:
    full = stick_model(Contact())
    assert reduce_fast(full, 1e-3) is full
    assert _design(Contact(), 1000.0, 0.004, 0.588, DetectorSettings()).model is not None
    assert _Design(Contact(), 1000.0, 0.004, 0.588, DetectorSettings()).model.fast == ()


def _responses(model, dt: float, x0: np.ndarray, vb: float, n: int = 300) -> np.ndarray:  # type: ignore[no-untyped-def]
    dm = discretise(model, dt, np.ones(2))
    x, out = x0.copy(), np.empty(n)
    for i in range(n):
        u = np.array([vb * i * dt, vb])
        out[i] = model.C @ x + model.D @ u
        x = dm.F @ x + dm.B @ u
    return out


@pytest.mark.parametrize(
    ("contact", "rate"),
    [
        (Contact(), 250.0),
        (Contact(sigma1=100.0), 1000.0),
        (Contact(M="fixed", sigma1=300.0), 1000.0),
        (Contact(sigma0=1e7, sigma1=300.0, m=5e-4, M=1.0), 2000.0),
    ],
)
def test_reduced_model_keeps_the_dc_gains_and_the_step_response(contact: Contact, rate: float) -> None:
    full = stick_model(contact)
    dt = 1.0 / rate
    red = reduce_fast(full, dt)
    assert red.fast and all(lam.real * dt < -FAST_LIMIT for lam in red.fast)
    assert red.n < full.n and "load" in red.states and "load_rate" in red.states
    # the same force at rest: per newton of load and per metre of base
    idx = [full.states.index(s) for s in red.states]
    np.testing.assert_allclose(red.equilibrium(1.0, 0.0), full.equilibrium(1.0, 0.0)[idx], rtol=1e-9, atol=1e-12)
    for ft, xb in [(1.0, 0.0), (0.3, 0.002)]:
        x = red.equilibrium(ft, xb)
        assert red.C @ x + red.D @ np.array([xb, 0.0]) == pytest.approx(ft, rel=1e-12, abs=1e-12)
    # the response of ft to a load impulse (a step of the load) and to a base starting to move at 1 mm/s:
    # after the first sample (which the eliminated mode's transient alone spans) the two agree
    for x0f, x0r, vb in [(full.G[:, 0], red.G[:, 0], 0.0), (np.zeros(full.n), np.zeros(red.n), 1e-3)]:
        yf, yr = _responses(full, dt, x0f, vb), _responses(red, dt, x0r, vb)
        tol = 1e-6 * np.abs(yf).max() + 10.0 * np.exp(-FAST_LIMIT) * np.abs(yf).max()
        np.testing.assert_allclose(yr[1:], yf[1:], rtol=0, atol=tol)


def test_scaled_riccati_solution_satisfies_the_equation() -> None:
    # stiff bristles at 1 kHz: the realisation spans 1e-8 m to 1 N
    design = _Design(Contact(sigma0=1e7, sigma1=300.0, m=5e-4), 1000.0, 0.004, 0.5, DetectorSettings())
    dm = design._sampled(design.dt, 0)
    P, K, S = steady_state(dm.F, dm.C, dm.Q, 0.004**2)
    post = P - np.outer(K, K) * S
    np.testing.assert_allclose(dm.F @ post @ dm.F.T + dm.Q, P, rtol=1e-7, atol=1e-9 * np.abs(P).max())
    assert np.abs(np.linalg.eigvals(dm.F - dm.F @ np.outer(K, dm.C))).max() < 1.0


def test_doubling_agrees_with_the_schur_solution() -> None:
    from scipy.linalg import solve_discrete_are

    from slipguard.estimation.kalman import _doubling

    for q in [(10.0, 10.0), (1e-5, 1e-2)]:
        dm = discretise(stick_model(Contact()), 1e-3, np.array(q))
        ref = solve_discrete_are(dm.F.T, dm.C[:, None], dm.Q, np.array([[0.004**2]]))
        np.testing.assert_allclose(_doubling(dm.F, dm.C, dm.Q, 0.004**2), ref, rtol=0, atol=1e-8 * np.abs(ref).max())


def test_a_nearly_undamped_pad_builds_by_doubling() -> None:
    # beyond the box: a pad damper of 0.017 N s/m leaves a mode at 1e-6 e-folds per sample, where the
    # Schur method's reordering fails for the slow filter
    contact = Contact(m=0.00629, k=12062.0, beta=0.0172, M=1.3145, sigma0=1.904e7, sigma1=0.0, sigma2=1.8435)
    design = _Design(contact, 6686.0, 0.0066, 0.5, DetectorSettings())
    for f in range(2):
        dm = design._sampled(design.dt, f)
        P, K, S = steady_state(dm.F, dm.C, dm.Q, 0.0066**2)
        post = P - np.outer(K, K) * S
        np.testing.assert_allclose(dm.F @ post @ dm.F.T + dm.Q, P, rtol=0, atol=1e-8 * np.abs(P).max())
        assert np.abs(np.linalg.eigvals(dm.F - dm.F @ np.outer(K, dm.C))).max() < 1.0


def test_what_remains_impossible_gets_one_message_naming_what_to_check(monkeypatch) -> None:  # type: ignore[no-untyped-def]
    from slipguard.estimation import kalman

    monkeypatch.setattr(kalman, "_solve", lambda *args, **kwargs: None)
    with pytest.raises(EstimationError, match=r"no stabilising solution.*rate 10 Hz.*sample rate.*damping"):
        _Design(Contact(), 10.0, 0.004, 0.5, DetectorSettings())
    dm = discretise(stick_model(Contact()), 1e-3, np.ones(2))
    with pytest.raises(EstimationError, match="measurement-noise variance"):
        steady_state(dm.F, dm.C, dm.Q, 0.0)


def test_detect_reports_the_reduced_modes_and_the_cli_prints_them(tmp_path, capsys) -> None:  # type: ignore[no-untyped-def]
    from slipguard.cli.main import main

    run = simulate(_slip_scenario(Contact(), 250.0))
    res = detect(run, Contact(), mu=0.588)
    assert len(res.fast_modes) == 1 and res.fast_modes[0].real / 250.0 < -FAST_LIMIT
    assert detect(simulate("ramp-to-slip"), Contact(), mu=0.588).fast_modes == ()
    path = tmp_path / "slow.csv"
    run.to_csv(path)
    assert main(["detect", str(path), "--contact", "ramp-to-slip", "--mu", "0.588", "-o", str(tmp_path / "a.csv")]) == 0
    assert "model reduced: 1 mode(s)" in capsys.readouterr().out
