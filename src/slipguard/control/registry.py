"""The grip controllers by name: one registry for the library, the sweep and the command line.

:data:`CONTROLLER_NAMES` names the controllers and ``CONTROLLERS`` maps each
name to its class; :func:`make_controller`
builds one by name, and :func:`resolve_controller` turns what a caller gave
(a controller object, or a name) into a controller for one scenario.
The classes are imported on first use: naming a controller costs nothing.
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

from slipguard._api import positional_deprecated
from slipguard.control.protocol import Controller
from slipguard.errors import EstimationError

if TYPE_CHECKING:  # pragma: no cover
    from slipguard.scenario.schema import Actuator, Contact, Scenario

# CONTROLLERS is built on first use by the module's __getattr__
__all__ = [
    "CONTROLLERS",  # noqa: F822
    "CONTROLLER_NAMES",
    "check_controller",
    "controller_class",
    "make_controller",
    "resolve_controller",
]

#: the controllers by name (the KF law, the KF law with its velocity term, and the three baselines) -> (module,
#: class), imported on first use so that the command line's parsers can name them without importing numpy
_CLASSES = {
    "kf": ("slipguard.control.grip", "GripController"),
    "kf-velocity": ("slipguard.control.grip", "VelocityGripController"),
    "constant": ("slipguard.control.baselines", "ConstantGrip"),
    "increase-only": ("slipguard.control.baselines", "IncreaseOnlyGrip"),
    "cone": ("slipguard.control.baselines", "ConeGrip"),
}
#: the names of the controllers, in the order the tables list them
CONTROLLER_NAMES = tuple(_CLASSES)
#: the controllers that are the KF law (told the sensor's delay; may measure mu with a dither)
_KF_LAWS = ("kf", "kf-velocity")


def __getattr__(name: str) -> Any:
    """``CONTROLLERS``, the dict of name -> class, built on first use (PEP 562)."""
    if name == "CONTROLLERS":
        return {n: controller_class(n) for n in CONTROLLER_NAMES}
    msg = f"module {__name__!r} has no attribute {name!r}"
    raise AttributeError(msg)


def controller_class(name: str) -> type:
    """The class of the controller called ``name``.

    Parameters
    ----------
    name : {"kf", "constant", "increase-only", "cone"}
        A controller's name.
    """
    module, cls = _CLASSES[check_controller(name)]
    found: type = getattr(importlib.import_module(module), cls)
    return found


def check_controller(name: str) -> str:
    """The name, if it names a controller; else an :class:`~slipguard.errors.EstimationError` naming the choices.

    Parameters
    ----------
    name : str
        A controller's name.
    """
    if not isinstance(name, str) or name not in _CLASSES:
        msg = f"unknown controller {name!r}; expected one of {', '.join(CONTROLLER_NAMES)}"
        raise EstimationError(msg)
    return name


@positional_deprecated(2, ("rate", "mu", "actuator"))
def make_controller(
    name: str, contact: Contact, *, rate: float, mu: float | None, actuator: Actuator | None = None, **kwargs: Any
) -> Any:
    """A fresh controller by name (:data:`CONTROLLER_NAMES`).

    Parameters
    ----------
    name : {"kf", "constant", "increase-only", "cone"}
        Which controller.
    contact : Contact
        The contact's model parameters.
    rate : float
        Control rate, Hz.
    mu : float or None
        Friction estimate mu_hat, > 0 (None: only ``"kf"`` with a ``dither``).
    actuator : Actuator, optional
        The actuator as the robot knows it.
    **kwargs
        Passed to the controller.
    """
    return controller_class(name)(contact, rate=rate, mu=mu, actuator=actuator, **kwargs)


def resolve_controller(
    controller: Controller | str, scenario: Scenario, *, mu: float | None = None, **kwargs: Any
) -> Controller:
    """A controller for one scenario: the object as given, or a fresh one built by name.

    Parameters
    ----------
    controller : Controller or str
        A controller object (used as it is), or a name of :data:`CONTROLLER_NAMES`,
        built for the scenario's contact, sensor rate and actuator (the KF
        law is also told the sensor's delay, as a robot knows its own).
    scenario : Scenario
        The scenario the controller will command.
    mu : float, optional
        Friction estimate mu_hat, > 0; needed for a controller given by name
        (except ``"kf"`` with a ``dither``, which measures it).
    **kwargs
        Passed to a controller built by name (its ``delay``, ``noise``, ...).

    Returns
    -------
    Controller
    """
    if isinstance(controller, str):
        check_controller(controller)
        if mu is None and not (controller in _KF_LAWS and kwargs.get("dither")):
            msg = f"the controller {controller!r} is given by name, so it needs the friction estimate mu"
            raise EstimationError(msg)
        if controller in _KF_LAWS and scenario.sensor.delay:
            kwargs.setdefault("delay", scenario.sensor.delay)
        built: Controller = make_controller(
            controller, scenario.contact, rate=scenario.sensor.rate, mu=mu, actuator=scenario.actuator, **kwargs
        )
        return built
    if not callable(getattr(controller, "update", None)):  # the annotation is not checked at run time
        msg = (
            f"a controller must be a name ({', '.join(CONTROLLER_NAMES)}) or an object with update(ft, fn, base), "
            f"got {type(controller).__name__}"
        )
        raise EstimationError(msg)
    if mu is not None or kwargs:
        given = ", ".join(["mu"] * (mu is not None) + sorted(kwargs))
        msg = f"{given} would be ignored: they build a controller given by name, and this one is an object"
        raise EstimationError(msg)
    return controller
