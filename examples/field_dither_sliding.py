"""The dither method and the sliding estimate on MuJoCo's contact and on sensor faults.

Prints the tables of docs/foreign-contacts.md, section 9:

- ``open``: each built-in scenario with the default grip dither
  (:func:`slipguard.evaluation.dither_scores.dithered`), simulated on the
  LuGre model and on MuJoCo, then detected with method ``dither`` (force
  only, no mu_hat) and with ``kf`` (mu_hat = 0.98 mu_d).  Per run: slips
  found, false alarms, mu_hat against the true ``mu_d * mu_scale`` where the
  method says sliding and the contact truly slides, and the sliding state and
  velocity of both methods against the run's ``sliding`` and ``v_rel``;
- ``closed``: the KF grip law with the default dither, with mu_hat = 0.6 and
  with none, on the five closed-loop scenarios, on both engines;
- ``closed-faults``: the same closed loops with faults in the controller's
  sensor feed (:func:`feed_faults`), the KF law with and without the dither;
- ``restart``: plain ``ramp-to-slip`` on both engines with the 300 ms gap
  (the filters start again 80 ms before the slip), and with the gap and
  jitter: the kf detector's sliding estimate against the truth;
- ``spike``: one spike of 1000, 10 or 1 N on ft at 2.0 s of the dithered
  ``ramp-to-slip`` (the object slides): for how long the dither method's
  ``sliding`` goes off and its samples stop being tellable;
- ``faults``: dithered ``ramp-to-slip``, ``hold-shake-noslip`` and ``explore-fn3`` on both
  engines with one field fault at a time (:func:`inject`), both methods.

Run: ``python examples/field_dither_sliding.py [open|closed|closed-faults|restart|spike|faults ...]
[--engine lugre|mujoco]``
(MuJoCo: ``pip install "slipguard[mujoco]"``).
"""

from __future__ import annotations

import argparse
import inspect
import math
import warnings
from collections.abc import Sequence
from typing import Any

import numpy as np

import slipguard as sg
from slipguard.errors import EstimationError
from slipguard.evaluation.dither_scores import dithered
from slipguard.evaluation.scores import score_detection
from slipguard.sim.truth import slip_events

#: the stand-in mu_hat of the kf detector, as slipguard evaluate's (mu_d lowered by 2 %)
MU_FACTOR = 0.98
#: mu_hat counts as right within this relative error of the truth
MU_TOLERANCE = 0.05
SUITE = (
    "canon-presliding",
    "explore-fn1.5",
    "explore-fn3",
    "explore-fn4.5",
    "grip-release",
    "hold-shake-noslip",
    "hold-shake-slip",
    "lift-and-shake",
    "load-steps-noslip",
    "payload-bump",
    "ramp-to-slip",
    "wet-surface",
)
CLOSED = ("grip-release", "hold-shake-slip", "lift-and-shake", "payload-bump", "wet-surface")
FAULTS = ("clean", "nan", "gap", "jitter", "spike", "moving", "all")


def _detect(log: Any, contact: Any, **kw: Any) -> Any:
    """``slipguard.detect`` with the sliding estimate asked for where the detector makes it opt-in."""
    if "sliding" in inspect.signature(sg.detect).parameters and kw.get("method", "kf") != "dither":
        kw["sliding"] = True
    return sg.detect(log, contact, **kw)


def sliding_figures(res: Any, true_sliding: np.ndarray, v_rel: np.ndarray) -> dict[str, float]:
    """Agreement of ``res.sliding`` with the truth, share of sliding samples covered, median velocity error.

    The velocity error is ``|v - v_rel| / |v_rel|`` over the truly sliding
    samples, 1 where the estimate is missing (NaN), as ``score_sliding`` counts it.
    """
    est = np.asarray(res.sliding).astype(bool)
    truth = np.asarray(true_sliding).astype(bool)
    v = np.asarray(res.slip_velocity, dtype=float)
    err = np.abs(v[truth] - v_rel[truth]) / np.abs(v_rel[truth])
    err = np.where(np.isfinite(err), err, 1.0)
    return {
        "agree": float(np.mean(est == truth)),
        "covered": float((est & truth).sum() / truth.sum()) if truth.any() else math.nan,
        "v_err": float(np.median(err)) if err.size else math.nan,
    }


def mu_figures(res: Any, true_sliding: np.ndarray, mu_true: np.ndarray) -> dict[str, float]:
    """mu_hat against the truth where the method says sliding and the contact slides: samples, within 5 %, median."""
    both = np.asarray(res.sliding, dtype=bool) & true_sliding.astype(bool) & np.isfinite(res.mu_hat)
    err = np.abs(res.mu_hat[both] / mu_true[both] - 1.0)
    return {
        "mu_n": int(both.sum()),
        "mu_within": float(np.mean(err <= MU_TOLERANCE)) if err.size else math.nan,
        "mu_err": float(np.median(err)) if err.size else math.nan,
    }


def open_loop(engine: str, names: Sequence[str] = SUITE) -> list[dict[str, Any]]:
    """The dithered suite on one engine: per scenario, the dither and the kf method's figures."""
    rows = []
    for name in names:
        sc = dithered(sg.load_scenario(name))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # canon-*'s glide flag on MuJoCo (section 3)
            run = sg.simulate(sc, engine=engine)
        truth, v_rel = np.asarray(run["sliding"]).astype(bool), np.asarray(run["v_rel"], dtype=float)
        mu_true = sc.contact.mu_d * sc.mu_scale(run.t)
        events = run.events()
        for method, mu in (("dither", None), ("kf", MU_FACTOR * sc.contact.mu_d)):
            row: dict[str, Any] = {"scenario": name, "engine": engine, "method": method}
            try:
                res = _detect(run, sc.contact, method=method, mu=mu)
            except EstimationError as exc:
                rows.append({**row, "refused": str(exc)})
                continue
            s = score_detection(run.t, res.alarm, events)
            row.update(
                events=s.events,
                found=s.detected,
                delays=s.delays,
                fa=s.false_alarms,
                minutes=s.minutes,
                true_sliding=int(truth.sum()),
                **sliding_figures(res, truth, v_rel),
            )
            if method == "dither":
                row.update(mu_figures(res, truth, mu_true))
            rows.append(row)
    return rows


def closed_loop(engine: str, names: Sequence[str] = CLOSED, mu: float = 0.6) -> list[dict[str, Any]]:
    """The KF law with the default dither, with mu_hat and without, on one engine."""
    from slipguard.evaluation.control_scores import control_score

    rows = []
    for name in names:
        sc = sg.load_scenario(name)
        for label, m in (("kf + dither", mu), ("kf + dither, no mu", None)):
            ctl = sg.GripController(sc.contact, rate=sc.sensor.rate, mu=m, actuator=sc.actuator, dither=True)
            run = sg.simulate(sc, engine=engine, controller=ctl)
            mh = np.asarray(run["mu_hat"], dtype=float)
            rows.append({"engine": engine, "variant": label, **control_score(run, label), "mu_hat": float(mh[-1])})
    return rows


def feed_faults() -> Any:
    """The faults of ``closed-faults``: 1 % of samples lost, 0.5 gaps/s of 20 ms, 0.2 % spikes of +-10 N (seed 1)."""
    from slipguard.sim.closed_loop import SensorFaults

    return SensorFaults(dropout=0.01, gap_rate=0.5, gap_length=0.02, spike_rate=0.002, spike_size=10.0, seed=1)


def closed_faults(engine: str, names: Sequence[str] = CLOSED, mu: float = 0.6) -> list[dict[str, Any]]:
    """The KF law (mu_hat given), with the dither, and with the dither and no mu_hat, clean and with feed faults."""
    from slipguard.evaluation.control_scores import closed_loop_run, control_score

    rows = []
    variants: tuple[tuple[str, float | None, dict[str, Any]], ...] = (
        ("kf", mu, {}),
        ("kf + dither", mu, {"dither": True}),
        ("kf + dither, no mu", None, {"dither": True}),
    )
    for name in names:
        for label, m, extra in variants:
            for faults in (None, feed_faults()):
                run = closed_loop_run(name, "kf", m, engine=engine, faults=faults, **extra)
                mh = np.asarray(run["mu_hat"], dtype=float)
                rows.append(
                    {
                        "engine": engine if faults is None else f"{engine}, faults",
                        "variant": label,
                        **control_score(run, label),
                        "mu_hat": float(mh[-1]),
                    }
                )
    return rows


def inject(run: Any, fault: str, seed: int = 0) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """A run's log (t, ft, fn, base) with one field fault, and which of the run's samples it keeps.

    ``nan``: 10 lost ft and 5 lost fn samples at random; ``gap``: the rows of
    0.8-1.1 s removed (300 ms); ``jitter``: stamps moved by uniform +-0.2 ms;
    ``spike``: +1000 N on ft at three samples (at 1/5, 1/2 and 4/5 of the log); ``moving``: the log starts at
    0.5 s, where the base (if it moves) is at full speed and the contact
    already loaded; ``all``: nan, gap, jitter and two spikes at once.
    Seeded with ``numpy.random.default_rng(seed)``.
    """
    rng = np.random.default_rng(seed)
    t, ft, fn, base = (np.array(run[c], dtype=float) for c in ("t", "ft", "fn", "base"))
    keep = np.ones(len(t), dtype=bool)
    if fault in ("nan", "all"):
        idx = rng.choice(np.arange(200, len(t) - 200), 10, replace=False)
        ft[idx] = np.nan
        fn[idx[:5]] = np.nan
    if fault in ("jitter", "all"):
        t = t + rng.uniform(-2e-4, 2e-4, len(t))
    n = len(t)
    if fault == "spike":
        ft[[n // 5, n // 2, 4 * n // 5]] += 1000.0
    if fault == "all":
        ft[[n // 5, 4 * n // 5]] += 1000.0
    if fault in ("gap", "all"):
        keep = ~((t > 0.8) & (t < 1.1 - 1e-9))
    if fault == "moving":
        keep = t >= 0.5
        t = t - 0.5
    if fault not in FAULTS:
        msg = f"unknown fault {fault!r}; expected one of {', '.join(FAULTS)}"
        raise ValueError(msg)
    return {"t": t[keep], "ft": ft[keep], "fn": fn[keep], "base": base[keep]}, keep


#: the dithered scenarios the faults are injected into
FAULTED = ("ramp-to-slip", "hold-shake-noslip", "explore-fn3")


def faults(engine: str, names: Sequence[str] = FAULTED) -> list[dict[str, Any]]:
    """Each fault of :func:`inject` on the dithered scenarios, both methods: what holds and what is reported."""
    rows = []
    for name in names:
        sc = dithered(sg.load_scenario(name))
        run = sg.simulate(sc, engine=engine)
        for fault in FAULTS:
            log, keep = inject(run, fault)
            t0 = log["t"][0]
            truth = np.asarray(run["sliding"])[keep].astype(bool)
            v_rel = np.asarray(run["v_rel"], dtype=float)[keep]
            events = slip_events(log["t"], truth, run.scenario.truth) if fault == "moving" else run.events()
            for method, mu in (("dither", None), ("kf", MU_FACTOR * sc.contact.mu_d)):
                try:
                    res = _detect(log, sc.contact, method=method, mu=mu)
                except EstimationError as exc:
                    rows.append(
                        {"scenario": name, "engine": engine, "fault": fault, "method": method, "refused": str(exc)}
                    )
                    continue
                s = score_detection(log["t"], res.alarm, events)
                used = res.status == 0 if len(res.status) else np.ones(len(res.t), dtype=bool)
                late = used & (log["t"] >= t0 + 0.3)  # past the filters' settling
                nan = sum(int(np.isnan(np.asarray(x)[late]).sum()) for x in (res.residual, res.statistic))
                row = {
                    "scenario": name,
                    "engine": engine,
                    "fault": fault,
                    "method": method,
                    "events": s.events,
                    "found": s.detected,
                    "fa": s.false_alarms,
                    "nan_after": nan,
                    "v_nan_after": int(np.isnan(res.slip_velocity[late]).sum()),
                    "alarm_end": bool(res.alarm[-1]),
                    "truth_end": bool(truth[-1]),
                    "lost": res.lost,
                    "outliers": len(res.outliers),
                    "gaps": len(res.gaps),
                    **sliding_figures(res, truth, v_rel),
                }
                if method == "dither":
                    row.update(
                        mu_figures(res, truth, sc.contact.mu_d * sc.mu_scale(log["t"])),
                        tellable=float(np.mean(res.tellable)),
                    )
                rows.append(row)
    return rows


def restart(engine: str) -> list[str]:
    """Plain ramp-to-slip, clean, with the gap and with the gap and jitter: the kf sliding estimate's figures."""
    run = sg.simulate("ramp-to-slip", engine=engine)
    truth_all, v_all = np.asarray(run["sliding"]).astype(bool), np.asarray(run["v_rel"], dtype=float)
    lines = []
    for fault in ("clean", "gap", "jitter+gap"):
        log, keep = inject(run, "gap" if fault == "gap" else "clean")
        if fault == "jitter+gap":
            jittered, _ = inject(run, "jitter")
            keep = ~((jittered["t"] > 0.8) & (jittered["t"] < 1.1 - 1e-9))
            log = {c: v[keep] for c, v in jittered.items()}
        res = _detect(log, run.scenario.contact, mu=MU_FACTOR * run.scenario.contact.mu_d)
        fig = sliding_figures(res, truth_all[keep], v_all[keep])
        on = np.flatnonzero(res.sliding)
        first = f"{log['t'][on[0]]:.3f} s" if on.size else "never"
        lines.append(
            f"ramp-to-slip {engine:6s} {fault:10s} covered {fig['covered']:.3f}, median velocity error "
            f"{fig['v_err']:.3f}, sliding from {first}, displacement {float(res.slip_displacement[-1]):.2f} m "
            f"of {float(run['gross_slip'][-1]):.2f} m"
        )
    return lines


def spike(engine: str) -> list[str]:
    """One spike on ft at 2.0 s of the dithered ramp-to-slip: what the dither method loses against the clean log."""
    sc = dithered(sg.load_scenario("ramp-to-slip"))
    run = sg.simulate(sc, engine=engine)
    log, _ = inject(run, "clean")
    clean = _detect(log, sc.contact, method="dither")
    lines = []
    for size in (1000.0, 10.0, 1.0):
        ft = log["ft"].copy()
        ft[np.searchsorted(log["t"], 2.0)] += size
        res = _detect({**log, "ft": ft}, sc.contact, method="dither")
        off = np.flatnonzero(clean.sliding & ~res.sliding)
        blind = np.flatnonzero(clean.tellable & ~res.tellable)
        span = f"{log['t'][off[0]]:.3f}-{log['t'][off[-1]]:.3f} s" if off.size else "-"
        lines.append(
            f"{engine:6s} spike {size:6g} N at 2.0 s: sliding off on {off.size} samples ({span}), "
            f"{blind.size} samples no longer tellable, {len(res.outliers)} outlier(s) reported"
        )
    return lines


def _f(x: float, fmt: str = ".3f") -> str:
    return "-" if not isinstance(x, (int, float)) or (isinstance(x, float) and math.isnan(x)) else format(x, fmt)


def print_open(rows: Sequence[dict[str, Any]]) -> None:
    """The open-loop table, then totals per engine and method."""
    print(
        f"{'scenario':18s} {'engine':6s} {'method':6s} {'found':>6s} {'med ms':>6s} {'FA':>3s} "
        f"{'agree':>6s} {'cover':>6s} {'v err':>6s} {'mu n':>5s} {'mu<5%':>6s} {'mu err':>6s}"
    )
    for r in rows:
        if "refused" in r:
            print(f"{r['scenario']:18s} {r['engine']:6s} {r['method']:6s} refused: {r['refused'][:80]}")
            continue
        med = f"{1e3 * float(np.median(r['delays'])):.0f}" if r["delays"] else "-"
        mu = f"{r['mu_n']:5d} {_f(r['mu_within'], '.3f'):>6s} {_f(r['mu_err'], '.4f'):>6s}" if "mu_n" in r else ""
        print(
            f"{r['scenario']:18s} {r['engine']:6s} {r['method']:6s} {r['found']:>2d}/{r['events']:<3d} {med:>6s} "
            f"{r['fa']:3d} {_f(r['agree'], '.4f'):>6s} {_f(r['covered']):>6s} {_f(r['v_err']):>6s} {mu}"
        )
    for engine in dict.fromkeys(r["engine"] for r in rows):
        for method in ("dither", "kf"):
            for part in ("all", "fingertip"):
                rs = [
                    r
                    for r in rows
                    if r["engine"] == engine
                    and r["method"] == method
                    and "refused" not in r
                    and (part == "all" or not str(r["scenario"]).startswith("canon"))
                ]
                if not rs:
                    continue
                delays = [d for r in rs for d in r["delays"]]
                minutes = sum(r["minutes"] for r in rs)
                n = sum(r.get("mu_n", 0) for r in rs)
                within = sum(r["mu_within"] * r["mu_n"] for r in rs if r.get("mu_n")) / n if n else math.nan
                truth = sum(r["true_sliding"] for r in rs)
                cover = sum(r["covered"] * r["true_sliding"] for r in rs if r["true_sliding"]) / truth
                print(
                    f"TOTAL {engine} {method} {part}: found {sum(r['found'] for r in rs)}/"
                    f"{sum(r['events'] for r in rs)}, median delay "
                    f"{_f(1e3 * float(np.median(delays)) if delays else math.nan, '.0f')} ms, "
                    f"{sum(r['fa'] for r in rs)} false alarms ({sum(r['fa'] for r in rs) / minutes:.2f}/min), "
                    f"sliding covered {cover:.3f}, mu within 5 % on {_f(within)} of {n} samples"
                )


def print_closed(rows: Sequence[dict[str, Any]]) -> None:
    """The closed-loop table."""
    print(
        f"{'scenario':16s} {'engine':13s} {'variant':19s} {'slip mm':>9s} {'fn mean':>8s} {'eff.':>5s} "
        f"{'mu_hat':>7s} lost"
    )
    for r in rows:
        print(
            f"{r['scenario']:16s} {r['engine']:13s} {r['variant']:19s} {r['slip_mm']:9.3f} {r['fn_mean']:8.3f} "
            f"{r['efficiency']:5.2f} {_f(r['mu_hat'], '.4f'):>7s} {'yes' if r['lost'] else 'no'}"
        )


def print_faults(rows: Sequence[dict[str, Any]]) -> None:
    """The fault table."""
    print(
        f"{'scenario':17s} {'engine':6s} {'fault':7s} {'method':6s} {'found':>5s} {'FA':>3s} {'NaN':>3s} "
        f"{'vNaN':>4s} {'end':>5s} {'lost':>4s} {'outl':>4s} {'gaps':>4s} {'agree':>6s} {'cover':>6s} "
        f"{'mu<5%':>6s} {'tell':>5s}"
    )
    for r in rows:
        if "refused" in r:
            print(f"{r['scenario']:17s} {r['engine']:6s} {r['fault']:7s} {r['method']:6s} refused: {r['refused']}")
            continue
        end = f"{int(r['alarm_end'])}/{int(r['truth_end'])}"
        print(
            f"{r['scenario']:17s} {r['engine']:6s} {r['fault']:7s} {r['method']:6s} "
            f"{r['found']:>2d}/{r['events']:<2d} {r['fa']:3d} {r['nan_after']:3d} {r['v_nan_after']:4d} {end:>5s} "
            f"{r['lost']:4d} {r['outliers']:4d} "
            f"{r['gaps']:4d} {_f(r['agree'], '.4f'):>6s} {_f(r['covered']):>6s} "
            f"{_f(r.get('mu_within', math.nan)):>6s} {_f(r.get('tellable', math.nan), '.2f'):>5s}"
        )


def main(argv: Sequence[str] | None = None) -> int:
    """Run the parts asked for and print their tables."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parts = ["open", "closed", "closed-faults", "restart", "spike", "faults"]
    p.add_argument("parts", nargs="*", default=parts, choices=parts)
    p.add_argument(
        "--engine", action="append", choices=["lugre", "mujoco"], help="engines to run (repeatable; default both)"
    )
    args = p.parse_args(argv)
    engines = args.engine or ["lugre", "mujoco"]
    if "open" in args.parts:
        print_open([r for e in engines for r in open_loop(e)])
    if "closed" in args.parts:
        print_closed([r for e in engines for r in closed_loop(e)])
    if "closed-faults" in args.parts:
        print_closed([r for e in engines for r in closed_faults(e)])
    if "restart" in args.parts:
        print("\n".join(line for e in engines for line in restart(e)))
    if "spike" in args.parts:
        print("\n".join(line for e in engines for line in spike(e)))
    if "faults" in args.parts:
        print_faults([r for e in engines for r in faults(e)])
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
