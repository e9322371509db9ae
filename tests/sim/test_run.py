"""The Run: unpacking, columns of docs/format.md in order, sample times, CSV/Parquet round trips,
and the derived columns recomputed from the states."""

from __future__ import annotations

import math

import numpy as np
import pytest
from numpy.testing import assert_allclose, assert_array_equal

from slipguard.model.lugre import friction_force, stribeck
from slipguard.scenario import Component, Contact, Scenario, Sensor, Signal
from slipguard.sim import simulate
from slipguard.sim.truth import cumulative_trapezoid

#: the columns of docs/format.md ("Outputs"), in that order
SPEC_COLUMNS = [
    "t",
    "ft",
    "fn",
    "ft_true",
    "fn_true",
    "load",
    "base",
    "x1",
    "x2",
    "x3",
    "x4",
    "x5",
    "v_rel",
    "rho",
    "w",
    "slip_disp",
    "sliding",
    "gross_slip",
]


def sig(*components: Component) -> Signal:
    return Signal(tuple(components))


def ramp_to_slip(duration: float = 1.0, rate: float = 1000.0, **sensor: float) -> Scenario:
    """Default contact, grip 1 N, load ramped at 2 N/s: slides from about 0.4 s."""
    return Scenario(
        duration=duration,
        sensor=Sensor(rate=rate, **sensor),
        grip=sig(Component("constant", {"value": 1.0})),
        load=sig(Component("ramp", {"rate": 2.0})),
        base=sig(Component("sine", {"amplitude": 1e-4, "frequency": 2.0})),
    )


@pytest.fixture(scope="module")
def run():
    return simulate(ramp_to_slip(noise_t=0.01, noise_n=0.01, dropout=0.05, seed=3, resolution=1e-4))


def test_unpacks_as_t_ft_fn(run):
    t, ft, fn = run
    assert t is run.t and ft is run.ft and fn is run.fn
    assert len(run) == len(t) == 1001


def test_columns_in_spec_order(run):
    assert list(run.columns) == SPEC_COLUMNS
    assert list(run.data) == SPEC_COLUMNS
    assert list(run.to_pandas().columns) == SPEC_COLUMNS
    for name in SPEC_COLUMNS:
        assert run[name] is getattr(run, name)
        assert run[name].shape == (len(run),)
    with pytest.raises(AttributeError, match="no column"):
        run.nonexistent  # noqa: B018


def test_sliding_is_zero_or_one(run):
    assert set(np.unique(run.sliding)) <= {0, 1}
    assert run.sliding.any() and not run.sliding.all()  # this run slides for part of the time


@pytest.mark.parametrize(
    ("duration", "rate", "n"),
    [
        (1.0, 1000.0, 1001),
        (0.3, 1000.0, 301),
        (0.3005, 1000.0, 301),
        (0.2999, 1000.0, 300),
        (0.1, 250.0, 26),
        (0.7, 30.0, 22),
        (1.0, 1.0, 2),
    ],
)
def test_sample_times(duration, rate, n):
    s = Scenario(duration=duration, sensor=Sensor(rate=rate), grip=sig(Component("constant", {"value": 1.0})))
    r = simulate(s)
    assert len(r) == n
    assert_allclose(r.t, np.arange(n) / rate, rtol=1e-15, atol=0)
    assert r.t[-1] <= duration + 1e-12
    assert duration - r.t[-1] < 1 / rate


def test_csv_round_trip(run, tmp_path):
    path = tmp_path / "run.csv"
    run.to_csv(path)
    text = path.read_text()
    lines = text.splitlines()
    assert lines[0] == ",".join(SPEC_COLUMNS)
    assert len(lines) == 1 + len(run)
    back = np.genfromtxt(path, delimiter=",", skip_header=1)
    assert back.shape == (len(run), len(SPEC_COLUMNS))
    for j, name in enumerate(SPEC_COLUMNS):
        col = np.asarray(run[name], dtype=float)
        assert_array_equal(np.isnan(back[:, j]), np.isnan(col), err_msg=name)
        ok = ~np.isnan(col)
        assert_allclose(back[ok, j], col[ok], rtol=1e-15, atol=0, err_msg=name)
    # a lost sample is an empty field, in ft and fn
    lost = np.flatnonzero(np.isnan(run.ft))
    assert lost.size > 0
    fields = lines[1 + lost[0]].split(",")
    assert fields[1] == "" and fields[2] == ""
    assert "nan" not in text.lower()
    # sliding is written as 0 / 1
    assert {line.split(",")[16] for line in lines[1:]} == {"0", "1"}


def test_parquet_round_trip(run, tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    path = tmp_path / "run.parquet"
    run.to_parquet(path)
    table = pq.read_table(path)
    assert table.column_names == SPEC_COLUMNS
    for name in SPEC_COLUMNS:
        back = table.column(name).to_numpy(zero_copy_only=False)
        assert_array_equal(back, run[name], err_msg=name)  # NaN compares equal here
    assert np.issubdtype(table.column("sliding").to_numpy().dtype, np.integer)


def test_to_pandas(run):
    df = run.to_pandas()
    assert df.shape == (len(run), len(SPEC_COLUMNS))
    for name in SPEC_COLUMNS:
        assert_array_equal(df[name].to_numpy(), run[name])
    assert_array_equal(run.to_numpy()[:, SPEC_COLUMNS.index("ft_true")], run.ft_true)


def test_no_partial_file_on_failure(run, tmp_path):
    from slipguard.errors import SlipguardError

    with pytest.raises(SlipguardError, match="does not exist"):
        run.to_csv(tmp_path / "missing-folder" / "run.csv")
    assert list(tmp_path.iterdir()) == []


# --- derived columns, recomputed from the states -------------------------------------------


def test_derived_columns_compliant(run):
    s = run.scenario
    c = s.contact
    t = run.t
    assert_allclose(run.load, 2.0 * t, rtol=1e-15)
    assert_allclose(run.base, 1e-4 * np.sin(4 * math.pi * t), rtol=1e-15, atol=1e-20)
    assert_array_equal(run.fn_true, 1.0)
    v = run.x2 - run.x4
    assert_allclose(run.v_rel, v, rtol=1e-15, atol=0)
    # measured tangential force of a compliant pad: k (x1 - xb) + beta (x2 - xb')
    dxb = 1e-4 * 4 * math.pi * np.cos(4 * math.pi * t)
    assert_allclose(run.ft_true, c.k * (run.x1 - run.base) + c.beta * (run.x2 - dxb), rtol=1e-12, atol=1e-12)
    sv = c.mu_d + (c.mu_s - c.mu_d) * np.exp(-((v / c.nu0) ** 2))  # s / fn, fn = 1
    assert_allclose(run.rho, c.sigma0 * np.abs(run.x5) / sv, rtol=1e-12)
    assert_allclose(run.w, c.sigma0 * np.abs(v) * run.x5 / sv, rtol=1e-12, atol=1e-18)
    expected_sliding = (run.rho >= s.truth.utilisation) & (np.abs(run.w) >= s.truth.min_sliding_velocity)
    assert_array_equal(run.sliding, expected_sliding.astype(int))
    dt = 1 / s.sensor.rate
    aw = np.abs(run.w)
    assert_allclose(run.slip_disp, np.concatenate(([0.0], np.cumsum(0.5 * dt * (aw[1:] + aw[:-1])))), rtol=1e-12)
    assert_allclose(run.gross_slip, cumulative_trapezoid(aw * run.sliding, t), rtol=1e-12)
    assert run.slip_disp[0] == 0.0 and run.gross_slip[0] == 0.0
    assert np.all(np.diff(run.slip_disp) >= 0) and np.all(np.diff(run.gross_slip) >= 0)
    assert np.all(run.gross_slip <= run.slip_disp + 1e-15)


def test_derived_columns_rigid_pad():
    c = Contact(pad="rigid")
    s = Scenario(
        duration=0.5,
        contact=c,
        grip=sig(Component("constant", {"value": 2.0})),
        load=sig(Component("sine", {"amplitude": 1.0, "frequency": 3.0})),
        mu_scale=sig(Component("table", {"t": (0.0, 0.5), "value": (1.0, 0.5)})),
    )
    r = simulate(s)
    v = r.x2 - r.x4
    fn_eff = 2.0 * np.interp(r.t, [0.0, 0.5], [1.0, 0.5])
    sv = stribeck(v, fn_eff, c.mu_s, c.mu_d, c.nu0)
    # the measured force of a rigid pad is -g
    assert_allclose(r.ft_true, -friction_force(v, r.x5, sv, c.sigma0, c.sigma1, c.sigma2), rtol=1e-12, atol=1e-12)
    assert_allclose(r.rho, c.sigma0 * np.abs(r.x5) / sv, rtol=1e-12)


def test_events_from_the_sliding_column(run):
    events = run.events()
    assert len(events) >= 1
    onset = np.flatnonzero(run.sliding)[0]
    assert events[0].onset == run.t[onset]


def test_stats(run):
    assert run.stats["steps"] > 0 and run.stats["rejected"] >= 0
