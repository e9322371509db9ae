"""Slip-avoidance grip control: the KF-residual law and its baselines (docs/method.md section 4)."""

from __future__ import annotations

from typing import Any

from slipguard.control.baselines import ConeGrip, ConstantGrip, IncreaseOnlyGrip
from slipguard.control.grip import GripController, GripSettings
from slipguard.errors import EstimationError
from slipguard.scenario.schema import Actuator, Contact

__all__ = ["CONTROLLERS", "ConeGrip", "ConstantGrip", "GripController", "GripSettings", "IncreaseOnlyGrip",
           "make_controller"]  # fmt: skip

#: the controllers by name: the KF law and the three baselines
CONTROLLERS: dict[str, type] = {"kf": GripController, "constant": ConstantGrip, "increase-only": IncreaseOnlyGrip,
                                "cone": ConeGrip}  # fmt: skip


def make_controller(name: str, contact: Contact, rate: float, mu: float, actuator: Actuator | None = None,
                    **kwargs: Any) -> Any:  # fmt: skip
    """A fresh controller by name (:data:`CONTROLLERS`).

    Parameters
    ----------
    name : {"kf", "constant", "increase-only", "cone"}
        Which controller.
    contact : Contact
        The contact's model parameters.
    rate : float
        Control rate, Hz.
    mu : float
        Friction estimate mu_hat, > 0.
    actuator : Actuator, optional
        The actuator as the robot knows it.
    **kwargs
        Passed to the controller.
    """
    if name not in CONTROLLERS:
        msg = f"unknown controller {name!r}; expected one of {', '.join(CONTROLLERS)}"
        raise EstimationError(msg)
    return CONTROLLERS[name](contact, rate, mu, actuator=actuator, **kwargs)
