"""Signal components: values and derivatives by hand, packing for the compiled evaluator."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose

from slipguard.scenario.signals import KIND_CODES, Component, Signal, pack
from slipguard.sim.integrator import signal_eval

PI = math.pi

# (component, [(t, value, derivative), ...]) computed by hand from the table of docs/format.md;
# the derivative is the right-hand one at a kink
HAND: list[tuple[str, Component, list[tuple[float, float, float]]]] = [
    ("constant", Component("constant", {"value": 2.5}), [(-1.0, 2.5, 0.0), (0.0, 2.5, 0.0), (7.0, 2.5, 0.0)]),
    (
        "step",
        Component("step", {"time": 0.3, "value": -2.0}),
        [(0.0, 0.0, 0.0), (0.2999, 0.0, 0.0), (0.3, -2.0, 0.0), (5.0, -2.0, 0.0)],
    ),
    (
        "ramp-default",
        Component("ramp", {"rate": 1.5}),
        [(-0.5, 0.0, 0.0), (0.0, 0.0, 1.5), (2.0, 3.0, 1.5), (100.0, 150.0, 1.5)],
    ),
    (
        "ramp-window",
        Component("ramp", {"rate": 2.0, "start": 0.5, "stop": 1.5}),
        [(0.2, 0.0, 0.0), (0.5, 0.0, 2.0), (1.0, 1.0, 2.0), (1.5, 2.0, 0.0), (3.0, 2.0, 0.0)],
    ),
    (
        "ramp-negative",
        Component("ramp", {"rate": -4.0, "start": 1.0, "stop": 1.25}),
        [(0.0, 0.0, 0.0), (1.125, -0.5, -4.0), (2.0, -1.0, 0.0)],
    ),
    (
        "sine-default",
        Component("sine", {"amplitude": 3.0, "frequency": 0.25}),
        # 2*pi*0.25*t = pi/2 * t
        [(-0.1, 0.0, 0.0), (0.0, 0.0, 3.0 * PI / 2), (1.0, 3.0, 0.0), (2.0, 0.0, -3.0 * PI / 2), (3.0, -3.0, 0.0)],
    ),
    (
        "sine-phase-start",
        Component("sine", {"amplitude": 0.5, "frequency": 2.0, "phase": PI / 6, "start": 0.25}),
        [
            (0.1, 0.0, 0.0),
            (0.25, 0.25, 0.5 * 4 * PI * math.cos(PI / 6)),
            (0.375, 0.5 * math.cos(PI / 6), -0.5 * 4 * PI * 0.5),
        ],
    ),
    (
        "table",
        Component("table", {"t": (0.0, 1.0, 3.0), "value": (0.0, 2.0, -2.0)}),
        [
            (-1.0, 0.0, 0.0),
            (0.0, 0.0, 2.0),
            (0.5, 1.0, 2.0),
            (1.0, 2.0, -2.0),
            (2.0, 0.0, -2.0),
            (3.0, -2.0, 0.0),
            (5.0, -2.0, 0.0),
        ],
    ),
    ("table-one-point", Component("table", {"t": (1.0,), "value": (0.7,)}), [(0.0, 0.7, 0.0), (2.0, 0.7, 0.0)]),
]


@pytest.mark.parametrize(("comp", "points"), [h[1:] for h in HAND], ids=[h[0] for h in HAND])
def test_component_by_hand(comp, points):
    t = np.array([p[0] for p in points])
    assert_allclose(comp.value(t), [p[1] for p in points], rtol=1e-14, atol=1e-15)
    assert_allclose(comp.derivative(t), [p[2] for p in points], rtol=1e-14, atol=1e-14)
    # scalar times give the same as arrays
    for ti, v, d in points:
        assert_allclose(comp.value(ti), v, rtol=1e-14, atol=1e-15)
        assert_allclose(comp.derivative(ti), d, rtol=1e-14, atol=1e-14)


@pytest.mark.parametrize(("comp", "points"), [h[1:] for h in HAND], ids=[h[0] for h in HAND])
def test_compiled_component_by_hand(comp, points):
    comps, table = pack(Signal((comp,)))
    for ti, v, d in points:
        val, d1, _ = signal_eval(comps, table, ti, ti)
        assert_allclose(val, v, rtol=1e-14, atol=1e-15)
        assert_allclose(d1, d, rtol=1e-14, atol=1e-14)


def test_sine_second_derivative():
    amp, freq, phase, start = 0.4, 3.0, 0.3, 0.1
    comps, table = pack(
        Signal((Component("sine", {"amplitude": amp, "frequency": freq, "phase": phase, "start": start}),))
    )
    w = 2 * PI * freq
    for t in np.linspace(0.1, 2.0, 37):
        _, _, d2 = signal_eval(comps, table, t, t)
        assert_allclose(d2, -amp * w * w * math.sin(w * (t - start) + phase), rtol=1e-12, atol=1e-12)
    assert signal_eval(comps, table, 0.05, 0.05) == (0.0, 0.0, 0.0)


def test_derivative_matches_finite_difference_between_kinks():
    sig = Signal(
        (
            Component("ramp", {"rate": 2.0, "start": 0.5, "stop": 1.5}),
            Component("sine", {"amplitude": 0.5, "frequency": 2.0, "phase": 0.3, "start": 0.25}),
            Component("table", {"t": (0.0, 1.0, 3.0), "value": (0.0, 2.0, -2.0)}),
            Component("constant", {"value": 1.0}),
        )
    )
    t = np.array([0.3, 0.7, 1.2, 1.7, 2.4, 3.3])  # away from every kink
    h = 1e-6
    fd = (sig(t + h) - sig(t - h)) / (2 * h)
    assert_allclose(sig.derivative(t), fd, rtol=1e-7, atol=1e-7)


def test_signal_is_the_sum_of_its_components():
    a = Component("ramp", {"rate": 2.0, "start": 0.5})
    b = Component("sine", {"amplitude": 1.0, "frequency": 1.0})
    c = Component("step", {"time": 0.7, "value": 3.0})
    sig = Signal((a, b, c))
    t = np.linspace(-0.5, 2.0, 101)
    assert_allclose(sig(t), a.value(t) + b.value(t) + c.value(t), rtol=1e-15, atol=0)
    assert_allclose(sig.derivative(t), a.derivative(t) + b.derivative(t), rtol=1e-15, atol=0)


def test_empty_signal_is_its_default():
    t = np.linspace(0.0, 1.0, 5)
    assert_allclose(Signal()(t), 0.0, atol=0)
    assert_allclose(Signal(default=1.0)(t), 1.0, atol=0)
    assert_allclose(Signal(default=1.0).derivative(t), 0.0, atol=0)
    comps, table = pack(Signal(default=1.0))
    assert comps.shape == (1, 6)
    assert signal_eval(comps, table, 0.3, 0.3) == (1.0, 0.0, 0.0)


# --- packing: compiled evaluation equals the numpy one --------------------------------------------

MIXED = Signal(
    (
        Component("constant", {"value": -0.3}),
        Component("step", {"time": 0.2, "value": 1.5}),
        Component("ramp", {"rate": 2.0, "start": 0.1, "stop": 0.6}),
        Component("ramp", {"rate": -0.5}),
        Component("sine", {"amplitude": 0.7, "frequency": 4.0, "phase": 1.1, "start": 0.05}),
        Component("table", {"t": (0.0, 0.3, 0.35, 0.9), "value": (1.0, 1.0, 0.4, 2.0)}),
        Component("table", {"t": (0.5, 0.55), "value": (0.0, -1.0)}),
    )
)


def _random_signal(rng: np.random.Generator) -> Signal:
    comps = []
    for _ in range(rng.integers(1, 6)):
        kind = rng.choice(list(KIND_CODES))
        if kind == "constant":
            comps.append(Component(kind, {"value": rng.normal()}))
        elif kind == "step":
            comps.append(Component(kind, {"time": rng.uniform(0, 1), "value": rng.normal()}))
        elif kind == "ramp":
            start = rng.uniform(0, 0.5)
            stop = start + rng.uniform(0, 1) if rng.random() < 0.5 else math.inf
            comps.append(Component(kind, {"rate": rng.normal(), "start": start, "stop": stop}))
        elif kind == "sine":
            comps.append(
                Component(
                    kind,
                    {
                        "amplitude": rng.normal(),
                        "frequency": rng.uniform(0, 10),
                        "phase": rng.uniform(-3, 3),
                        "start": rng.uniform(0, 0.5),
                    },
                )
            )
        else:
            n = int(rng.integers(1, 6))
            tt = np.cumsum(rng.uniform(0.01, 0.4, n)) - 0.1
            comps.append(Component(kind, {"t": tuple(tt), "value": tuple(rng.normal(size=n))}))
    return Signal(tuple(comps))


def _check_packed(sig: Signal, times: np.ndarray) -> None:
    comps, table = pack(sig)
    vals = np.array([signal_eval(comps, table, t, t)[0] for t in times])
    ders = np.array([signal_eval(comps, table, t, t)[1] for t in times])
    assert_allclose(vals, sig(times), rtol=1e-12, atol=1e-12)
    assert_allclose(ders, sig.derivative(times), rtol=1e-12, atol=1e-12)


def test_packed_mixed_signal_on_grid_and_breakpoints():
    times = np.concatenate([np.linspace(-0.2, 1.5, 1001), MIXED.breakpoints()])
    _check_packed(MIXED, times)


@pytest.mark.parametrize("seed", range(20))
def test_packed_random_signals(seed):
    rng = np.random.default_rng(seed)
    sig = _random_signal(rng)
    times = np.concatenate([rng.uniform(-0.3, 2.0, 300), sig.breakpoints()])
    _check_packed(sig, times)


def test_pack_layout():
    comps, table = pack(MIXED)
    assert comps.shape == (7, 6)
    assert list(comps[:, 0]) == [0, 1, 2, 2, 3, 4, 4]
    # tables: t then value, concatenated; rows hold [4, offset, length]
    assert list(comps[5, 1:3]) == [0, 4]
    assert list(comps[6, 1:3]) == [8, 2]
    assert_allclose(table, [0.0, 0.3, 0.35, 0.9, 1.0, 1.0, 0.4, 2.0, 0.5, 0.55, 0.0, -1.0], rtol=0, atol=0)
    assert comps[3, 3] == math.inf  # an open ramp keeps stop = inf


def test_steps_switch_on_the_segment_time():
    """A step at a segment boundary belongs to the segment after it (tseg decides)."""
    comps, table = pack(Signal((Component("step", {"time": 0.5, "value": 2.0}),)))
    assert signal_eval(comps, table, 0.5, 0.49)[0] == 0.0  # segment before the step: its end sees 0
    assert signal_eval(comps, table, 0.5, 0.51)[0] == 2.0
    comps, table = pack(Signal((Component("ramp", {"rate": 3.0, "start": 0.5, "stop": 1.0}),)))
    assert signal_eval(comps, table, 0.5, 0.49)[1] == 0.0
    assert signal_eval(comps, table, 0.5, 0.51)[1] == 3.0
    assert signal_eval(comps, table, 1.0, 0.99)[1] == 3.0


# --- breakpoints ------------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("comp", "expected"),
    [
        (Component("constant", {"value": 1.0}), ()),
        (Component("step", {"time": 0.4, "value": 1.0}), (0.4,)),
        (Component("ramp", {"rate": 1.0}), (0.0,)),
        (Component("ramp", {"rate": 1.0, "start": 0.2, "stop": 0.9}), (0.2, 0.9)),
        (Component("sine", {"amplitude": 1.0, "frequency": 1.0, "start": 0.3}), (0.3,)),
        (Component("table", {"t": (0.0, 0.5, 2.0), "value": (1.0, 2.0, 3.0)}), (0.0, 0.5, 2.0)),
    ],
)
def test_component_breakpoints(comp, expected):
    assert comp.breakpoints() == expected


def test_signal_breakpoints_sorted_and_unique():
    sig = Signal(
        (
            Component("step", {"time": 0.5, "value": 1.0}),
            Component("ramp", {"rate": 1.0, "start": 0.2, "stop": 0.5}),
            Component("table", {"t": (0.1, 0.2), "value": (0.0, 1.0)}),
        )
    )
    assert sig.breakpoints() == (0.1, 0.2, 0.5)
    assert Signal().breakpoints() == ()


def test_is_constant():
    assert Signal().is_constant
    assert Signal((Component("constant", {"value": 2.0}),)).is_constant
    assert not Signal((Component("ramp", {"rate": 0.0}),)).is_constant


@pytest.mark.parametrize(
    ("kind", "params", "match"),
    [
        ("square", {}, "unknown signal kind"),
        ("ramp", {}, "needs rate"),
        ("sine", {"amplitude": 1.0}, "needs frequency"),
    ],
)
def test_component_rejects_bad_kinds(kind, params, match):
    with pytest.raises(ValueError, match=match):
        Component(kind, params)


def test_pack_inputs_keeps_each_signal_in_its_slot():
    """The integrator's one input table: each signal's rows, evaluated alone, give that signal."""
    from slipguard.sim.integrator import pack_inputs

    base = Signal(
        (
            Component("sine", {"amplitude": 1e-3, "frequency": 2.0}),
            Component("table", {"t": (0.0, 0.5), "value": (0.0, 1e-3)}),
        )
    )
    load = Signal((Component("table", {"t": (0.1, 0.2, 0.4), "value": (0.0, 1.0, -1.0)}),))
    grip = MIXED
    mu = Signal(default=1.0)
    rows, table = pack_inputs((base, load, grip, mu))
    times = np.linspace(-0.1, 1.2, 301)
    for slot, sig in zip((0, 3, 5, 7), (base, load, grip, mu), strict=True):
        mine = rows[rows[:, 0] == slot, 1:]
        vals = np.array([signal_eval(mine, table, t, t)[:2] for t in times])
        assert_allclose(vals[:, 0], sig(times), rtol=1e-12, atol=1e-15, err_msg=f"slot {slot}")
        assert_allclose(vals[:, 1], sig.derivative(times), rtol=1e-12, atol=1e-15, err_msg=f"slot {slot}")


def _dense_minimum(signal, t0, t1, n=2_000_001):
    t = np.linspace(t0, t1, n)
    return float(signal(t).min())


@pytest.mark.parametrize(
    "components",
    [
        [Component("constant", {"value": 1.0}), Component("sine", {"amplitude": 2.0, "frequency": 3.0, "phase": 0.3})],
        [Component("table", {"t": (0.0, 0.4, 0.9), "value": (1.0, -0.5, 2.0)})],
        [Component("step", {"time": 0.7, "value": -3.0}), Component("ramp", {"rate": 2.0, "start": 0.2, "stop": 0.5})],
        [
            Component("sine", {"amplitude": 1.0, "frequency": 7.0, "start": 0.35, "phase": 1.0}),
            Component("constant", {"value": 0.2}),
        ],
    ],
)
def test_minimum_matches_a_dense_grid(components):
    """The minimum at the check times equals a 2-million-point grid's (independent truth) to its resolution."""
    signal = Signal(tuple(components))
    low, at = signal.minimum(0.0, 1.2)
    dense = _dense_minimum(signal, 0.0, 1.2)
    assert low <= dense + 1e-9
    assert low == pytest.approx(dense, abs=1e-6)
    assert float(signal(at)) == pytest.approx(low)
