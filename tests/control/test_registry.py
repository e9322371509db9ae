"""The one registry of controllers: a controller is an object or a name, alike in simulate() and closed_loop_run."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

import slipguard as sg
from slipguard.control import CONTROLLER_NAMES, CONTROLLERS, Controller, GripController, resolve_controller
from slipguard.errors import EstimationError, ScenarioError
from slipguard.evaluation.control_scores import closed_loop_run

MU = 0.601


def test_every_named_controller_is_a_controller() -> None:
    sc = sg.load_scenario("grip-release")
    assert tuple(CONTROLLERS) == CONTROLLER_NAMES
    for name in CONTROLLER_NAMES:
        ctl = resolve_controller(name, sc, mu=MU)
        assert isinstance(ctl, CONTROLLERS[name])
        assert isinstance(ctl, Controller)


def test_a_name_builds_what_the_object_is() -> None:
    # the same controller given by name and as an object: the same run, sample for sample
    sc = sg.load_scenario("payload-bump")
    by_name = sg.simulate(sc, controller="kf", mu=MU)
    by_object = sg.simulate(sc, controller=GripController(sc.contact, rate=sc.sensor.rate, mu=MU, actuator=sc.actuator))
    through_eval = closed_loop_run(sc, GripController(sc.contact, rate=sc.sensor.rate, mu=MU, actuator=sc.actuator))
    for col in ("fn_cmd", "fn_true", "ft", "residual"):
        np.testing.assert_array_equal(by_name[col], by_object[col])
        np.testing.assert_array_equal(by_name[col], through_eval[col])
    assert np.ptp(by_name.fn_cmd) > 0  # the controller did command something


def test_resolve_refuses_what_it_cannot_stand_behind() -> None:
    sc = sg.load_scenario("grip-release")
    with pytest.raises(EstimationError, match="needs the friction estimate mu"):
        resolve_controller("kf", sc)
    with pytest.raises(EstimationError, match="unknown controller 'pid'"):
        resolve_controller("pid", sc, mu=MU)
    with pytest.raises(EstimationError, match="mu would be ignored"):
        resolve_controller(GripController(sc.contact, rate=sc.sensor.rate, mu=MU), sc, mu=MU)
    with pytest.raises(EstimationError, match="update"):
        resolve_controller(object(), sc)  # type: ignore[arg-type]
    with pytest.raises(ScenarioError, match="no controller is given"):
        sg.simulate(sc, mu=MU)


def test_the_kf_law_given_by_name_is_told_the_sensor_delay() -> None:
    sc = sg.load_scenario("grip-release")
    delayed = dataclasses.replace(sc, sensor=dataclasses.replace(sc.sensor, delay=3))
    assert resolve_controller("kf", delayed, mu=MU).delay == 3
    assert resolve_controller("kf", sc, mu=MU).delay == 0
