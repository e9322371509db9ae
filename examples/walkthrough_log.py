"""A walk through a force log, without a notebook: simulate, write, read, detect, plot.

1. Simulate a built-in scenario (the contact model of the paper, a sensor
   with noise): a :class:`slipguard.Run`, one row per sample, with the
   ground truth (``sliding``, ``gross_slip``) beside the measured forces.
2. Write what a robot would have recorded, ``t, ft, fn, base``, as CSV.
3. Read it back with :func:`slipguard.io.logs.read_log`, which validates it
   (times increasing, units, lost samples).
4. Run the Kalman-filter detector and the three baselines over the log
   (:func:`slipguard.detect`), given only the contact's parameters and a
   friction estimate ``mu_hat = 0.98 mu_d``.
5. Score each against the run's ground truth (docs/format.md's rules) and draw
   the run and the detector's output.

Run::

    python examples/walkthrough_log.py                        # ramp-to-slip, into ./walkthrough/
    python examples/walkthrough_log.py --scenario hold-shake-slip --out /tmp/walk
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import slipguard
from slipguard.evaluation.scores import score_detection
from slipguard.io.logs import read_log, write_log_csv


def main(argv: list[str] | None = None) -> int:
    """Walk through one log; write the CSV and the figures into ``--out``."""
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--scenario", default="ramp-to-slip", help="built-in scenario or file (default ramp-to-slip)")
    p.add_argument("--out", default="walkthrough", help="folder for the CSV and the figures (default ./walkthrough)")
    args = p.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    # 1. simulate
    scenario = slipguard.load_scenario(args.scenario)
    run = slipguard.simulate(scenario)
    events = run.events()
    print(
        f"1. simulated {scenario.label}: {len(run)} samples over {scenario.duration:g} s, "
        f"{len(events)} slip event(s): " + ", ".join(f"{e.onset:.3f}-{e.end:.3f} s" for e in events)
    )
    print(f"   final gross slip {1e3 * run.gross_slip[-1]:.2f} mm, creep {1e3 * run.slip_disp[-1]:.2f} mm")

    # 2. write what the robot records
    csv = out / f"{scenario.label}.csv"
    write_log_csv(csv, run.t, run.ft, run.fn, base=run.base)
    print(f"2. wrote {csv} (columns t, ft, fn, base)")

    # 3. read it back, validated
    log = read_log(csv)
    print(f"3. read {len(log)} samples at {log.rate:.0f} Hz, {int(log.lost.sum())} lost")

    # 4.-5. detect with each method, score against the ground truth
    mu = 0.98 * scenario.contact.mu_d
    print(f"4. detectors given the contact and mu_hat = {mu:.3f}:")
    for method in ("kf", "cone", "highpass", "innovation"):
        result = slipguard.detect(log, scenario.contact, mu=mu, method=method)
        s = score_detection(log.t, result.alarm, events)
        delay = f"{1e3 * min(s.delays):.0f} ms" if s.delays else "-"
        print(f"   {method:10s} found {s.detected}/{s.events}, first delay {delay}, false alarms {s.false_alarms}")
        if method == "kf":
            kf = result

    run.plot(out / "run.png")
    kf.plot(out / "detection.png")
    print(f"5. figures: {out / 'run.png'} (forces, utilisation, sliding), {out / 'detection.png'} (kf detector)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
