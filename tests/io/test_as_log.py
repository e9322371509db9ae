"""A Log is the one input of detect, explore and fit: as_log converts what they accept, and refuses the rest by type."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from slipguard.errors import LogError
from slipguard.estimation.detector import detect
from slipguard.estimation.exploration import read_breakaway
from slipguard.estimation.identification import fit_scenario
from slipguard.io.logs import Log, as_log
from slipguard.scenario import load_scenario
from slipguard.sim import simulate


@pytest.fixture(scope="module")
def run():  # type: ignore[no-untyped-def]
    return simulate(load_scenario("ramp-to-slip").replace(duration=1.0))


def test_a_log_is_returned_as_it_is() -> None:
    log = Log.from_arrays(np.arange(50) / 1000.0, np.zeros(50), np.ones(50))
    assert as_log(log) is log


def test_a_run_gives_its_recorded_columns_as_read_only_views(run) -> None:  # type: ignore[no-untyped-def]
    log = run.to_log()
    assert as_log(run).source == log.source == run.scenario.label
    for name in ("t", "ft", "fn", "base", "load"):
        assert np.shares_memory(getattr(log, name), run.data[name])
        assert not getattr(log, name).flags.writeable
    assert log.has_base and run.data["t"].flags.writeable  # the run's own arrays stay writable


def test_a_mapping_and_a_table_of_columns_become_the_same_log(run) -> None:  # type: ignore[no-untyped-def]
    cols = {"t": run.t, "ft": run.ft, "fn": run.fn}
    from_map = as_log(cols, source="m")
    from_obj = as_log(SimpleNamespace(**cols))
    np.testing.assert_array_equal(from_map.ft, from_obj.ft)
    assert not from_map.has_base and np.all(from_map.base == 0.0) and from_map.load is None
    assert from_map.source == "m" and from_obj.source == "<arrays>"
    with_base = as_log({**cols, "base": run.base})
    assert with_base.has_base and np.shares_memory(with_base.base, run.base)


@pytest.mark.parametrize("bad", [[1.0, 2.0], np.zeros((3, 10)), 3.0, "run.csv"])
def test_anything_else_is_a_type_error_that_says_what_is_accepted(bad: object) -> None:
    with pytest.raises(TypeError, match="expected a log: a slipguard Log .* a simulated Run, or a mapping"):
        as_log(bad)


def test_a_missing_column_is_named(run) -> None:  # type: ignore[no-untyped-def]
    with pytest.raises(LogError, match="no column 'fn'; expected columns t, ft, fn"):
        as_log({"t": run.t, "ft": run.ft})


def test_detect_reads_the_same_from_every_form_of_a_log(run) -> None:  # type: ignore[no-untyped-def]
    c = run.scenario.contact
    cols = {"t": run.t, "ft": run.ft, "fn": run.fn, "base": run.base}
    alarms = [detect(x, c, method="kf", mu=0.98 * c.mu_d) for x in (run, run.to_log(), cols, SimpleNamespace(**cols))]
    for other in alarms[1:]:
        np.testing.assert_array_equal(other.alarm, alarms[0].alarm)
        np.testing.assert_array_equal(other.residual, alarms[0].residual)
    with pytest.raises(TypeError):
        detect([run.t, run.ft, run.fn], c)


def test_explore_and_fit_read_the_same_from_a_run_and_its_log() -> None:
    run = simulate(load_scenario("explore-fn3").replace(duration=2.0))
    a, _ = read_breakaway(run, run.scenario.contact, source="x")
    b, _ = read_breakaway(run.to_log(), run.scenario.contact, source="x")
    assert (a.ratio, a.ratio_d, a.fn) == (b.ratio, b.ratio_d, b.fn)
    s1, s2 = fit_scenario(run, run.scenario.contact), fit_scenario(run.to_log(), run.scenario.contact)
    assert s1.grip.components[0].params == s2.grip.components[0].params
    assert s1.base.components[0].params == s2.base.components[0].params
