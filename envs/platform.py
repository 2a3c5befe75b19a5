"""Kinematically driven support platform under both feet (base of ``PlatformTilt-v0`` and
``PlatformTranslation-v0``) and its motion profiles.

How the platform is driven
    The platform is a dynamic body with one joint (a hinge for tilting, a slide for
    translating) whose state is *prescribed*: before every 1 ms physics step the env sets
    the joint position to the profile value x(t) and its velocity to the mean velocity
    of the coming step, (x(t + dt) - x(t)) / dt, so that MuJoCo's semi-implicit Euler step
    lands on x(t + dt). The joint has an armature of 1e6 (kg m^2 or kg) and gravity
    compensation, so that the robot's contact forces change the platform velocity within
    a step by < 1e-6 (its pose error is < 1e-9 rad / m, overwritten at the next step).

    Why not a mocap body (the simplest exact kinematic driver): MuJoCo's contact Jacobian
    only contains degrees of freedom, so a mocap platform's velocity is invisible to the
    friction constraints — a translating mocap platform slides under the feet instead of
    carrying them. A stiff position servo would lag under load. The prescribed joint is
    exact in position and moves the feet through friction like a real platform.

    Contact velocity: MuJoCo evaluates the constraint reference velocity in ``mj_step1``,
    i.e. from the previous step's platform velocity, so the contact sees the platform
    velocity with a 1 ms lag (a sine of 1 Hz: < 0.4 % of its peak velocity).

    The platform's geoms use the world collision bits (they touch the robot, not the
    floor) and count as ground for the fall check. MuJoCo runs with elliptic friction
    cones and impratio 100 (:func:`wbc_bench.envs.stance.use_exact_friction`): the
    platform carries the feet by friction.

Motion profiles (:class:`MotionProfile`, tau = t - ``start_time``, x = 0 for tau < 0)
    ``"sine"``  x = A w(tau) sin(2 pi f tau) with the smooth amplitude fade-in
               w = 3u^2 - 2u^3, u = min(1, tau / ``fade_in``) (w = 1 for ``fade_in`` = 0):
               position and velocity are continuous (also at the onset) if fade_in > 0
    ``"step"``  x = A s(tau / T), s(u) = 10u^3 - 15u^4 + 6u^5 (minimum jerk) for
               0 <= u <= 1, then A: a sudden, smooth step of duration T = ``duration``
    ``"ramp"``  x = A min(1, tau / T): constant velocity A / T during T, then hold
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import mujoco
import numpy as np

from wbc_bench.envs.base import EnvConfig, MultiContactBalanceEnv
from wbc_bench.envs.stance import use_exact_friction
from wbc_bench.robots.toro_like import WORLD_CONAFFINITY, WORLD_CONTYPE

__all__ = ["MotionProfile", "PlatformConfig", "MovingPlatformEnv", "PROFILES"]

PROFILES = ("sine", "step", "ramp")
#: Platform joint armature (kg m^2 for the hinge, kg for the slide).
PLATFORM_ARMATURE = 1e6
#: Half extents of the platform plate (m).
PLATE_HALF = (0.45, 0.45, 0.03)


@dataclass(frozen=True)
class MotionProfile:
    """A scalar motion profile x(t) (rad or m) with its derivative; see the module docstring."""

    kind: str
    amplitude: float
    frequency: float = 0.5
    start_time: float = 0.5
    duration: float = 0.2
    fade_in: float = 1.0

    def __call__(self, t: float) -> tuple[float, float]:
        """(x(t), xdot(t))."""
        tau = t - self.start_time
        A = self.amplitude
        if tau <= 0.0:
            return 0.0, 0.0
        if self.kind == "sine":
            w_ = 2.0 * math.pi * self.frequency
            if self.fade_in > 0.0 and tau < self.fade_in:
                u = tau / self.fade_in
                w, dw = u * u * (3.0 - 2.0 * u), 6.0 * u * (1.0 - u) / self.fade_in
            else:
                w, dw = 1.0, 0.0
            s, c = math.sin(w_ * tau), math.cos(w_ * tau)
            return A * w * s, A * (dw * s + w * w_ * c)
        u = tau / self.duration
        if u >= 1.0:
            return A, 0.0
        if self.kind == "step":
            return A * u**3 * (10.0 - 15.0 * u + 6.0 * u * u), A * 30.0 * u * u * (1.0 - u) ** 2 / self.duration
        return A * u, A / self.duration  # ramp

    def values(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Vectorised (x, xdot) at the times ``t``."""
        xs = np.array([self(float(ti)) for ti in np.ravel(t)])
        return xs[:, 0].reshape(np.shape(t)), xs[:, 1].reshape(np.shape(t))


@dataclass
class PlatformConfig(EnvConfig):
    """Keyword arguments shared by the platform envs (units in the subclasses' docstrings).

    ``amplitude`` is in the subclass' unit (deg for tilt, m for translation) and is
    range-checked against the subclass config's :attr:`AMPLITUDE_RANGE`.
    """

    profile: str = "sine"
    amplitude: float = 0.0
    frequency: float = 0.5
    start_time: float = 0.5
    duration: float = 0.2
    fade_in: float = 1.0
    platform_height: float = 0.15

    #: allowed amplitude range (subclass unit); set by the subclass config
    AMPLITUDE_RANGE: ClassVar[tuple[float, float]] = (0.0, 0.0)
    AMPLITUDE_UNIT: ClassVar[str] = ""

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.profile not in PROFILES:
            raise ValueError(f"profile={self.profile!r}; valid: {PROFILES}")
        lo, hi = self.AMPLITUDE_RANGE
        if not (math.isfinite(self.amplitude) and lo <= self.amplitude <= hi):
            u = self.AMPLITUDE_UNIT
            raise ValueError(f"amplitude={self.amplitude} {u} outside [{lo}, {hi}] {u}")
        if not (math.isfinite(self.frequency) and 0.0 < self.frequency <= 5.0):
            raise ValueError(f"frequency={self.frequency} Hz outside (0, 5] Hz")
        if not (math.isfinite(self.start_time) and 0.0 <= self.start_time < self.episode_seconds):
            raise ValueError(f"start_time={self.start_time} s outside [0, episode_seconds={self.episode_seconds}) s")
        if not (math.isfinite(self.duration) and 0.01 <= self.duration <= 10.0):
            raise ValueError(f"duration={self.duration} s outside [0.01, 10] s")
        if not (math.isfinite(self.fade_in) and 0.0 <= self.fade_in <= 10.0):
            raise ValueError(f"fade_in={self.fade_in} s outside [0, 10] s")
        if not (math.isfinite(self.platform_height) and 0.05 <= self.platform_height <= 0.5):
            raise ValueError(f"platform_height={self.platform_height} m outside [0.05, 0.5] m")


class MovingPlatformEnv(MultiContactBalanceEnv):
    """Base of the platform envs: a plate under both feet whose one joint follows a profile.

    Subclasses define :meth:`_add_platform_joint` (joint type and axis), optionally
    :meth:`_platform_body_pos` (the joint's position), and
    :meth:`_profile_scale` (kwarg unit -> joint unit).
    """

    config_class: ClassVar[type[PlatformConfig]] = PlatformConfig

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        m = self.model
        j = m.joint("platform_joint").id
        self._padr, self._dadr = int(m.jnt_qposadr[j]), int(m.jnt_dofadr[j])
        self._qpos, self._qvel, self._xpos = self.data.qpos, self.data.qvel, self.data.xpos  # views (hot path)
        self._pbody = m.body("platform").id
        self._pgeom = m.geom("platform_plate").id
        mask = self.quantities.ground_geom.copy()
        mask[m.body_geomadr[self._pbody] : m.body_geomadr[self._pbody] + m.body_geomnum[self._pbody]] = True
        self.quantities.set_ground_geoms(mask)
        self.quantities.fall_height = self.cfg.fall_height + self.cfg.platform_height
        use_exact_friction(m)
        c = self.cfg
        self.profile = MotionProfile(c.profile, c.amplitude * self._profile_scale(), c.frequency, c.start_time,
                                     c.duration, c.fade_in)

    # ------------------------------------------------------------- subclass
    def _profile_scale(self) -> float:
        return 1.0

    def _add_platform_joint(self, body: mujoco.MjsBody) -> None:
        raise NotImplementedError

    def _platform_body_pos(self) -> tuple[float, float, float]:
        return (0.0, 0.0, self.cfg.platform_height)

    # ---------------------------------------------------------------- hooks
    def _stand_offset(self) -> tuple[float, float, float]:
        return (0.0, 0.0, self.cfg.platform_height)

    def _add_scene_objects(self, spec: mujoco.MjSpec) -> None:
        pos = np.array(self._platform_body_pos())
        body = spec.worldbody.add_body(name="platform", pos=pos.tolist())
        body.gravcomp = 1.0
        body.explicitinertial = True
        body.mass = 100.0
        body.inertia = [10.0, 10.0, 20.0]
        self._add_platform_joint(body)
        top = self.cfg.platform_height - pos[2]  # top surface height in the body frame
        g = body.add_geom(name="platform_plate", type=mujoco.mjtGeom.mjGEOM_BOX, size=list(PLATE_HALF),
                          pos=[0.0, 0.0, top - PLATE_HALF[2]], rgba=[0.35, 0.45, 0.6, 1.0])
        g.contype, g.conaffinity = WORLD_CONTYPE, WORLD_CONAFFINITY
        g.friction = [self.cfg.ground_friction, 0.005, 0.0001]
        g.priority = 1
        # a static pedestal under the plate (visual only)
        ped = spec.worldbody.add_geom(name="platform_pedestal", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                                      size=[0.08, 0.5 * (self.cfg.platform_height - 2 * PLATE_HALF[2]), 0],
                                      pos=[0, 0, 0.5 * (self.cfg.platform_height - 2 * PLATE_HALF[2])],
                                      rgba=[0.3, 0.3, 0.32, 1.0])
        ped.contype = ped.conaffinity = 0

    def _drive(self, t: float) -> None:
        t1 = t + self.dt_physics
        if t == self._next[0]:  # the previous step's end (data.time advances by the same sum)
            x0 = self._next[1]
        else:
            x0, _ = self.profile(t)
        x1, _ = self.profile(t1)
        self._next = (t1, x1)
        self._qpos[self._padr] = x0
        self._qvel[self._dadr] = (x1 - x0) / self.dt_physics

    def _on_reset(self, options: dict[str, Any] | None) -> None:
        self._next = (math.nan, 0.0)  # (time, x) of the last profile evaluation ahead
        self._drive(float(self.data.time))

    def _before_substep(self) -> None:
        self._drive(float(self.data.time))

    def _platform_info(self) -> dict[str, Any]:
        x, v = self.profile(float(self.data.time))
        return {"cmd": x, "cmd_vel": v, "q": float(self._qpos[self._padr])}
