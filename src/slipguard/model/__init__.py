"""The contact model, each formula once: LuGre friction (eqs 4-6), the force the sensor reads, the actuator, the sensor.

- :mod:`~slipguard.model.lugre`: the Stribeck curve, the bristle rate, the friction force;
- :mod:`~slipguard.model.contact`: the true tangential force of a run or of one sample;
- :mod:`~slipguard.model.actuator`: the grip actuator's lag and rate limit;
- :mod:`~slipguard.model.sensor`: delay, noise, quantisation and dropout, for a run or one sample.

The compiled integrator (:mod:`slipguard.sim.integrator`) evaluates its own
scalar twins of the friction and actuator laws inside a step; tests hold each
twin equal to the formula here.
"""

from slipguard.model.actuator import actuator_force, clip_command
from slipguard.model.contact import contact_stribeck, tangential_force, tangential_force_at
from slipguard.model.lugre import CONTACT_FORCE_MIN, bristle_rate, friction_force, steady_state_friction, stribeck
from slipguard.model.sensor import OnlineSensor, apply_sensor

__all__ = [
    "CONTACT_FORCE_MIN",
    "OnlineSensor",
    "actuator_force",
    "apply_sensor",
    "bristle_rate",
    "clip_command",
    "contact_stribeck",
    "friction_force",
    "steady_state_friction",
    "stribeck",
    "tangential_force",
    "tangential_force_at",
]
