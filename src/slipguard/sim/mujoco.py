"""A MuJoCo bench: the scenario of format v1 on contact physics slipguard did not write.

Every figure slipguard reports from its own simulator comes from the LuGre
model the detector is built on.  This module runs the same scenarios on
MuJoCo's soft-constraint contact instead (``pip install "slipguard[mujoco]"``),
and it gives a MuJoCo user the (ft, fn) of a pad geom so that slipguard's
detector can run inside their own simulation (:func:`pad_forces`).
docs/foreign-contacts.md describes the scene, the settings and what MuJoCo's
contact cannot represent.

The scene (:func:`build_mjcf`), gravity off, x tangential and z normal:

- the **pad**, a sphere of mass ``m``, on two slide joints.  ``pad_x`` has
  stiffness ``k`` and damping ``beta``: its spring's rest position is moved to
  the base position xb(t) at every step and the damper is made relative to
  the base by an applied force ``beta * xb'(t)``, so the pad's mount is
  ``k (x1 - xb) + beta (x2 - xb')``, the force the sensor measures.  ``pad_z``
  carries the grip: a motor pressing the pad onto the object with the
  normal force fn(t).  A rigid pad (``pad = "rigid"``) has ``pad_x``
  prescribed to the base (its state is set at every step, and an armature of
  1e6 kg makes it immovable to the contact solver);
- the **object**, a long box of mass ``M`` on one slide joint ``object_x``
  (which also bears the grip), loaded along x by the scenario's load; a fixed
  object (``M = "fixed"``) is the same box welded to the world;
- one contact **pair** pad-object: condim 3, elliptic cone, friction
  ``mu = mu_d * mu_scale(t)`` (the pair's coefficient is set at every step),
  soft contact by ``solref``/``solimp``, and the noslip solver so that a
  contact below its friction limit sticks without creep.

Time step 0.1 ms (at most: it is shortened so that a whole number of steps
fits in a sensor period), ``implicitfast`` integrator.  The inputs are
evaluated at the start of every step.  Before t = 0 the normal contact
settles for 50 ms under fn(0) with the tangential joints held, so the run
starts from rest like the LuGre simulator.

Ground truth, from the contact itself:

- ``v_rel = x2 - x4``, the relative tangential velocity of the contact
  point (neither body rotates, so it is the velocity of the pad over the
  object at the contact);
- ``rho = |f_t| / (mu fn)``, the friction utilisation of the contact force
  returned by MuJoCo (1 without contact);
- ``w = v_rel``: without bristles, all relative motion is sliding;
- ``sliding = 1`` where ``rho >= utilisation`` (0.95) and
  ``|v_rel| >= min_sliding_velocity`` (1 mm/s), the scenario's
  ``[truth]``; the creep of a stuck contact under these settings is below
  1e-6 m/s, far under that threshold.

Columns as the LuGre simulator's; ``x5`` (the bristle deflection) has no
equivalent and is NaN.  ``fn_true`` is the contact's normal force (what a
sensor in the pad measures), not the actuator's force: they differ by the
pad's normal inertia and the soft contact's settling, a few mN.
"""

from __future__ import annotations

import math
import re
import warnings
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from slipguard.errors import ScenarioError, SlipguardError
from slipguard.model.sensor import apply_sensor
from slipguard.scenario.loader import load_scenario
from slipguard.scenario.schema import Actuator, Scenario
from slipguard.sim.run import Run
from slipguard.sim.truth import cumulative_trapezoid, sliding_flags

if TYPE_CHECKING:  # pragma: no cover
    from slipguard.control.protocol import Controller
    from slipguard.sim.closed_loop import SensorFaults

__all__ = [
    "MujocoSettings",
    "DEFAULT_SETTINGS",
    "GLIDE_LIMIT",
    "MIN_VERSION",
    "require_mujoco",
    "build_mjcf",
    "build_model",
    "pad_forces",
    "simulate_mujoco",
]

#: the oldest MuJoCo this module's tests pass with (3.1.6, 3.2.0 and 4.1.0 pass; 3.0.0 and 3.1.0 do not:
#: their contact forces read back as zero)
MIN_VERSION = "3.1.6"
#: an armature that makes a prescribed joint immovable to the contact solver, kg
_RIGID_ARMATURE = 1.0e6
#: half sizes of the object's box, m: long enough that a pad never slides off it
_OBJECT_HALF = (100.0, 100.0, 1.0)
#: radius of the pad's sphere, m
_PAD_RADIUS = 0.005
#: settling of the normal contact before t = 0, s
_SETTLE = 0.05


class MujocoUnavailable(SlipguardError, ImportError):
    """MuJoCo is not installed (``pip install "slipguard[mujoco]"``)."""


def _version(text: str) -> tuple[int, ...]:
    return tuple(int(x) for x in re.findall(r"\d+", text)[:3])


def require_mujoco() -> ModuleType:
    """Import MuJoCo, or fail with the command that installs it.

    Returns
    -------
    module
        The ``mujoco`` package.

    Raises
    ------
    MujocoUnavailable
        When ``import mujoco`` fails or the version is older than
        :data:`MIN_VERSION`.
    """
    try:
        import mujoco
    except ImportError as exc:
        msg = f'the MuJoCo engine needs the mujoco package (>= {MIN_VERSION}): pip install "slipguard[mujoco]" ({exc})'
        raise MujocoUnavailable(msg) from exc
    if _version(mujoco.__version__) < _version(MIN_VERSION):
        msg = (
            f"mujoco {mujoco.__version__} is too old; the MuJoCo engine needs >= {MIN_VERSION}: "
            'pip install "slipguard[mujoco]"'
        )
        raise MujocoUnavailable(msg)
    module: ModuleType = mujoco  # mujoco has no type information (see pyproject.toml)
    return module


@dataclass(frozen=True)
class MujocoSettings:
    """The MuJoCo contact settings of the bench (docs/foreign-contacts.md).

    Parameters
    ----------
    timestep : float
        Largest time step, s; shortened so that a whole number of steps fits
        in one sensor period.
    solref : tuple of float
        The normal contact's time constant, s, and damping ratio.
    friction_timeconst : float
        The frictional dimensions' time constant (``solreffriction``, damping
        ratio 1), s, at low sliding speed.  The noslip solver makes the
        contact's relative tangential acceleration equal MuJoCo's reference
        ``-b v_rel`` (``b = 2 / (dmax * timeconst)``), so this is how fast a
        contact that can hold stops sliding.
    friction_reference : float
        The largest friction reference force ``m_t b |v_rel|`` as a fraction
        of the friction limit ``mu fn`` (``m_t``: the contact's tangential
        effective mass, ``1 / (1/m + 1/M)``).  Where a fast slide would
        exceed it, the time constant is lengthened for that step.  The
        elliptic cone couples that reference into the normal force: at about
        0.2-0.4 ``mu fn`` a sliding pad is pushed off the object (measured:
        fn swinging between 0 and 26 N on ``ramp-to-slip`` and
        ``canon-stick-slip`` with a fixed 2 ms).
    solimp : tuple of float
        The contact's impedance: dmin, dmax, width (m), midpoint, power.
    impratio : float
        Ratio of frictional to normal impedance (elliptic cones only).
    noslip_iterations : int
        Iterations of the noslip solver, which removes the creep of a stuck
        contact (0: off; the contact then creeps under any tangential load).
    noslip_tolerance : float
        Its tolerance.
    friction : {"mu_d", "mu_s"}
        Which coefficient of the scenario's contact MuJoCo's single Coulomb
        coefficient takes (times ``mu_scale(t)``).
    damper : {"explicit", "joint"}
        The pad's damper ``beta``: ``"explicit"``, a generalised force
        ``-beta (x2 - xb')`` on ``pad_x`` set at every step, with the
        ``Euler`` integrator; ``"joint"``, MuJoCo's joint damping, which the
        ``implicitfast`` integrator integrates implicitly.  An implicit
        damper makes the noslip solver's contact forces act on a different
        mass matrix than the one they were solved for, and a stuck contact
        slips by mm/s after a load change (docs/foreign-contacts.md).
    """

    timestep: float = 1.0e-4
    solref: tuple[float, float] = (0.002, 1.0)
    friction_timeconst: float = 0.002
    friction_reference: float = 0.05
    solimp: tuple[float, float, float, float, float] = (0.9, 0.95, 0.001, 0.5, 2.0)
    impratio: float = 1.0
    noslip_iterations: int = 10
    noslip_tolerance: float = 1.0e-8
    friction: str = "mu_d"
    damper: str = "explicit"

    def check(self) -> None:
        """Refuse settings the bench cannot run, with the field that is wrong."""
        if self.damper not in ("explicit", "joint"):
            msg = f"MujocoSettings.damper is {self.damper!r}; expected 'explicit' or 'joint'"
            raise ScenarioError(msg)
        if not (self.timestep > 0 and self.friction_timeconst > 0 and self.friction_reference > 0):
            msg = "MujocoSettings: timestep, friction_timeconst and friction_reference must be > 0"
            raise ScenarioError(msg)

    def mu(self, scenario: Scenario) -> float:
        """The Coulomb coefficient the scene uses (before ``mu_scale``).

        Parameters
        ----------
        scenario : Scenario
            The scenario whose contact gives it.
        """
        if self.friction not in ("mu_d", "mu_s"):
            msg = f"MujocoSettings.friction is {self.friction!r}; expected 'mu_d' or 'mu_s'"
            raise ScenarioError(msg)
        c = scenario.contact
        return float(c.mu_d if self.friction == "mu_d" else c.mu_s)


#: the settings that make MuJoCo's contact stick without creep (docs/foreign-contacts.md)
DEFAULT_SETTINGS = MujocoSettings()


def _fmt(values: ArrayLike) -> str:
    return " ".join(f"{float(v):.12g}" for v in np.atleast_1d(np.asarray(values, dtype=float)))


def build_mjcf(scenario: Scenario, settings: MujocoSettings = DEFAULT_SETTINGS, timestep: float | None = None) -> str:
    """The MJCF scene of a scenario's contact (see the module's description).

    Parameters
    ----------
    scenario : Scenario
        Its ``[contact]`` gives the masses, the pad's mount and the friction.
    settings : MujocoSettings
        Contact and solver settings.
    timestep : float, optional
        The time step, s (default ``settings.timestep``).

    Returns
    -------
    str
        The MJCF document.
    """
    c = scenario.contact
    mu = settings.mu(scenario)
    dt = settings.timestep if timestep is None else timestep
    rigid = c.rigid_pad
    settings.check()
    joint_damper = settings.damper == "joint"
    damping = f' damping="{c.beta:.12g}"' if joint_damper else ""
    integrator = "implicitfast" if joint_damper else "Euler"
    pad_x = (
        f'<joint name="pad_x" type="slide" axis="1 0 0" armature="{_RIGID_ARMATURE:g}"/>'
        if rigid
        else f'<joint name="pad_x" type="slide" axis="1 0 0" stiffness="{c.k:.12g}"{damping}/>'
    )
    hx, hy, hz = _OBJECT_HALF
    surface = f'type="box" size="{hx:g} {hy:g} {hz:g}" pos="0 0 {-hz:g}"'
    if c.fixed_object:
        obj = f'<geom name="object" {surface} contype="0" conaffinity="0"/>'
    else:
        obj = (
            f'<body name="object"><joint name="object_x" type="slide" axis="1 0 0"/>'
            f'<inertial pos="0 0 0" mass="{float(c.M):.12g}" diaginertia="1 1 1"/>'
            f'<geom name="object" {surface} contype="0" conaffinity="0"/></body>'
        )
    pad_mass = 1.0e-3 if rigid else c.m
    return f"""<mujoco model="slipguard-{scenario.label}">
  <option timestep="{dt:.12g}" gravity="0 0 0" integrator="{integrator}" cone="elliptic"
          impratio="{settings.impratio:.12g}" noslip_iterations="{settings.noslip_iterations:d}"
          noslip_tolerance="{settings.noslip_tolerance:.12g}"/>
  <worldbody>
    {obj}
    <body name="pad" pos="0 0 {_PAD_RADIUS:g}">
      {pad_x}
      <joint name="pad_z" type="slide" axis="0 0 1"/>
      <geom name="pad" type="sphere" size="{_PAD_RADIUS:g}" mass="{pad_mass:.12g}" contype="0" conaffinity="0"/>
    </body>
  </worldbody>
  <contact>
    <pair name="grip" geom1="pad" geom2="object" condim="3" friction="{mu:.12g} {mu:.12g} 0.005 0.0001 0.0001"
          solref="{_fmt(settings.solref)}" solreffriction="{settings.friction_timeconst:.12g} 1"
          solimp="{_fmt(settings.solimp)}"/>
  </contact>
  <actuator>
    <motor name="grip" joint="pad_z" gear="-1"/>
  </actuator>
</mujoco>
"""


def build_model(
    scenario: Scenario | str | Path, settings: MujocoSettings = DEFAULT_SETTINGS, timestep: float | None = None
) -> Any:
    """The compiled MuJoCo model of a scenario's scene (``mujoco.MjModel``).

    Parameters
    ----------
    scenario : Scenario, str or Path
        A scenario, a scenario file or a built-in name.
    settings : MujocoSettings
        Contact and solver settings.
    timestep : float, optional
        The time step, s (default ``settings.timestep``).
    """
    mujoco = require_mujoco()
    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    return mujoco.MjModel.from_xml_string(build_mjcf(sc, settings, timestep))


def pad_forces(
    model: Any, data: Any, geom: int | str, tangent: ArrayLike, normal: ArrayLike, frame: str = "world"
) -> tuple[float, float]:
    """The tangential and normal force that the contacts of a MuJoCo scene put on one geom.

    Sums ``mujoco.mj_contactForce`` over every active contact that involves
    ``geom`` (the force the other geom exerts on it, rotated from the contact
    frame into the world), then projects the sum on ``tangent`` and
    ``normal``.  Call it after ``mj_step`` or ``mj_forward``.  With slipguard's
    sign convention (``tangent`` the direction the object is loaded,
    ``normal`` pointing from the object into the pad), ``ft`` is the force the
    pad receives along the load (the load itself while the object is held
    at rest) and ``fn`` is positive while pressed: the pair
    :class:`~slipguard.SlipDetector` takes.

    Parameters
    ----------
    model : mujoco.MjModel
        The model.
    data : mujoco.MjData
        Its data, with the contacts of the current step.
    geom : int or str
        The pad's geom, by id or name.
    tangent, normal : array_like, shape (3,)
        Unit vectors of the sensor's tangential axis and its normal (the
        direction in which the contact pushes the pad).
    frame : {"world", "geom"}
        Whether ``tangent`` and ``normal`` are given in world coordinates or
        in the geom's own frame (they then turn with the geom).

    Returns
    -------
    ft, fn : float
        The forces, N.  Both 0 when the geom touches nothing.
    """
    mujoco = require_mujoco()
    gid = model.geom(geom).id if isinstance(geom, str) else int(geom)
    if not 0 <= gid < model.ngeom:
        msg = f"geom {geom!r} is not a geom of this model (it has {model.ngeom})"
        raise SlipguardError(msg)
    t_ax, n_ax = np.asarray(tangent, dtype=float).reshape(3), np.asarray(normal, dtype=float).reshape(3)
    if frame == "geom":
        rot = np.asarray(data.geom_xmat[gid], dtype=float).reshape(3, 3)
        t_ax, n_ax = rot @ t_ax, rot @ n_ax
    elif frame != "world":
        msg = f"frame is {frame!r}; expected 'world' or 'geom'"
        raise SlipguardError(msg)
    total = np.zeros(3)
    wrench = np.zeros(6)
    for i in range(data.ncon):
        con = data.contact[i]
        g1, g2 = int(con.geom1), int(con.geom2)
        if gid not in (g1, g2) or con.efc_address < 0:
            continue
        mujoco.mj_contactForce(model, data, i, wrench)
        # the contact frame's rows are the normal (from geom1 to geom2) and two tangents; the
        # force in it is what geom1 exerts on geom2
        on_g2 = np.asarray(con.frame, dtype=float).reshape(3, 3).T @ wrench[:3]
        total += on_g2 if gid == g2 else -on_g2
    return float(total @ t_ax), float(total @ n_ax)


def _substeps(rate: float, timestep: float) -> tuple[int, float]:
    """Steps per sensor period and the step that fits them exactly, s."""
    n = max(1, math.ceil(1.0 / (rate * timestep) - 1e-9))
    return n, 1.0 / (rate * n)


class _Scene:
    """A scenario's compiled scene with its joint addresses, stepped with inputs set per step."""

    def __init__(self, scenario: Scenario, settings: MujocoSettings) -> None:
        self.mujoco = require_mujoco()
        mj = self.mujoco
        self.sc = scenario
        self.n_sub, self.dt = _substeps(scenario.sensor.rate, settings.timestep)
        self.model = mj.MjModel.from_xml_string(build_mjcf(scenario, settings, self.dt))
        self.data = mj.MjData(self.model)
        self.mu0 = settings.mu(scenario)
        m = self.model
        self.pad_x_q, self.pad_x_v = int(m.joint("pad_x").qposadr[0]), int(m.joint("pad_x").dofadr[0])
        self.fixed = scenario.contact.fixed_object
        self.rigid = scenario.contact.rigid_pad
        if not self.fixed:
            self.obj_q, self.obj_v = int(m.joint("object_x").qposadr[0]), int(m.joint("object_x").dofadr[0])
        self.pad_geom = int(m.geom("pad").id)
        self.beta = 0.0 if self.rigid else float(scenario.contact.beta)
        self.joint_damper = settings.damper == "joint"
        self.tau_f = float(settings.friction_timeconst)
        c = scenario.contact
        m_pad = math.inf if self.rigid else float(c.m)
        self.m_t = 1.0 / (1.0 / m_pad + 1.0 / c.object_mass)
        # tau_f(v) = max(tau_f, 2 m_t |v| / (dmax c mu fn)) keeps m_t b |v| <= c mu fn
        self.srf_scale = 2.0 * self.m_t / (float(settings.solimp[1]) * float(settings.friction_reference))
        self.k = float(scenario.contact.k)

    def set_inputs(self, base: float, dbase: float, load: float, mu: float, fn: float) -> None:
        """The inputs of the next step."""
        d, m = self.data, self.model
        if self.rigid:
            d.qpos[self.pad_x_q] = base
            d.qvel[self.pad_x_v] = dbase
        else:
            m.qpos_spring[self.pad_x_q] = base
            v_pad = 0.0 if self.joint_damper else d.qvel[self.pad_x_v]  # MuJoCo's joint damper: -beta x2
            d.qfrc_applied[self.pad_x_v] = -self.beta * (v_pad - dbase)
        if not self.fixed:
            d.qfrc_applied[self.obj_v] = load
        m.pair_friction[0, 0] = m.pair_friction[0, 1] = max(mu, 1e-5)
        v = abs(d.qvel[self.pad_x_v] - (0.0 if self.fixed else d.qvel[self.obj_v]))
        m.pair_solreffriction[0, 0] = max(self.tau_f, self.srf_scale * v / max(mu * fn, 1e-6))
        d.ctrl[0] = fn

    def settle(self, base: float, fn: float, mu: float) -> None:
        """Let the normal contact settle under fn with the tangential joints held at the base, t -> 0."""
        d = self.data
        d.qpos[self.pad_x_q] = base
        for _ in range(int(round(_SETTLE / self.dt))):
            self.set_inputs(base, 0.0, 0.0, mu, fn)
            self.mujoco.mj_step(self.model, d)
            d.qpos[self.pad_x_q] = base
            d.qvel[self.pad_x_v] = 0.0
            if not self.fixed:
                d.qpos[self.obj_q] = 0.0
                d.qvel[self.obj_v] = 0.0
        d.time = 0.0

    def states(self) -> tuple[float, float, float, float]:
        """x1, x2 (pad) and x3, x4 (object) now, m and m/s."""
        d = self.data
        x1, x2 = float(d.qpos[self.pad_x_q]), float(d.qvel[self.pad_x_v])
        if self.fixed:
            return x1, x2, 0.0, 0.0
        return x1, x2, float(d.qpos[self.obj_q]), float(d.qvel[self.obj_v])

    def contact(self) -> tuple[float, float]:
        """The tangential (along x) and normal force the object puts on the pad, N."""
        return pad_forces(self.model, self.data, self.pad_geom, (1.0, 0.0, 0.0), (0.0, 0.0, 1.0))


def simulate_mujoco(
    scenario: Scenario | str | Path,
    *,
    controller: Controller | None = None,
    settings: MujocoSettings = DEFAULT_SETTINGS,
    faults: SensorFaults | None = None,
) -> Run:
    """Simulate a scenario on MuJoCo's contact, in open loop or with a grip controller.

    ``slipguard.simulate(scenario, engine="mujoco")`` calls this with the
    default settings.  The run has the columns of the LuGre simulator's
    (``x5`` NaN: MuJoCo's contact has no bristles) and the same sensor
    effects, drawn from the same generator: an open-loop run and a
    closed-loop run with the same seed see the same noise as the LuGre
    runs of that seed.

    Parameters
    ----------
    scenario : Scenario, str or Path
        A scenario, a scenario file or a built-in name.
    controller : Controller, optional
        A grip controller, stepped once per sensor sample on the measured
        forces; its command, held until the next sample, passes through the
        scenario's ``[actuator]`` (lag, rate limit, bounds: the closed form of
        the LuGre closed loop) and is the motor's force on the pad.
    settings : MujocoSettings
        Contact and solver settings (default: :data:`DEFAULT_SETTINGS`).
    faults : SensorFaults, optional
        Closed loop only: faults injected into the controller's sensor feed
        (lost samples, gaps, spikes; the plant is unchanged), drawn as in the
        LuGre closed loop (:func:`slipguard.sim.closed_loop.fault_masks`).

    Returns
    -------
    Run
        One row per sensor sample; ``stats`` holds ``steps`` (MuJoCo steps),
        ``substeps`` (steps per sample), with a controller the injected
        ``lost`` samples and ``spikes``, and ``glide_um``: the relative
        motion, um, while the contact moved with its friction below the limit,
        which Coulomb friction cannot do.  Over :data:`GLIDE_LIMIT` the run
        is flagged with a ``RuntimeWarning``.
    """
    from slipguard.model.actuator import actuator_force, clip_command
    from slipguard.sim.closed_loop import _Sensor
    from slipguard.sim.open_loop import sample_times

    sc = scenario if isinstance(scenario, Scenario) else load_scenario(scenario)
    if faults is not None and faults.any and controller is None:
        msg = "sensor faults are injected into a controller's feed: give a controller (an open-loop run has none)"
        raise SlipguardError(msg)
    scene = _Scene(sc, settings)
    mj, d, m = scene.mujoco, scene.data, scene.model
    t = sample_times(sc)
    n, n_sub, dt = len(t), scene.n_sub, scene.dt
    ts = (np.arange(n * n_sub) * dt).reshape(n, n_sub)  # the start of every step
    base, dbase = sc.base(ts), sc.base.derivative(ts)
    load = sc.load(ts)
    mu = scene.mu0 * sc.mu_scale(ts)
    act = sc.actuator or Actuator()
    closed = controller is not None
    grip = np.empty_like(ts) if closed else np.maximum(sc.grip(ts), 0.0)
    fn0 = min(max(float(sc.grip(0.0)), act.fn_min), act.fn_max) if closed else float(grip[0, 0])
    scene.settle(float(base[0, 0]), fn0, float(mu[0, 0]))

    x = np.full((n, 5), np.nan)
    ft_true, fn_true, f_fric = np.zeros(n), np.zeros(n), np.zeros(n)
    sensor = _Sensor(sc, faults) if closed else None
    ft_meas, fn_meas = np.zeros(n), np.zeros(n)
    record = {key: np.full(n, np.nan) for key in ("fn_cmd", "residual", "mu_hat")}
    alarm = np.zeros(n, dtype=np.int8)
    fn_act = fn0  # the actuator's force at the present sample (closed loop)
    for i in range(n):
        x1, x2, x3, x4 = scene.states()
        x[i, :4] = (x1, x2, x3, x4)
        if closed:
            grip[i, 0] = fn_act
        scene.set_inputs(base[i, 0], dbase[i, 0], load[i, 0], mu[i, 0], grip[i, 0])
        mj.mj_step(m, d)  # its constraint forces are those of the state at t[i]
        f_t, f_n = scene.contact()
        f_fric[i], fn_true[i] = f_t, f_n
        ft_true[i] = f_t if scene.rigid else scene.k * (x1 - base[i, 0]) + scene.beta * (x2 - dbase[i, 0])
        if closed:
            assert sensor is not None and controller is not None  # noqa: S101 - narrowing
            ft_meas[i], fn_meas[i] = sensor.read(i, ft_true, fn_true)
            command = clip_command(float(controller.update(ft_meas[i], fn_meas[i], float(base[i, 0]))), i, act)
            record["fn_cmd"][i] = command
            record["residual"][i] = float(getattr(controller, "residual", math.nan))
            record["mu_hat"][i] = float(getattr(controller, "mu_hat", math.nan))
            alarm[i] = bool(getattr(controller, "alarm", False))
            for j in range(1, n_sub):
                grip[i, j] = actuator_force(fn_act, command, j * dt, act)
            fn_act = actuator_force(fn_act, command, n_sub * dt, act)
        for j in range(1, n_sub):
            scene.set_inputs(base[i, j], dbase[i, j], load[i, j], mu[i, j], grip[i, j])
            mj.mj_step(m, d)
        if not np.isfinite(d.qpos).all():
            msg = f"{sc.source}: MuJoCo's state diverged at t = {t[i]:.4f} s (try a shorter MujocoSettings.timestep)"
            raise SlipguardError(msg)
    if not closed:
        ft_meas, fn_meas = apply_sensor(ft_true, fn_true, sc.sensor)
    data = _columns(sc, t, x, ft_true, fn_true, f_fric, mu[:, 0], (ft_meas, fn_meas))
    if closed:
        data["fn_cmd"] = record["fn_cmd"]
        data["residual"] = record["residual"]
        data["alarm"] = alarm
        data["mu_hat"] = record["mu_hat"]
    glide = _glide(data, sc)
    if glide > GLIDE_LIMIT:
        warnings.warn(
            f"{sc.label}: on MuJoCo the contact moved {1e3 * glide:.3g} mm with its friction below the "
            f"limit (rho < {sc.truth.utilisation:g}), which a Coulomb contact cannot: "
            f"{_glide_cause(settings, scene)}; "
            "its slip figures are not those of Coulomb friction (docs/foreign-contacts.md)",
            RuntimeWarning,
            stacklevel=2,
        )
    injected = sensor.injected if sensor is not None else {}
    return Run(sc, data, {"steps": n * n_sub, "substeps": n_sub, **injected, "glide_um": int(round(1e6 * glide))})


def _glide_cause(settings: MujocoSettings, scene: _Scene) -> str:
    if settings.noslip_iterations <= 0:
        return "with the noslip solver off, MuJoCo's soft friction lets a contact below its limit slide"
    if settings.damper == "joint":
        return "the implicitly integrated joint damper leaves the noslip solver a slip"
    cap = settings.friction_reference * scene.mu0 * float(scene.sc.grip(0.0)) / scene.m_t
    return (
        f"MuJoCo's friction reference was capped at about {cap:.3g} m/s^2 (friction_reference * mu fn / m_t) "
        "to keep the normal force, too little for this contact's masses to stop a slide"
    )


#: relative motion with the friction below its limit beyond which a run is flagged, m
GLIDE_LIMIT = 1.0e-4


def _glide(data: dict[str, NDArray[Any]], sc: Scenario) -> float:
    """The relative motion while the contact moves (|v_rel| >= 1 mm/s) with rho below its utilisation, m."""
    v = np.abs(np.asarray(data["v_rel"], dtype=float))
    gliding = (np.asarray(data["rho"]) < sc.truth.utilisation) & (v >= sc.truth.min_sliding_velocity)
    return float(cumulative_trapezoid(v * gliding, np.asarray(data["t"], dtype=float))[-1])


def _columns(
    sc: Scenario,
    t: NDArray[np.float64],
    x: NDArray[np.float64],
    ft_true: NDArray[np.float64],
    fn_true: NDArray[np.float64],
    f_fric: NDArray[np.float64],
    mu: NDArray[np.float64],
    measured: tuple[NDArray[np.float64], NDArray[np.float64]],
) -> dict[str, NDArray[Any]]:
    """The output columns of format v1 from the sampled MuJoCo states and contact forces."""
    v = x[:, 1] - x[:, 3]
    limit = mu * fn_true
    touching = limit > 1e-9
    rho = np.where(touching, np.abs(f_fric) / np.where(touching, limit, 1.0), 1.0)
    sliding = sliding_flags(rho, v, sc.truth)
    data: dict[str, NDArray[Any]] = {
        "t": t,
        "ft": measured[0],
        "fn": measured[1],
        "ft_true": ft_true,
        "fn_true": fn_true,
        "load": sc.load(t),
        "base": sc.base(t),
    }
    for i in range(5):
        data[f"x{i + 1}"] = x[:, i]
    data["v_rel"] = v
    data["rho"] = rho
    data["w"] = v.copy()
    data["slip_disp"] = cumulative_trapezoid(np.abs(v), t)
    data["sliding"] = sliding
    data["gross_slip"] = cumulative_trapezoid(np.abs(v) * sliding, t)
    return data
