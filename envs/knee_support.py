"""``wbc_bench/KneeSupport-v0``: lean forward against a knee support to reach further
(thesis 7.3.2, Fig. 7.6: experiment E13, the robot in an aircraft fuselage; balancing in
confined spaces with contacts other than hands and feet).

The robot stands in its stand posture; in front of each shin a rigid rest, its face
parallel to the knee pad, ``gap`` ahead of it (placed at reset), the rests in front of a
wall up to their top (the confined space: the hands reach forwards over it, the feet
cannot step forwards); the CoM setpoint sinks
``lower`` until ``switch_time`` so that the knees meet their rests (the thesis: "the robot
lowers the center of mass until the knees establish contact"). The knees are
**point contacts** here (thesis 3.4.3: a unilateral force perpendicular to the shin,
friction, no torque): this scene's robot spec has the knee frames of kind ``"point"`` and
the knees among its ``end_effectors`` (feet, knees, hands), so every reference controller
takes them with that contact model. The env's contact plan (the trajectory interface of
Table 6.2 with ``TaskTrajectory.support``, which MCB follows with the fader of 6.7.3): the
knees become supports at ``switch_time``; from ``shift_time`` the CoM setpoint moves
``com_shift`` forwards (minimum jerk over ``shift_seconds``) and the hands' setpoints
``com_shift + reach`` (the reach the knees make possible); then it holds. Without the
knees the CoM cannot leave the feet's support polygon (the soles end 13 cm ahead of the
ankles): the thesis' TORO reached x_c = 20.5 cm, 7.5 cm beyond it, its knees pressing
136-138 N each.

Arguments (besides :class:`~wbc_bench.envs.base.EnvConfig`)
    ================ ====== ======= =============================================
    name             unit   default meaning
    ================ ====== ======= =============================================
    com_shift        m      0.15    forward motion of the CoM setpoint, in [0, 0.4]
    reach            m      0.05    extra forward motion of the hand setpoints
    switch_time      s      0.5     the knees become supports (the fader: 1.5 s)
    shift_time       s      2.5     the CoM setpoint starts to move
    shift_seconds    s      3.0     duration of the motion
    support_friction -      0.6     friction of the knee support's face
    knee_model       -      point   the knees' contact model for the controllers:
                                    ``"point"`` (3.44, E13) or ``"rectangular"``
                                    (the pad's 3 x 18 cm rectangle, 3.42)
    knee_support     -      True    False: no rests, the knees stay interaction
                                    tasks (the comparison without the knee support)
    lower            m      0.015   the CoM setpoint sinks this much until
                                    ``switch_time`` (the knees meet their rests)
    gap              m      0.01    each rest's face ahead of its knee pad at reset
    reach_tolerance  m      0.05    at the episode's end a CoM this far behind its
                                    setpoint (x) is a failure
    ================ ====== ======= =============================================

The episode lasts ``shift_time + shift_seconds + 3 s`` unless ``episode_seconds`` is given.
Info adds ``com_desired`` (3,), ``com_error`` (3,: desired - actual CoM), ``reach_failed``
and ``feet_hull_front`` (m: the soles' front edge, world x); a knee's normal force is the
common ``contact_wrench_local`` f_z of its frame (z along the pad's normal).

Termination: the common fall rule; the knee pads may touch the support
(``allowed_contacts``: feet and knees). The last step of an episode whose CoM stayed more
than ``reach_tolerance`` behind its setpoint ends as a failure (``fallen`` and
``reach_failed`` set): a policy that holds its posture does not reach.

Version history: v0 — initial version.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from wbc_bench.envs.base import EnvConfig, MultiContactBalanceEnv, check_range
from wbc_bench.envs.stance import use_exact_friction
from wbc_bench.plans.contact_sequence import min_jerk
from wbc_bench.plans.trajectory import FrameTrajectory, TaskTrajectory
from wbc_bench.robots.toro_like import SOLE_PX
from wbc_bench.wbc.robot_spec import RobotSpec

__all__ = ["KneeSupportConfig", "KneeSupportEnv"]

KNEES = ("left_knee", "right_knee")
HANDS = ("left_hand", "right_hand")
FEET = ("left_foot", "right_foot")
KNEE_MODELS = ("point", "rectangular")
#: half sizes of each knee rest (m): along the shin, across, thickness; its centre 1 cm
#: below the pad's (the rest ends at the pad's upper end, 4 cm below the knee joint)
SUPPORT_HALF = (0.10, 0.10, 0.04)
SUPPORT_OFFSET = -0.01
#: the wall's face this far beyond the rests' farthest corner (m)
WALL_GAP = 0.02


@dataclass
class KneeSupportConfig(EnvConfig):
    """KneeSupport-v0 kwargs (see the module docstring)."""

    allowed_contacts: tuple[str, ...] = FEET + KNEES
    com_shift: float = 0.15
    reach: float = 0.05
    lower: float = 0.015
    gap: float = 0.01
    switch_time: float = 1.5
    shift_time: float = 2.5
    shift_seconds: float = 3.0
    support_friction: float = 0.6
    knee_model: str = "point"
    knee_support: bool = True
    reach_tolerance: float = 0.05
    episode_seconds: float | None = None  # default: shift_time + shift_seconds + 3 s

    def __post_init__(self) -> None:
        if self.knee_model not in KNEE_MODELS:
            raise ValueError(f"knee_model={self.knee_model!r}; valid: {', '.join(map(repr, KNEE_MODELS))}")
        if self.episode_seconds is None:
            self.episode_seconds = self.shift_time + self.shift_seconds + 3.0
        super().__post_init__()
        check_range("com_shift", self.com_shift, 0.0, 0.4, "m")
        check_range("reach", self.reach, 0.0, 0.3, "m")
        check_range("lower", self.lower, 0.0, 0.15, "m")
        check_range("gap", self.gap, 0.0, 0.1, "m")
        check_range("switch_time", self.switch_time, 0.0, 60.0, "s")
        check_range("shift_time", self.shift_time, 0.0, 60.0, "s")
        check_range("shift_seconds", self.shift_seconds, 0.05, 60.0, "s")
        check_range("support_friction", self.support_friction, 0.01, 5.0)
        check_range("reach_tolerance", self.reach_tolerance, 0.001, 1.0, "m")
        if self.shift_time < self.switch_time:
            raise ValueError(f"shift_time={self.shift_time} s before switch_time={self.switch_time} s: the CoM "
                             "would leave the feet's support polygon before the knees support")


class KneeSupportEnv(MultiContactBalanceEnv):
    """Knees against a support in front, the CoM and hands shifted forwards (thesis E13)."""

    config_class = KneeSupportConfig
    description = "knees (point contacts) against a support in front; CoM and hands shifted forwards (thesis E13)"

    def __init__(self, **kwargs: Any) -> None:
        self._com0 = np.zeros(3)
        self._hand0 = np.zeros((2, 3))
        self._hand_R0 = np.tile(np.eye(3), (2, 1, 1))
        super().__init__(**kwargs)
        use_exact_friction(self.model)
        m = self.model
        self._hand_sites = np.array([m.site(self.robot_spec.contact(h).site).id for h in HANDS])
        self.feet_hull_front = float(self.stance_origin[0] + SOLE_PX[1])
        self._mocap: list[int] = []
        if self.cfg.knee_support:
            self._mocap = [int(m.body_mocapid[m.body(f"{k}_support").id]) for k in KNEES]
            ground = m.geom_bodyid == 0
            for k in KNEES:
                ground[m.geom(f"{k}_support_geom").id] = True  # rigid (placed once per episode): ground
            self.quantities.set_ground_geoms(ground)

    # ---------------------------------------------------------------- scene
    def _robot_spec_overrides(self, spec: RobotSpec) -> dict[str, Any]:
        frames = dict(spec.contact_frames)
        if self.cfg.knee_model == "point":
            for k in KNEES:
                frames[k] = dataclasses.replace(frames[k], kind="point", px=(0.0, 0.0), py=(0.0, 0.0))
        return {"contact_frames": frames, "end_effectors": FEET + KNEES + HANDS}

    def _add_scene_objects(self, spec: mujoco.MjSpec) -> None:
        """The knee support: a rigid rest for each knee (a mocap body, 8 cm thick, 20 cm
        wide, 20 cm along the shin, up to the pad's upper end), placed at reset with its face parallel to the pad and
        ``gap`` ahead of it (:meth:`_place_supports`: after the joints' reset noise, so
        that both knees meet their rests at once), in front of a wall (static, 80 cm wide,
        10 cm thick, up to the rests' top, its face WALL_GAP beyond the rests' farthest
        corner at the stand keyframe) over which the hands reach."""
        from wbc_bench.envs.scene import WORLD_CONAFFINITY, WORLD_CONTYPE, add_static_box

        if not self.cfg.knee_support:
            return
        far, top = self._rest_extent()
        add_static_box(spec, "knee_wall", (0.05, 0.40, 0.5 * top), (far + WALL_GAP + 0.05, 0.0, 0.5 * top),
                       rgba=(0.55, 0.55, 0.6, 1))
        for k in KNEES:
            b = spec.worldbody.add_body(name=f"{k}_support", mocap=True)
            g = b.add_geom(name=f"{k}_support_geom", type=mujoco.mjtGeom.mjGEOM_BOX, size=list(SUPPORT_HALF),
                           pos=[SUPPORT_OFFSET, 0.0, SUPPORT_HALF[2]], rgba=[0.6, 0.6, 0.65, 1])
            g.contype, g.conaffinity = WORLD_CONTYPE, WORLD_CONAFFINITY
            g.friction = [self.cfg.support_friction, 0.005, 0.0001]
            g.priority = 1

    def _rest_extent(self) -> tuple[float, float]:
        """The rests' farthest x and highest z (m, world) with the robot at its stand
        keyframe: the corners of each rest placed as :meth:`_place_supports` places it."""
        from wbc_bench.envs.thesis_scenes import _site_pose

        far, top = -np.inf, -np.inf
        hx, hy, hz = SUPPORT_HALF
        corners = np.array([[SUPPORT_OFFSET + sx * hx, sy * hy, hz + sz * hz]
                            for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        for k in KNEES:
            p, R = _site_pose({}, f"{k}_site")
            Rr = np.column_stack([R[:, 0], -R[:, 1], -R[:, 2]])
            c = p - self.cfg.gap * R[:, 2] + corners @ Rr.T
            far, top = max(far, float(c[:, 0].max())), max(top, float(c[:, 2].max()))
        return far, top

    def _place_supports(self) -> None:
        """Each rest's face on its knee pad's plane, ``gap`` ahead of the pad (the rest's
        frame: the pad's, moved along -z; its box lies on the side away from the shin)."""
        m, d = self.model, self.data
        if not self._mocap:
            return
        mujoco.mj_kinematics(m, d)
        for k, mid in zip(KNEES, self._mocap):
            s = m.site(self.robot_spec.contact(k).site).id
            R = d.site_xmat[s].reshape(3, 3)
            # the rest's z axis points away from the robot (-z of the pad's frame); its x
            # up the shin; the box's face at its origin
            Rr = np.column_stack([R[:, 0], -R[:, 1], -R[:, 2]])
            d.mocap_pos[mid] = d.site_xpos[s] - self.cfg.gap * R[:, 2]
            mujoco.mju_mat2Quat(d.mocap_quat[mid], Rr.ravel())

    # ---------------------------------------------------------------- task
    def setpoints(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The desired CoM (3,) and hand positions (2, 3) at time ``t`` (world)."""
        c = self.cfg
        s, _, _ = min_jerk((t - c.shift_time) / c.shift_seconds)
        low, _, _ = min_jerk(t / c.switch_time) if c.switch_time > 0 else (1.0, 0.0, 0.0)
        com = self._com0 + np.array([c.com_shift * s, 0.0, -c.lower * low])
        hands = self._hand0 + np.array([(c.com_shift + c.reach) * s, 0.0, 0.0])
        return com, hands

    def trajectory(self, t: float | None = None) -> TaskTrajectory:
        """Table 6.2 with the contact plan: the knees support from ``switch_time``; the
        CoM's and the hands' setpoints (orientation: as at reset)."""
        t = self.data.time if t is None else t
        com, hands = self.setpoints(t)
        ee = {h: FrameTrajectory(pos=hands[k], rot=self._hand_R0[k].copy()) for k, h in enumerate(HANDS)}
        on = self.cfg.knee_support and t >= self.cfg.switch_time
        return TaskTrajectory(com=FrameTrajectory(pos=com), ee=ee, support={k: on for k in KNEES})

    def _on_reset(self, options: dict[str, Any] | None) -> None:
        m, d = self.model, self.data
        self._place_supports()
        mujoco.mj_forward(m, d)
        self._com0 = d.sensordata[self._com_sl].copy()
        self._hand0 = d.site_xpos[self._hand_sites].copy()
        self._hand_R0 = d.site_xmat[self._hand_sites].reshape(-1, 3, 3).copy()

    def _task_info(self) -> dict[str, Any]:
        d, c = self.data, self.cfg
        com, _ = self.setpoints(d.time)
        err = com - d.sensordata[self._com_sl]
        # the last step: a CoM short of its setpoint by more than reach_tolerance (x) failed
        last = self._steps >= self.max_steps
        failed = bool(last and err[0] > c.reach_tolerance)
        info: dict[str, Any] = {"com_desired": com, "com_error": err, "feet_hull_front": self.feet_hull_front,
                                "reach_failed": failed}
        if failed:
            info["fallen"] = True  # the task failed: the reach was not made
        return info
