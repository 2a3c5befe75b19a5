"""``wbc_bench/Slope-v0``: quiet stance on an inclined rigid plane (static environment).

What it models
    The floor is an infinite rigid plane through the stance origin, inclined by
    ``angle`` degrees, rising in the horizontal ``direction``. The robot stands on it with
    both soles flat on the plane and the pelvis upright (a human-like stance on a slope,
    trunk vertical): the stand posture keeps each ankle vertically below its hip and
    turns the feet with the ankle pitch/roll joints so that the soles are parallel to the
    surface, Ry(p) Rx(r) e_z = n; on a cross slope the uphill leg is bent (the downhill leg keeps
    the nominal length) so that both soles lie on the plane (:mod:`wbc_bench.envs.stance`,
    posture evaluated by forward kinematics). This posture is the scene's nominal posture
    (``robot_spec.nominal_posture``: the PD mode, ``pd_hold`` and MCB's null-space
    posture use it) and the ``stand`` keyframe; the soles' midpoint is at the world
    origin (``stance_origin``).

    Static balance needs tangential contact forces |f_t| / f_n = tan(angle) at both feet
    (the normals are parallel, so internal stress cannot help): the robot slides when
    tan(angle) exceeds the floor friction ``ground_friction``, and a controller whose
    contact model assumes mu (MCB: 0.5, :class:`~wbc_bench.wbc.robot_spec.ContactFrame`) cannot
    satisfy its own friction constraints beyond atan(mu / sqrt 2) = 19.5 deg (its
    inscribed friction pyramid). MuJoCo runs with elliptic friction cones and impratio 100
    here (:func:`wbc_bench.envs.stance.use_exact_friction`), so that a foot sticks
    (creep 0.05-0.07 mm/s on 20 deg) while its force is inside the Coulomb cone.

Reference
    EUROBENCH / Torricelli et al. (2015) category "surface inclination" (static
    environment; thesis Fig. 10.1, which merges the inclination categories).

Arguments (besides those of :class:`~wbc_bench.envs.base.EnvConfig`)
    =============  =====  =======  ==================================================
    name           unit   default  meaning
    =============  =====  =======  ==================================================
    ``angle``      deg    10.0     inclination of the plane, in [0, 40]
    ``direction``  deg    0.0      direction of steepest ascent in the horizontal
                                   plane: 0 = +x (the robot faces uphill), 90 = +y
                                   (left foot uphill), 180 = facing downhill
    ``push_impulse`` N s  0.0      an optional push on the pelvis (the mechanics of
                                   Push-v0, :class:`~wbc_bench.envs.push.BodyPush`),
                                   in [0, 300]; 0 = quiet stance
    ``push_direction`` deg 180.0   push direction relative to the uphill direction
                                   (180 = downhill, 0 = uphill, 90 = to its left)
    ``push_time``  s      1.0      start of the push, in [0, episode)
    ``push_duration`` s   0.1      duration of the (rectangular) push, [0.001, 1]
    =============  =====  =======  ==================================================

    Why a push: on a rigid slope a stiff posture holds (``pd_hold`` stands on 36 deg with
    friction 1.0: its CoM stays above the feet and the plane's friction holds them), so
    quiet stance measures only a controller's friction model. A push downhill needs the
    tangential forces to grow at the tilted friction cone's steep side and the CoM to be
    caught: the ladder in ``tasks/slope.yaml`` pushes at every level.

    ``ground_friction`` (inherited) is the friction of the inclined plane. Postures that
    need a joint beyond its range (e.g. a cross slope above ~21 deg: ankle roll limit
    0.4 rad) raise ``ValueError`` naming the joint.

Info keys added
    ``slope_angle`` (rad), ``slope_normal`` (3,) unit normal of the plane (world); with a
    push also the ``push_*`` keys of Push-v0.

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
from wbc_bench.envs.push import BodyPush, check_single_push
from wbc_bench.envs.stance import (
    NOMINAL_LEG_LENGTH,
    LegPose,
    check_joint_limits,
    foot_angles_for_normal,
    set_root_in_key,
    sole_poses,
    stand_posture,
    use_exact_friction,
)

__all__ = ["SlopeConfig", "SlopeEnv", "slope_normal"]


def slope_normal(angle_deg: float, direction_deg: float) -> np.ndarray:
    """Unit normal of a plane inclined by ``angle_deg`` rising towards ``direction_deg``."""
    a, d = math.radians(angle_deg), math.radians(direction_deg)
    return np.array([-math.sin(a) * math.cos(d), -math.sin(a) * math.sin(d), math.cos(a)])


@dataclass
class SlopeConfig(EnvConfig):
    """Keyword arguments of :class:`SlopeEnv` (see the module docstring)."""

    angle: float = 10.0
    direction: float = 0.0
    push_impulse: float = 0.0
    push_direction: float = 180.0
    push_time: float = 1.0
    push_duration: float = 0.1

    def __post_init__(self) -> None:
        super().__post_init__()
        check_single_push(self.push_impulse, self.push_direction, self.push_time, self.push_duration,
                          self.episode_seconds)
        if not (math.isfinite(self.angle) and 0.0 <= self.angle <= 40.0):
            raise ValueError(f"angle={self.angle} deg outside [0, 40] deg")
        if not math.isfinite(self.direction):
            raise ValueError(f"direction={self.direction} deg must be finite (any value, taken mod 360)")


class SlopeEnv(MultiContactBalanceEnv):
    """Stance on an inclined plane, soles flat on the surface."""

    config_class = SlopeConfig
    description = "stance on an inclined rigid plane (EUROBENCH surface inclination)"

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        set_root_in_key(self.model, self._key_stand, self._root_pos)
        use_exact_friction(self.model)
        c = self.cfg
        self.push: BodyPush | None = None
        if c.push_impulse > 0.0:
            pushes = [(c.push_time, c.push_impulse, c.direction + c.push_direction, c.push_duration)]
            self.push = BodyPush(self.model, "pelvis", pushes, "rect", 0.0, self.dt_physics)
        self._has_substep_hook = self.push is not None  # quiet stance: the plain physics loop

    def _on_reset(self, options: dict[str, Any] | None) -> None:
        if self.push is not None:
            self.push.reset(self.data, self.np_random)

    def _before_substep(self) -> None:
        if self.push is not None:
            self.push.before_substep(self.data)

    def _posture_overrides(self) -> dict[str, float]:
        cfg = self.cfg
        n = slope_normal(cfg.angle, cfg.direction)
        self._normal = n
        pitch, roll = foot_angles_for_normal(n)
        # equal legs first; then bend the uphill leg (delta = L_right - L_left) so that
        # both soles lie on the plane; the downhill leg keeps the nominal length
        legs = LegPose(foot_pitch=pitch, foot_roll=roll)
        soles = sole_poses(stand_posture(legs, legs))
        delta = float((soles["right"][0] - soles["left"][0]) @ n / n[2])
        left = LegPose(NOMINAL_LEG_LENGTH - max(delta, 0.0), pitch, roll)
        right = LegPose(NOMINAL_LEG_LENGTH + min(delta, 0.0), pitch, roll)
        posture = stand_posture(left, right)
        check_joint_limits(posture, f"Slope: angle={cfg.angle} deg, direction={cfg.direction} deg")
        soles = sole_poses(posture)
        mid = 0.5 * (soles["left"][0] + soles["right"][0])
        self._root_pos = -mid  # soles' midpoint at the origin, on the plane
        return posture

    def _add_scene_objects(self, spec: mujoco.MjSpec) -> None:
        # the floor plane itself is turned about the origin: R e_z = n
        n = self._normal
        axis = np.array([-n[1], n[0], 0.0])
        s = np.linalg.norm(axis)
        floor = spec.geom("floor")
        if s > 1e-12:
            ang = math.atan2(s, n[2])
            axis /= s
            floor.quat = [math.cos(ang / 2), *(math.sin(ang / 2) * axis)]
        self._slope_angle = math.radians(self.cfg.angle)

    def _task_info(self) -> dict[str, Any]:
        info = {"slope_angle": self._slope_angle, "slope_normal": self._normal.copy()}
        if self.push is not None:
            info.update(self.push.info(self.dt, self.data))
        return info
