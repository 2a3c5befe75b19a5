"""``wbc_bench/HandSupport-v0``: switch the right hand to support and lift the right foot
(contact switching; thesis E10, 6.5.3, Fig. 6.17).

TORO stands next to a support structure and rests its right hand on the *handle*
(thesis Fig. 6.17): a post beside the right hip whose flat top is at palm height
(0.90 m, 0.38 m to the right of the feet's centre, 5 cm forward). The palm lies on it
face down, so the support pushes the hand *up* (contact normal world z): the hand is
a point contact (3.44) whose normal force carries part of the weight, and left foot +
right hand span a support polygon similar to that of both feet — which is why the
thesis can replace the right foot by the hand. ``handle_pos`` / ``palm_heading`` place
the handle elsewhere (the arm's posture by inverse kinematics): E10's reproduction also
uses one at the end of the stretched arm, ``handle_pos=(0.05, -0.72, 1.10),
palm_heading=-90``, where the optimum of MCB-ACT's potential moves the thesis' 6.6 cm
towards the hand (:func:`wbc_bench.experiments.thesis.run_e10`). ``support="wall"`` gives the
other support: the hand pressed sideways against a vertical wall at shoulder
height (the scene of E1, :class:`~wbc_bench.envs.thesis_scenes.HandWallScene`); a
sideways normal force is bounded only by the feet's friction, so a controller that
optimises the support wrench (MCB-ACT) leans far into the wall.

The env gives the scripted sequence of E10 through the trajectory interface (Table 6.2
and its contact plan, ``TaskTrajectory.support``):

1. ``t < switch_time``: quiet stance; the hand touches the support (interaction task:
   in the first half of the phase its setpoint moves from the reset pose onto the
   support's surface and it presses with ``touch_force``, Table 6.2's F_def, ramped in
   by minimum jerk; the press stays on afterwards as the support's default wrench);
2. ``switch_time``: the plan makes the right hand a support (the controller fades it in,
   6.7.3);
3. ``release_time``: the plan makes the right foot an interaction task (a controller
   must first move its CoM over the remaining support: left foot + right hand);
4. ``lift_time``: the right foot's setpoint rises by ``lift_height`` within
   ``lift_seconds`` (minimum jerk) and stays there: balance on the left foot and the
   right hand until the end of the episode.

Arguments (besides :class:`~wbc_bench.envs.base.EnvConfig`)
    ================ ====== ======= =============================================
    name             unit   default meaning
    ================ ====== ======= =============================================
    support          -      handle  ``handle`` (palm down on a post, E10) or
                                    ``wall`` (palm sideways on a wall, E1 scene)
    handle_pos       m      None    the palm's point on the handle (x, y, z; the
                                    feet's midpoint on the floor is the origin);
                                    None: (0.05, -0.38, 0.90). The right arm's
                                    posture comes from inverse kinematics (palm
                                    face down, fingers heading ``palm_heading``);
                                    ValueError if the IK does not get there or
                                    the post would touch the arm
    palm_heading     deg    -45.0   the fingers' heading about the vertical
                                    (0: forward, -90: to the right), [-180, 180]
    handle_shift     m      0.0     the post's 12 x 12 cm top centred this far
                                    ahead of the palm along the fingers (keeps a
                                    far handle clear of the forearm), [-0.05, 0.05]
    switch_time      s      1.0     right hand -> support
    release_time     s      3.0     right foot -> interaction
    lift_time        s      7.0     right foot setpoint starts to rise
    lift_height      m      0.05    foot lift
    lift_seconds     s      1.0     duration of the lift
    balance_seconds  s      10.0    one-foot + hand balance after the lift
    wall_friction    -      0.8     friction of the hand support (handle or wall)
    touch_force      N      5.0     the hand's press on the support before the switch
                                    (a light touch; the support's f_min is 20 N),
                                    [0, 100]
    push_impulse     N s    0.0     an optional push on the pelvis while the robot
                                    balances on left foot + hand (the mechanics of
                                    Push-v0, :class:`~wbc_bench.envs.push.BodyPush`),
                                    in [0, 300]
    push_direction   deg    180.0   direction in the world frame (0 = forward, +x;
                                    90 = to the left, +y; 180 = backwards)
    push_time        s      None    start of the push; default: 1 s after the lift
                                    ends (``lift_time + lift_seconds + 1``)
    push_duration    s      0.1     duration of the (rectangular) push, [0.001, 1]
    ================ ====== ======= =============================================

Info adds ``phase`` (0-3 as above), ``right_foot_height`` (m, sole above its start) and
``hand_force`` (3,): the force the support exerts on the right hand; with a push also the
``push_*`` keys of Push-v0.

Termination: the common fall check with the right hand an allowed contact; the right
foot may touch the ground again (it is an allowed contact) — success is measured by
``right_foot_height`` and survival.

Version history: v0 — initial version.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Any

import numpy as np

import mujoco

from wbc_bench.plans.contact_sequence import min_jerk
from wbc_bench.envs.base import check_range
from wbc_bench.envs.push import BodyPush, check_single_push
from wbc_bench.envs.scene import add_static_box
from wbc_bench.envs.thesis_scenes import (E1_RIGHT_ARM, HandWallConfig, HandWallScene, _site_pose, arm_ik,
                                          robot_geom_within)
from wbc_bench.plans.trajectory import FrameTrajectory, TaskTrajectory

__all__ = ["HandSupportConfig", "HandSupportEnv", "E10_RIGHT_ARM", "DEFAULT_HANDLE", "DEFAULT_PALM_HEADING",
           "handle_arm_posture"]

#: Right arm with the palm face down on the handle (palm site at (0.05, -0.38, 0.90) m,
#: site z = world up, fingers forward and outwards at 45 deg; found by inverse
#: kinematics of the palm site from the ``stand`` keyframe, all joints >= 0.31 rad inside
#: their ranges). The elbow is bent 0.70 rad: 130 N on the palm need 59 % of its 40 Nm.
E10_RIGHT_ARM: dict[str, float] = {
    "right_shoulder_pitch": 0.3136, "right_shoulder_roll": -0.0930, "right_shoulder_yaw": -0.4161,
    "right_elbow": 0.6956, "right_wrist_yaw": -0.4571, "right_wrist_pitch": -1.0865,
}

#: The palm's point on the default handle (m): E10_RIGHT_ARM's palm site
DEFAULT_HANDLE: tuple[float, float, float] = (0.05, -0.38, 0.90)


#: The fingers' heading (deg about the vertical, 0 = forward) on the default handle
DEFAULT_PALM_HEADING = -45.0


@functools.lru_cache(maxsize=32)
def _handle_arm(handle: tuple[float, float, float], heading: float) -> tuple[tuple[str, float], ...]:
    if np.allclose(handle, DEFAULT_HANDLE, rtol=0.0, atol=1e-9) and heading == DEFAULT_PALM_HEADING:
        return tuple(E10_RIGHT_ARM.items())
    from scipy.spatial.transform import Rotation

    _, R0 = _site_pose(E10_RIGHT_ARM, "right_palm_site")
    R = Rotation.from_euler("z", heading - DEFAULT_PALM_HEADING, degrees=True).as_matrix() @ R0
    q, e_pos, e_rot = arm_ik(E10_RIGHT_ARM, "right_palm_site", np.asarray(handle), R)
    if e_pos > 1e-3 or e_rot > 1e-2:
        raise ValueError(f"handle_pos={handle}, palm_heading={heading}: the right arm's inverse kinematics "
                         f"(palm face down, from E10_RIGHT_ARM) ends {100 * e_pos:.1f} cm / {np.degrees(e_rot):.1f} deg "
                         "away (needs 1 mm / 0.6 deg): out of reach, or try another palm_heading")
    return tuple(q.items())


def handle_arm_posture(handle: tuple[float, float, float] | None = None,
                       heading: float = DEFAULT_PALM_HEADING) -> dict[str, float]:
    """The right arm's joint angles (rad) with the palm face down on a handle at
    ``handle`` (the palm site, m; default :data:`DEFAULT_HANDLE`), the fingers heading
    ``heading`` (deg about the vertical; the default's -45 and the default handle give
    :data:`E10_RIGHT_ARM`), the rest of the robot in its stand posture: inverse
    kinematics of the arm (:func:`~wbc_bench.envs.thesis_scenes.arm_ik` from
    E10_RIGHT_ARM), cached. ValueError if it ends >= 1 mm / 0.6 deg away (a local
    solver: that is "out of reach" only for this start and heading)."""
    h = DEFAULT_HANDLE if handle is None else tuple(float(v) for v in handle)
    return dict(_handle_arm(h, float(heading)))


@dataclass
class HandSupportConfig(HandWallConfig):
    switch_time: float = 1.0
    release_time: float = 3.0
    lift_time: float = 7.0
    lift_height: float = 0.05
    lift_seconds: float = 1.0
    balance_seconds: float = 10.0
    support: str = "handle"
    handle_pos: tuple[float, float, float] | None = None
    palm_heading: float = DEFAULT_PALM_HEADING
    handle_shift: float = 0.0
    touch_force: float = 5.0
    push_impulse: float = 0.0
    push_direction: float = 180.0
    push_time: float | None = None  # default: 1 s after the lift
    push_duration: float = 0.1
    episode_seconds: float | None = None  # default: lift_time + lift_seconds + balance_seconds

    def _default_episode_seconds(self) -> float:
        return self.lift_time + self.lift_seconds + self.balance_seconds

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.support not in ("handle", "wall"):
            raise ValueError(f"support={self.support!r}: expected 'handle' or 'wall'")
        if self.support != "handle" and (self.handle_pos is not None or self.handle_shift != 0.0
                                         or self.palm_heading != DEFAULT_PALM_HEADING):
            raise ValueError("handle_pos / handle_shift / palm_heading are for support='handle' "
                             f"(got support={self.support!r})")
        if self.handle_pos is not None:
            h = np.asarray(self.handle_pos, dtype=float)
            if h.shape != (3,) or not np.all(np.isfinite(h)):
                raise ValueError(f"handle_pos={self.handle_pos!r}: expected three finite numbers (x, y, z) in m")
            lo, hi = np.array([-0.3, -1.0, 0.5]), np.array([0.5, -0.15, 1.6])
            if np.any(h < lo) or np.any(h > hi):
                raise ValueError(f"handle_pos={self.handle_pos!r} outside x in [-0.3, 0.5], y in [-1, -0.15], "
                                 "z in [0.5, 1.6] m (the right hand's side)")
            self.handle_pos = (float(h[0]), float(h[1]), float(h[2]))
        check_range("handle_shift", self.handle_shift, -0.05, 0.05, "m")
        check_range("palm_heading", self.palm_heading, -180.0, 180.0, "deg")
        check_range("touch_force", self.touch_force, 0.0, 100.0, "N")
        if not (0.0 <= self.switch_time < self.release_time < self.lift_time):
            raise ValueError("need 0 <= switch_time < release_time < lift_time "
                             f"(got {self.switch_time}, {self.release_time}, {self.lift_time})")
        if not (0.0 <= self.lift_height <= 0.3) or not self.lift_seconds > 0:
            raise ValueError(f"lift_height={self.lift_height} outside [0, 0.3] m or lift_seconds <= 0")
        check_range("balance_seconds", self.balance_seconds, 0.0, 600.0, "s")
        if self.push_time is None:
            self.push_time = self.lift_time + self.lift_seconds + 1.0
        check_single_push(self.push_impulse, self.push_direction, self.push_time, self.push_duration,
                          self.episode_seconds)


class HandSupportEnv(HandWallScene):
    """E10: right hand to support, lift the right foot, balance on left foot + right hand."""

    config_class = HandSupportConfig
    description = "contact switching: right hand to support, lift the right foot, balance on left foot + hand (thesis E10)"

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        m = self.model
        self._rf_site = m.site(self.robot_spec.contact("right_foot").site).id
        self._hand_idx = self.contact_frame_names.index("right_hand")
        self._rf0 = np.zeros(3)
        self._palm_site = m.site(self.robot_spec.contact("right_hand").site).id
        self._hand0 = np.zeros(3)  # the palm at reset, the touch's start
        self._handR0 = np.eye(3)
        self._touch = np.zeros(3)  # the palm's setpoint on the support's surface
        self._press = np.zeros(6)
        self._rfR0 = np.eye(3)
        c = self.cfg
        self.push: BodyPush | None = None
        if c.push_impulse > 0.0:
            self.push = BodyPush(m, "pelvis", [(c.push_time, c.push_impulse, c.push_direction, c.push_duration)],
                                 "rect", 0.0, self.dt_physics)
        self._has_substep_hook = self.push is not None
        if c.support == "handle":
            self._check_post_clearance()

    def _posture_overrides(self) -> dict[str, float]:
        c = self.cfg
        return handle_arm_posture(c.handle_pos, c.palm_heading) if c.support == "handle" else dict(E1_RIGHT_ARM)

    def _add_scene_objects(self, spec: mujoco.MjSpec) -> None:
        if self.cfg.support == "wall":
            return super()._add_scene_objects(spec)
        p, R = _site_pose(handle_arm_posture(self.cfg.handle_pos, self.cfg.palm_heading), "right_palm_site")
        self.palm_contact = p
        # the handle: a post whose 12 x 12 cm top face is at the palm (Fig. 6.17's support
        # structure); by default it stands 0.38 m to the side, clear of the right foot and
        # leg. ``handle_shift`` moves it ahead along the fingers (horizontal).
        f = np.array([R[0, 0], R[1, 0], 0.0])
        c = p + self.cfg.handle_shift * f / max(float(np.linalg.norm(f)), 1e-9)
        half = np.array([0.06, 0.06, 0.5 * p[2]])
        add_static_box(spec, "hand_support", half, (c[0], c[1], half[2]), friction=self.cfg.wall_friction,
                       rgba=(0.6, 0.55, 0.5, 1))

    def _check_post_clearance(self, clearance: float = 0.005) -> None:
        """ValueError if the post comes closer than ``clearance`` (m) to the robot anywhere
        but the right hand at the stand keyframe: a far handle's post can reach under the
        forearm, which then rests on it once the robot leans. (The default handle's post
        is 7.4 mm from the forearm; the check sees the stand pose only.)"""
        m = self.model
        d = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, d, self._key_stand)
        mujoco.mj_forward(m, d)
        hit = robot_geom_within(m, d, m.geom("hand_support").id, clearance,
                                set(self.robot_spec.contact("right_hand").geoms))
        if hit is not None:
            dist, name = hit
            raise ValueError(f"the handle's post is {100 * dist:.1f} cm from {name!r} at the stand pose "
                             f"(handle_pos={self.cfg.handle_pos}, palm_heading={self.cfg.palm_heading}, needs >= "
                             f"{100 * clearance:.1f} cm); "
                             "move it ahead along the fingers with handle_shift")

    def phase(self, t: float) -> int:
        c = self.cfg
        return int(t >= c.switch_time) + int(t >= c.release_time) + int(t >= c.lift_time)

    def trajectory(self, t: float | None = None) -> TaskTrajectory:
        """Table 6.2 with the contact plan of E10 at time ``t`` (default: now)."""
        t = self.data.time if t is None else t
        ph = self.phase(t)
        c = self.cfg
        tr = TaskTrajectory(support={"right_hand": ph >= 1, "right_foot": ph < 2})
        # the touch (phase 0): the palm's setpoint onto the support's surface and the press,
        # min jerk over the first half of the phase; the press stays as the default wrench
        T = 0.5 * c.switch_time
        s, ds, dds = min_jerk(t / T) if T > 0.0 else (1.0, 0.0, 0.0)
        if ph == 0:
            d = self._touch - self._hand0
            tr.ee["right_hand"] = FrameTrajectory(pos=self._hand0 + s * d, rot=self._handR0.copy(),
                                                  vel=np.r_[d * ds / T, 0, 0, 0], acc=np.r_[d * dds / T ** 2, 0, 0, 0])
        if c.touch_force > 0.0:
            tr.F_def["right_hand"] = self._press if s >= 1.0 else s * self._press
        if ph >= 3:
            s, ds, dds = min_jerk((t - c.lift_time) / c.lift_seconds)
            T = c.lift_seconds
            tr.ee["right_foot"] = FrameTrajectory(
                pos=self._rf0 + np.array([0.0, 0.0, c.lift_height * s]), rot=self._rfR0.copy(),
                vel=np.r_[0, 0, c.lift_height * ds / T, 0, 0, 0], acc=np.r_[0, 0, c.lift_height * dds / T ** 2, 0, 0, 0])
        return tr

    def _on_reset(self, options: dict[str, Any] | None) -> None:
        import mujoco

        super()._on_reset(options)
        mujoco.mj_kinematics(self.model, self.data)
        self._rf0 = self.data.site_xpos[self._rf_site].copy()
        self._hand0 = self.data.site_xpos[self._palm_site].copy()
        self._handR0 = self.data.site_xmat[self._palm_site].reshape(3, 3).copy()
        n = self._handR0[:, 2]  # the support's normal (into the hand)
        self._touch = self._hand0 - float((self._hand0 - self.palm_contact) @ n) * n  # onto the surface
        self._press = np.r_[-self.cfg.touch_force * n, 0.0, 0.0, 0.0]  # the wrench the hand applies (F_def)
        self._rfR0 = self.data.site_xmat[self._rf_site].reshape(3, 3).copy()
        if self.push is not None:
            self.push.reset(self.data, self.np_random)

    def _before_substep(self) -> None:
        if self.push is not None:
            self.push.before_substep(self.data)

    def _task_info(self) -> dict[str, Any]:
        info = super()._task_info()
        d = self.data
        info["phase"] = self.phase(d.time)
        info["right_foot_height"] = float(d.site_xpos[self._rf_site, 2] - self._rf0[2])
        if self._full_info:
            info["hand_force"] = self._wrench[self._hand_idx, 0:3].copy()
        if self.push is not None:
            info.update(self.push.info(self.dt, self.data))
        return info
