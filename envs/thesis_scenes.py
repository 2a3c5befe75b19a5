"""Scenes of the thesis experiments reproduced with MCB (issue [B]); not registered ids.

``HandWallScene`` (E1, thesis 6.1.3, Fig. 6.3): the right hand rests sideways against a
vertical support at shoulder height (TORO: 1.42 m above the floor); feet and right hand
(point contact, f_min = 20 N) support the robot, the left hand is an interaction task.
"""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

from wbc_bench.envs.base import EnvConfig, MultiContactBalanceEnv
from wbc_bench.envs.scene import add_static_box
from wbc_bench.robot import build_robot_spec, stand_qpos, STAND_POSTURE

__all__ = ["HandWallScene", "HandWallConfig", "E1_RIGHT_ARM"]

#: Right arm abducted with the palm facing the wall on the right (palm site at about
#: (0.10, -0.64, 1.38) m; found by inverse kinematics of the palm site, z axis = +y). The
#: elbow is bent (1.35 rad) so that the hand can stay on the wall while the CoM moves
#: 17 cm towards it and 10 cm away from it.
E1_RIGHT_ARM: dict[str, float] = {
    "right_shoulder_pitch": -0.227, "right_shoulder_roll": -0.619, "right_shoulder_yaw": -1.3752,
    "right_elbow": 1.3483, "right_wrist_yaw": 0.3852, "right_wrist_pitch": -1.1363,
}


def _site_pose(posture: dict[str, float], site: str) -> tuple[np.ndarray, np.ndarray]:
    m = build_robot_spec().compile()
    d = mujoco.MjData(m)
    d.qpos[:] = stand_qpos(m, posture={**STAND_POSTURE, **posture})
    mujoco.mj_kinematics(m, d)
    s = m.site(site).id
    return d.site_xpos[s].copy(), d.site_xmat[s].reshape(3, 3).copy()


@dataclass
class HandWallConfig(EnvConfig):
    """E1 scene kwargs: ``allowed_contacts`` includes the right hand."""

    allowed_contacts: tuple[str, ...] = ("left_foot", "right_foot", "right_hand")
    wall_friction: float = 0.8


class HandWallScene(MultiContactBalanceEnv):
    """E1: a vertical support for the right hand at shoulder height (thesis Fig. 6.3)."""

    config_class = HandWallConfig
    description = "E1 scene: right hand against a vertical support at shoulder height"

    def _posture_overrides(self) -> dict[str, float]:
        return dict(E1_RIGHT_ARM)

    def _add_scene_objects(self, spec: mujoco.MjSpec) -> None:
        p, R = _site_pose(E1_RIGHT_ARM, "right_palm_site")
        self.palm_contact = p
        # the wall's +y face touches the palm; 0.4 m wide, from the floor to 1.8 m
        half = np.array([0.2, 0.05, 0.9])
        add_static_box(spec, "hand_wall", half, (p[0], p[1] - half[1], half[2]), friction=self.cfg.wall_friction,
                       rgba=(0.6, 0.55, 0.5, 1))
