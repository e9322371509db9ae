"""Closed-loop simulation: a grip controller stepped at the sensor rate.

At each sample the controller reads the measured forces (the sensor effects
of the scenario applied, so it sees the same noise, delay and dropouts as an
open-loop run with the same seed) and the base position, and returns a normal
force command.  The command is held until the next sample and passes through
the scenario's ``[actuator]``: a first-order lag ``tau`` with its rate capped
at ``rate_limit`` and its value kept in ``[fn_min, fn_max]`` (docs/model.md,
"Closed loop").  The contact is integrated between samples by the same
compiled integrator as in open loop, the actuator's force entering it as an
input known in closed form.

:class:`SensorFaults` adds faults to the controller's sensor feed only (the
plant and its ground truth are the same run for run): lost samples, gaps
(runs of lost samples) and spikes, drawn from their own seeded generator so
that the scenario's noise stays the same with and without faults.  A sample
that arrives after its control tick is, to the controller, lost at that tick
(the next tick brings a newer one); a constant latency is the scenario's
``sensor.delay``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

from slipguard import _jit
from slipguard._slots import CODE_ACTUATOR, U_GRIP
from slipguard.control.protocol import Controller
from slipguard.errors import SlipguardError
from slipguard.model.actuator import actuator_force, clip_command
from slipguard.model.contact import tangential_force_at
from slipguard.model.sensor import OnlineSensor
from slipguard.scenario.schema import Actuator, Scenario
from slipguard.sim.integrator import integrate, pack_contact, pack_inputs
from slipguard.sim.open_loop import (
    DEFAULT_TOLERANCE,
    H_MAX,
    Tolerance,
    fill_prescribed,
    input_breakpoints,
    output_columns,
    sample_times,
)
from slipguard.sim.run import CLOSED_LOOP_COLUMNS, Run

__all__ = ["Controller", "SensorFaults", "fault_masks", "simulate_closed_loop", "actuator_force"]

#: the integrator's input slot of the normal force, and the code of the actuator's input (slipguard._slots)
_GRIP_SLOT = float(U_GRIP)
_ACTUATOR_CODE = float(CODE_ACTUATOR)


@dataclass(frozen=True)
class SensorFaults:
    """Faults injected into the controller's sensor feed (the plant is unchanged).

    Parameters
    ----------
    dropout : float
        Probability that a sample is lost (NaN in ft and fn), in [0, 1).
    gap_rate : float
        Gaps (runs of lost samples) per second of run, >= 0.
    gap_length : float
        Length of each gap, s.
    spike_rate : float
        Probability that a sample is a spike, in [0, 1).
    spike_size : float
        A spike adds ``+-spike_size`` (N, each sign at random) to ft and to fn.
    seed : int
        Seed of the fault generator (``numpy.random.default_rng(seed)``).
    """

    dropout: float = 0.0
    gap_rate: float = 0.0
    gap_length: float = 0.02
    spike_rate: float = 0.0
    spike_size: float = 10.0
    seed: int = 0

    def __post_init__(self) -> None:
        for name in ("dropout", "spike_rate"):
            v = getattr(self, name)
            if not (math.isfinite(v) and 0.0 <= v < 1.0):
                msg = f"the fault {name} must be a probability in [0, 1), got {v!r}"
                raise SlipguardError(msg)
        for name in ("gap_rate", "gap_length", "spike_size"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v >= 0.0):
                msg = f"the fault {name} must be a finite number >= 0, got {v!r}"
                raise SlipguardError(msg)

    @property
    def any(self) -> bool:
        """Whether any fault is injected."""
        return self.dropout > 0 or (self.gap_rate > 0 and self.gap_length > 0) or self.spike_rate > 0


def fault_masks(
    faults: SensorFaults, n: int, rate: float
) -> tuple[NDArray[np.bool_], NDArray[np.float64], NDArray[np.float64]]:
    """Which of ``n`` samples are lost, and the spike added to ft and fn (N), for a feed at ``rate`` Hz.

    One generator, ``numpy.random.default_rng(faults.seed)``, draws in this
    order: the dropouts (``n`` uniforms), the gap starts (a uniform per
    sample, a gap starting with probability ``gap_rate / rate``), the spikes
    (``n`` uniforms) and their signs (``2 n``).  A spike on a lost sample is
    lost with it.

    Parameters
    ----------
    faults : SensorFaults
        The faults.
    n : int
        Number of samples.
    rate : float
        Sample rate, Hz.

    Returns
    -------
    lost : ndarray of bool
        Lost samples.
    spike_t, spike_n : ndarray
        Added to the measured ft and fn, N (0 where no spike).
    """
    rng = np.random.default_rng(faults.seed)
    lost = rng.random(n) < faults.dropout
    starts = np.flatnonzero(rng.random(n) < faults.gap_rate / rate)
    width = int(round(faults.gap_length * rate))
    for i in starts if width > 0 else ():
        lost[i : i + width] = True
    spiked = (rng.random(n) < faults.spike_rate) & ~lost
    signs = np.where(rng.random((2, n)) < 0.5, -1.0, 1.0)
    return lost, faults.spike_size * spiked * signs[0], faults.spike_size * spiked * signs[1]


class _Sensor(OnlineSensor):
    """The sensor law applied online (:class:`~slipguard.model.sensor.OnlineSensor`), and the injected faults."""

    def __init__(self, scenario: Scenario, faults: SensorFaults | None = None) -> None:
        s, n = scenario.sensor, scenario.n_samples
        super().__init__(s, n)
        self.spike_t: NDArray[np.float64] | None = None
        self.spike_n: NDArray[np.float64] | None = None
        if faults is not None and faults.any:
            lost, self.spike_t, self.spike_n = fault_masks(faults, n, s.rate)
            self.injected = {
                "lost": int(np.count_nonzero(lost & ~self.lost)),
                "spikes": int(np.count_nonzero(self.spike_t[~self.lost])),
            }
            self.lost = self.lost | lost
        else:
            self.injected = {"lost": 0, "spikes": 0}

    def read(self, i: int, ft_true: NDArray[np.float64], fn_true: NDArray[np.float64]) -> tuple[float, float]:
        """The measured (ft, fn) of sample ``i``, a spike added where one is injected."""
        ft, fn = super().read(i, ft_true, fn_true)
        if self.spike_t is not None and self.spike_n is not None and self.spike_t[i] != 0.0 and math.isfinite(ft):
            ft, fn = ft + float(self.spike_t[i]), fn + float(self.spike_n[i])
        return ft, fn


class _Inputs:
    """The known inputs at every sample time, evaluated once."""

    def __init__(self, scenario: Scenario, t: NDArray[np.float64]) -> None:
        self.base = scenario.base(t)
        self.dbase = scenario.base.derivative(t)
        self.scale = scenario.mu_scale(t)


def simulate_closed_loop(
    scenario: Scenario,
    controller: Controller,
    *,
    tol: Tolerance = DEFAULT_TOLERANCE,
    faults: SensorFaults | None = None,
) -> Run:
    """Simulate a scenario with ``controller`` commanding the normal force.

    Parameters
    ----------
    scenario : Scenario
        The scenario; its ``[[grip]]`` gives only fn at t = 0, its
        ``[actuator]`` (default: ideal, bounds 0-20 N) how fn follows the command.
    controller : Controller
        Stepped once per sensor sample.
    tol : Tolerance
        Error tolerances of the integrator.
    faults : SensorFaults, optional
        Faults added to what the controller reads (the measured columns
        record what it read; the ground truth is that of the plant).

    Returns
    -------
    Run
        The columns of format v1 plus ``fn_cmd``, ``residual``, ``alarm`` and
        ``mu_hat``; its ``stats`` count the injected ``lost`` samples and ``spikes``.
    """
    act = scenario.actuator or Actuator()
    c = scenario.contact
    t = sample_times(scenario)
    n = len(t)
    _jit.for_size(n, "a closed loop")  # before the controller's detector takes its first step
    p = pack_contact(c)
    rows, table = pack_inputs((scenario.base, scenario.load, scenario.grip, scenario.mu_scale))
    rows = np.vstack([rows[rows[:, 0] != _GRIP_SLOT], np.zeros((1, 7))])
    rows[-1, :2] = (_GRIP_SLOT, _ACTUATOR_CODE)
    breaks = input_breakpoints(scenario, float(t[-1]))
    sensor = _Sensor(scenario, faults)
    x = np.zeros((n, 5))
    ft_true, fn_true = np.zeros(n), np.zeros(n)
    ft_meas, fn_meas = np.zeros(n), np.zeros(n)
    record = {key: np.full(n, np.nan) for key in ("fn_cmd", "residual", "mu_hat")}
    alarm = np.zeros(n, dtype=np.int8)
    fn_true[0] = min(max(float(scenario.grip(0.0)), act.fn_min), act.fn_max)
    y, h, steps, rejected = np.zeros(5), 1e-5, 0, 0
    atol = tol.atol()
    inputs = _Inputs(scenario, t)
    k_break = 0
    for i in range(n):
        ft_true[i] = tangential_force_at(
            c, y, float(inputs.base[i]), float(inputs.dbase[i]), float(fn_true[i] * inputs.scale[i])
        )
        ft_meas[i], fn_meas[i] = sensor.read(i, ft_true, fn_true)
        command = clip_command(float(controller.update(ft_meas[i], fn_meas[i], float(inputs.base[i]))), i, act)
        record["fn_cmd"][i] = command
        record["residual"][i] = float(getattr(controller, "residual", math.nan))
        record["mu_hat"][i] = float(getattr(controller, "mu_hat", math.nan))
        alarm[i] = bool(getattr(controller, "alarm", False))
        if i == n - 1:
            break
        rows[-1, 2:] = (t[i], fn_true[i], command, act.tau, act.rate_limit)
        while k_break < len(breaks) and breaks[k_break] <= t[i]:
            k_break += 1
        stops = t[i + 1 : i + 2]
        if k_break < len(breaks) and breaks[k_break] < t[i + 1]:
            stops = np.append(breaks[k_break : np.searchsorted(breaks, t[i + 1])], t[i + 1])
        _, y, h, st, rj = integrate(t[i : i + 2], stops, p, rows, table, tol.rtol, atol, H_MAX, y, h)
        steps, rejected = steps + st, rejected + rj
        x[i + 1] = y
        fn_true[i + 1] = actuator_force(fn_true[i], command, t[i + 1] - t[i], act)
    fill_prescribed(scenario, t, x)
    data = output_columns(scenario, t, x, fn_true=fn_true, measured=(ft_meas, fn_meas))
    columns = {**record, "alarm": alarm}
    data.update((name, columns[name]) for name in CLOSED_LOOP_COLUMNS)
    return Run(scenario, data, {"steps": steps, "rejected": rejected, **sensor.injected})
