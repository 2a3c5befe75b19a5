"""``wbc_bench/Ridge-v0``: stance with each foot on its own inward-inclined, low-friction plate.

What it models
    Two separate rigid plates, inclined towards each other (a "V" in the y-z plane, open
    at the bottom): the left foot stands on a plate whose normal is tilted by ``angle``
    towards -y (inwards), the right foot on the mirror plate. With a low ``friction``
    coefficient mu < tan(angle) a vertical support force at each foot lies outside its
    friction cone, so the robot can only stand by pressing its feet outwards against the
    plates: the horizontal components of the two contact forces cancel (internal stress,
    in the null space of the contact map Ad_sup^T), their vertical components carry the
    weight — thesis Section 3.3, Fig. 3.3 ("internal stress while balancing on a
    ridge"). Per foot, with normal force N and tangential force T = mu_c N up the plate:
    N (cos(angle) + mu_c sin(angle)) = m g / 2, i.e. the squeeze grows with the angle.
    Each plate ends 3 cm (in its plane) inside the sole's inner edge and the plates'
    inner edges are 0.3 m above the floor: a foot that slips down its plate slides off
    the edge (rather than wedging in the bottom of a closed V), and the leg hits the
    plate's edge — a fall.

    Stand posture (:mod:`wbc_bench.envs.stance`): the pelvis upright, each foot rolled
    by +-``angle`` so that the sole is flat on its surface; the ankle roll takes up to
    ``ANKLE_ROLL_MAX`` = 0.45 rad, the rest is hip abduction (the stance widens). The
    plates are built through the soles; the soles' midpoint (``stance_origin``) is
    raised so that the plates' inner edges are ``EDGE_HEIGHT`` = 0.3 m above the floor.
    This posture is the scene's nominal posture (``robot_spec.nominal_posture``) and
    the ``stand`` keyframe. ``fall_height`` is measured from the soles' height. MuJoCo
    runs with elliptic friction cones and impratio 100 here
    (:func:`wbc_bench.envs.stance.use_exact_friction`), so that a foot sticks (almost) exactly
    while its force is inside the Coulomb cone.

    MCB's contact model assumes mu = 0.5 with an inscribed pyramid (mu/sqrt 2 = 0.354
    per axis, :class:`~wbc_bench.wbc.contacts.RectangularContact`), so it produces internal
    stress once tan(angle) > 0.354 (angle > 19.5 deg) and keeps |f_t|/f_n <= 0.354: a
    plate friction above 0.354 is needed for it. ``pd_hold`` (gravity compensation with
    minimum-norm, i.e. vertical, foot forces and a joint PD) does not squeeze on purpose
    and slips once tan(angle) exceeds ``friction`` by enough.

Reference
    Thesis Section 3.3, Fig. 3.3 (internal stress, balancing on a ridge); EUROBENCH /
    Torricelli et al. (2015) "surface inclination" and "irregular terrain" (static).
    (A roof-shaped ridge, whose plates fall away outwards, is limited by this robot's
    outward foot roll — ankle roll range 0.4 rad = 23 deg, and hip adduction would cross
    the feet — so the inward form, which reaches 45 deg with hip abduction, is used.)

Arguments (besides those of :class:`~wbc_bench.envs.base.EnvConfig`)
    ============  =====  =======  ===================================================
    name          unit   default  meaning
    ============  =====  =======  ===================================================
    ``angle``     deg    30.0     inclination of each plate, in [0, 45]
    ``friction``  -      0.5      Coulomb friction of both plates, in (0, 2]
    ============  =====  =======  ===================================================

Info keys added
    ``ridge_angle`` (rad), ``ridge_friction``, ``ridge_normals`` (2, 3) unit normals of
    the left and right plate, ``internal_force`` (N): the horizontal squeeze
    0.5 (f_y,right - f_y,left) of the measured foot forces (world y; > 0 when the ground
    pushes the feet inwards, i.e. the robot presses them outwards).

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
from wbc_bench.envs.scene import add_static_box
from wbc_bench.robots.toro_like import FOOT_WIDTH
from wbc_bench.envs.stance import (
    LegPose,
    check_joint_limits,
    set_root_in_key,
    sole_poses,
    stand_posture,
    use_exact_friction,
)

__all__ = ["RidgeConfig", "RidgeEnv", "ANKLE_ROLL_MAX"]

#: Largest foot roll taken by the ankle roll joint alone (rad); the rest is hip roll.
ANKLE_ROLL_MAX = 0.45
#: Height of the plates' inner edges above the floor (m).
EDGE_HEIGHT = 0.3
#: Plate extent, in its plane from the sole centre line: half length along x, inwards
#: (foot half width + 3 cm), outwards; thickness (m).
PLATE_HALF_X, PLATE_INNER, PLATE_OUTER, PLATE_THICKNESS = 0.5, FOOT_WIDTH / 2 + 0.03, 0.45, 0.04


@dataclass
class RidgeConfig(EnvConfig):
    """Keyword arguments of :class:`RidgeEnv` (see the module docstring)."""

    angle: float = 30.0
    friction: float = 0.5

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (math.isfinite(self.angle) and 0.0 <= self.angle <= 45.0):
            raise ValueError(f"angle={self.angle} deg outside [0, 45] deg")
        if not (math.isfinite(self.friction) and 0.0 < self.friction <= 2.0):
            raise ValueError(f"friction={self.friction} outside (0, 2]")


class RidgeEnv(MultiContactBalanceEnv):
    """Feet on two inward-inclined low-friction surfaces: balancing needs internal stress."""

    config_class = RidgeConfig
    description = "feet on two inward-inclined low-friction surfaces: needs internal stress (thesis Fig. 3.3)"

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        set_root_in_key(self.model, self._key_stand, self._root_pos)
        use_exact_friction(self.model)
        self.quantities.fall_height = self.cfg.fall_height + self._stance[2]
        self._lf, self._rf = (self.contact_frame_names.index(n) for n in ("left_foot", "right_foot"))

    def _posture_overrides(self) -> dict[str, float]:
        b = math.radians(self.cfg.angle)
        hip = max(0.0, b - ANKLE_ROLL_MAX)
        # left foot rolled by +b (normal towards -y), right by -b; hip abduction takes the rest
        posture = stand_posture(LegPose(foot_roll=b, hip_roll=hip), LegPose(foot_roll=-b, hip_roll=-hip))
        check_joint_limits(posture, f"Ridge: angle={self.cfg.angle} deg")
        soles = sole_poses(posture)
        (pl, Rl), (pr, _) = soles["left"], soles["right"]
        mid = 0.5 * (pl + pr)
        half_width = 0.5 * (pl[1] - pr[1])
        z0 = EDGE_HEIGHT + PLATE_INNER * math.sin(b)  # soles' height above the floor
        self._stance = np.array([0.0, 0.0, z0])
        self._root_pos = self._stance - mid
        self._sole_half_width = half_width
        nl = Rl[:, 2].copy()
        self._normals = np.array([nl, nl * [1.0, -1.0, 1.0]])
        return posture

    def _stand_offset(self) -> tuple[float, float, float]:
        return tuple(float(v) for v in self._stance)

    def _add_scene_objects(self, spec: mujoco.MjSpec) -> None:
        b = math.radians(self.cfg.angle)
        half = [PLATE_HALF_X, 0.5 * (PLATE_INNER + PLATE_OUTER), PLATE_THICKNESS]
        for side, s in (("left", 1.0), ("right", -1.0)):
            n = self._normals[0 if s > 0 else 1]
            t = np.array([0.0, s * math.cos(b), math.sin(b)])  # in the plate, outwards-up
            sole = self._stance + [0.0, s * self._sole_half_width, 0.0]
            centre = sole + t * 0.5 * (PLATE_OUTER - PLATE_INNER) - n * PLATE_THICKNESS
            quat = [math.cos(s * b / 2), math.sin(s * b / 2), 0.0, 0.0]  # Rx(s b)
            add_static_box(spec, f"ridge_{side}", half, centre, quat, friction=self.cfg.friction,
                           rgba=(0.62, 0.5, 0.38, 1))

    def _task_info(self) -> dict[str, Any]:
        W = self._wrench
        return {
            "ridge_angle": math.radians(self.cfg.angle),
            "ridge_friction": self.cfg.friction,
            "ridge_normals": self._normals.copy(),
            "internal_force": 0.5 * float(W[self._rf, 1] - W[self._lf, 1]),
        }
