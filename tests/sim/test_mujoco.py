"""The MuJoCo bench against closed forms: stick below mu*fn, Newton's law above, equilibrium, the sensor, (ft, fn).

Skipped when mujoco is not importable (``pip install "slipguard[mujoco]"``).
"""

from __future__ import annotations

import builtins
import math
from collections.abc import Callable
from pathlib import Path
from types import ModuleType

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco", reason='the MuJoCo bench needs mujoco: pip install "slipguard[mujoco]"')

import slipguard  # noqa: E402
from slipguard.cli.main import main  # noqa: E402
from slipguard.errors import ScenarioError  # noqa: E402
from slipguard.scenario import Actuator, Component, Contact, Scenario, Sensor, Signal  # noqa: E402
from slipguard.sim import mujoco as smj  # noqa: E402
from slipguard.sim.closed_loop import actuator_force  # noqa: E402
from slipguard.sim.sensor import apply_sensor  # noqa: E402

FN = 2.0
MU = 0.6


def _held(load: Signal, duration: float, pad: str = "compliant", **sensor: float) -> Scenario:
    """The default contact (pad on its mount, a free 100 g object), grip 2 N, mu_d 0.6, base at rest.

    With ``pad="rigid"`` the pad does not move tangentially: a block on a fixed plane, pressed by 2 N.
    """
    return Scenario(
        duration=duration,
        contact=Contact(pad=pad),
        sensor=Sensor(**sensor),  # type: ignore[arg-type]
        grip=Signal((Component("constant", {"value": FN}),)),
        load=load,
        name="test",
    )


def _ramp_hold(value: float, ramp: float = 0.2) -> Signal:
    return Signal((Component("ramp", {"rate": value / ramp, "stop": ramp}),))


@pytest.mark.parametrize("pad", ["compliant", "rigid"])
def test_below_the_friction_limit_the_object_sticks_without_creep(pad: str) -> None:
    # ramped to 0.9 mu fn and held: the contact must stick (no sliding sample), and over the
    # hold the pad and the object must not move apart: creep bound 1e-9 m, 1e-9 m/s
    run = smj.simulate_mujoco(_held(_ramp_hold(0.9 * MU * FN), 0.8, pad))
    assert not run.sliding.any()
    assert not run.events()
    hold = run.t >= 0.3
    gap = (run.x1 - run.x3)[hold]
    assert np.ptp(gap) < 1e-9
    assert np.max(np.abs(run.v_rel[hold])) < 1e-9
    assert np.max(run.rho[hold]) < 0.95
    assert np.isnan(run.x5).all()  # no bristles in MuJoCo's contact


def test_while_stuck_the_measured_force_equals_the_applied_load() -> None:
    # equilibrium of the object at rest: the pad's mount carries the whole load
    load = 0.5 * MU * FN
    run = smj.simulate_mujoco(_held(_ramp_hold(load), 1.0))
    late = run.t >= 0.8
    np.testing.assert_allclose(run.ft_true[late], load, atol=2e-4)
    np.testing.assert_allclose(run.fn_true[late], FN, atol=1e-6)
    # the contact's friction utilisation is the load over the limit
    np.testing.assert_allclose(run.rho[late], load / (MU * FN), atol=2e-4)


@pytest.mark.parametrize(("factor", "pad"), [(1.2, "compliant"), (2.0, "compliant"), (1.5, "rigid")])
def test_above_the_limit_a_free_object_slides_by_newtons_law(factor: float, pad: str) -> None:
    # a constant load above mu fn: after the pad's transient the object accelerates at
    # (L - mu fn) / M, and the pad (its mount, or the plane) holds the kinetic friction mu fn
    load = factor * MU * FN
    m_obj = 0.1
    run = smj.simulate_mujoco(_held(Signal((Component("constant", {"value": load}),)), 0.6, pad))
    late = run.t >= 0.3
    accel = np.polyfit(run.t[late], run.x4[late], 1)[0]
    assert accel == pytest.approx((load - MU * FN) / m_obj, rel=2e-3)
    assert run.sliding[late].all()
    np.testing.assert_allclose(run.rho[late], 1.0, atol=1e-6)
    np.testing.assert_allclose(run.ft_true[run.t >= 0.5], MU * FN, atol=5e-3)
    np.testing.assert_allclose(run.fn_true[late], FN, atol=1e-3)  # sliding does not lift the pad
    events = run.events()
    assert len(events) == 1 and events[0].onset < 0.02  # the pad first swings onto its spring


def test_the_threshold_is_mu_fn() -> None:
    # just below and just above mu fn (ramped slowly, so no overshoot): stick, then slide
    below = smj.simulate_mujoco(_held(_ramp_hold(0.97 * MU * FN, 0.3), 0.5))
    above = smj.simulate_mujoco(_held(_ramp_hold(1.03 * MU * FN, 0.3), 0.5))
    assert not below.sliding.any()
    assert above.sliding[-50:].all()
    onset = above.events()[0].onset
    # the load crosses mu fn at 0.3 / 1.03 s; the slide is labelled once |v_rel| >= 1 mm/s
    assert 0.3 / 1.03 <= onset <= 0.3


def test_the_sensor_samples_and_noise_are_the_scenarios() -> None:
    sc = _held(_ramp_hold(0.5), 0.3, rate=300.0, noise_t=0.01, noise_n=0.02, seed=7)  # type: ignore[arg-type]
    run = smj.simulate_mujoco(sc)
    assert len(run) == sc.n_samples == 91
    np.testing.assert_allclose(run.t, np.arange(91) / 300.0)
    assert run.stats["substeps"] == 34  # 0.1 ms does not divide 1/300 s: 34 steps of 98 us
    ft, fn = apply_sensor(run.ft_true, run.fn_true, sc.sensor)
    np.testing.assert_array_equal(run.ft, ft)
    np.testing.assert_array_equal(run.fn, fn)
    rng = np.random.default_rng(7)
    np.testing.assert_allclose(run.ft - run.ft_true, 0.01 * rng.standard_normal(91), atol=1e-15)
    assert list(run.columns) == list(slipguard.sim.COLUMNS)


_BLOCK = """<mujoco>
  <option timestep="1e-3" gravity="0 0 -9.81" cone="elliptic" noslip_iterations="20"/>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 1" friction="0.8"/>
    <body name="block" pos="0 0 0.05"><freejoint/>
      <geom name="block" type="box" size="0.05 0.05 0.05" mass="0.5" friction="0.8"/></body>
  </worldbody>
</mujoco>"""


def test_pad_forces_equal_the_hand_computed_contact_of_a_block_on_a_plane() -> None:
    # a 0.5 kg block on a plane, pushed along +x by 1 N (below 0.8 * 0.5 * 9.81 N): at rest the
    # floor pushes it back by 1 N along x and up by M g, over its four corner contacts
    model = mujoco.MjModel.from_xml_string(_BLOCK)
    data = mujoco.MjData(model)
    body = model.body("block").id
    for _ in range(1500):
        data.xfrc_applied[body, :3] = (1.0, 0.0, 0.0)
        mujoco.mj_step(model, data)
    assert data.ncon == 4
    ft, fn = smj.pad_forces(model, data, "block", (1.0, 0.0, 0.0), (0.0, 0.0, 1.0))
    assert ft == pytest.approx(-1.0, abs=1e-6)
    assert fn == pytest.approx(0.5 * 9.81, abs=1e-6)
    # the floor's side of the same contacts: Newton's third law
    ft2, fn2 = smj.pad_forces(model, data, model.geom("floor").id, (1.0, 0.0, 0.0), (0.0, 0.0, -1.0))
    assert (ft2, fn2) == pytest.approx((1.0, 0.5 * 9.81), abs=1e-6)
    # axes in the geom's frame: the same block yawed by 90 degrees, so that world x is its -y; the
    # push tilts it by under 1e-3 rad, which its own axes follow
    yawed = mujoco.MjModel.from_xml_string(_BLOCK.replace('pos="0 0 0.05">', 'pos="0 0 0.05" euler="0 0 90">'))
    ydata = mujoco.MjData(yawed)
    for _ in range(1500):
        ydata.xfrc_applied[body, :3] = (1.0, 0.0, 0.0)
        mujoco.mj_step(yawed, ydata)
    local = smj.pad_forces(yawed, ydata, "block", (0, -1, 0), (0, 0, 1), frame="geom")
    assert local == pytest.approx((-1.0, 0.5 * 9.81), abs=5e-3)
    with pytest.raises(slipguard.SlipguardError, match="frame"):
        smj.pad_forces(model, data, "block", (1, 0, 0), (0, 0, 1), frame="body")


def test_the_slip_detector_finds_the_slide_of_a_mujoco_run() -> None:
    sc = _held(_ramp_hold(1.5 * MU * FN, 0.3), 0.35)
    det = slipguard.SlipDetector(sc.contact, rate=1000.0, mu=0.98 * MU, noise=1e-3)
    run = smj.simulate_mujoco(sc, controller=None)
    alarms = [det.update(float(a), float(b))[2] for a, b in zip(run.ft, run.fn, strict=True)]
    onset = run.events()[0].onset
    first = run.t[int(np.argmax(alarms))]
    assert any(alarms) and abs(first - onset) < 0.05


class _Step:
    """A controller that commands 3 N from the tenth sample on."""

    def __init__(self) -> None:
        self.i = 0

    def update(self, ft: float, fn: float, base: float = 0.0) -> float:
        self.i += 1
        return FN if self.i <= 10 else 3.0


def test_the_closed_loop_drives_the_pressing_motor_through_the_actuator() -> None:
    act = Actuator(tau=0.02, rate_limit=50.0, fn_min=0.2, fn_max=15.0)
    sc = _held(_ramp_hold(0.5), 0.15).replace(actuator=act)
    run = slipguard.simulate(sc, engine="mujoco", controller=_Step())
    expected = [FN]
    for i in range(len(run) - 1):
        expected.append(actuator_force(expected[-1], FN if i < 10 else 3.0, 1e-3, act))
    # the contact's normal force follows the actuator's (the pad's soft normal settles in ms)
    np.testing.assert_allclose(run.fn_true, expected, atol=0.01)
    assert run.fn_cmd[10] == 3.0 and run.fn_cmd[9] == FN
    assert {"fn_cmd", "residual", "alarm", "mu_hat"} <= set(run.columns)


def test_engine_choice_and_the_cli(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(ScenarioError, match="engine"):
        slipguard.simulate("ramp-to-slip", engine="bullet")
    out = tmp_path / "run.csv"
    assert main(["simulate", "explore-fn3", "--engine", "mujoco", "-o", str(out)]) == 0
    assert "(mujoco)" in capsys.readouterr().out
    header = out.read_text().splitlines()[0].split(",")
    assert header == list(slipguard.sim.COLUMNS)


def test_a_missing_mujoco_is_named_with_its_install_command(monkeypatch: pytest.MonkeyPatch) -> None:
    real_import = builtins.__import__

    def no_mujoco(name: str, *args: object, **kwargs: object) -> object:
        if name == "mujoco":
            raise ImportError("No module named 'mujoco'")
        return real_import(name, *args, **kwargs)  # type: ignore[arg-type]

    monkeypatch.setattr(builtins, "__import__", no_mujoco)
    with pytest.raises(smj.MujocoUnavailable, match=r'pip install "slipguard\[mujoco\]"'):
        slipguard.simulate("ramp-to-slip", engine="mujoco")
    assert math.isfinite(1.0)


def test_too_old_a_mujoco_is_refused(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(mujoco, "__version__", "3.0.0")
    with pytest.raises(smj.MujocoUnavailable, match=r"3\.0\.0 is too old.*>= 3\.1\.6"):
        smj.require_mujoco()


def test_evaluate_scores_detectors_and_controllers_on_mujoco_runs(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import json

    out = tmp_path / "scores.json"
    assert (
        main(
            [
                "evaluate",
                "explore-fn3",
                "--engine",
                "mujoco",
                "--methods",
                "kf,cone",
                "--setting",
                "mu",
                "--json",
                str(out),
            ]
        )
        == 0
    )
    rows = json.loads(out.read_text())
    assert [r["method"] for r in rows] == ["kf", "cone"]
    assert all(r["events"] == 1 for r in rows)  # the finger slides once over the fixed surface
    from slipguard.evaluation.control_scores import evaluate_control

    sc = slipguard.load_scenario("payload-bump").replace(duration=1.0)
    ctl = evaluate_control([sc], ("kf",), mu=0.6, engine="mujoco")
    assert ctl[0]["slip_mm"] == 0.0 and not ctl[0]["lost"]
    assert capsys.readouterr().out


def test_the_example_runs_the_detector_inside_a_users_mujoco_scene(
    load_example: Callable[[str], ModuleType], capsys: pytest.CaptureFixture[str]
) -> None:
    module = load_example("mujoco_detector")
    assert module.main(["--seconds", "3.6"]) == 0
    out = capsys.readouterr().out
    # the box is held down to M g / mu = 1.635 N, which the released grip reaches at 3.23 s
    assert "held down to 1.635 N, reached at 3.230 s" in out
    onset = float(out.split("slid from t = ")[1].split(" s")[0])
    alarm = float(out.split("first alarm at t = ")[1].split(" s")[0])
    assert 3.23 <= onset < 3.3
    assert onset - 0.05 <= alarm < onset + 0.2


def test_a_heavy_contact_that_glides_below_its_limit_is_flagged() -> None:
    # canon-stick-slip: a 1 kg pad at 1 N grip.  The friction reference MuJoCo may use without lifting
    # the pad is 0.05 m/s^2 there, so after break-away the pad glides with its friction below the limit
    sc = slipguard.load_scenario("canon-stick-slip").replace(duration=8.0)
    with pytest.warns(RuntimeWarning, match="friction below the limit"):
        run = smj.simulate_mujoco(sc)
    assert run.stats["glide_um"] > 1e3 * smj.GLIDE_LIMIT * 1e3


def test_a_fingertip_contact_does_not_glide() -> None:
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", RuntimeWarning)
        run = smj.simulate_mujoco(slipguard.load_scenario("hold-shake-slip").replace(duration=1.0))
    assert run.stats["glide_um"] <= 5


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore:.*friction below the limit:RuntimeWarning")  # the variants without noslip glide
def test_the_settings_table_shows_noslip_is_what_sticks(
    load_example: Callable[[str], ModuleType], capsys: pytest.CaptureFixture[str]
) -> None:
    module = load_example("mujoco_contact_settings")
    default = module.measure(smj.DEFAULT_SETTINGS)
    assert default["stick_v"] < 1e-12 and default["drift"] < 1e-12
    assert default["slide_fn_err"] < 1e-6 and default["creep_after"] < 1e-5
    assert default["onset"] == pytest.approx(1.2, abs=0.02)  # the load reaches mu fn at 1.2 s
    off = module.measure(smj.MujocoSettings(noslip_iterations=0))
    assert off["stick_v"] > 1e-2  # without noslip the soft friction creeps at cm/s
    joint = module.measure(smj.MujocoSettings(damper="joint"))
    assert joint["stick_v"] > 1e-4  # the implicit damper leaves noslip a slip of mm/s
