"""Logs of contacts that slipguard's LuGre model did not make, for the fit and the exploration to face.

``mujoco_exploration``: a MuJoCo scene (soft contact, condim 3, elliptic cone)
of a fingertip pad on a compliant tangential mount (k, beta, the default
contact's) pressed with a constant normal force onto a fixed object and slid
by a base ramp, as ``explore-fn3`` does; sampled at 1 kHz with white noise.
``coulomb_exploration``: the same drive on a Coulomb-plus-viscous contact (a
regularised sign), integrated with scipy.  Neither has bristles, a Stribeck
peak or presliding: what the fit cannot determine there it must say so.
"""

from __future__ import annotations

import numpy as np

from slipguard.io.logs import Log

SCENE = """
<mujoco>
  <option timestep="{dt}" gravity="0 0 0" cone="elliptic" impratio="100" integrator="implicitfast"/>
  <default><geom solref="0.001 1" solimp="0.99 0.999 0.001"/></default>
  <worldbody>
    <geom name="object" type="box" size="0.2 0.05 0.01" pos="0 0 -0.01" friction="{mu} 0.005 0.0001"
          condim="3"/>
    <body name="carriage" pos="0 0 0.006">
      <joint name="base" type="slide" axis="1 0 0"/>
      <inertial pos="0 0 0" mass="1" diaginertia="1e-3 1e-3 1e-3"/>
      <body name="pad">
        <joint name="pad_x" type="slide" axis="1 0 0" stiffness="{k}" damping="{beta}"/>
        <joint name="pad_z" type="slide" axis="0 0 1"/>
        <geom name="pad" type="box" size="0.005 0.005 0.005" mass="{m}" friction="{mu} 0.005 0.0001"
              condim="3"/>
      </body>
    </body>
  </worldbody>
  <actuator>
    <motor name="press" joint="pad_z" gear="1"/>
  </actuator>
</mujoco>
"""


def mujoco_exploration(
    fn: float = 3.0,
    speed: float = 0.003,
    duration: float = 1.5,
    *,
    mu: float = 0.7,
    noise: float = 0.004,
    seed: int = 0,
    dt: float = 1e-4,
    rate: float = 1000.0,
    k: float = 2000.0,
    beta: float = 2.0,
    m: float = 0.002,
) -> tuple[Log, dict[str, np.ndarray]]:
    """A MuJoCo exploration: pad pressed with ``fn`` (N), base slid at ``speed`` (m/s) over a fixed object.

    ft is the force the compliant mount transmits, ``k (x_pad - x_base) + beta (v_pad - v_base)`` (N,
    the sensor's definition), fn the contact's normal force (N), both sampled at ``rate`` (Hz) with white
    noise ``noise`` (N, seeded); the base is the commanded position (m).  Also returns the truth:
    ``ft``, ``fn`` without noise (N) and ``v_rel``, the pad's velocity over the object (m/s).
    """
    import mujoco

    model = mujoco.MjModel.from_xml_string(SCENE.format(dt=dt, mu=mu, k=k, beta=beta, m=m))
    data = mujoco.MjData(model)
    jb, jx = (model.joint(n).qposadr[0] for n in ("base", "pad_x"))
    vb, vx = model.joint("base").dofadr[0], model.joint("pad_x").dofadr[0]
    pad = model.geom("pad").id
    data.ctrl[0] = -fn
    every = int(round(1.0 / (rate * dt)))
    n = int(round(duration * rate)) + 1
    t, ft, fnm, base, v_rel = (np.zeros(n) for _ in range(5))
    force = np.zeros(6)
    for i in range(n * every):
        time = i * dt
        if i % every == 0:
            j = i // every
            f_n = 0.0
            for c in range(data.ncon):
                con = data.contact[c]
                if pad in (con.geom1, con.geom2):
                    mujoco.mj_contactForce(model, data, c, force)
                    f_n += force[0]
            t[j], fnm[j], base[j] = time, f_n, data.qpos[jb]
            ft[j] = k * data.qpos[jx] + beta * data.qvel[vx]
            v_rel[j] = data.qvel[vb] + data.qvel[vx]
        data.qpos[jb], data.qvel[vb] = speed * time, speed
        mujoco.mj_step(model, data)
    rng = np.random.default_rng(seed)
    log = Log.from_arrays(
        t,
        ft + noise * rng.standard_normal(n),
        fnm + noise * rng.standard_normal(n),
        base,
        source=f"mujoco exploration, fn {fn:g} N, {1e3 * speed:g} mm/s",
    )
    return log, {"ft": ft, "fn": fnm, "v_rel": v_rel}


def coulomb_exploration(
    fn: float = 3.0,
    speed: float = 0.003,
    duration: float = 1.5,
    *,
    mu: float = 0.5,
    viscous: float = 0.5,
    eps: float = 1e-4,
    noise: float = 0.004,
    seed: int = 0,
    rate: float = 1000.0,
    k: float = 2000.0,
    beta: float = 2.0,
    m: float = 0.002,
) -> tuple[Log, dict[str, np.ndarray]]:
    """A Coulomb-plus-viscous exploration: the pad on its mount slid over a fixed object by a base ramp.

    The pad (mass ``m``, kg) hangs from the base on a spring ``k`` (N/m) and damper ``beta`` (N s/m); the
    friction on it is ``-(mu fn tanh(v / eps) + viscous v)`` (N; v the pad's velocity, m/s), integrated
    with scipy's LSODA to 1e-10; ft and fn are sampled at ``rate`` with white noise ``noise`` (N, seeded).
    Returns the log and the truth (``ft``, ``fn`` without noise, N; ``v_rel``, m/s).
    """
    from scipy.integrate import solve_ivp

    def rhs(t: float, y: np.ndarray) -> list[float]:
        x, v = y
        spring = k * (x - speed * t) + beta * (v - speed)
        return [v, (-spring - mu * fn * np.tanh(v / eps) - viscous * v) / m]

    t = np.arange(int(round(duration * rate)) + 1) / rate
    sol = solve_ivp(rhs, (0.0, t[-1]), [0.0, 0.0], t_eval=t, method="LSODA", rtol=1e-10, atol=1e-13, max_step=1e-3)
    x, v = sol.y
    base = speed * t
    ft = k * (x - base) + beta * (v - speed)
    fns = np.full(t.size, fn)
    rng = np.random.default_rng(seed)
    log = Log.from_arrays(
        t,
        ft + noise * rng.standard_normal(t.size),
        fns + noise * rng.standard_normal(t.size),
        base,
        source=f"coulomb exploration, fn {fn:g} N",
    )
    return log, {"ft": ft, "fn": fns, "v_rel": v}
