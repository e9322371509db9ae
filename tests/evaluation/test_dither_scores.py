"""``slipguard evaluate SUITE --dither``: the dithered suite scored against the simulator's truth."""

from __future__ import annotations

import numpy as np
import pytest

from slipguard.cli.main import main
from slipguard.evaluation.dither_scores import evaluate_dithered, grip_cost


def test_the_dithered_suite_is_scored_and_what_cannot_be_dithered_is_said() -> None:
    rows = evaluate_dithered(["ramp-to-slip", "canon-stick-slip"])
    refused = [r for r in rows if "refused" in r]
    assert [r["scenario"] for r in refused] == ["canon-stick-slip"]
    assert "no dither frequency fits" in refused[0]["refused"]
    by = {r["method"]: r for r in rows if r["scenario"] == "ramp-to-slip"}
    assert set(by) == {"dither", "kf (mu_hat)", "cone (true mu_d)"}
    assert (by["dither"]["events"], by["dither"]["detected"], by["dither"]["false_alarms"]) == (1, 1, 0)
    assert by["dither"]["mu_within"] > 0.9 and by["dither"]["mu_err_median"] < 0.02


def test_the_grip_cost_compares_the_law_with_and_without_the_dither() -> None:
    rows = grip_cost(["payload-bump"], 0.6)
    assert [r["variant"] for r in rows] == ["kf", "kf + dither", "kf + dither, no mu"]
    plain, dithered, blind = rows
    assert plain["mu_hat"] == dithered["mu_hat"] == 0.6
    assert abs(dithered["fn_mean"] - plain["fn_mean"]) < 0.05  # a zero-mean sine costs little mean grip
    assert blind["mu_hat"] == pytest.approx(0.6, rel=0.05)  # measured at the first slip, against the true mu_d


def test_the_command_line(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["evaluate", "ramp-to-slip", "--dither"]) == 0
    assert "dither (force only, no mu_hat)" in capsys.readouterr().out
    assert main(["evaluate", "ramp-to-slip", "--dither-amplitude", "0.1"]) == 2
    assert "goes with --dither" in capsys.readouterr().err


def test_a_given_frequency_and_corner_are_used(capsys: pytest.CaptureFixture[str]) -> None:
    rows = evaluate_dithered(["ramp-to-slip"], frequency=30.0, bandwidth=4.0)
    dither = next(r for r in rows if r["method"] == "dither")
    assert dither["frequency"] == pytest.approx(30.0, abs=0.05)  # found again in fn
    assert dither["detected"] == 1 and 0 < dither["sigma_stuck"] < 0.02
    assert main(["evaluate", "ramp-to-slip", "--dither-bandwidth", "4"]) == 2
    assert "goes with --dither" in capsys.readouterr().err
    assert main(["evaluate", "--control", "payload-bump", "--dither", "--dither-frequency", "30", "--mu", "0.6"]) == 2
    assert "without --control" in capsys.readouterr().err


def test_the_answerable_events_follow_the_matched_filter_bound() -> None:
    import slipguard as sg
    from slipguard.estimation.dither import coupling_model, pad_gain, two_component_factor
    from slipguard.evaluation.dither_scores import answerable, dithered

    run = sg.simulate(dithered(sg.load_scenario("hold-shake-slip")))
    events = run.events()
    at60 = answerable(run, 40.3, 0.06, 0.004, 0.131)
    at150 = answerable(run, 40.3, 0.15, 0.004, 0.131)
    assert len(at60) == len(events) == 9
    # the bound is linear in the amplitude and the first event (4-13 ms) ends before the lock-in settles
    for (_, a), (_, b) in zip(at60, at150, strict=True):
        assert b == pytest.approx(2.5 * a, rel=1e-12)
    assert events[0].end < 0.131 and at60[0][1] > two_component_factor(4.0) and not at60[0][0]
    # the closed form on one event: A sqrt(sum |H G_pad|^2 / 2) / sigma_t
    ev = events[3]
    m = (run.t >= ev.onset) & (run.t <= ev.end)
    c, v = run.scenario.contact, abs(run.v_rel[m])
    s = c.mu_d + (c.mu_s - c.mu_d) * np.exp(-((v / c.nu0) ** 2))
    h = coupling_model(s, v, run.fn_true[m], c, 40.3) * pad_gain(c, 40.3)
    assert at60[3][1] == pytest.approx(0.06 * np.sqrt(np.sum(np.abs(h) ** 2) / 2) / 0.004, rel=1e-12)
    # the micro-slides of a few mm/s for tens of ms are below the bound at 60 mN: measured 8 of the 9
    assert sum(not a for a, _ in at60) >= 7


def test_the_table_says_what_the_dither_answers() -> None:
    from slipguard.evaluation.dither_scores import format_dithered

    rows = evaluate_dithered(["explore-fn3"])
    d = next(r for r in rows if r["method"] == "dither")
    # a slow slide (3 mm/s): found from the complex coupling, its speed read, its mu_hat not claimed
    assert (d["detected"], d["answerable"], d["answerable_found"]) == (1, 1, 1)
    assert d["v_samples"] > 0.9 * d["said_sliding"] and d["v_err_median"] < 0.15 and d["mu_samples"] == 0
    assert "1/1" in format_dithered(rows)
