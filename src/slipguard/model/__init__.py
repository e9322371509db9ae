"""The contact model: LuGre friction (eqs 4-6) and the pad-object dynamics."""

from slipguard.model.lugre import friction_force, steady_state_friction, stribeck

__all__ = ["friction_force", "steady_state_friction", "stribeck"]
