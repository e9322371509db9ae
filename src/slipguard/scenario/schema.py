"""The scenario of format v1 as frozen dataclasses (all quantities SI)."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, fields, replace
from pathlib import Path
from typing import TYPE_CHECKING

from slipguard.errors import ScenarioError
from slipguard.scenario.rules import FIELDS, cross_failures, field_failure
from slipguard.scenario.signals import Signal

if TYPE_CHECKING:  # pragma: no cover
    from _typeshed import DataclassInstance

__all__ = ["Contact", "Sensor", "Actuator", "Truth", "Scenario"]


def _validate(section: str, obj: DataclassInstance) -> None:
    """Every rule of :mod:`slipguard.scenario.rules` on one section's fields, on construction.

    A file's loader words its own message (with the file and the key); this
    is the same rule for a section built in code.
    """
    values: dict[str, float] = {}
    for f in fields(obj):
        name = f"{section}.{f.name}" if section else f.name
        value = getattr(obj, f.name)
        if name not in FIELDS or isinstance(value, str):
            continue
        failure = field_failure(name, value)
        if failure is not None:
            msg = f"{name} {failure}"
            raise ScenarioError(msg)
        values[f.name] = value
    for rule in cross_failures(section, values):
        key, other = rule.key.partition(".")[2], rule.other.partition(".")[2]
        msg = rule.text(repr(values[key]), repr(values[other]))
        raise ScenarioError(msg)


@dataclass(frozen=True)
class Contact:
    """Parameters of the pad-object contact (equations (1)-(6)).

    Parameters
    ----------
    m : float
        Pad mass, kg (unused with a rigid pad).
    k : float
        Pad tangential stiffness, N/m (unused with a rigid pad).
    beta : float
        Pad damping, N s/m (unused with a rigid pad).
    M : float or "fixed"
        Object mass, kg, or ``"fixed"`` for an object that cannot move.
    sigma0 : float
        Bristle stiffness, N/m.
    sigma1 : float
        Bristle damping, N s/m.
    sigma2 : float
        Viscous friction, N s/m.
    mu_s : float
        Static friction coefficient.
    mu_d : float
        Kinetic friction coefficient, ``0 < mu_d <= mu_s``.
    nu0 : float
        Stribeck velocity, m/s.
    pad : {"compliant", "rigid"}
        A rigid pad moves with the base.
    """

    m: float = 0.002
    k: float = 2000.0
    beta: float = 2.0
    M: float | str = 0.1
    sigma0: float = 1.0e4
    sigma1: float = 10.0
    sigma2: float = 0.1
    mu_s: float = 0.8
    mu_d: float = 0.6
    nu0: float = 1.0e-3
    pad: str = "compliant"

    def __post_init__(self) -> None:
        if self.pad not in ("compliant", "rigid"):
            msg = f'contact.pad = {self.pad!r} must be "compliant" or "rigid"'
            raise ScenarioError(msg)
        if isinstance(self.M, str) and self.M != "fixed":
            msg = f'contact.M = {self.M!r} must be a number > 0 or "fixed"'
            raise ScenarioError(msg)
        if self.M == "fixed" and self.pad == "rigid":
            msg = 'contact.M = "fixed" cannot go with contact.pad = "rigid": nothing could move'
            raise ScenarioError(msg)
        _validate("contact", self)

    @property
    def fixed_object(self) -> bool:
        """True when the object cannot move (``M = "fixed"``)."""
        return self.M == "fixed"

    @property
    def rigid_pad(self) -> bool:
        """True when the pad moves with the base."""
        return self.pad == "rigid"

    @property
    def object_mass(self) -> float:
        """The object mass in kg (``inf`` for a fixed object)."""
        return math.inf if self.fixed_object else float(self.M)

    def replace(self, **changes: float | str) -> Contact:
        """A copy with some parameters changed.

        Parameters
        ----------
        **changes : float or str
            New values, by field name (``mu_s=0.9``).
        """
        # mypy checks **changes against every field's type at once; __post_init__ checks each field
        return replace(self, **changes)  # type: ignore[arg-type]


@dataclass(frozen=True)
class Sensor:
    """What the force sensor does to the true forces.

    Parameters
    ----------
    rate : float
        Sampling rate of both forces, Hz.
    noise_t, noise_n : float
        Standard deviation of white noise on ft and fn, N.
    seed : int
        Seed of the noise and dropout generator.
    resolution : float
        Quantisation step, N (0: none).
    delay : int
        Whole samples of delay on both forces.
    dropout : float
        Probability that a sample is lost (NaN), in [0, 1).
    """

    rate: float = 1000.0
    noise_t: float = 0.0
    noise_n: float = 0.0
    seed: int = 0
    resolution: float = 0.0
    delay: int = 0
    dropout: float = 0.0

    def __post_init__(self) -> None:
        _validate("sensor", self)


@dataclass(frozen=True)
class Actuator:
    """How the normal force follows the command in closed loop.

    Parameters
    ----------
    tau : float
        First-order lag, s (0: ideal).
    rate_limit : float
        Largest rate of change of fn, N/s (``inf``: none).
    fn_min, fn_max : float
        Bounds of the normal force, N.
    """

    tau: float = 0.0
    rate_limit: float = math.inf
    fn_min: float = 0.0
    fn_max: float = 20.0

    def __post_init__(self) -> None:
        _validate("actuator", self)


@dataclass(frozen=True)
class Truth:
    """Parameters of the ground-truth slip labelling.

    Parameters
    ----------
    utilisation : float
        Friction utilisation rho at or above which the contact may slide.
    min_sliding_velocity : float
        Gross sliding velocity |w|, m/s, at or above which it slides.
    min_event : float
        Shortest slip event kept, s.
    merge_gap : float
        Slip runs closer than this are one event, s.
    """

    utilisation: float = 0.95
    min_sliding_velocity: float = 1.0e-3
    min_event: float = 0.005
    merge_gap: float = 0.02

    def __post_init__(self) -> None:
        _validate("truth", self)


@dataclass(frozen=True)
class Scenario:
    """One run of the contact model: parameters, sensor and inputs.

    Parameters
    ----------
    duration : float
        Length of the run, s.
    contact : Contact
        The contact's parameters.
    sensor : Sensor
        The sensor.
    load, grip, base, mu_scale : Signal
        External tangential force on the object (N), normal force (N), base
        position (m) and friction multiplier, as functions of time.
    actuator : Actuator or None
        The grip actuator (closed-loop scenarios only).
    truth : Truth
        Ground-truth labelling parameters.
    name : str
        A label.
    source : str
        Where the scenario came from (a path or a built-in name), for messages.
    """

    duration: float
    contact: Contact = field(default_factory=Contact)
    sensor: Sensor = field(default_factory=Sensor)
    load: Signal = field(default_factory=Signal)
    grip: Signal = field(default_factory=Signal)
    base: Signal = field(default_factory=Signal)
    mu_scale: Signal = field(default_factory=lambda: Signal(default=1.0))
    actuator: Actuator | None = None
    truth: Truth = field(default_factory=Truth)
    name: str = ""
    source: str = "<scenario>"

    def __post_init__(self) -> None:
        _validate("", self)

    @property
    def n_samples(self) -> int:
        """Number of sensor samples, t = i / rate from 0 through ``duration``."""
        return int(math.floor(self.duration * self.sensor.rate + 1e-9)) + 1

    @property
    def label(self) -> str:
        """A short label: the file's stem (or built-in name), else the name."""
        if self.source and not self.source.startswith("<"):
            return Path(self.source).name.removesuffix(".toml")
        return self.name or "scenario"

    def replace(self, **changes: object) -> Scenario:
        """A copy with some fields changed (see :func:`dataclasses.replace`).

        Parameters
        ----------
        **changes : object
            New values, by field name (``duration=1.0``, ``contact=...``).
        """
        # mypy checks **changes against every field's type at once; __post_init__ checks each field
        return replace(self, **changes)  # type: ignore[arg-type]
