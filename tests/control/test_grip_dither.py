"""The grip dither (docs/dither.md): its default choice, the actuator's gain, and off meaning off."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

import slipguard as sg
from slipguard.control import GripController
from slipguard.control.dither import (
    GAP_RATIO,
    Dither,
    command_amplitude,
    default_dither,
    dither_band,
    pad_mode,
    stuck_modes,
)
from slipguard.errors import EstimationError
from slipguard.model.actuator import actuator_force
from slipguard.scenario import Actuator, Contact


def test_the_stuck_modes_are_those_of_the_two_masses() -> None:
    c = Contact()
    lo, hi = stuck_modes(c)
    # the product and the sum of the squared angular frequencies of the 2x2 system, in closed form
    w1, w2 = (2 * math.pi * lo) ** 2, (2 * math.pi * hi) ** 2
    assert w1 * w2 == pytest.approx(c.k * c.sigma0 / (c.m * float(c.M)), rel=1e-9)
    assert w1 + w2 == pytest.approx((c.k + c.sigma0) / c.m + c.sigma0 / float(c.M), rel=1e-9)
    assert stuck_modes(c.replace(M="fixed"))[0] == pytest.approx(math.sqrt((c.k + c.sigma0) / c.m) / (2 * math.pi))
    assert pad_mode(c) == pytest.approx(math.sqrt(c.k / c.m) / (2 * math.pi))


def test_the_default_frequency_stays_octaves_from_the_resonances_and_the_actuator() -> None:
    sc = sg.load_scenario("lift-and-shake")
    d = default_dither(sc.contact, sc.actuator, sc.sensor.rate)
    lo, hi = dither_band(sc.contact, sc.actuator, sc.sensor.rate)
    assert lo < d.frequency < hi
    # at least sqrt(GAP_RATIO) in ratio from every stuck mode and from both ends of the band
    for f in (*stuck_modes(sc.contact), lo, hi):
        assert max(d.frequency / f, f / d.frequency) >= math.sqrt(GAP_RATIO) - 1e-9
    # within the share of the actuator's rate limit
    assert 2 * math.pi * d.frequency * command_amplitude(d, sc.actuator) <= 0.5 * sc.actuator.rate_limit + 1e-9


def test_a_slow_actuator_lowers_the_amplitude_to_its_rate_budget() -> None:
    act = Actuator(tau=0.02, rate_limit=20.0, fn_min=0.0, fn_max=10.0)
    d = default_dither(Contact(), act, 1000.0)
    assert 2 * math.pi * d.frequency * command_amplitude(d, act) == pytest.approx(0.5 * act.rate_limit)
    with pytest.raises(EstimationError, match="no dither frequency fits"):
        default_dither(Contact(m=1.0), None, 1000.0)  # a 1 kg pad: ft cannot follow friction above 0.1 Hz
    with pytest.raises(EstimationError, match="amplitude"):
        Dither(0.0, 30.0)


def _lockin_amplitude(x: np.ndarray, f: float, dt: float) -> float:
    t = np.arange(len(x)) * dt
    n = int(round(round(len(x) * dt * f) / (f * dt)))  # whole periods
    z = np.sum((x[-n:] - x[-n:].mean()) * np.exp(-2j * np.pi * f * t[-n:])) * 2 / n
    return float(abs(z))


def test_the_command_amplitude_gives_the_amplitude_at_the_contact_through_the_lag() -> None:
    act = Actuator(tau=0.02, rate_limit=200.0, fn_min=0.0, fn_max=20.0)
    d, dt = Dither(0.06, 43.6), 1e-3
    fn, out = 2.0, []
    for i in range(3000):  # the actuator's own law, the command held over each sample
        fn = actuator_force(fn, 2.0 + command_amplitude(d, act) * math.sin(2 * math.pi * d.frequency * i * dt), dt, act)
        out.append(fn)
    # a first-order lag under a zero-order hold: within 3 % of the continuous gain at 0.044 of the sample rate
    assert _lockin_amplitude(np.array(out[1000:]), d.frequency, dt) == pytest.approx(d.amplitude, rel=0.03)


def test_off_is_off_and_on_adds_the_sine() -> None:
    sc = sg.load_scenario("payload-bump")
    kw = {"rate": sc.sensor.rate, "mu": 0.6, "actuator": sc.actuator, "noise": 0.004}
    plain = sg.simulate(sc, controller=GripController(sc.contact, **kw))
    off = sg.simulate(sc, controller=GripController(sc.contact, dither=False, **kw))
    np.testing.assert_array_equal(plain.fn_cmd, off.fn_cmd)
    d = Dither(0.05, 40.0)
    a, b = GripController(sc.contact, **kw), GripController(sc.contact, dither=d, **kw)
    rng = np.random.default_rng(3)
    for i in range(400):
        ft, fn = 0.5 + 0.004 * rng.standard_normal(), 2.0 + 0.004 * rng.standard_normal()
        ca, cb = a.update(ft, fn), b.update(ft, fn)
        assert cb - ca == pytest.approx(
            command_amplitude(d, sc.actuator) * math.sin(2 * math.pi * 40.0 * i / 1e3), abs=1e-12
        )


def test_the_command_line_adds_the_dither(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    from slipguard.cli.main import main

    out = tmp_path / "run.csv"
    assert main(["control", "payload-bump", "--mu", "0.6", "--dither", "-o", str(out)]) == 0
    assert "dither 0.06 N at 43.6 Hz" in capsys.readouterr().out
    assert (
        main(["control", "payload-bump", "--mu", "0.6", "--dither-frequency", "0", "-o", str(tmp_path / "bad.csv")])
        == 2
    )
    assert "--dither-frequency must be > 0" in capsys.readouterr().err
    assert not (tmp_path / "bad.csv").exists()
    assert (
        main(
            [
                "control",
                "payload-bump",
                "--mu",
                "0.6",
                "--controller",
                "cone",
                "--dither",
                "-o",
                str(tmp_path / "bad.csv"),
            ]
        )
        == 2
    )
    assert "option of the kf controller" in capsys.readouterr().err


def test_without_mu_the_dither_is_required() -> None:
    c = Contact()
    with pytest.raises(EstimationError, match="or a dither"):
        GripController(c, rate=1000.0, mu=None)
    with pytest.raises(EstimationError, match="runs the dither's lock-in itself"):
        GripController(c, rate=1000.0, mu=0.6, method="dither", dither=True)


@pytest.mark.parametrize(("name", "truth", "tol"), [("payload-bump", 0.6, 0.05), ("wet-surface", 0.6 * 0.45, 0.15)])
def test_with_a_dither_mu_hat_is_learned_at_the_first_slip(name: str, truth: float, tol: float) -> None:
    from slipguard.evaluation.control_scores import closed_loop_run, control_score

    sc = sg.load_scenario(name)
    run = closed_loop_run(sc, "kf", None, dither=True)
    mu_hat = np.asarray(run["mu_hat"])
    slid = np.flatnonzero(np.asarray(run["sliding"]).astype(bool))
    onset = run.t[slid[0]]
    known = np.flatnonzero(np.isfinite(mu_hat))
    assert known.size and run.t[known[0]] >= onset  # unknown until the contact has slid
    assert np.all(np.isfinite(mu_hat[known[0] :]))
    assert mu_hat[-1] == pytest.approx(truth, rel=tol)  # against the simulator's mu_d (times mu_scale)
    assert not control_score(run, "kf")["lost"]
