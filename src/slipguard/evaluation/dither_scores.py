"""Scoring the grip dither (``slipguard evaluate SUITE --dither``; docs/dither.md).

Each scenario gets the default dither (:func:`slipguard.control.dither.default_dither`,
an ideal actuator: in open loop the grip signal is the normal force) as one
more ``[[grip]]`` sine; the run is scored against its ground truth with

- ``dither``: force only, no friction estimate; its mu_hat is scored while
  it says sliding and the contact truly slides, against ``mu_d * mu_scale``;
- ``kf``: the Kalman detector with the stand-in mu_hat (mu_d lowered by 2 %);
- ``cone (true mu_d)``: the friction cone with the contact's true mu_d.

:func:`grip_cost` measures what the dither costs a closed loop: the KF law
with and without it (extra mean grip, N; gross slip, mm), and the KF law
with the dither and no mu_hat at all.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from slipguard.errors import EstimationError
from slipguard.scenario import Scenario
from slipguard.scenario.signals import Component, Signal

__all__ = ["MU_TOLERANCE", "dithered", "evaluate_dithered", "format_dithered", "grip_cost", "format_grip_cost"]

#: mu_hat counts as right within this relative error of the truth
MU_TOLERANCE = 0.05


def dithered(scenario: Scenario, amplitude: float | None = None, frequency: float | None = None) -> Scenario:
    """The scenario with the default dither added to its grip (an open-loop ``[[grip]]`` sine).

    Parameters
    ----------
    scenario : Scenario
        The scenario.
    amplitude : float, optional
        Amplitude in fn, N (default :data:`~slipguard.control.dither.DEFAULT_AMPLITUDE`).
    frequency : float, optional
        Frequency, Hz (default: the rule's).

    Raises
    ------
    EstimationError
        When no dither frequency fits the contact and the sensor
        (:func:`~slipguard.control.dither.default_dither`).
    """
    from slipguard.control.dither import DEFAULT_AMPLITUDE, Dither, default_dither

    if frequency is None:
        d = default_dither(scenario.contact, None, scenario.sensor.rate, amplitude)
    else:
        d = Dither(DEFAULT_AMPLITUDE if amplitude is None else amplitude, frequency)
    sine = Component("sine", {"amplitude": d.amplitude, "frequency": d.frequency})
    return scenario.replace(
        grip=Signal((*scenario.grip.components, sine), scenario.grip.default), name=f"{scenario.label} (dithered)"
    )


def _mu_scores(run: Any, sliding: np.ndarray, mu_hat: np.ndarray) -> dict[str, float]:
    truth = run.scenario.contact.mu_d * run.scenario.mu_scale(run.t)
    both = sliding & np.asarray(run["sliding"]).astype(bool) & np.isfinite(mu_hat)
    if not both.any():
        return {"mu_samples": 0, "mu_within": float("nan"), "mu_err_median": float("nan")}
    err = np.abs(mu_hat[both] / truth[both] - 1.0)
    return {
        "mu_samples": int(both.sum()),
        "mu_within": float(np.mean(err <= MU_TOLERANCE)),
        "mu_err_median": float(np.median(err)),
    }


def _sigma_stuck(run: Any, res: Any) -> float:
    """The median uncertainty of the coupling where the contact is truly stuck and the lock-in can tell."""
    stuck = ~np.asarray(run["sliding"]).astype(bool) & res.tellable
    return float(np.median(res.mu_std[stuck])) if stuck.any() else float("nan")


def evaluate_dithered(
    suite: Iterable[str | Path],
    amplitude: float | None = None,
    frequency: float | None = None,
    bandwidth: float | None = None,
    engine: str = "lugre",
) -> list[dict[str, Any]]:
    """Simulate the dithered suite and score ``dither`` (force only) against ``kf`` (mu_hat) and the true cone.

    Parameters
    ----------
    suite : iterable of str or Path
        Scenario files, folders, built-in names, or ``builtin``.
    amplitude : float, optional
        The dither's amplitude in fn, N.
    frequency : float, optional
        The dither's frequency, Hz (default: the rule's, per scenario).
    bandwidth : float, optional
        The lock-in's corner, Hz (default: the rule's).
    engine : {"lugre", "mujoco"}
        The simulator (:func:`slipguard.simulate`; MuJoCo's contact, the
        dither chosen from the scenario's contact as on LuGre).

    Returns
    -------
    list of dict
        Per scenario and method: ``scenario, method, events, detected,
        delays (s), false_alarms, minutes`` and for ``dither`` ``mu_samples,
        mu_within, mu_err_median, sigma_stuck`` (the median ``mu_std``
        where the contact is truly stuck and the lock-in can tell); a scenario no dither fits, or whose
        dither cannot tell, has a row with ``refused`` (the reason).
    """
    from slipguard.estimation.detector import detect
    from slipguard.estimation.dither import DitherSettings
    from slipguard.evaluation.scores import score_detection
    from slipguard.evaluation.suite import MU_FACTOR, expand_suite
    from slipguard.sim import simulate_many

    scenarios: list[Scenario] = []
    rows: list[dict[str, Any]] = []
    for sc in expand_suite(suite):
        try:
            scenarios.append(dithered(sc, amplitude, frequency))
        except EstimationError as exc:
            rows.append({"scenario": sc.label, "method": "dither", "refused": str(exc)})
    for run in simulate_many(scenarios, engine=engine):
        label = run.scenario.label.removesuffix(" (dithered)")
        contact, events = run.scenario.contact, run.events()
        log = {"t": run.t, "ft": run.ft, "fn": run.fn, "base": run.base}
        try:
            res = detect(log, contact, method="dither", settings=DitherSettings(bandwidth=bandwidth))
        except EstimationError as exc:
            rows.append({"scenario": label, "method": "dither", "refused": str(exc)})
        else:
            rows.append(
                {
                    "scenario": label,
                    "method": "dither",
                    **score_detection(run.t, res.alarm, events).as_dict(),
                    **_mu_scores(run, res.sliding, res.mu_hat),
                    "frequency": res.dither_frequency,
                    "sigma_stuck": _sigma_stuck(run, res),
                }
            )
        for method, mu, name in (
            ("kf", MU_FACTOR * contact.mu_d, "kf (mu_hat)"),
            ("cone", contact.mu_d, "cone (true mu_d)"),
        ):
            res = detect(log, contact, mu=mu, method=method)
            rows.append({"scenario": label, "method": name, **score_detection(run.t, res.alarm, events).as_dict()})
    return rows


def format_dithered(rows: Sequence[dict[str, Any]]) -> str:
    """The table of :func:`evaluate_dithered`: per scenario and method, then totals."""
    from slipguard.evaluation.suite import summarise

    head = (
        f"{'scenario':20s} {'method':17s} {'events':>6s} {'found':>5s} {'med ms':>7s} {'p95 ms':>7s} "
        f"{'FA/min':>7s} {'mu<5%':>6s} {'mu err':>7s} {'sigma_b':>7s}"
    )
    lines = ["dithered scenarios: dither (force only, no mu_hat) against kf (mu_hat) and the cone (true mu_d)", head]

    def ms(d: Sequence[float], q: float) -> str:
        return f"{1e3 * float(np.percentile(d, q)):.0f}" if len(d) else "-"

    for r in rows:
        if "refused" in r:
            lines.append(f"{r['scenario']:20s} {r['method']:17s} refused: {r['refused']}")
            continue
        s = summarise([r])
        mu = ""
        if "mu_within" in r:
            mu = (
                f" {100 * r['mu_within']:5.0f}% {100 * r['mu_err_median']:6.1f}%"
                if r["mu_samples"]
                else f" {'-':>6s} {'-':>7s}"
            )
            mu += f" {r['sigma_stuck']:7.4f}"
        lines.append(
            f"{r['scenario']:20s} {r['method']:17s} {s.events:6d} {s.detected:5d} {ms(s.delays, 50):>7s} "
            f"{ms(s.delays, 95):>7s} {s.false_alarm_rate:7.2f}{mu}"
        )
    for m in dict.fromkeys(str(r["method"]) for r in rows):
        scored = [r for r in rows if r["method"] == m and "refused" not in r]
        if not scored:
            continue
        s = summarise(scored)
        mu = ""
        if m == "dither":
            n = sum(int(r["mu_samples"]) for r in scored)
            within = sum(r["mu_within"] * r["mu_samples"] for r in scored if r["mu_samples"]) / n if n else float("nan")
            mu = f" {100 * within:5.0f}%"
        lines.append(
            f"{'TOTAL':20s} {m:17s} {s.events:6d} {s.detected:5d} {ms(s.delays, 50):>7s} "
            f"{ms(s.delays, 95):>7s} {s.false_alarm_rate:7.2f}{mu}"
        )
    refused = [r for r in rows if "refused" in r]
    if refused:
        lines.append(f"({len(refused)} scenario(s) refused by the dither method: not in the totals)")
    return "\n".join(lines)


def grip_cost(scenarios: Sequence[str | Path | Scenario], mu: float, engine: str = "lugre") -> list[dict[str, Any]]:
    """What the dither costs the KF law in closed loop, and the law with a dither and no mu_hat.

    Parameters
    ----------
    scenarios : sequence
        Closed-loop scenarios (with an ``[actuator]``).
    mu : float
        mu_hat of the runs that are given one.
    engine : {"lugre", "mujoco"}
        The simulator the controller commands (:func:`~slipguard.evaluation.control_scores.closed_loop_run`).

    Returns
    -------
    list of dict
        Per scenario and variant (``kf``, ``kf + dither``, ``kf + dither, no mu``):
        the control scores of :func:`~slipguard.evaluation.control_scores.control_score`
        and the final ``mu_hat``.
    """
    from slipguard.evaluation.control_scores import closed_loop_run, control_score
    from slipguard.scenario import load_scenario

    rows: list[dict[str, Any]] = []
    for item in scenarios:
        sc = item if isinstance(item, Scenario) else load_scenario(item)
        variants: tuple[tuple[str, float | None, dict[str, Any]], ...] = (
            ("kf", mu, {}),
            ("kf + dither", mu, {"dither": True}),
            ("kf + dither, no mu", None, {"dither": True}),
        )
        for label, m, extra in variants:
            run = closed_loop_run(sc, "kf", m, engine=engine, **extra)
            mh = np.asarray(run["mu_hat"], dtype=float)
            rows.append({"scenario": sc.label, "variant": label, **control_score(run, "kf"), "mu_hat": float(mh[-1])})
    return rows


def format_grip_cost(rows: Sequence[dict[str, Any]]) -> str:
    """The table of :func:`grip_cost`, with the dither's extra mean grip and slip against ``kf``."""
    base = {r["scenario"]: r for r in rows if r["variant"] == "kf"}
    lines = [
        "grip cost of the dither (closed loop, KF law)",
        f"{'scenario':16s} {'variant':19s} {'slip mm':>8s} {'fn mean':>8s} {'+fn N':>7s} {'+slip mm':>8s} "
        f"{'eff.':>5s} {'mu_hat':>7s} lost",
    ]
    for r in rows:
        b = base[r["scenario"]]
        lines.append(
            f"{r['scenario']:16s} {r['variant']:19s} {r['slip_mm']:8.3f} {r['fn_mean']:8.3f} "
            f"{r['fn_mean'] - b['fn_mean']:+7.3f} {r['slip_mm'] - b['slip_mm']:+8.3f} {r['efficiency']:5.2f} "
            f"{r['mu_hat']:7.4f} {'yes' if r['lost'] else 'no'}"
        )
    return "\n".join(lines)
