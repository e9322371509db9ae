"""Detection scores on the public suite: the numbers in the README must not regress."""

from __future__ import annotations

import json

import numpy as np
import pytest

from slipguard.cli.main import main
from slipguard.evaluation.suite import evaluate_runs, expand_suite, summarise
from slipguard.sim import simulate_many

pytestmark = pytest.mark.slow


@pytest.fixture(scope="module")
def runs():
    return simulate_many(expand_suite(["builtin"]))


@pytest.fixture(scope="module")
def with_mu(runs):
    return evaluate_runs(runs, ("kf", "cone", "highpass", "innovation"), "mu")


def test_kf_with_mu_meets_the_targets(with_mu) -> None:
    s = summarise([r for r in with_mu if r["method"] == "kf"])
    assert s.events >= 21  # the public suite's slip events
    assert s.detected >= 0.95 * s.events
    assert float(np.median(s.delays)) <= 0.010
    assert s.false_alarm_rate <= 1.0


def test_kf_with_mu_is_never_beaten_on_found_or_false_alarms(with_mu) -> None:
    by = {(r["scenario"], r["method"]): r for r in with_mu}
    for name in {r["scenario"] for r in with_mu}:
        kf = by[(name, "kf")]
        for base in ("cone", "highpass", "innovation"):
            other = by[(name, base)]
            assert (kf["detected"], -kf["false_alarms"]) >= (other["detected"], -other["false_alarms"]), (name, base)
    # and over the suite it is strictly better than each baseline
    total = {m: summarise([r for r in with_mu if r["method"] == m]) for m in ("kf", "cone", "highpass", "innovation")}
    for base in ("cone", "highpass", "innovation"):
        k, o = total["kf"], total[base]
        assert (k.detected, -k.false_alarms) > (o.detected, -o.false_alarms), base


def test_kf_with_mu_is_not_later_where_it_ties_on_found_and_false_alarms(with_mu) -> None:
    # where a baseline also finds every event with as few false alarms, the KF
    # must not announce later (hold-shake-slip: the predictive cone, section 5.1)
    by = {(r["scenario"], r["method"]): r for r in with_mu}
    compared = 0
    for name in {r["scenario"] for r in with_mu}:
        kf = by[(name, "kf")]
        if kf["events"] == 0:
            continue
        for base in ("cone", "highpass", "innovation"):
            other = by[(name, base)]
            if kf["detected"] == other["detected"] == kf["events"] and kf["false_alarms"] == other["false_alarms"]:
                compared += 1
                assert np.median(kf["delays"]) <= np.median(other["delays"]), (name, base)
    assert compared >= 6  # explore-* and payload-bump (cone), hold-shake-slip, lift-and-shake, grip-release, ...


def test_force_only_finds_the_abrupt_slips(runs) -> None:
    rows = evaluate_runs(runs, ("kf",), "force")
    found = {r["scenario"]: r["detected"] for r in rows}
    # a break-away with a Stribeck drop, a friction drop, a jerk: abrupt, found from force alone
    for name in ("grip-release", "wet-surface", "lift-and-shake", "canon-stick-slip"):
        assert found[name] == next(r["events"] for r in rows if r["scenario"] == name), name
    assert summarise(rows).false_alarms == 0


@pytest.mark.parametrize("changes", [{"k": 0.7}, {"M": 1.3}, {"sigma0": 0.7, "m": 1.3, "beta": 1.3}])
def test_kf_survives_parameter_errors_of_30_percent(runs, changes) -> None:
    def wrong(c):
        return c.replace(
            **{
                p: getattr(c, p) * f
                for p, f in changes.items()
                if not isinstance(getattr(c, p), str) and not (c.rigid_pad and p in ("k", "m", "beta"))
            }
        )

    s = summarise(evaluate_runs(runs, ("kf",), "mu", contact_of=wrong))
    assert s.detected >= 0.9 * s.events
    assert float(np.median(s.delays)) <= 0.015
    assert s.false_alarm_rate <= 2.0


def test_evaluate_command_prints_and_writes_json(tmp_path, capsys) -> None:
    path = tmp_path / "m.json"
    assert main(["evaluate", "ramp-to-slip", "wet-surface", "--methods", "kf,cone", "--json", str(path)]) == 0
    out = capsys.readouterr().out
    assert "TOTAL" in out and "cone (oracle)" in out
    rows = json.loads(path.read_text())
    assert {r["method"] for r in rows} == {"kf", "cone", "cone (oracle)"}
    assert set(rows[0]) >= {"scenario", "method", "events", "detected", "delays", "false_alarms", "minutes"}


def test_evaluate_refuses_unknown_methods_and_scenarios(capsys) -> None:
    assert main(["evaluate", "ramp-to-slip", "--methods", "kf,magic"]) == 2
    assert main(["evaluate", "no-such-scenario"]) == 2
    assert "magic" in capsys.readouterr().err
