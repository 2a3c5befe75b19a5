"""``wbc_bench/BodySwayPlatform-v0``: a platform servoed to the robot's own body sway (EUROBENCH).

What it models
    A rigid plate (0.6 m x 0.6 m, top at ``platform_height``) under both feet, on a hinge
    parallel to the world y axis that runs through the ankle joints of the nominal stance
    (x = 0, z = ``platform_height`` + 0.09 m). Its pitch angle is *sway referenced*: a
    servo makes it follow

        theta_cmd = ``gain`` * theta_sway,
        theta_sway = atan2(x_com - x_a, z_com - z_a) - theta_sway0,

    the change since the reset of the sagittal sway angle of the robot's CoM about the
    ankle axis (x_a, z_a) (the stand posture has its CoM 1.5 cm in front of the ankles,
    theta_sway0 = 1 deg, the reference posture), through a
    first-order lag of time constant ``servo_time_constant`` and clamped to
    +-``max_angle``. A positive platform angle (rotation about +y) lowers the toes: with
    ``gain = 1`` a forward sway tilts the platform toes-down by the same angle, so the
    ankle angle does not change with the sway (the classic sway-referenced support of
    posturography); ``gain > 1`` over-compensates, ``gain = 0`` is a level rigid platform.
    The plate is driven kinematically (its hinge position and velocity are prescribed
    before every physics step; armature :data:`~wbc_bench.envs.rocker.DRIVEN_ARMATURE`).
    A push on the torso (``kick_impulse`` N s along +x over ``kick_duration`` s from
    ``kick_time``; negative = backwards) starts the sway; sensor noise also does.

    The platform counts as ground for the fall check; ``fall_height`` is measured from
    ``platform_height``. MuJoCo runs with elliptic friction cones and a hard frictional
    impedance (impratio 100; :func:`~wbc_bench.envs.stance.use_exact_friction`; the tilting plate carries
    the feet by friction).

    This is the suite's open challenge: the thesis (ch. 10) names "Body Sway Referenced
    Platform" as the one EUROBENCH category its controllers do not master. MCB has no
    model of the coupling: it regulates its CoM to the initial (estimated) position while
    the feet rotate with the plate (the estimator assumes resting feet). Because its CoM
    compliance holds the CoM stiffly over the ankles, the sway it lets through is small
    and it masters moderate gains. Measured (seed 0, 4 s, 20 N s push at 1 s;
    ``tasks/body_sway.yaml``): MCB survives gains 0-4 (peak plate tilt 3.0 / 6.2 / 13.1
    deg at gains 1 / 2 / 4) and falls at gains 6 and 10 (at 2.6 / 2.4 s; the plate has then
    reached its 20 deg clamp); with a 5 N s push it survives up to gain 10 (plate <
    3 deg). ``pd_hold`` falls at every gain, also on the rigid plate (gain 0) under the
    20 N s push, and the sooner the higher the gain (5 N s push: it survives gain 0 and
    falls at gain 1).

Reference
    EUROBENCH / Torricelli et al. (2015) "body sway referenced platform" (thesis Fig. 10.1
    and ch. 10, the one category the thesis' controllers do not master).

Arguments (besides those of :class:`~wbc_bench.envs.base.EnvConfig`)
    ========================  =====  =======  ========================================
    name                      unit   default  meaning
    ========================  =====  =======  ========================================
    ``gain``                  -      1.0      platform angle per sway angle, in [0, 10]
    ``servo_time_constant``   s      0.05     first-order lag of the servo, [0.005, 1]
    ``max_angle``             deg    20.0     clamp of the platform angle, in [1, 30]
    ``platform_height``       m      0.10     plate top above the floor, in [0.05, 0.5]
    ``kick_impulse``          N s    20.0     push on the torso along +x, in [-100, 100]
    ``kick_time``             s      1.0      start of the push, >= 0
    ``kick_duration``         s      0.1      duration of the push, in [0.02, 0.5]
    ========================  =====  =======  ========================================

    ``ground_friction`` (inherited) is the friction of the plate.

Info keys added
    ``platform_angle`` (rad) pitch of the plate (positive: toes down),
    ``platform_angle_cmd`` (rad) the servo's target gain * theta_sway (before the lag and
    the clamp), ``sway_angle`` (rad) theta_sway, ``kick_force`` (3,) push on the torso now
    (N, world), ``platform_pos`` (3,) / ``platform_quat`` (4,) the plate's pose (the
    scorers measure slip and CoP in its frame).

Version history
    v0 — initial version.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from wbc_bench.envs.base import EnvConfig, MultiContactBalanceEnv
from wbc_bench.envs.base import check_range
from wbc_bench.envs.compliant_mat import TorsoKick
from wbc_bench.envs.stance import use_exact_friction
from wbc_bench.envs.rocker import DRIVEN_ARMATURE, PrescribedJoint
from wbc_bench.robots.toro_like import ANKLE_HEIGHT, WORLD_CONAFFINITY, WORLD_CONTYPE

__all__ = ["BodySwayConfig", "BodySwayPlatformEnv", "PLATE_HALF"]

#: Half extents of the plate (m).
PLATE_HALF = (0.30, 0.30, 0.015)


@dataclass
class BodySwayConfig(EnvConfig):
    """Keyword arguments of :class:`BodySwayPlatformEnv` (see the module docstring)."""

    gain: float = 1.0
    servo_time_constant: float = 0.05
    max_angle: float = 20.0
    platform_height: float = 0.10
    kick_impulse: float = 20.0
    kick_time: float = 1.0
    kick_duration: float = 0.1

    def __post_init__(self) -> None:
        super().__post_init__()
        check_range("gain", self.gain, 0.0, 10.0, "")
        check_range("servo_time_constant", self.servo_time_constant, 0.005, 1.0, "s")
        check_range("max_angle", self.max_angle, 1.0, 30.0, "deg")
        check_range("platform_height", self.platform_height, 0.05, 0.5, "m")
        check_range("kick_impulse", self.kick_impulse, -100.0, 100.0, "N s")
        check_range("kick_duration", self.kick_duration, 0.02, 0.5, "s")
        if not (math.isfinite(self.kick_time) and self.kick_time >= 0.0):
            raise ValueError(f"kick_time={self.kick_time} s must be finite and >= 0")
        if self.kick_impulse != 0.0 and self.kick_time >= self.episode_seconds:
            raise ValueError(f"kick_time={self.kick_time} s outside [0, episode_seconds={self.episode_seconds}) s")


class BodySwayPlatformEnv(MultiContactBalanceEnv):
    """Stance on a platform whose pitch follows the robot's sagittal CoM sway."""

    config_class = BodySwayConfig
    description = "platform pitch servoed to the robot's body sway (EUROBENCH body-sway referenced; open challenge)"

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        m, c = self.model, self.cfg
        self.hinge = PrescribedJoint(m, "platform_hinge")
        self._plate = m.body("platform").id
        mask = self.quantities.ground_geom.copy()
        mask[m.geom_bodyid == self._plate] = True
        self.quantities.set_ground_geoms(mask)
        self.quantities.fall_height = c.fall_height + c.platform_height
        use_exact_friction(m)
        self._root = m.body(self.robot_spec.base_body).id
        self._axis_xz = (0.0, c.platform_height + ANKLE_HEIGHT)
        self._alpha = self.dt_physics / (c.servo_time_constant + self.dt_physics)
        self._lim = math.radians(c.max_angle)
        d = float(np.sign(c.kick_impulse)) or 1.0
        self.kick = TorsoKick(abs(c.kick_impulse), c.kick_time, c.kick_duration, (d, 0.0, 0.0))
        self._torso = m.body("torso").id
        self._sway0 = 0.0
        self._reset_task()

    def _reset_task(self) -> None:
        self._theta = 0.0
        self._cmd = 0.0
        self._sway = 0.0
        self._kick_now = np.zeros(3)

    # ---------------------------------------------------------------- scene
    def _stand_offset(self) -> tuple[float, float, float]:
        return (0.0, 0.0, float(self.cfg.platform_height))

    def _add_scene_objects(self, spec: mujoco.MjSpec) -> None:
        c = self.cfg
        za = c.platform_height + ANKLE_HEIGHT
        body = spec.worldbody.add_body(name="platform", pos=[0.0, 0.0, za])
        body.gravcomp = 1.0
        j = body.add_joint(name="platform_hinge", type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0.0, 1.0, 0.0])
        j.armature = DRIVEN_ARMATURE
        g = body.add_geom(name="platform_plate", type=mujoco.mjtGeom.mjGEOM_BOX, size=list(PLATE_HALF),
                          pos=[0.025, 0.0, -ANKLE_HEIGHT - PLATE_HALF[2]], rgba=[0.45, 0.55, 0.4, 1.0], mass=20.0)
        g.contype, g.conaffinity = WORLD_CONTYPE, WORLD_CONAFFINITY
        g.friction = [c.ground_friction, 0.005, 0.0001]
        g.priority = 1
        # visual: the servo's support column and the hinge axle
        col = spec.worldbody.add_geom(name="platform_column", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                                      size=[0.06, 0.5 * (c.platform_height - 0.05), 0],
                                      pos=[0.0, 0.0, 0.5 * (c.platform_height - 0.05)], rgba=[0.3, 0.3, 0.32, 1.0])
        col.contype = col.conaffinity = 0

    # ---------------------------------------------------------------- task
    def _sway_angle(self) -> float:
        com = self.data.subtree_com[self._root]
        xa, za = self._axis_xz
        return math.atan2(com[0] - xa, com[2] - za) - self._sway0

    def _before_substep(self) -> None:
        d = self.data
        self._sway = self._sway_angle()
        self._cmd = self.cfg.gain * self._sway
        th0 = self._theta
        th1 = th0 + self._alpha * (self._cmd - th0)  # first-order servo, one step ahead
        th1 = min(self._lim, max(-self._lim, th1))
        self.hinge.apply(d, th0, th1)
        self._theta = th1
        f = self.kick.force(d.time, self.dt_physics)
        d.xfrc_applied[self._torso, 0:3] = f
        self._kick_now = f

    def _on_reset(self, options: dict[str, Any] | None) -> None:
        self.data.xfrc_applied[:] = 0.0
        self._reset_task()
        mujoco.mj_kinematics(self.model, self.data)
        mujoco.mj_comPos(self.model, self.data)
        self._sway0 = 0.0
        self._sway0 = self._sway_angle()

    def _task_info(self) -> dict[str, Any]:
        return {
            "platform_angle": float(self.data.qpos[self.hinge.qadr]),
            "platform_angle_cmd": float(self._cmd),
            "sway_angle": float(self._sway),
            "kick_force": self._kick_now.copy(),
            "platform_pos": self.data.xpos[self._plate].copy(),
            "platform_quat": self.data.xquat[self._plate].copy(),
        }
