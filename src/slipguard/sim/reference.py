"""A reference solution with scipy's ``solve_ivp`` (Radau or LSODA), for tests and benchmarks.

Independent of what it checks.  The compiled integrator
(:mod:`slipguard.sim.integrator`), the numpy friction laws
(:mod:`slipguard.model.lugre`) and the simulator's output columns
(:func:`slipguard.sim.simulate.output_columns`) are not used here: the
right-hand side of equations (1)-(6) and the measured force are written again
below, from the equations of docs/model.md section 1, in their expanded form

    m x2' = -k (x1 - xb) - beta (x2 - xb') - g          pad
    M x4' =  g + load                                   object
    z'    =  v - sigma0 |v| z / s,      v = x2 - x4     bristles
    g     =  sigma0 z + (sigma1 + sigma2) v - sigma0 sigma1 |v| z / s
    s     =  fn lam (mu_d + (mu_s - mu_d) exp(-(v / nu0)^2))

(``lam`` is ``mu_scale``), so that a term dropped or mistyped in the
simulator's formulas shows as a difference.  Without contact
(``fn lam <= CONTACT_FREE``) g = 0 and the bristles relax as
``z' = -sigma0 z / max(sigma1, 1e-6 sigma0)`` (docs/model.md, "Loss of
contact").  The force the sensor measures is ``k (x1 - xb) + beta (x2 - xb')``,
or ``-g`` for a rigid pad; the utilisation ``rho = sigma0 |z| / s`` and the
sliding velocity ``w = sigma0 |v| z / s`` (docs/format.md, outputs) are also
computed here.

Shared with the simulator, because they are not what this module checks: the
scenario and its input signals' values (:mod:`slipguard.scenario`, tested in
``tests/scenario``), the sensor model (:func:`slipguard.sim.sensor.apply_sensor`)
and the merging of sliding samples into slip events (:class:`Run`).

The integration restarts at every time where an input or its derivative jumps,
so the solver only ever sees smooth pieces; a step component belongs to the
piece that starts at its time, a kink's derivative to the piece after it.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, Literal

import numpy as np
from numpy.typing import NDArray
from scipy.integrate import cumulative_trapezoid, solve_ivp

from slipguard.scenario.schema import Scenario
from slipguard.scenario.signals import Component, Signal
from slipguard.sim.run import Run
from slipguard.sim.sensor import apply_sensor

__all__ = ["reference_states", "simulate_reference", "reference_columns", "CONTACT_FREE", "Method"]

#: the stiff solvers of ``solve_ivp`` the reference may use
Method = Literal["Radau", "LSODA", "BDF"]

#: at or below this normal force times mu_scale, N, there is no contact (docs/model.md: a 1 nN floor)
CONTACT_FREE = 1e-9


# --------------------------------------------------------------------------- the inputs on one smooth piece


def _slope(c: Component, t: float) -> float:
    """The component's time derivative at ``t``, from the right at a kink (format v1's components)."""
    if c.kind == "ramp":
        return c.number("rate") if c.number("start") <= t < c.number("stop") else 0.0
    if c.kind == "sine":
        start, omega = c.number("start"), 2.0 * math.pi * c.number("frequency")
        if t < start:
            return 0.0
        return c.number("amplitude") * omega * math.cos(omega * (t - start) + c.number("phase"))
    if c.kind == "table":
        tt, vv = np.asarray(c.series("t")), np.asarray(c.series("value"))
        i = int(np.searchsorted(tt, t, side="right")) - 1
        return float((vv[i + 1] - vv[i]) / (tt[i + 1] - tt[i])) if 0 <= i < len(tt) - 1 else 0.0
    return 0.0  # constant, step


def _on_piece(signal: Signal, t: float, t_mid: float) -> tuple[float, float]:
    """Value and derivative at ``t`` of the smooth piece that contains ``t_mid``.

    Steps are switched, and piecewise-constant slopes read, at the piece's
    midpoint; a sine's derivative, continuous on the piece, at ``t``.
    """
    if not signal.components:
        return signal.default, 0.0
    value = sum(float(c.value(t_mid if c.kind == "step" else t)) for c in signal.components)
    slope = sum(_slope(c, t if c.kind == "sine" else t_mid) for c in signal.components)
    return value, slope


def _breakpoints(scenario: Scenario, t_end: float) -> list[float]:
    """Sorted times in (0, t_end) where an input or its derivative jumps, then t_end."""
    points = {
        b
        for sig in (scenario.base, scenario.load, scenario.grip, scenario.mu_scale)
        for b in sig.breakpoints()
        if 0.0 < b < t_end
    }
    return [*sorted(points), t_end]


# --------------------------------------------------------------------------- equations (1)-(6)


def _stribeck(v: NDArray[np.float64] | float, fn: NDArray[np.float64] | float, scenario: Scenario) -> Any:
    """s = fn (mu_d + (mu_s - mu_d) exp(-(v / nu0)^2)), N (``fn`` already times mu_scale)."""
    c = scenario.contact
    return fn * c.mu_d + fn * (c.mu_s - c.mu_d) * np.exp(-np.square(np.divide(v, c.nu0)))


def _rhs(scenario: Scenario, t_mid: float) -> Callable[[float, NDArray[np.float64]], NDArray[np.float64]]:
    """dy/dt of y = (x1, x2, x3, x4, z) on the smooth piece around ``t_mid``."""
    c = scenario.contact
    s0, s1, s2 = c.sigma0, c.sigma1, c.sigma2

    def f(t: float, y: NDArray[np.float64]) -> NDArray[np.float64]:
        xb, dxb = _on_piece(scenario.base, t, t_mid)
        grip, _ = _on_piece(scenario.grip, t, t_mid)
        lam, _ = _on_piece(scenario.mu_scale, t, t_mid)
        load, _ = _on_piece(scenario.load, t, t_mid)
        fn = grip * lam
        x1, x2, x4, z = y[0], y[1], y[3], y[4]
        if c.rigid_pad:
            x1, x2 = xb, dxb
        if c.fixed_object:
            x4 = 0.0
        v = x2 - x4
        if fn > CONTACT_FREE:
            s = float(_stribeck(v, fn, scenario))
            dz = v - s0 * abs(v) * z / s
            g = s0 * z + (s1 + s2) * v - s0 * s1 * abs(v) * z / s
        else:
            dz = -s0 * z / max(s1, 1e-6 * s0)
            g = 0.0
        dy = np.zeros(5)
        dy[4] = dz
        if not c.rigid_pad:
            dy[0] = x2
            dy[1] = (-c.k * (x1 - xb) - c.beta * (x2 - dxb) - g) / c.m
        if not c.fixed_object:
            dy[2] = x4
            dy[3] = (g + load) / c.object_mass
        return dy

    return f


def _base_at(scenario: Scenario, t: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """xb and xb' at the output times (xb' from the right at a kink), m and m/s."""
    xb = (
        np.array([sum(float(c.value(ti)) for c in scenario.base.components) for ti in t])
        if scenario.base.components
        else np.zeros(len(t))
    )
    dxb = np.array([sum(_slope(c, float(ti)) for c in scenario.base.components) for ti in t])
    return xb, dxb


def reference_states(
    scenario: Scenario,
    t: NDArray[np.float64] | None = None,
    rtol: float = 1e-9,
    atol: float = 1e-12,
    method: Method = "Radau",
) -> NDArray[np.float64]:
    """States x1..x5 at ``t``, integrated by ``solve_ivp``, restarted at every input discontinuity.

    Parameters
    ----------
    scenario : Scenario
        What to integrate (open loop).
    t : ndarray, optional
        Output times, s, increasing from 0 (default: the sample times ``i / rate``).
    rtol, atol : float
        Tolerances of ``solve_ivp`` (``atol`` in the states' units: m, m/s).
    method : {"Radau", "LSODA", "BDF"}
        The stiff solver of ``solve_ivp``.

    Returns
    -------
    ndarray, shape (len(t), 5)
        x1, x2 (m, m/s), x3, x4 (m, m/s), z (m); a rigid pad's x1, x2 are the
        base's, a fixed object's x3, x4 are 0.

    Raises
    ------
    RuntimeError
        When the solver fails on a piece.
    """
    t = np.arange(scenario.n_samples) / scenario.sensor.rate if t is None else np.asarray(t, dtype=float)
    stops = [float(t[0]), *_breakpoints(scenario, float(t[-1]))]
    out = np.zeros((len(t), 5))
    y = np.zeros(5)
    for a, b in zip(stops[:-1], stops[1:], strict=True):
        mask = (t > a) & (t <= b) if a > t[0] else (t >= a) & (t <= b)
        t_eval = np.union1d(t[mask], [b])
        sol = solve_ivp(_rhs(scenario, 0.5 * (a + b)), (a, b), y, method=method, rtol=rtol, atol=atol, t_eval=t_eval)
        if not sol.success:
            msg = f"reference integration failed on [{a}, {b}]: {sol.message}"
            raise RuntimeError(msg)
        out[mask] = sol.y[:, np.isin(t_eval, t[mask])].T
        y = sol.y[:, -1]
    xb, dxb = _base_at(scenario, t)
    if scenario.contact.rigid_pad:
        out[:, 0], out[:, 1] = xb, dxb
    if scenario.contact.fixed_object:
        out[:, 2:4] = 0.0
    return out


def reference_columns(scenario: Scenario, t: NDArray[np.float64], x: NDArray[np.float64]) -> dict[str, NDArray[Any]]:
    """The output columns of format v1 from reference states, by this module's own formulas.

    Parameters
    ----------
    scenario : Scenario
        The scenario (open loop).
    t : ndarray
        Sample times, s.
    x : ndarray, shape (len(t), 5)
        States from :func:`reference_states`.

    Returns
    -------
    dict of str to ndarray
        The columns of :data:`slipguard.sim.run.COLUMNS` (forces N, positions
        m, velocities m/s).
    """
    c = scenario.contact
    xb, dxb = _base_at(scenario, t)
    fn_true = scenario.grip(t)
    f_lim = fn_true * scenario.mu_scale(t)
    v = x[:, 1] - x[:, 3]
    z = x[:, 4]
    contact = f_lim > CONTACT_FREE
    s = np.where(contact, _stribeck(v, np.where(contact, f_lim, 1.0), scenario), 1.0)
    if c.rigid_pad:
        g = c.sigma0 * z + (c.sigma1 + c.sigma2) * v - c.sigma0 * c.sigma1 * np.abs(v) * z / s
        ft_true = -np.where(contact, g, 0.0)
    else:
        ft_true = c.k * (x[:, 0] - xb) + c.beta * (x[:, 1] - dxb)
    rho = np.where(contact, c.sigma0 * np.abs(z) / s, 1.0)
    w = np.where(contact, c.sigma0 * np.abs(v) * z / s, v)
    sliding = ((rho >= scenario.truth.utilisation) & (np.abs(w) >= scenario.truth.min_sliding_velocity)).astype(np.int8)
    ft, fn = apply_sensor(ft_true, fn_true, scenario.sensor)
    data: dict[str, NDArray[Any]] = {
        "t": t,
        "ft": ft,
        "fn": fn,
        "ft_true": ft_true,
        "fn_true": fn_true,
        "load": scenario.load(t),
        "base": xb,
    }
    for i in range(5):
        data[f"x{i + 1}"] = x[:, i]
    data["v_rel"], data["rho"], data["w"] = v, rho, w
    data["slip_disp"] = cumulative_trapezoid(np.abs(w).astype(float), t, initial=0)
    data["sliding"] = sliding
    data["gross_slip"] = cumulative_trapezoid((np.abs(w) * sliding).astype(float), t, initial=0)
    return data


def simulate_reference(scenario: Scenario, rtol: float = 1e-9, atol: float = 1e-12, method: Method = "Radau") -> Run:
    """The full output table of a scenario from the reference (noise as in :func:`slipguard.sim.simulate`).

    Parameters
    ----------
    scenario : Scenario
        The scenario (open loop).
    rtol, atol : float
        Tolerances of ``solve_ivp``.
    method : {"Radau", "LSODA", "BDF"}
        The stiff solver.

    Returns
    -------
    Run
        The columns of format v1, computed by this module alone from its states.
    """
    t = np.arange(scenario.n_samples) / scenario.sensor.rate
    return Run(scenario, reference_columns(scenario, t, reference_states(scenario, t, rtol, atol, method)))
