"""The KF grip law with the grip dither, fed a sensor with faults (LuGre closed loop; docs/foreign-contacts.md 9.2).

The faults go into the controller's feed only (:class:`slipguard.sim.closed_loop.SensorFaults`; the MuJoCo
engine's closed loop does not take them): 1 % of the samples lost, two 20 ms gaps a second on average, and
0.2 % of the samples a +-10 N spike on ft and fn.
"""

from __future__ import annotations

import numpy as np
import pytest

from slipguard.evaluation.control_scores import closed_loop_run, control_score
from slipguard.sim.closed_loop import SensorFaults

FAULTS = SensorFaults(dropout=0.01, gap_rate=0.5, gap_length=0.02, spike_rate=0.002, spike_size=10.0, seed=1)


@pytest.mark.parametrize("name", ["grip-release", "hold-shake-slip", "lift-and-shake", "payload-bump", "wet-surface"])
def test_with_mu_hat_given_the_dithered_law_holds_every_object_through_the_faults(name: str) -> None:
    # measured: at most 0.251 mm of slip (wet-surface), the same as without the faults to 0.03 mm
    run = closed_loop_run(name, "kf", 0.6, faults=FAULTS, dither=True)
    score = control_score(run, "kf + dither")
    assert not score["lost"] and score["slip_mm"] < 0.5
    assert np.isfinite(np.asarray(run["fn_cmd"], dtype=float)).all()
