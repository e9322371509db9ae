"""``slipguard evaluate SUITE --dither``: the dithered suite scored against the simulator's truth."""

from __future__ import annotations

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
