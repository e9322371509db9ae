"""Which MuJoCo contact settings stick without creep, and which keep a slide's normal force.

Runs two built-in scenarios on the MuJoCo bench under variants of its
settings and prints, per variant:

- ``stick v``: the largest |v_rel| on ``load-steps-noslip`` (a stuck object
  under 0.5 N and -1 N load steps, 3 N grip, limit 1.8 N), m/s;
- ``drift``: how far pad and object moved apart over its last 1.4 s, m;
- ``slide fn err``: the largest |fn_true - 2 N| while ``ramp-to-slip``
  slides (the object reaches 26 m/s), N;
- ``onset``: that slide's ground-truth onset, s (the closed form: the load,
  ramped at 1 N/s, reaches mu_d fn = 1.2 N at 1.2 s);
- ``creep after``: a 1.5 N, 50 ms load pulse on the default contact at 2 N
  grip slides the object; the relative motion after the slip ends (slip_disp
  minus gross_slip over 0.5 s), m: how well the contact sticks again.

Run: ``python examples/mujoco_contact_settings.py`` (docs/foreign-contacts.md
quotes its table).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from dataclasses import replace

import numpy as np

from slipguard.scenario import Component, Scenario, Signal, load_scenario
from slipguard.sim import mujoco as smj

VARIANTS: list[tuple[str, smj.MujocoSettings]] = [
    ("default (noslip 10, friction 2 ms scheduled)", smj.DEFAULT_SETTINGS),
    ("noslip off", replace(smj.DEFAULT_SETTINGS, noslip_iterations=0)),
    ("noslip off, impratio 100", replace(smj.DEFAULT_SETTINGS, noslip_iterations=0, impratio=100.0)),
    ("friction 2 ms, not scheduled", replace(smj.DEFAULT_SETTINGS, friction_reference=1e9)),
    ("friction 0.2 s, not scheduled", replace(smj.DEFAULT_SETTINGS, friction_timeconst=0.2, friction_reference=1e9)),
    ("joint damper (implicitfast)", replace(smj.DEFAULT_SETTINGS, damper="joint")),
]


#: 2 N grip, a 1.5 N load for 50 ms from 0.1 s
PULSE = Scenario(
    duration=0.5,
    grip=Signal((Component("constant", {"value": 2.0}),)),
    load=Signal((Component("table", {"t": (0.0, 0.1, 0.1001, 0.15, 0.1501), "value": (0.0, 0.0, 1.5, 1.5, 0.0)}),)),
    name="pulse",
)


def measure(settings: smj.MujocoSettings) -> dict[str, float]:
    """The four figures of one variant (see the module's description).

    Parameters
    ----------
    settings : MujocoSettings
        The bench's settings.

    Returns
    -------
    dict
        ``stick_v`` (m/s), ``drift`` (m), ``slide_fn_err`` (N), ``onset`` (s, NaN without a slide),
        ``creep_after`` (m).
    """
    steps = smj.simulate_mujoco(load_scenario("load-steps-noslip"), settings=settings)
    ramp = smj.simulate_mujoco(load_scenario("ramp-to-slip"), settings=settings)
    pulse = smj.simulate_mujoco(PULSE, settings=settings)
    gap = steps.x1 - steps.x3
    sliding = ramp.sliding == 1
    events = ramp.events()
    return {
        "stick_v": float(np.max(np.abs(steps.v_rel))),
        "drift": float(abs(gap[-1] - gap[1600])),
        "slide_fn_err": float(np.max(np.abs(ramp.fn_true[sliding] - 2.0))) if sliding.any() else 0.0,
        "onset": events[0].onset if events else float("nan"),
        "creep_after": float(pulse.slip_disp[-1] - pulse.gross_slip[-1]),
    }


def main(argv: Sequence[str] | None = None) -> int:
    """Print the table.

    Parameters
    ----------
    argv : sequence of str, optional
        Ignored (no options).

    Returns
    -------
    int
        0.
    """
    print(
        f"{'variant':46s} {'stick v m/s':>12s} {'drift m':>10s} {'slide fn err N':>15s} {'onset s':>8s} "
        f"{'creep after m':>14s}"
    )
    for label, settings in VARIANTS:
        r = measure(settings)
        print(
            f"{label:46s} {r['stick_v']:12.2g} {r['drift']:10.2g} {r['slide_fn_err']:15.3g} {r['onset']:8.3f} "
            f"{r['creep_after']:14.2g}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
