"""slipguard's slip detector inside a MuJoCo simulation of your own.

A fingertip presses a 100 g box against a smooth wall; gravity loads the
contact tangentially and the grip is released at 0.5 N/s until the box
slides down.  Every millisecond (the sensor rate) the fingertip's contact
force is read with :func:`slipguard.sim.mujoco.pad_forces`, noise is added
as a force sensor would, and the pair goes to
:class:`slipguard.SlipDetector`.  The run prints when the box started to
slide (|v| >= 1 mm/s) and when the detector raised its alarm.

Run: ``python examples/mujoco_detector.py [--seconds 4] [--seed 0]``
(needs ``pip install "slipguard[mujoco]"``).

The scene follows docs/foreign-contacts.md: condim 3, elliptic cone, 0.1 ms
step, and the noslip solver so the box does not creep while it is held.
Its damper is integrated explicitly (RK4), because an implicitly integrated
joint damper leaves the noslip solver a slip of mm/s after a load change.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence

import numpy as np

import slipguard
from slipguard.sim.mujoco import pad_forces, require_mujoco

MU = 0.6  # the fingertip-box friction
BOX_MASS = 0.1  # kg
GRIP0, RELEASE = 3.0, 0.5  # N, N/s
RATE, STEP = 1000.0, 1.0e-4  # sensor rate (Hz), MuJoCo step (s)
NOISE = 0.004  # sensor noise, N

SCENE = f"""<mujoco model="finger-box-wall">
  <option timestep="{STEP}" gravity="0 0 -9.81" integrator="RK4" cone="elliptic" noslip_iterations="20"/>
  <worldbody>
    <geom name="wall" type="box" size="0.005 0.2 0.5" pos="-0.025 0 0" friction="0.00001"/>
    <body name="box" pos="0 0 0">
      <joint name="box_z" type="slide" axis="0 0 1"/>
      <geom name="box" type="box" size="0.02 0.02 0.02" mass="{BOX_MASS}" friction="{MU}"/>
    </body>
    <body name="finger" pos="0.03 0 0">
      <joint name="finger_x" type="slide" axis="1 0 0"/>
      <geom name="pad" type="sphere" size="0.01" mass="0.01" friction="{MU}"/>
    </body>
  </worldbody>
  <contact>
    <pair geom1="pad" geom2="box" condim="3" friction="{MU} {MU} 0.005 0.0001 0.0001" solref="0.002 1"/>
    <pair geom1="wall" geom2="box" condim="3" friction="0.00001 0.00001 0.005 0.0001 0.0001" solref="0.002 1"/>
  </contact>
  <actuator><motor name="press" joint="finger_x" gear="-1"/></actuator>
</mujoco>
"""


def main(argv: Sequence[str] | None = None) -> int:
    """Run the scene, print the slide's onset and the alarm.

    Parameters
    ----------
    argv : sequence of str, optional
        Command-line arguments (default: ``sys.argv[1:]``).

    Returns
    -------
    int
        0 when the detector raised an alarm, 1 otherwise.
    """
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=4.0, help="simulated time, s")
    ap.add_argument("--seed", type=int, default=0, help="seed of the sensor noise")
    args = ap.parse_args(argv)
    mujoco = require_mujoco()
    model = mujoco.MjModel.from_xml_string(SCENE)
    data = mujoco.MjData(model)
    box_v = model.joint("box_z").dofadr[0]
    # the detector's contact: a pad that does not move tangentially, a free 100 g object
    contact = slipguard.Contact(pad="rigid", M=BOX_MASS, mu_s=MU, mu_d=MU)
    det = slipguard.SlipDetector(contact, rate=RATE, mu=0.98 * MU, noise=NOISE)
    rng = np.random.default_rng(args.seed)
    per_sample = round(1.0 / (RATE * STEP))
    onset = alarm_at = None
    for i in range(int(args.seconds * RATE) + 1):
        t = i / RATE
        data.ctrl[0] = max(GRIP0 - RELEASE * max(t - 0.5, 0.0), 0.0)
        for _ in range(per_sample):
            mujoco.mj_step(model, data)
        # the box is loaded downwards; the box pushes the pad along +x
        ft, fn = pad_forces(model, data, "pad", tangent=(0.0, 0.0, -1.0), normal=(1.0, 0.0, 0.0))
        ft += NOISE * rng.standard_normal()
        fn += NOISE * rng.standard_normal()
        _, _, alarm = det.update(ft, fn)
        if onset is None and abs(data.qvel[box_v]) >= 1e-3:
            onset = t
        if alarm and alarm_at is None:
            alarm_at = t
    hold = BOX_MASS * 9.81 / MU
    print(
        f"grip {GRIP0} N released at {RELEASE} N/s from 0.5 s: the box can be held down to {hold:.3f} N, "
        f"reached at {0.5 + (GRIP0 - hold) / RELEASE:.3f} s"
    )
    print(f"the box slid from t = {onset} s" if onset is not None else "the box did not slide")
    print(f"first alarm at t = {alarm_at} s" if alarm_at is not None else "no alarm")
    if onset is not None and alarm_at is not None:
        print(f"delay {1e3 * (alarm_at - onset):+.0f} ms")
    return 0 if alarm_at is not None else 1


if __name__ == "__main__":
    sys.exit(main())
