"""Sweeps: parameter names and ranges, points, validity, scores, and determinism on Dask."""

from __future__ import annotations

import functools
import json
import pickle
import warnings
from typing import Any

import numpy as np
import pytest

from slipguard.errors import ScenarioError, SlipguardError
from slipguard.estimation.detector import detect
from slipguard.evaluation import sweep as sw
from slipguard.evaluation.scores import score_detection
from slipguard.evaluation.suite import MU_FACTOR
from slipguard.scenario import Scenario, parse_scenario
from slipguard.sim import simulate

#: a 0.5 s run that slips at about 0.3 s (load ramped at 4 N/s on a 2 N grip)
DOC: dict[str, Any] = {
    "duration": 0.5,
    "contact": {
        "m": 0.002,
        "k": 2000.0,
        "beta": 2.0,
        "M": 0.1,
        "sigma0": 1.0e4,
        "sigma1": 10.0,
        "sigma2": 0.1,
        "mu_s": 0.8,
        "mu_d": 0.6,
        "nu0": 1.0e-3,
    },
    "sensor": {"rate": 1000.0, "noise_t": 0.004, "noise_n": 0.004, "seed": 7},
    "load": [{"kind": "ramp", "rate": 4.0}],
    "grip": [{"kind": "constant", "value": 2.0}],
}
VARY = ["mu_s=0.7:0.9:2", "noise_t=0.002:0.006:2"]
TIMEOUT = 120.0


@pytest.fixture(scope="module")
def scenario() -> Scenario:
    return parse_scenario(DOC, "short.toml")


@pytest.fixture(scope="module")
def serial(scenario: Scenario) -> sw.SweepResult:
    return sw.sweep(scenario, VARY, seed=3, workers=0, progress=False)


# ---------------------------------------------------------------- names and ranges


@pytest.mark.parametrize(
    ("name", "dotted"),
    [
        ("mu_s", "contact.mu_s"),
        ("contact.mu_s", "contact.mu_s"),
        ("noise_t", "sensor.noise_t"),
        ("tau", "actuator.tau"),
        ("utilisation", "truth.utilisation"),
        ("duration", "duration"),
    ],
)
def test_names_resolve_bare_or_dotted(name: str, dotted: str) -> None:
    assert sw.resolve_name(name) == dotted


@pytest.mark.parametrize(
    ("spec", "words"),
    [
        ("foo=1:2:3", "is no such scenario parameter"),
        ("sensor.mu_s=1:2:3", "no such"),
        ("mu_s=a:1:3", "not a number"),
        ("mu_s=0.9:0.5:3", "must be <="),
        ("mu_s=0:1:3", "outside its range"),
        ("dropout=0:1:2", "[0, 1)"),
        ("noise_t=0:1:0", ">= 1"),
        ("mu_s=0.5:1", "NAME=LO:HI:N"),
        ("mu_s", "expected NAME=LO:HI:N"),
        ("delay=0:1:3", "whole numbers"),
        ("mu_s=0.5:0.5:3", "equal values"),
        ("utilisation=0.5:1.5:3", "(0, 1]"),
    ],
)
def test_bad_vary_is_one_clear_error(spec: str, words: str) -> None:
    with pytest.raises(ScenarioError, match=None) as info:
        sw.parse_vary(spec)
    assert words in str(info.value)
    assert spec in str(info.value)


def test_a_parameter_given_twice_is_an_error(scenario: Scenario) -> None:
    with pytest.raises(ScenarioError, match="given twice"):
        sw.sweep(scenario, ["mu_s=0.7:0.9:2", "contact.mu_s=0.7:0.9:2"], workers=0, progress=False)


def test_grid_is_the_product_of_linspaces_last_fastest() -> None:
    pts = sw.sweep_points([sw.parse_vary(v) for v in ("mu_s=0.5:1.0:6", "noise_t=0.002:0.01:3")])
    assert len(pts) == 18
    assert [p["contact.mu_s"] for p in pts[:4]] == [0.5, 0.5, 0.5, 0.6]
    np.testing.assert_allclose([p["sensor.noise_t"] for p in pts[:3]], np.linspace(0.002, 0.01, 3))


def test_random_draws_are_seeded_uniform_and_whole_where_needed() -> None:
    vary = [sw.parse_vary("mu_s=0.5:1.0", samples=True), sw.parse_vary("delay=0:3", samples=True)]
    a, b = sw.sweep_points(vary, 50, seed=1), sw.sweep_points(vary, 50, seed=1)
    assert a == b
    assert a != sw.sweep_points(vary, 50, seed=2)
    mu = np.array([p["contact.mu_s"] for p in a])
    assert np.all((mu >= 0.5) & (mu <= 1.0))
    delays = {p["sensor.delay"] for p in a}
    assert delays <= {0.0, 1.0, 2.0, 3.0} and len(delays) > 1


# ---------------------------------------------------------------- valid points


def test_mu_s_below_mu_d_clamps_mu_d_and_says_so(scenario: Scenario) -> None:
    pts = sw.sweep_points([sw.parse_vary("mu_s=0.5:0.7:3")])
    scens, notes = sw.point_scenarios(scenario, pts)
    assert [s.contact.mu_d for s in scens] == [0.5, 0.6, 0.6]
    assert len(notes) == 1 and "mu_d clamped" in notes[0]


def test_mu_d_above_mu_s_when_both_varied_is_an_error(scenario: Scenario) -> None:
    with pytest.raises(ScenarioError, match=r"mu_d = 0\.7 must be <= contact\.mu_s = 0\.6"):
        sw.sweep(scenario, ["mu_s=0.6:0.8:2", "mu_d=0.5:0.7:2"], workers=0, progress=False)


def test_fn_max_not_above_fn_min_is_an_error(scenario: Scenario) -> None:
    with pytest.raises(ScenarioError, match="fn_max"):
        sw.sweep(scenario, ["fn_min=0:30:2"], workers=0, progress=False)


def test_each_point_gets_its_own_noise_seed_unless_common(scenario: Scenario) -> None:
    pts = sw.sweep_points([sw.parse_vary("mu_s=0.7:0.9:3")])
    seeds = {s.sensor.seed for s in sw.point_scenarios(scenario, pts, seed=3)[0]}
    assert len(seeds) == 3
    assert seeds == {s.sensor.seed for s in sw.point_scenarios(scenario, pts, seed=3)[0]}
    assert {s.sensor.seed for s in sw.point_scenarios(scenario, pts, common_noise=True)[0]} == {7}


# ---------------------------------------------------------------- scores


def _direct(scenario: Scenario, seed: int) -> list[dict[str, Any]]:
    pts = sw.sweep_points([sw.parse_vary(v) for v in VARY])
    out = []
    for s in sw.point_scenarios(scenario, pts, seed)[0]:
        run = simulate(s)
        res = detect(run, s.contact, mu=MU_FACTOR * s.contact.mu_d, method="kf")
        out.append(score_detection(run.t, res.alarm, run.events()).as_dict())
    return out


def test_scores_match_the_directly_computed_ones(scenario: Scenario, serial: sw.SweepResult) -> None:
    direct = _direct(scenario, 3)
    assert [r["index"] for r in serial.rows] == list(range(4))
    assert sum(d["events"] for d in direct) >= 4  # every point slips: a real test of the scores
    for row, d in zip(serial.rows, direct, strict=True):
        assert (row["events"], row["detected"], row["false_alarms"]) == (d["events"], d["detected"], d["false_alarms"])
        med = 1e3 * float(np.median(d["delays"])) if d["delays"] else None
        assert row["delay_median_ms"] == med


def _closed_loop(scenario: Scenario) -> Scenario:
    from slipguard.scenario import Actuator

    return scenario.replace(actuator=Actuator(tau=0.02, rate_limit=200.0, fn_min=0.2, fn_max=15.0))


def test_control_scores_match_the_directly_computed_ones(scenario: Scenario) -> None:
    from slipguard.evaluation.control_scores import closed_loop_run, control_score

    base = _closed_loop(scenario)
    res = sw.sweep(base, ["mu_s=0.7:0.9:2"], controller="increase-only", seed=3, workers=0, progress=False)
    assert res.mode == "control" and res.columns == list(sw.CONTROL_COLUMNS)
    scens = sw.point_scenarios(base, sw.sweep_points([sw.parse_vary("mu_s=0.7:0.9:2")]), 3)[0]
    for row, s in zip(res.rows, scens, strict=True):
        direct = control_score(closed_loop_run(s, "increase-only", MU_FACTOR * s.contact.mu_d), "increase-only")
        assert {k: row[k] for k in sw.CONTROL_COLUMNS} == {k: direct[k] for k in sw.CONTROL_COLUMNS}
    assert "slip_mm" in res.table().splitlines()[0]


def increase_only(scenario: Scenario, mu_factor: float = MU_FACTOR) -> Any:
    """A controller factory: the increase-only baseline as the sweep builds it by name."""
    from slipguard.control import IncreaseOnlyGrip

    return IncreaseOnlyGrip(
        scenario.contact, rate=scenario.sensor.rate, mu=mu_factor * scenario.contact.mu_d, actuator=scenario.actuator
    )


def test_a_controller_factory_gives_the_rows_of_the_same_controller_by_name(scenario: Scenario) -> None:
    base = _closed_loop(scenario)
    vary = ["mu_s=0.7:0.9:2"]
    named = sw.sweep(base, vary, controller="increase-only", seed=3, workers=0, progress=False)
    for factory in (increase_only, functools.partial(increase_only, mu_factor=MU_FACTOR)):
        assert pickle.loads(pickle.dumps(factory))  # what a process executor does with it
        res = sw.sweep(base, vary, controller=factory, seed=3, workers=0, progress=False)
        assert res.mode == "control" and res.meta["controller"] == "increase_only"
        assert res.rows == named.rows
    other = sw.sweep(
        base, vary, controller=functools.partial(increase_only, mu_factor=0.5), seed=3, workers=0, progress=False
    )
    assert [r["fn_mean"] for r in other.rows] != [r["fn_mean"] for r in named.rows]  # the factory's mu is used


def _bad_controllers(scenario: Scenario) -> dict[str, tuple[Any, str, str]]:
    """Controllers a sweep refuses, before any run: (controller, method, the words of the refusal)."""
    from slipguard.control import IncreaseOnlyGrip

    one = increase_only(scenario)
    return {
        "no-argument": (
            lambda: one,
            "kf",
            "controller: the factory <lambda> is called with one argument, the point's Scenario, and cannot be",
        ),
        "not-a-controller": (
            lambda s: None,
            "kf",
            "controller: the factory <lambda> returned NoneType, not a "
            r"controller \(an object with update",
        ),
        "the-same-twice": (
            lambda s: one,
            "kf",
            "controller: the factory <lambda> returned the same object twice; each point needs a fresh controller",
        ),
        "an-object": (
            one,
            "kf",
            r"controller: a sweep builds a fresh controller for each point, so it takes a name "
            r"\(kf, .*\) or a factory .*, not a controller object \(IncreaseOnlyGrip\)",
        ),
        "a-class": (IncreaseOnlyGrip, "kf", r"not a controller class \(IncreaseOnlyGrip\)"),
        "a-number": (
            42,
            "kf",
            r"controller must be a name \(kf, kf-velocity, constant, increase-only, cone\) or a factory "
            "called with each point's Scenario that returns a fresh controller; got int",
        ),
        "a-method": (
            increase_only,
            "cone",
            "method='cone' would be ignored: it sets the detector of a controller "
            "given by name, and controller is a factory",
        ),
    }


@pytest.mark.parametrize(
    "case", ["no-argument", "not-a-controller", "the-same-twice", "an-object", "a-class", "a-number", "a-method"]
)
def test_a_bad_controller_is_refused_before_any_run(
    scenario: Scenario, case: str, monkeypatch: pytest.MonkeyPatch
) -> None:
    controller, method, words = _bad_controllers(_closed_loop(scenario))[case]
    monkeypatch.setattr(sw, "_execute", None)  # no run may start
    with pytest.raises(sw.SweepArgumentError, match=words):
        sw.sweep(
            _closed_loop(scenario), ["mu_s=0.7:0.9:2"], controller=controller, method=method, workers=0, progress=False
        )


def test_a_factory_that_cannot_be_pickled_is_refused_before_the_cluster_starts(
    scenario: Scenario,
    monkeypatch: pytest.MonkeyPatch,
) -> None:
    import threading

    pytest.importorskip("distributed")
    lock = threading.Lock()

    def holding_a_lock(s: Scenario) -> Any:
        with lock:
            return increase_only(s)

    monkeypatch.setattr(sw, "_run_dask", None)  # no cluster may start
    with pytest.raises(
        sw.SweepArgumentError,
        match=r"controller: the factory holding_a_lock cannot be pickled for "
        r"the Dask workers \(TypeError: cannot pickle '_thread.lock'",
    ):
        sw.sweep(_closed_loop(scenario), ["mu_s=0.7:0.9:2"], controller=holding_a_lock, workers=1, progress=False)
    res = sw.sweep(_closed_loop(scenario), ["mu_s=0.7:0.9:2"], controller=holding_a_lock, workers=0, progress=False)
    assert len(res.rows) == 2  # serially it needs no pickling


def test_unknown_method_or_controller_is_an_error(scenario: Scenario) -> None:
    with pytest.raises(SlipguardError, match="unknown controller"):
        sw.sweep(scenario, ["mu_s=0.7:0.9:2"], controller="pid", workers=0, progress=False)
    with pytest.raises(SlipguardError, match="unknown detection method"):
        sw.sweep(scenario, ["mu_s=0.7:0.9:2"], method="magic", workers=0, progress=False)


def test_result_table_json_and_pandas(serial: sw.SweepResult, tmp_path: Any) -> None:
    text = serial.table()
    assert "mu_s" in text.splitlines()[0] and "FA/min" in text.splitlines()[0]
    assert len(text.splitlines()) == 2 + 4
    doc = json.loads(serial.to_json(tmp_path / "s.json"))
    assert doc["rows"] == json.loads((tmp_path / "s.json").read_text())["rows"]
    assert doc["parameters"] == ["contact.mu_s", "sensor.noise_t"] and doc["mode"] == "detection"
    pytest.importorskip("pandas")
    df = serial.to_pandas()
    assert list(df.index) == [0, 1, 2, 3] and "fa_per_min" in df.columns


def test_without_dask_it_runs_serially_with_a_warning(
    monkeypatch: pytest.MonkeyPatch, scenario: Scenario, serial: sw.SweepResult
) -> None:
    monkeypatch.setattr(sw, "_distributed", lambda: None)
    with pytest.warns(RuntimeWarning, match="slipguard\\[sweep\\]"):
        res = sw.sweep(scenario, VARY, seed=3, workers=2, progress=False)
    assert res.rows == serial.rows and res.meta["backend"] == "serial"
    with pytest.raises(SlipguardError, match="pip install"):
        sw.sweep(scenario, VARY, seed=3, scheduler="tcp://127.0.0.1:1", progress=False)


# ---------------------------------------------------------------- on Dask


@pytest.fixture(scope="module")
def client() -> Any:
    distributed = pytest.importorskip("distributed")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        with (
            distributed.LocalCluster(
                n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None, silence_logs=40
            ) as cluster,
            distributed.Client(cluster, timeout=60) as c,
        ):
            c.wait_for_workers(2, timeout=60)
            yield c


# A two-process cluster costs 110-200 s of the fast lane's wall time on a loaded 2-core machine (its workers
# start interpreters and load the compiled kernels): these two run in the slow lane; the one-worker Dask run
# below stays in the fast one.
@pytest.mark.slow
def test_two_dask_workers_give_the_serial_table(client: Any, scenario: Scenario, serial: sw.SweepResult) -> None:
    res = sw.sweep(scenario, VARY, seed=3, scheduler=client, progress=False, timeout=TIMEOUT)
    assert res.rows == serial.rows
    assert res.meta["workers"] == 2
    # a controller factory travels to the workers (by cloudpickle; a closure here) and builds there
    mu_factor = MU_FACTOR
    base = _closed_loop(scenario)
    factory = lambda s: increase_only(s, mu_factor)  # noqa: E731 - a closure, pickled by value
    on_dask = sw.sweep(
        base, ["mu_s=0.7:0.9:2"], controller=factory, seed=3, scheduler=client, progress=False, timeout=TIMEOUT
    )
    serially = sw.sweep(base, ["mu_s=0.7:0.9:2"], controller=factory, seed=3, workers=0, progress=False)
    assert on_dask.rows == serially.rows and on_dask.meta["backend"] == "dask"


@pytest.mark.slow
def test_scheduler_address_and_random_draws(client: Any, scenario: Scenario) -> None:
    vary = ["mu_s=0.7:0.9", "noise_t=0.002:0.006"]
    local = sw.sweep(scenario, vary, samples=4, seed=11, workers=0, progress=False)
    remote = sw.sweep(
        scenario, vary, samples=4, seed=11, scheduler=client.scheduler.address, progress=False, timeout=TIMEOUT
    )
    assert remote.rows == local.rows and remote.meta["backend"] == "dask"


def test_one_local_worker_gives_the_same_table(scenario: Scenario, serial: sw.SweepResult) -> None:
    pytest.importorskip("distributed")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        res = sw.sweep(scenario, VARY, seed=3, workers=1, progress=False, timeout=TIMEOUT)
    assert res.rows == serial.rows
    assert res.meta["backend"] == "dask-local" and res.meta["workers"] == 1
