"""The dither method on a grasp that tightens or loosens, with no periodic grip component (docs/dither.md, 8).

Each case is an open-loop run whose grip only ramps (no sine): method
``dither`` finds no dither in fn and fits the coupling ``b`` of ``ft = drift +
b fn`` over a sliding window (:mod:`slipguard.estimation.coupling`).  Per
case: the share of samples where the grip's variation can tell, whether the
method's ``sliding`` agrees with the truth there, mu_hat against ``mu_d``
while it says sliding, false sliding samples, the slips found and the delay;
a case nowhere tellable prints the refusal.

- ``slide V``: a finger slid over a fixed surface at V m/s (``explore-fn3``'s
  contact) while its grip goes 2 -> 3 N (0.5-1.0 s) and back (1.5-2.0 s);
- ``stuck``: a held object (``ramp-to-slip``'s contact) under a constant
  0.5 N load, the same grasp 1 s later (the load's step rings first);
- ``lift``: the same with the load ramping at 0.4 N/s from 0.1 N (grip 2.5 -> 3.5 N);
- ``loosen``: the held object under 0.8 N while its grip is let go at 1 N/s
  from 2.5 N to 0.6 N (1.0-2.9 s): it slips at about 2.4 s;
- ``steady``: the slid finger with a 5 mN grasp change: too small to tell.

Run: ``python examples/field_dither_grasp.py [--engine lugre|mujoco]``
(MuJoCo: ``pip install "slipguard[mujoco]"``).
"""

from __future__ import annotations

import argparse
import warnings
from collections.abc import Sequence

import numpy as np

import slipguard as sg
from slipguard.errors import EstimationError
from slipguard.evaluation.scores import score_detection
from slipguard.scenario import Scenario
from slipguard.scenario.signals import Component, Signal

MU_TOLERANCE = 0.05


def _signal(*parts: tuple[str, dict[str, float]]) -> Signal:
    return Signal(tuple(Component(kind, params) for kind, params in parts), 0.0)


def _trapezoid(f0: float, rise: float, t0: float, t1: float, t2: float, t3: float) -> Signal:
    return _signal(
        ("constant", {"value": f0}),
        ("ramp", {"rate": rise / (t1 - t0), "start": t0, "stop": t1}),
        ("ramp", {"rate": -rise / (t3 - t2), "start": t2, "stop": t3}),
    )


def cases() -> dict[str, Scenario]:
    """The scenarios of the table (see the module's description)."""
    ex, rs = sg.load_scenario("explore-fn3"), sg.load_scenario("ramp-to-slip")
    out = {
        f"slide {v:g} m/s": ex.replace(
            duration=2.5, grip=_trapezoid(2.0, 1.0, 0.5, 1.0, 1.5, 2.0), base=_signal(("ramp", {"rate": v}))
        )
        for v in (0.005, 0.02, 0.05)
    }
    out["stuck"] = rs.replace(
        duration=3.0, grip=_trapezoid(2.0, 1.0, 1.0, 1.5, 2.0, 2.5), load=_signal(("constant", {"value": 0.5}))
    )
    out["lift"] = rs.replace(
        duration=2.7,
        grip=_trapezoid(2.5, 1.0, 1.0, 1.5, 2.0, 2.5),
        load=_signal(("constant", {"value": 0.1}), ("ramp", {"rate": 0.4})),
    )
    out["loosen"] = rs.replace(
        duration=3.3,
        grip=_signal(("constant", {"value": 2.5}), ("ramp", {"rate": -1.0, "start": 1.0, "stop": 2.9})),
        load=_signal(("constant", {"value": 0.8})),
    )
    out["steady"] = ex.replace(
        duration=2.5, grip=_trapezoid(2.0, 0.005, 0.5, 1.0, 1.5, 2.0), base=_signal(("ramp", {"rate": 0.02}))
    )
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """Print the table."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--engine", choices=("lugre", "mujoco"), default="lugre")
    args = p.parse_args(argv)
    print(
        f"{'case':16s} {'tellable':>8s} {'agree*':>7s} {'mu_hat':>7s} {'mu<5%':>6s} {'false sl.':>9s} "
        f"{'events':>6s} {'found':>5s} {'delay ms':>8s}"
    )
    for name, sc in cases().items():
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # (MuJoCo's glide flag: reported in its own docs)
            run = sg.simulate(sc, engine=args.engine)
        try:
            res = sg.detect(run, sc.contact, method="dither")
        except EstimationError as exc:
            text = str(exc)
            own = text[text.find("the grip's aperiodic") :]
            print(f"{name:16s} refused: {own}")
            continue
        truth = np.asarray(run["sliding"]).astype(bool)
        told = res.tellable
        agree = float(np.mean(res.sliding[told] == truth[told])) if told.any() else float("nan")
        both = res.sliding & truth & np.isfinite(res.mu_hat)  # (mu_hat is NaN where it cannot tell)
        mu = res.mu_hat[both] / (sc.contact.mu_d * sc.mu_scale(run.t)[both])
        mu_med = f"{sc.contact.mu_d * float(np.median(mu)):7.4f}" if mu.size else f"{'-':>7s}"
        within = f"{100 * float(np.mean(np.abs(mu - 1) <= MU_TOLERANCE)):5.0f}%" if mu.size else f"{'-':>6s}"
        s = score_detection(run.t, res.alarm, run.events())
        delay = f"{1e3 * float(np.median(s.delays)):8.0f}" if len(s.delays) else f"{'-':>8s}"
        print(
            f"{name:16s} {100 * told.mean():7.0f}% {100 * agree:6.1f}% {mu_med} {within} "
            f"{int((res.sliding & ~truth).sum()):9d} {s.events:6d} {s.detected:5d} {delay}"
        )
    print("(* where tellable; mu_hat: the median where the method gives one and the contact slides)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
