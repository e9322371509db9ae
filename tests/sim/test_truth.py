"""Ground truth of docs/format.md on hand-made arrays: rho, w, sliding, integrals, slip events."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal
from scipy.integrate import cumulative_trapezoid as scipy_cumtrapz

from slipguard.model.lugre import bristle_rate
from slipguard.scenario.schema import Truth
from slipguard.sim.truth import (
    SlipEvent,
    cumulative_trapezoid,
    sliding_flags,
    slip_events,
    utilisation_and_sliding_velocity,
)

SIGMA0 = 1.0e4


def test_rho_and_w_by_hand():
    # s = 1.6 N: saturation at z = s / sigma0 = 1.6e-4 m
    v = np.array([0.0, 0.01, -0.02, 0.01, 0.005])
    z = np.array([0.8e-4, 1.6e-4, -1.6e-4, -0.4e-4, 3.2e-4])
    s = np.full(5, 1.6)
    rho, w = utilisation_and_sliding_velocity(v, z, s, SIGMA0)
    assert_allclose(rho, [0.5, 1.0, 1.0, 0.25, 2.0], rtol=1e-14)
    assert_allclose(w, [0.0, 0.01, -0.02, -0.0025, 0.01], rtol=1e-14, atol=1e-18)


def test_v_rel_splits_into_bristle_rate_and_w():
    """v_rel = dx5/dt + w, whatever the state (docs/format.md, column w)."""
    rng = np.random.default_rng(0)
    v = rng.normal(0, 0.01, 1000)
    s = rng.uniform(0.1, 5.0, 1000)
    z = rng.uniform(-1.5, 1.5, 1000) * s / SIGMA0
    _, w = utilisation_and_sliding_velocity(v, z, s, SIGMA0)
    assert_allclose(bristle_rate(v, z, s, SIGMA0) + w, v, rtol=1e-12, atol=1e-17)


def test_no_contact_is_full_utilisation_and_all_sliding():
    v = np.array([0.01, -0.3, 0.0])
    z = np.array([1e-4, 0.0, 2e-4])
    s = np.array([0.0, -1.0, 0.0])
    rho, w = utilisation_and_sliding_velocity(v, z, s, SIGMA0)
    assert_array_equal(rho, 1.0)
    assert_array_equal(w, v)


@pytest.mark.parametrize(
    ("rho", "w", "expected"),
    [
        ([0.95, 0.9499, 1.2, 0.99, 0.99, 0.96], [1e-3, 1.0, 5e-3, 0.99e-3, -2e-3, -1e-3], [1, 0, 1, 0, 1, 1]),
        ([0.0, 1.0], [0.0, 0.0], [0, 0]),
    ],
)
def test_sliding_flags(rho, w, expected):
    flags = sliding_flags(np.array(rho), np.array(w), Truth(utilisation=0.95, min_sliding_velocity=1e-3))
    assert_array_equal(flags, expected)
    assert flags.dtype == np.int8


def test_sliding_flags_follow_truth_parameters():
    rho, w = np.array([0.8, 0.8, 0.99]), np.array([5e-4, 2e-4, 2e-4])
    assert_array_equal(sliding_flags(rho, w, Truth(utilisation=0.8, min_sliding_velocity=3e-4)), [1, 0, 0])
    assert_array_equal(sliding_flags(rho, w, Truth(utilisation=1.0, min_sliding_velocity=0.0)), [0, 0, 0])


def test_cumulative_trapezoid_by_hand():
    t = np.array([0.0, 0.5, 1.0, 2.0])
    y = np.array([0.0, 2.0, 2.0, 0.0])
    assert_allclose(cumulative_trapezoid(y, t), [0.0, 0.5, 1.5, 2.5], rtol=1e-15)
    assert_array_equal(cumulative_trapezoid(np.array([3.0]), np.array([0.0])), [0.0])


def test_cumulative_trapezoid_matches_scipy():
    rng = np.random.default_rng(1)
    t = np.cumsum(rng.uniform(1e-3, 2e-3, 500)) - 1e-3
    y = rng.normal(size=500)
    assert_allclose(cumulative_trapezoid(y, t), scipy_cumtrapz(y, t, initial=0.0), rtol=1e-12, atol=1e-15)


def test_cumulative_trapezoid_is_exact_for_linear_functions():
    t = np.linspace(0.0, 2.0, 201)
    assert_allclose(cumulative_trapezoid(3.0 * t + 1.0, t), 1.5 * t**2 + t, rtol=1e-13, atol=1e-15)


# --- slip events ----------------------------------------------------------------------------------

RATE = 1000.0
TRUTH = Truth(min_event=0.005, merge_gap=0.02)


def flags_with(runs: list[tuple[int, int]], n: int = 1000) -> tuple[np.ndarray, np.ndarray]:
    """Sample times i / RATE and flags that are 1 on the inclusive sample ranges ``runs``."""
    f = np.zeros(n, dtype=np.int8)
    for a, b in runs:
        f[a : b + 1] = 1
    return np.arange(n) / RATE, f


def events_as_samples(events: list[SlipEvent]) -> list[tuple[int, int]]:
    return [(round(e.onset * RATE), round(e.end * RATE)) for e in events]


@pytest.mark.parametrize(
    ("runs", "expected"),
    [
        ([], []),
        ([(100, 150)], [(100, 150)]),
        ([(0, 10)], [(0, 10)]),  # sliding from the first sample
        ([(990, 999)], [(990, 999)]),  # to the last
        ([(100, 104)], []),  # lasts 4 ms < min_event
        ([(100, 105)], [(100, 105)]),  # lasts exactly min_event: kept
        ([(100, 100)], []),  # one sample lasts 0 s
        ([(100, 150), (160, 200)], [(100, 200)]),  # gap 10 ms < merge_gap: joined
        ([(100, 150), (169, 200)], [(100, 200)]),  # gap 19 ms: joined
        ([(100, 150), (170, 200)], [(100, 150), (170, 200)]),  # gap of exactly merge_gap: not under it
        ([(100, 150), (300, 400)], [(100, 150), (300, 400)]),
        # short runs merged into one long enough event
        ([(100, 101), (110, 111), (120, 121)], [(100, 121)]),
        # a short run far from others is dropped, the others kept
        ([(100, 200), (500, 502), (700, 800)], [(100, 200), (700, 800)]),
        # chains: each gap under merge_gap, the whole span much longer
        ([(100, 110), (125, 135), (150, 160), (175, 185)], [(100, 185)]),
    ],
)
def test_slip_events(runs, expected):
    t, f = flags_with(runs)
    events = slip_events(t, f, TRUTH)
    assert events_as_samples(events) == expected
    for e in events:  # onset and end are sample times
        assert e.onset in t and e.end in t
        assert e.duration == pytest.approx(e.end - e.onset)


@pytest.mark.parametrize("start", range(0, 900, 7))
def test_gap_of_exactly_merge_gap_never_merges(start):
    """A tie must not depend on the rounding of i / rate (20 samples at 1 kHz = merge_gap)."""
    t, f = flags_with([(start, start + 10), (start + 30, start + 40)])
    assert len(slip_events(t, f, TRUTH)) == 2
    t, f = flags_with([(start, start + 10), (start + 29, start + 40)])
    assert len(slip_events(t, f, TRUTH)) == 1


@pytest.mark.parametrize("start", range(0, 900, 7))
def test_event_of_exactly_min_event_is_kept(start):
    t, f = flags_with([(start, start + 5)])
    assert len(slip_events(t, f, TRUTH)) == 1
    t, f = flags_with([(start, start + 4)])
    assert slip_events(t, f, TRUTH) == []


def test_merge_gap_and_min_event_parameters():
    t, f = flags_with([(100, 110), (150, 160)])
    assert len(slip_events(t, f, Truth(min_event=0.005, merge_gap=0.05))) == 1
    assert len(slip_events(t, f, Truth(min_event=0.005, merge_gap=0.0))) == 2
    assert slip_events(t, f, Truth(min_event=0.011, merge_gap=0.0)) == []
    # min_event = 0 keeps single samples
    t, f = flags_with([(100, 100)])
    assert events_as_samples(slip_events(t, f, Truth(min_event=0.0, merge_gap=0.0))) == [(100, 100)]


def test_slip_events_accept_bool_and_float_flags():
    t, f = flags_with([(100, 150)])
    assert slip_events(t, f.astype(bool), TRUTH) == slip_events(t, f.astype(float), TRUTH) == [SlipEvent(0.1, 0.15)]
