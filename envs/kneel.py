"""``wbc_bench/Kneel-v0``: balance solely on both knees, pushed on the back (thesis 7.3.2,
Fig. 7.9: experiment E15; multi-contact balancing on other contacts than hands and feet).

The robot kneels on a bench (a static box, top ``bench_height`` above the floor): both
shins horizontal, the knee pads (3 cm x 18 cm on the front of each shin, thesis 7.3.2)
flat on the bench top, the thighs leaning ``lean`` rad forward of vertical so that the
hips are above the pads' middle, the trunk upright, the feet in the air behind the
bench's rear edge. Support: the two knee pads as rectangular contacts (3.42: six DoF
each, CoP along the pad's 18 cm); the robot spec of this scene has them as its
``default_support`` and the feet and hands as interaction end-effectors
(``end_effectors``: knees, feet, hands), so that every reference controller takes the
knees as supports, the base estimation (5.2) anchors on them (Table 5.1 with the thesis'
alpha_knee = 0.5 each), and the world origin (:attr:`KneelEnv.stance_origin`) is the
pads' midpoint in the ``stand`` keyframe. A push (the mechanics of Push-v0,
:class:`~wbc_bench.envs.push.BodyPush`) acts on the backpack: the torso ``push_height``
above the waist joint, by default forwards (from behind).

Arguments (besides :class:`~wbc_bench.envs.base.EnvConfig`)
    ================ ====== ======= =============================================
    name             unit   default meaning
    ================ ====== ======= =============================================
    bench_height     m      0.40    the bench top above the floor, in [0.15, 0.8]
    bench_friction   -      0.8     friction of the bench top
    lean             rad    0.3     the thighs' forward lean (hip pitch -lean, knee
                                    pi/2 + lean: shins horizontal), in [0, 0.6]
    push_impulse     N s    0.0     push on the backpack, in [0, 300]; 0 = none
    push_direction   deg    0.0     push direction (world: 0 = forwards, 180 = a
                                    pull backwards)
    push_time        s      1.0     start of the push
    push_duration    s      0.1     duration (rectangular profile)
    push_height      m      0.30    application point above the waist joint
    ================ ====== ======= =============================================

Info adds, with a push, the ``push_*`` keys of Push-v0 (each knee pad's CoP is the common
``cop`` of its contact frame: x along the shin, + towards the knee).

Termination: the common fall rule: the pelvis below ``fall_height`` or a contact of any
body but the knee pads with the bench or the floor (``allowed_contacts``: the knees).

Version history: v0 — initial version.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from wbc_bench.envs.base import EnvConfig, MultiContactBalanceEnv, check_range
from wbc_bench.envs.push import BodyPush, check_single_push
from wbc_bench.envs.scene import add_static_box
from wbc_bench.envs.stance import use_exact_friction
from wbc_bench.robots.toro_like import STAND_POSTURE, stand_qpos
from wbc_bench.wbc.robot_spec import RobotSpec

__all__ = ["KneelConfig", "KneelEnv", "kneel_posture"]

KNEES = ("left_knee", "right_knee")


def kneel_posture(lean: float) -> dict[str, float]:
    """Joint angles of the kneeling posture: hips -lean, knees pi/2 + lean (shins
    horizontal), ankles 0 (the feet hang toes down), the rest as in the stand posture."""
    q = dict(STAND_POSTURE)
    for side in ("left", "right"):
        q[f"{side}_hip_pitch"] = -lean
        q[f"{side}_knee"] = 0.5 * math.pi + lean
        q[f"{side}_ankle_pitch"] = 0.0
    return q


@dataclass
class KneelConfig(EnvConfig):
    """Kneel-v0 kwargs (see the module docstring)."""

    allowed_contacts: tuple[str, ...] = KNEES
    bench_height: float = 0.40
    bench_friction: float = 0.8
    lean: float = 0.3
    push_impulse: float = 0.0
    push_direction: float = 0.0
    push_time: float = 1.0
    push_duration: float = 0.1
    push_height: float = 0.30
    episode_seconds: float = 5.0

    def __post_init__(self) -> None:
        super().__post_init__()
        check_range("bench_height", self.bench_height, 0.15, 0.8, "m")
        check_range("bench_friction", self.bench_friction, 0.01, 5.0)
        check_range("lean", self.lean, 0.0, 0.6, "rad")
        check_range("push_height", self.push_height, 0.0, 0.6, "m")
        check_single_push(self.push_impulse, self.push_direction, self.push_time, self.push_duration,
                          self.episode_seconds)


class KneelEnv(MultiContactBalanceEnv):
    """Balance on both knee pads on a bench, feet in the air, pushed on the back (thesis E15)."""

    config_class = KneelConfig
    description = "balance solely on both knees (3 x 18 cm pads) on a bench, pushed on the back (thesis E15)"

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        use_exact_friction(self.model)
        c, m = self.cfg, self.model
        self.push: BodyPush | None = None
        if c.push_impulse > 0.0:
            self.push = BodyPush(m, "torso", [(c.push_time, c.push_impulse, c.push_direction, c.push_duration)],
                                 "rect", c.push_height, self.dt_physics)
        self._has_substep_hook = self.push is not None

    # ---------------------------------------------------------------- scene
    def _posture_overrides(self) -> dict[str, float]:
        return kneel_posture(self.cfg.lean)

    def _robot_spec_overrides(self, spec: RobotSpec) -> dict[str, Any]:
        return {"default_support": KNEES, "end_effectors": KNEES + ("left_foot", "right_foot", "left_hand", "right_hand")}

    def _add_scene_objects(self, spec: mujoco.MjSpec) -> None:
        """The bench: its top at ``bench_height`` under the pads (the pads' midpoint at x =
        y = 0), from 30 cm in front of it to 15 cm behind (the pads span +-9 cm; the feet
        hang 27-32 cm behind), 80 cm wide."""
        c = self.cfg
        front, back, half_w = 0.30, 0.15, 0.40
        half = np.array([(front + back) / 2, half_w, c.bench_height / 2])
        add_static_box(spec, "bench", half, ((front - back) / 2, 0.0, c.bench_height / 2),
                       friction=c.bench_friction, rgba=(0.55, 0.5, 0.45, 1))

    def _keyframe_qpos(self, model: mujoco.MjModel) -> np.ndarray:
        """Kneeling: the posture with the pelvis upright, moved so that the pads' midpoint
        lies on the bench top at (0, 0, bench_height)."""
        q = stand_qpos(model, posture=self.robot_spec.nominal_posture)
        r = model.jnt_qposadr[model.joint("root").id]
        d = mujoco.MjData(model)
        d.qpos[:] = q
        d.qpos[r:r + 3] = 0.0
        mujoco.mj_kinematics(model, d)
        mid = np.mean([d.site_xpos[model.site(self.robot_spec.contact(k).site).id] for k in KNEES], axis=0)
        q[r:r + 3] = np.array([0.0, 0.0, self.cfg.bench_height]) - mid
        return q

    @property
    def stance_origin(self) -> tuple[float, float, float]:
        """The knee pads' midpoint in the ``stand`` keyframe (on the bench top)."""
        return (0.0, 0.0, float(self.cfg.bench_height))

    # ---------------------------------------------------------------- task
    def _on_reset(self, options: dict[str, Any] | None) -> None:
        if self.push is not None:
            self.push.reset(self.data, self.np_random)

    def _before_substep(self) -> None:
        if self.push is not None:
            self.push.before_substep(self.data)

    def _task_info(self) -> dict[str, Any]:
        return self.push.info(self.dt, self.data) if self.push is not None else {}
