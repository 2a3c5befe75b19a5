"""``wbc_bench/KneeRest-v0``: from the feet to the left foot and the right knee, by way of
the right hand (thesis 7.3.2, Fig. 7.8: experiment E14; balancing in confined spaces on a
contact that is not an end-effector of a limb).

The scene of E1/E10's wall variant (:class:`~wbc_bench.envs.thesis_scenes.HandWallScene`:
the right palm sideways against a vertical wall at shoulder height) and a **knee rest**: a
shelf 5 cm thick beside the right leg, its top parallel to the right knee pad in the
*knee-on-rest posture* (right hip roll ``hip_roll``, hip pitch ``-lean``, knee
``pi/2 + lean``: the shin horizontal, pointing backwards, the pad facing down and tilted
``hip_roll`` about the shin), 36 cm along the shin and 17 cm across, its inner edge >= 2 cm
outside the standing right leg. The knee is a **point contact** here (thesis 3.4.3: "the
optimization assumes a point contact for the right knee, generating only a unilateral
force perpendicular to the shin"; this scene's robot spec has ``right_knee`` of kind
``"point"`` among its ``end_effectors``), as is the hand (3.44, f_min 20 N); the knee's
f_min is 50 N (thesis 7.3.2).

The contact sequence of E14 through the trajectory interface (Table 6.2 and its contact
plan, ``TaskTrajectory.support``; a controller fades each switch in, 6.7.3):

0. ``t < switch_time``: both feet; the palm moves onto the wall and presses
   ``touch_force`` (as in HandSupport-v0);
1. ``switch_time``: the right hand becomes a support (phase II of the thesis);
2. ``release_time``: the right foot becomes an interaction task (the load moves to the
   left foot and the hand);
3. ``lift_time``: the right leg swings into the *hover posture* (the knee-on-rest posture
   with the thigh ``hover_lean`` further forward, no hip roll: the foot behind, the pad
   above the shelf's height) in ``lift_seconds`` (phase III, the foot lifted);
4. ``abduct_time``: the leg moves out over the shelf (hip roll ``hip_roll``) in
   ``abduct_seconds``;
5. ``place_time``: it lowers the pad onto the shelf, to ``press_depth`` below its top, in
   ``place_seconds`` (phase IV);
6. ``knee_time``: the right knee becomes a support;
7. ``hand_release_time``: the right hand becomes an interaction task (phase V); once the
   controllers' default fader (6.7.3: 1.5 s) has released it, its setpoint retreats
   ``hand_retreat`` from the wall in 0.5 s: balance on the left foot and the right knee
   until the end (``balance_seconds`` after the retreat).

The right foot's and the right knee's setpoints (both interaction tasks until the knee
supports; afterwards the foot holds the pose it was planned to have on the rest) are the
frames' poses in these postures, computed once per episode at reset by forward kinematics
from the reset state's pelvis (the plan of the operator); between two postures they move
by minimum jerk (position and rotation about the fixed axis). Each posture is checked at
construction: a joint outside its range, or a robot body within 1 cm of the shelf while
standing or in the hover posture, raises a ValueError (a contact plan this robot cannot
take).

Arguments (besides :class:`~wbc_bench.envs.thesis_scenes.HandWallConfig`)
    ================== ====== ======= =============================================
    name               unit   default meaning
    ================== ====== ======= =============================================
    hip_roll           rad    -0.3    right hip roll on the rest (negative: out),
                                      in [-0.6, -0.2]
    lean               rad    0.3     right thigh's forward lean on the rest, in
                                      [0.1, 0.6]
    hover_lean         rad    0.3     extra lean while the pad passes above the shelf,
                                      in [0.1, 0.5]
    press_depth        m      0.01    the planned pad below the shelf's top, [0, 0.03]
    switch_time        s      0.5     right hand -> support
    release_time       s      1.5     right foot -> interaction
    lift_time          s      3.0     the swing into the hover posture starts
    lift_seconds       s      1.5     its duration
    abduct_seconds     s      1.0     hover posture -> over the shelf
    place_seconds      s      1.0     -> the pad onto the shelf
    knee_delay         s      0.3     the knee becomes a support this long after the
                                      placing ends
    hand_delay         s      2.0     the hand becomes an interaction task this long
                                      after the knee supports
    hand_retreat       m      0.05    the palm's setpoint moves this far off the wall
    balance_seconds    s      3.0     on the left foot and the knee after the retreat
    rest_friction      -      0.8     friction of the shelf
    wall_friction      -      0.8     friction of the wall
    touch_force        N      5.0     the palm's press on the wall before the switch
    push_impulse       N s    0.0     an optional push on the pelvis on foot + knee
                                      (Push-v0's mechanics), in [0, 300]
    push_direction     deg    180.0   its direction (0 = forward, 90 = left)
    push_time          s      None    default: 1 s after the hand's retreat
    push_duration      s      0.1     duration of the (rectangular) push
    knee_min_contact   -      0.5     the pad touching the rest in less than this
                                      fraction of the last 0.5 s is a failure (the
                                      knee did not take the rest); 0: no check
    ================== ====== ======= =============================================

Info adds ``phase`` (0-7 as above), ``right_foot_height`` (m) and ``knee_contact`` (the
right knee pad touches the rest now), ``knee_failed``; with ``info_level="full"`` also
``hand_force`` (3,: the wall's force on the palm, world), ``knee_force`` (N: the right
knee frame's measured normal force, ``contact_wrench_local`` f_z: z along the pad's
normal) and ``left_foot_force`` (N: the left sole's f_z); with a push the ``push_*`` keys
of Push-v0.

Termination: the common fall rule with the feet, the right hand and the right knee
allowed contacts (the shelf is ground for it); the last step of an episode whose knee pad
touched the rest in less than ``knee_min_contact`` of its last 0.5 s ends as a failure
(``fallen`` and ``knee_failed`` set).

Version history: v0 — initial version.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from scipy.spatial.transform import Rotation

from wbc_bench.envs.base import check_range
from wbc_bench.envs.hand_support import HandSupportConfig, HandSupportEnv
from wbc_bench.envs.stance import use_exact_friction
from wbc_bench.envs.thesis_scenes import E1_RIGHT_ARM, _site_pose, robot_geom_within
from wbc_bench.plans.contact_sequence import min_jerk
from wbc_bench.plans.trajectory import FrameTrajectory, TaskTrajectory
from wbc_bench.robots.toro_like import STAND_POSTURE, stand_qpos
from wbc_bench.wbc.robot_spec import RobotSpec

__all__ = ["KneeRestConfig", "KneeRestEnv", "knee_rest_posture"]

LEG = ("right_hip_yaw", "right_hip_roll", "right_hip_pitch", "right_knee", "right_ankle_pitch", "right_ankle_roll")
#: the shelf's half sizes (m): along the shin, across, thickness
SHELF_HALF = (0.18, 0.085, 0.025)
#: the shelf's centre from the planned pad (m): along the shin (forwards, where the pad
#: passes while it lowers), across (outwards: the inner edge 5.5 cm inside of the pad)
SHELF_OFFSET = (0.04, SHELF_HALF[1] - 0.055)
#: the least distance (m) of the shelf from the robot in the stand and hover postures
CLEARANCE = 0.01
#: the controllers' default contact fader (6.7.3: 3 x 0.5 s): the hand's setpoint retreats
#: once it is released
RELEASE_FADER_SECONDS = 1.5
#: duration of the palm's retreat from the wall (s)
RETREAT_SECONDS = 0.5


def knee_rest_posture(hip_roll: float, lean: float) -> dict[str, float]:
    """The right leg's joint angles (rad) with the shin horizontal, pointing backwards:
    hip roll ``hip_roll``, hip pitch ``-lean``, knee ``pi/2 + lean``, ankles and hip yaw 0."""
    return {"right_hip_yaw": 0.0, "right_hip_roll": float(hip_roll), "right_hip_pitch": -float(lean),
            "right_knee": 0.5 * math.pi + float(lean), "right_ankle_pitch": 0.0, "right_ankle_roll": 0.0}


@dataclass
class KneeRestConfig(HandSupportConfig):
    """KneeRest-v0 kwargs (see the module docstring)."""

    allowed_contacts: tuple[str, ...] = ("left_foot", "right_foot", "right_hand", "right_knee")
    support: str = "wall"
    hip_roll: float = -0.3
    lean: float = 0.3
    hover_lean: float = 0.3
    press_depth: float = 0.01
    switch_time: float = 0.5
    release_time: float = 1.5
    lift_time: float = 3.0
    lift_seconds: float = 1.5
    abduct_seconds: float = 1.0
    place_seconds: float = 1.0
    knee_delay: float = 0.3
    hand_delay: float = 2.0
    hand_retreat: float = 0.05
    balance_seconds: float = 3.0
    rest_friction: float = 0.8
    knee_min_contact: float = 0.5

    # the phases' start times (s), from the durations
    @property
    def abduct_time(self) -> float:
        return self.lift_time + self.lift_seconds

    @property
    def place_time(self) -> float:
        return self.abduct_time + self.abduct_seconds

    @property
    def knee_time(self) -> float:
        return self.place_time + self.place_seconds + self.knee_delay

    @property
    def hand_release_time(self) -> float:
        return self.knee_time + self.hand_delay

    @property
    def retreat_time(self) -> float:
        """The palm's setpoint leaves the wall (the default fader's 1.5 s after the release)."""
        return self.hand_release_time + RELEASE_FADER_SECONDS

    def _default_episode_seconds(self) -> float:
        return self.retreat_time + RETREAT_SECONDS + self.balance_seconds

    def __post_init__(self) -> None:
        if self.support != "wall":
            raise ValueError(f"support={self.support!r}: KneeRest-v0's hand support is the wall")
        if self.push_time is None:
            self.push_time = self.retreat_time + RETREAT_SECONDS + 1.0
        super().__post_init__()
        check_range("hip_roll", self.hip_roll, -0.6, -0.2, "rad")
        check_range("lean", self.lean, 0.1, 0.6, "rad")
        check_range("hover_lean", self.hover_lean, 0.1, 0.5, "rad")
        check_range("press_depth", self.press_depth, 0.0, 0.03, "m")
        for name in ("abduct_seconds", "place_seconds"):
            check_range(name, getattr(self, name), 0.05, 60.0, "s")
        for name in ("knee_delay", "hand_delay"):
            check_range(name, getattr(self, name), 0.0, 60.0, "s")
        check_range("hand_retreat", self.hand_retreat, 0.0, 0.2, "m")
        check_range("rest_friction", self.rest_friction, 0.01, 5.0)
        check_range("knee_min_contact", self.knee_min_contact, 0.0, 1.0)


def _min_jerk_pose(t: float, t0: float, T: float, A: tuple[np.ndarray, np.ndarray],
                   B: tuple[np.ndarray, np.ndarray]) -> FrameTrajectory:
    """Minimum jerk from pose A = (x, R) to B over [t0, t0 + T]: the position on the line,
    the rotation about the fixed axis of R_A^T R_B (world twist and its derivative)."""
    s, ds, dds = min_jerk((t - t0) / T)
    (xa, Ra), (xb, Rb) = A, B
    w = Rotation.from_matrix(Ra.T @ Rb).as_rotvec()
    R = Ra @ Rotation.from_rotvec(s * w).as_matrix()
    dx, ww = xb - xa, Ra @ w
    return FrameTrajectory(pos=xa + s * dx, rot=R, vel=np.r_[dx, ww] * (ds / T), acc=np.r_[dx, ww] * (dds / T ** 2))


class KneeRestEnv(HandSupportEnv):
    """E14: feet -> right hand on the wall -> lift the right foot -> right knee on a rest ->
    release the hand: balance on the left foot and the right knee."""

    config_class = KneeRestConfig
    description = ("contact sequence: right hand on a wall, lift the right foot, right knee (point contact) on a "
                   "rest, release the hand (thesis E14)")

    def __init__(self, **kwargs: Any) -> None:
        self._plan: dict[str, dict[str, tuple[np.ndarray, np.ndarray]]] = {}
        super().__init__(**kwargs)
        use_exact_friction(self.model)
        m = self.model
        self._knee_idx = self.contact_frame_names.index("right_knee")
        self._lf_idx = self.contact_frame_names.index("left_foot")
        self._knee_site = m.site(self.robot_spec.contact("right_knee").site).id
        self._knee_hist = np.zeros(max(1, int(round(0.5 / self.dt))))
        self._knee_n = 0
        self._hand_off = np.zeros(3)
        self._rest_geom = m.geom("knee_rest").id
        self._pad_geom = m.geom(self.robot_spec.contact("right_knee").geoms[0]).id
        self._check_plan()

    # ---------------------------------------------------------------- scene
    def _postures(self) -> dict[str, dict[str, float]]:
        c = self.cfg
        return {"hover": knee_rest_posture(0.0, c.lean + c.hover_lean),
                "above": knee_rest_posture(c.hip_roll, c.lean + c.hover_lean),
                "rest": knee_rest_posture(c.hip_roll, c.lean)}

    def _robot_spec_overrides(self, spec: RobotSpec) -> dict[str, Any]:
        frames = dict(spec.contact_frames)
        frames["right_knee"] = dataclasses.replace(frames["right_knee"], kind="point", px=(0.0, 0.0), py=(0.0, 0.0))
        return {"contact_frames": frames,
                "end_effectors": ("left_foot", "right_foot", "right_knee", "left_hand", "right_hand")}

    def _add_scene_objects(self, spec: mujoco.MjSpec) -> None:
        """The wall (HandWallScene) and the shelf: its top face through the right knee pad
        in the knee-on-rest posture (stand keyframe's pelvis), parallel to the pad."""
        super()._add_scene_objects(spec)
        from wbc_bench.envs.scene import WORLD_CONAFFINITY, WORLD_CONTYPE

        p, R = _site_pose({**E1_RIGHT_ARM, **self._postures()["rest"]}, "right_knee_site")
        hx, hy, hz = SHELF_HALF
        center = p + SHELF_OFFSET[0] * R[:, 0] - SHELF_OFFSET[1] * R[:, 1] - hz * R[:, 2]
        q = np.empty(4)
        mujoco.mju_mat2Quat(q, R.ravel())
        g = spec.worldbody.add_geom(name="knee_rest", type=mujoco.mjtGeom.mjGEOM_BOX, size=[hx, hy, hz],
                                    pos=list(center), quat=list(q), rgba=[0.6, 0.6, 0.65, 1])
        g.contype, g.conaffinity = WORLD_CONTYPE, WORLD_CONAFFINITY
        g.friction = [self.cfg.rest_friction, 0.005, 0.0001]
        g.priority = 1
        self.rest_top = p  # the pad's centre on the shelf (world, stand keyframe)
        self.rest_normal = R[:, 2].copy()

    def _check_plan(self) -> None:
        """ValueError if a posture of the plan leaves a joint's range, or the robot comes
        within CLEARANCE of the shelf standing or in the hover posture."""
        m = self.model
        for name, post in self._postures().items():
            for j, v in post.items():
                lo, hi = m.jnt_range[m.joint(j).id]
                if not lo <= v <= hi:
                    raise ValueError(f"KneeRest-v0: the {name} posture's {j} = {v:.3f} rad is outside its range "
                                     f"[{lo:g}, {hi:g}] (hip_roll={self.cfg.hip_roll}, lean={self.cfg.lean}, "
                                     f"hover_lean={self.cfg.hover_lean})")
        d = mujoco.MjData(m)
        base = {**STAND_POSTURE, **E1_RIGHT_ARM}
        for name, post in (("stand", {}), ("hover", self._postures()["hover"])):
            d.qpos[:] = stand_qpos(m, posture={**base, **post})
            mujoco.mj_kinematics(m, d)
            hit = robot_geom_within(m, d, m.geom("knee_rest").id, CLEARANCE)
            if hit is not None:
                dist, geom = hit
                raise ValueError(f"KneeRest-v0: the knee rest is {100 * dist:.1f} cm from {geom!r} in the {name} "
                                 f"posture (needs >= {100 * CLEARANCE:g} cm): a contact plan the robot cannot take "
                                 f"(hip_roll={self.cfg.hip_roll}, lean={self.cfg.lean})")

    # ---------------------------------------------------------------- plan
    def phase(self, t: float) -> int:
        c = self.cfg
        return sum(int(t >= s) for s in (c.switch_time, c.release_time, c.lift_time, c.abduct_time, c.place_time,
                                          c.knee_time, c.hand_release_time))

    def _plan_poses(self) -> None:
        """The right foot's and knee's poses (world) at reset and in each posture, the
        pelvis and the other joints as in the reset state; the rest posture's with the
        pad ``press_depth`` lower (the thigh's lean reduced, the shin kept horizontal)."""
        m, c = self.model, self.cfg
        d = mujoco.MjData(m)
        d.qpos[:] = self.data.qpos
        sites = {"right_foot": self._rf_site, "right_knee": self._knee_site}
        jadr = {j: m.jnt_qposadr[m.joint(j).id] for j in LEG}

        def poses() -> dict[str, tuple[np.ndarray, np.ndarray]]:
            mujoco.mj_kinematics(m, d)
            return {k: (d.site_xpos[s].copy(), d.site_xmat[s].reshape(3, 3).copy()) for k, s in sites.items()}

        plan = {"reset": poses()}
        post = self._postures()
        # the pad lowers by ~ thigh length * sin(lean) * dlean: dlean for press_depth
        thigh = float(np.linalg.norm(self.data.xpos[m.body("right_shank").id] - self.data.xpos[m.body("right_thigh").id]))
        post["press"] = knee_rest_posture(c.hip_roll, c.lean - c.press_depth / max(thigh * math.sin(c.lean), 1e-3))
        for name in ("hover", "above", "press"):
            for j, v in post[name].items():
                d.qpos[jadr[j]] = v
            plan[name] = poses()
        self._plan = plan

    def trajectory(self, t: float | None = None) -> TaskTrajectory:
        """Table 6.2 with E14's contact plan at time ``t`` (default: now)."""
        t = self.data.time if t is None else t
        c = self.cfg
        ph = self.phase(t)
        tr = super().trajectory(min(t, c.lift_time - 1e-9))  # the hand's touch, the supports of phases 0-2
        tr.support["right_hand"] = 1 <= ph < 7
        tr.support["right_knee"] = ph >= 6
        tr.ee.pop("right_foot", None)
        P = self._plan
        segments = ((c.lift_time, c.lift_seconds, "reset", "hover"), (c.abduct_time, c.abduct_seconds, "hover", "above"),
                    (c.place_time, c.place_seconds, "above", "press"))
        if ph >= 3:
            k = min(ph - 3, 2)
            t0, T, a, b = segments[k]
            for ee in ("right_foot", "right_knee"):
                if ee == "right_knee" and ph >= 6:
                    continue  # a support
                tr.ee[ee] = _min_jerk_pose(t, t0, T, P[a][ee], P[b][ee])
        else:
            tr.ee["right_knee"] = FrameTrajectory(pos=P["reset"]["right_knee"][0].copy(),
                                                  rot=P["reset"]["right_knee"][1].copy())
        if ph >= 7:
            T = RETREAT_SECONDS
            s, ds, dds = min_jerk((t - c.retreat_time) / T)
            off = self._hand_off
            tr.ee["right_hand"] = FrameTrajectory(pos=self._touch + s * off, rot=self._handR0.copy(),
                                                  vel=np.r_[off * ds / T, 0, 0, 0], acc=np.r_[off * dds / T ** 2, 0, 0, 0])
            if "right_hand" in tr.F_def:  # the touch's press ends with the retreat
                tr.F_def["right_hand"] = (1.0 - s) * tr.F_def["right_hand"]
        return tr

    def _on_reset(self, options: dict[str, Any] | None) -> None:
        super()._on_reset(options)
        self._plan_poses()
        n = self._handR0[:, 2]  # the wall's normal, into the hand
        self._hand_off = self.cfg.hand_retreat * n
        self._knee_hist[:] = 0.0
        self._knee_n = 0

    # ---------------------------------------------------------------- info
    def _knee_touches(self) -> bool:
        """Whether the right knee pad touches the rest (MuJoCo's contacts at the step's end)."""
        d = self.data
        pair = {self._rest_geom, self._pad_geom}
        return any({int(g[0]), int(g[1])} == pair for g in d.contact.geom[:d.ncon])

    def _task_info(self) -> dict[str, Any]:
        info = super()._task_info()
        d, c = self.data, self.cfg
        info["phase"] = self.phase(d.time)
        touch = self._knee_touches()
        info["knee_contact"] = touch
        if self._full_info:
            info["knee_force"] = self._wrench_local_fz(self._knee_idx)
            info["left_foot_force"] = self._wrench_local_fz(self._lf_idx)
        h = self._knee_hist
        h[self._knee_n % h.size] = touch
        self._knee_n += 1
        failed = bool(self._steps >= self.max_steps and float(h.mean()) < c.knee_min_contact)
        info["knee_failed"] = failed
        if failed:
            info["fallen"] = True  # the knee did not take the rest: the task failed
        return info

    def _wrench_local_fz(self, i: int) -> float:
        """f_z of contact frame ``i``'s measured wrench in its own frame (N)."""
        R = self.data.site_xmat[self.quantities.frame_site[i]].reshape(3, 3)
        return float(R[:, 2] @ self._wrench[i, 0:3])
