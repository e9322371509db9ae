"""The break-away reading: a static peak only where one stands above the plateau beyond the noise.

Truth from the simulator's noise-free ``ft_true``, ``fn_true`` and its slip events.
"""

from __future__ import annotations

import math
import tomllib

import numpy as np
import pytest

import slipguard as sg
from slipguard.estimation.exploration import explore, peak_bound
from slipguard.scenario.loader import parse_scenario, resolve

FNS = (1.5, 3.0, 4.5)


def _no_peak(fn: float, seed: int) -> sg.Scenario:
    """explore-fn3 (3 mm/s, no Stribeck peak: the ratio rises straight to mu_d) at ``fn``, another noise seed."""
    doc = tomllib.loads(resolve("explore-fn3")[0])
    doc["grip"][0]["value"], doc["sensor"]["seed"] = fn, seed
    return parse_scenario(doc, f"<no peak, fn {fn}, seed {seed}>")


def _stribeck(fn: float, seed: int) -> sg.Scenario:
    """A stiff mount crept at 0.3 mm/s on the Stribeck curve (s(v) = 0.78) for 1 s, then slid at 5 mm/s (mu_d)."""
    doc = tomllib.loads(resolve("explore-fn3")[0])
    doc["contact"].update(k=2.0e4, beta=5.0, sigma0=1.0e5)
    doc["duration"], doc["grip"][0]["value"], doc["sensor"]["seed"] = 1.7, fn, seed
    doc["base"] = [{"kind": "ramp", "rate": 3e-4}, {"kind": "ramp", "rate": 5e-3 - 3e-4, "start": 1.0}]
    return parse_scenario(doc, f"<Stribeck peak, fn {fn}>")


def test_peak_bound_by_hand() -> None:
    # sigma (sqrt(2 ln N) + z) + sigma sqrt(w / N_p) = 0.001 (sqrt(2 ln 1000) + 3) + 0.001 sqrt(15 / 600)
    assert peak_bound(0.001, 1000, 600, 15) == pytest.approx(0.001 * (3.7169221888498383 + 3.0 + 0.15811388300841897))


def test_no_peak_reads_the_plateau_at_the_onset_of_sliding() -> None:
    """Without a Stribeck peak mu_hat is mu_d (no max-of-noise bias), read where the ratio reaches the plateau.

    Measured (seeds 1000-1002): each run's ratio 0.9-1.1 standard errors of its plateau mean below the true
    plateau (the largest smoothed ratio, the old reading, is 0.08-0.31 % = 12-25 of them above); mu_hat
    0.0005 % off the truth; the break-away 2-17 ms before the true ratio reaches the same band (0.28, 0.60, 0.92 s
    at 1.5, 3, 4.5 N; the simulator's onsets 0.22, 0.45, 0.67 s: LuGre closes on the plateau asymptotically, and
    the less noise the later the ratio is within it). Tolerances: 4 standard errors, 40 ms.
    """
    runs = [sg.simulate(_no_peak(fn, 1000 + i)) for i, fn in enumerate(FNS)]
    est = explore(runs)
    plateaus, ses = [], []
    for p, run in zip(est.points, runs, strict=True):
        true = np.abs(run.ft_true) / run.fn_true
        ev = run.events()[0]
        idx = np.flatnonzero((run.t >= ev.onset) & (run.t <= ev.end))
        plateau = float(true[idx[len(idx) // 2 :]].mean())
        # standard error of the plateau's mean ratio from the sensor's noise (white, noise_t = noise_n)
        sensor = run.scenario.sensor
        se = (
            math.hypot(sensor.noise_t, plateau * sensor.noise_n)
            / float(np.mean(run.fn_true))
            / math.sqrt(len(idx) // 2)
        )
        assert not p.peak_resolved
        assert 0 < p.peak_bound and p.peak_excess < p.peak_bound
        assert abs(p.ratio - plateau) < 4 * se
        knee = float(run.t[np.flatnonzero(true >= plateau - p.peak_bound)[0]])  # the same band on the truth
        assert abs(p.t - knee) < 0.040
        assert ev.onset - 0.05 < p.t < ev.onset + 0.35 < run.t[-1] - 0.4  # near the onset, far from the last sample
        plateaus.append(plateau)
        ses.append(se)
    mu_true = float(np.sum(np.square(FNS) * np.array(plateaus)) / np.sum(np.square(FNS)))
    # the slope's standard error: sqrt(sum fn^4 se^2) / sum fn^2
    se_mu = float(np.sqrt(np.sum(np.power(FNS, 4) * np.square(ses))) / np.sum(np.square(FNS)))
    assert est.mu == pytest.approx(mu_true, abs=4 * se_mu)
    assert est.mu == pytest.approx(est.mu_d, rel=1e-4)


def test_a_stribeck_peak_is_resolved_and_read() -> None:
    """With mu_s above mu_d the break-away is the static peak, before the slide, at the truth's peak ratio.

    Measured: each run's peak 0.76-1.7 % below the true largest |ft|/fn (the 15 ms smoothing trims a peak that is
    partly the damping transient of the velocity step), mu_hat 0.87 % below the truth's slope; the peak read
    8 ms before the true one at 3 and 4.5 N and 0.21 s before it at 1.5 N (the creep at s(v) = 0.78 is a flat
    top there, where the noise picks the sample). Tolerances: 4 % per run, 2.5 % on mu_hat, 0.25 s.
    """
    runs = [sg.simulate(_stribeck(fn, seed)) for seed, fn in enumerate(FNS)]
    est = explore(runs)
    peaks = []
    for p, run in zip(est.points, runs, strict=True):
        true = np.abs(run.ft_true) / run.fn_true
        k = int(np.argmax(true))
        assert p.peak_resolved and p.peak_excess > 10 * p.peak_bound
        assert p.ratio == pytest.approx(float(true[k]), rel=0.04)
        assert -0.25 < p.t - float(run.t[k]) <= 0.02
        assert p.t < run.events()[0].onset + 0.02
        peaks.append(float(true[k]))
    fn = np.array(FNS)
    assert est.mu == pytest.approx(float(np.sum(fn**2 * np.array(peaks)) / np.sum(fn**2)), rel=0.025)
