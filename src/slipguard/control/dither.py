"""A small periodic grip component that lets the contact say whether it slides (docs/dither.md).

A stuck contact transmits its load whatever the grip does; a sliding one
transmits ``mu fn``, so its ft follows any change of fn.  Adding a small sine
to the grip command and demodulating ft against the measured fn at its
frequency (:mod:`slipguard.estimation.dither`) measures the coupling ``b`` of
``ft = a + b fn``: 0 stuck, mu sliding.

This module chooses the dither (:func:`default_dither`) and turns it into a
command component through the actuator (:func:`dither_command`).  It imports
only the model and the scenario's types, so the controller and the detector
both use it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from slipguard.errors import EstimationError
from slipguard.scenario.schema import Actuator, Contact

__all__ = [
    "Dither",
    "DEFAULT_AMPLITUDE",
    "RATE_SHARE",
    "SAMPLES_PER_PERIOD",
    "ACTUATOR_MARGIN",
    "GAP_RATIO",
    "stuck_modes",
    "pad_mode",
    "dither_band",
    "default_dither",
    "command_amplitude",
    "dither_command",
    "lockin_bandwidth",
]

#: the default amplitude of the dither at the contact, N (in fn)
DEFAULT_AMPLITUDE = 0.06
#: the share of the actuator's rate limit the dither may use (the rest is the grip law's)
RATE_SHARE = 0.5
#: at least this many samples per dither period
SAMPLES_PER_PERIOD = 10.0
#: the dither stays this many times above the actuator's corner 1/(2 pi tau), where the grip law moves fn
ACTUATOR_MARGIN = 3.0


@dataclass(frozen=True)
class Dither:
    """A grip dither: ``amplitude sin(2 pi frequency t)`` in the normal force at the contact.

    Parameters
    ----------
    amplitude : float
        Amplitude of the dither in the normal force that reaches the contact, N (> 0).
    frequency : float
        Its frequency, Hz (> 0).
    """

    amplitude: float
    frequency: float

    def __post_init__(self) -> None:
        for name in ("amplitude", "frequency"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and math.isfinite(v) and v > 0):
                msg = f"the dither's {name} must be a finite number > 0, got {v!r}"
                raise EstimationError(msg)


def stuck_modes(contact: Contact) -> tuple[float, ...]:
    """Natural frequencies of the stuck contact, Hz (undamped; pad, bristle and object as springs and masses).

    Stuck, the pad (mass m, on the sensor spring k) and the object (mass M)
    are joined by the bristles' stiffness sigma0: a free object on a
    compliant pad has two modes (about ``sqrt(k / (m + M))`` and
    ``sqrt(sigma0 (1/m + 1/M))``), a fixed object one
    (``sqrt((k + sigma0) / m)``), a rigid pad one (``sqrt(sigma0 / M)``).

    Parameters
    ----------
    contact : Contact
        The contact's parameters.
    """
    s0 = float(contact.sigma0)
    if contact.rigid_pad:
        w2 = [s0 / contact.object_mass]
    elif contact.fixed_object:
        w2 = [(contact.k + s0) / contact.m]
    else:
        m, M, k = float(contact.m), contact.object_mass, float(contact.k)
        stiff = np.array([[k + s0, -s0], [-s0, s0]])
        w2 = sorted(float(v.real) for v in np.linalg.eigvals(stiff / np.array([[m], [M]])))
    return tuple(math.sqrt(max(v, 0.0)) / (2.0 * math.pi) for v in w2)


def pad_mode(contact: Contact) -> float:
    """The sliding pad's natural frequency ``sqrt(k / m) / (2 pi)``, Hz (``inf`` for a rigid pad).

    While the object slides the pad is held by the sensor spring k alone and
    ft measures the friction force through it: ``ft / F = (k + j w beta) /
    (k - m w^2 + j w beta)``.

    Parameters
    ----------
    contact : Contact
        The contact's parameters.
    """
    return math.inf if contact.rigid_pad else math.sqrt(contact.k / contact.m) / (2.0 * math.pi)


def dither_band(contact: Contact, actuator: Actuator | None, rate: float) -> tuple[float, float]:
    """The frequencies a dither may use, Hz: ``(lo, hi)``.

    ``lo`` is ``ACTUATOR_MARGIN`` times the actuator's corner ``1 / (2 pi
    tau)`` (the band where the grip law itself moves fn; 5 Hz for an ideal
    actuator, above the loads of a hand-held object); ``hi`` is the lowest of
    ``rate / SAMPLES_PER_PERIOD`` and half the sliding pad's mode (where ft
    still measures the friction force within a third).

    Parameters
    ----------
    contact : Contact
        The contact's parameters.
    actuator : Actuator or None
        The grip actuator (None: ideal).
    rate : float
        Sensor rate, Hz.
    """
    tau = 0.0 if actuator is None else float(actuator.tau)
    lo = ACTUATOR_MARGIN / (2.0 * math.pi * tau) if tau > 0 else 5.0
    hi = min(float(rate) / SAMPLES_PER_PERIOD, 0.5 * pad_mode(contact))
    return lo, hi


#: a stretch of the band whose ends are this far apart (ratio) puts its centre sqrt(3) = 1.7 times from each
GAP_RATIO = 3.0


def _gap_centre(lo: float, hi: float, modes: tuple[float, ...]) -> tuple[float, float, float]:
    """The log-centre of the highest stretch of ``[lo, hi]`` free of ``modes`` spanning GAP_RATIO (else the widest)."""
    edges = sorted({lo, hi, *(f for f in modes if lo < f < hi)})
    gaps = list(zip(edges[:-1], edges[1:], strict=True))
    wide = [g for g in gaps if g[1] >= GAP_RATIO * g[0]]
    best = wide[-1] if wide else max(gaps, key=lambda e: e[1] / e[0])
    return math.sqrt(best[0] * best[1]), best[0], best[1]


def command_amplitude(dither: Dither, actuator: Actuator | None) -> float:
    """The command amplitude that gives ``dither.amplitude`` at the contact through the actuator's lag, N.

    A first-order lag passes a sine of angular frequency w with gain
    ``1 / sqrt(1 + (w tau)^2)``; the command is larger by the inverse.

    Parameters
    ----------
    dither : Dither
        The dither wanted at the contact.
    actuator : Actuator or None
        The actuator (None: ideal).
    """
    tau = 0.0 if actuator is None else float(actuator.tau)
    return dither.amplitude * math.hypot(1.0, 2.0 * math.pi * dither.frequency * tau)


def default_dither(contact: Contact, actuator: Actuator | None, rate: float, amplitude: float | None = None) -> Dither:
    """The dither chosen from the actuator's band and the contact's resonances (docs/dither.md).

    The frequency is the log-centre of the highest stretch of
    :func:`dither_band` free of the stuck contact's modes
    (:func:`stuck_modes`) whose ends are at least ``GAP_RATIO`` apart (the
    widest if none is): as far as possible, in octaves, from the ringing of
    the stuck contact (which ft shows whatever fn does), from the band in
    which the grip law and the load move, and from the pad mode through
    which ft measures a sliding contact's friction, and, of two such
    stretches, the higher one (the lock-in's window is shorter).  The amplitude
    (default :data:`DEFAULT_AMPLITUDE`) is lowered, if need be, so that the
    command's rate ``2 pi f A_cmd`` (:func:`command_amplitude`) stays within
    :data:`RATE_SHARE` of the actuator's rate limit.

    Parameters
    ----------
    contact : Contact
        The contact's parameters.
    actuator : Actuator or None
        The grip actuator (None: ideal).
    rate : float
        Sensor and control rate, Hz.
    amplitude : float, optional
        Amplitude wanted at the contact, N.

    Returns
    -------
    Dither

    Raises
    ------
    EstimationError
        When the band is empty (a sensor too slow for a dither above the actuator's band).
    """
    lo, hi = dither_band(contact, actuator, rate)
    if not hi > lo:
        msg = (
            f"no dither frequency fits: the actuator's band ends at {lo:.3g} Hz and the sensor rate and the pad "
            f"allow at most {hi:.3g} Hz; give the dither's frequency"
        )
        raise EstimationError(msg)
    f, _, _ = _gap_centre(lo, hi, stuck_modes(contact))
    a = DEFAULT_AMPLITUDE if amplitude is None else float(amplitude)
    if actuator is not None and math.isfinite(actuator.rate_limit):
        gain = command_amplitude(Dither(1.0, f), actuator)
        a = min(a, RATE_SHARE * actuator.rate_limit / (2.0 * math.pi * f * gain))
    return Dither(a, f)


def lockin_bandwidth(contact: Contact, frequency: float) -> float:
    """Corner of the lock-in's low-pass for a dither at ``frequency``, Hz.

    A third of the distance to the nearest stuck mode (:func:`stuck_modes`)
    or to half the dither frequency (the band of the load and the grip law),
    whichever is nearer: their content then reaches the demodulated signal
    attenuated by at least ``1 / (1 + 3^2)`` per pole pair.

    Parameters
    ----------
    contact : Contact
        The contact's parameters.
    frequency : float
        The dither frequency, Hz.
    """
    near = min([0.5 * frequency, *(abs(frequency - f) for f in stuck_modes(contact))])
    return max(near / 3.0, 1e-3 * frequency)


def dither_command(t: float, dither: Dither, actuator: Actuator | None) -> float:
    """The dither's part of the grip command at time ``t``, N: ``A_cmd sin(2 pi f t)``.

    Parameters
    ----------
    t : float
        Time, s.
    dither : Dither
        The dither at the contact.
    actuator : Actuator or None
        The actuator (its lag sets ``A_cmd``, :func:`command_amplitude`).
    """
    return command_amplitude(dither, actuator) * math.sin(2.0 * math.pi * dither.frequency * t)
