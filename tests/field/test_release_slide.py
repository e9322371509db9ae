"""The release test: a slide that no alarm announces, told by the falling grip (docs/foreign-contacts.md, section 6).

On MuJoCo's Coulomb contact ``wet-surface``'s friction drop gives no break-away for the detector to see: |ft|
falls to ``mu fn``, the law lowers the grip with it, and the object was lost (7565 mm).  While the grip falls, a
sliding contact's |ft| falls in proportion to fn; a stuck one's is its load, which the grip trails.
"""

from __future__ import annotations

import importlib.util
import math

import numpy as np
import pytest

from slipguard.control.grip import GripSettings, release_slide
from slipguard.evaluation.control_scores import closed_loop_run, control_score

N = 15  # samples of the default window at 1 kHz
MU, TOL, STEADY, DROP = 0.6, 0.1, 0.03, 0.07


def test_a_sliding_contact_under_a_falling_grip_gives_its_coefficient() -> None:
    fn = np.linspace(1.6, 1.3, N)
    assert release_slide(0.27 * fn, fn, MU, TOL, STEADY, DROP) == pytest.approx(0.27, rel=1e-12)
    rng = np.random.default_rng(3)
    noisy = 0.27 * fn + rng.normal(0.0, 0.004, N)  # the public runs' sensor noise
    assert release_slide(noisy, fn, MU, TOL, STEADY, DROP) == pytest.approx(0.27, rel=0.02)


def test_a_stuck_contact_is_not_read_as_sliding() -> None:
    fn = np.linspace(1.6, 1.3, N)
    # a steady load while the grip falls
    assert math.isnan(release_slide(np.full(N, 0.45), fn, MU, TOL, STEADY, DROP))
    # a falling load that the grip trails by the actuator's lag (21 ms): |ft| falls relatively faster than fn
    t = np.arange(N) * 1e-3
    load = 0.8 - 4.0 * t
    grip = 2.0 * (0.8 - 4.0 * (t - 0.021))
    assert math.isnan(release_slide(load, grip, MU, TOL, STEADY, DROP))


def test_the_release_test_needs_a_falling_grip_and_a_new_surface() -> None:
    fn = np.linspace(1.6, 1.3, N)
    assert math.isnan(release_slide(0.27 * fn[::-1], fn[::-1], MU, TOL, STEADY, DROP))  # a rising grip
    assert math.isnan(release_slide(0.57 * fn, fn, MU, TOL, STEADY, DROP))  # within tol of mu_hat
    small = np.linspace(1.6, 1.55, N)  # fn fell by 3 % only
    assert math.isnan(release_slide(0.27 * small, small, MU, TOL, STEADY, DROP))
    ft = 0.27 * fn
    ft[4] = math.nan
    assert math.isnan(release_slide(ft, fn, MU, TOL, STEADY, DROP))


mujoco_only = pytest.mark.skipif(
    importlib.util.find_spec("mujoco") is None, reason='needs mujoco: pip install "slipguard[mujoco]"'
)


@mujoco_only
def test_wet_surface_on_mujoco_is_lost_without_the_release_test_and_held_with_it() -> None:
    off = GripSettings(release_drop=1.0)  # fn can never fall to 0: the test is off
    lost = control_score(closed_loop_run("wet-surface", "kf", 0.6, engine="mujoco", settings=off), "kf")
    assert lost["lost"] and lost["slip_mm"] > 1000.0  # measured: 7565 mm, the grip run down to fn_min
    run = closed_loop_run("wet-surface", "kf", 0.6, engine="mujoco")
    held = control_score(run, "kf")
    # measured: 4.18 mm, efficiency 1.40, mu_hat 0.2704 against the surface's 0.6 * 0.45 = 0.27
    assert not held["lost"] and held["slip_mm"] < 5.0
    assert float(run["mu_hat"][-1]) == pytest.approx(0.27, rel=0.02)
    assert held["efficiency"] < 1.6


@mujoco_only
def test_the_shaken_stuck_object_on_mujoco_teaches_no_mu() -> None:
    # the shake's falling half lowers ft and the trailing grip together; the detector explains it (|r| < 2 noise
    # widths there), so no reading: mu_hat stays, the efficiency as without the test (1.45)
    run = closed_loop_run("hold-shake-slip", "kf", 0.6, engine="mujoco")
    assert float(run["mu_hat"][-1]) == pytest.approx(0.6)
    assert control_score(run, "kf")["efficiency"] < 1.5
