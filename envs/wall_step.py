"""``wbc_bench/WallStep-v0``: anticipative balancing — hands on a wall, reference steps
known in advance (thesis 8.2.2, Fig. 8.6: experiment E17, the locked-inertia MPC).

The robot stands 40 cm in front of a vertical wall with both palms on it (palm sites at
(0.40, +-0.25, 1.15) m from the soles' midpoint, palms facing the wall, elbows bent 75
deg; the arms' posture by inverse kinematics, :data:`E17_ARMS`). Feet (rectangular, 3.42)
and hands (point contacts, 3.44: a normal force only) all support from the start. The
env prescribes, through the trajectory interface (Table 6.2), two instantaneous steps of
the CoM frame's reference: at ``com_step_time`` (1 s) the desired CoM jumps
``com_step`` (5 cm) forwards, at ``pitch_step_time`` (3.5 s) the desired hip pitch jumps
``pitch_step`` (5 deg; forwards, towards the wall); each hand's default support wrench
is ``hand_force`` (15 N) along its normal. The reference is a pure function of time
and the env publishes it ahead: its plan source's ``preview(dt, n)`` gives the
trajectories at t + dt ... t + n dt (the anticipation of an MPC; thesis: 0.5 s), and
learned agents see the current reference and the one ``preview_seconds`` ahead in the
observation key ``com_target``.

Arguments (besides :class:`~wbc_bench.envs.base.EnvConfig`)
    ================ ====== ======= =============================================
    name             unit   default meaning
    ================ ====== ======= =============================================
    com_step         m      0.05    forward step of the desired CoM, [-0.1, 0.2]
    com_step_time    s      1.0     when it happens
    pitch_step       deg    5.0     step of the desired hip pitch (+ forwards),
                                    [-15, 15]
    pitch_step_time  s      3.5     when it happens
    hand_force       N      15.0    default normal force of each hand, [0, 100]
    hand_f_min       N      5.0     the hands' minimum normal force (3.44), [0, 50]
    wall_friction    -      0.8     friction of the wall
    preview_seconds  s      0.5     look-ahead of ``com_target``, [0, 5]
    com_tolerance    m      0.02    the tracking check's CoM bound, (0, 0.5]
    rot_tolerance    deg    3.0     its hip-orientation bound, (0, 45]
    ================ ====== ======= =============================================

The episode lasts ``pitch_step_time + 3 s`` unless ``episode_seconds`` is given.
Observation adds ``com_target`` (8,): the desired CoM relative to the stance origin
(world-aligned, 3), the desired hip pitch (rad), and the same ``preview_seconds`` ahead.
Info adds ``com_desired`` (3,), ``pitch_desired`` (rad), ``com_error`` = desired - actual
CoM (3,), ``rot_error`` (rad: the angle between the hip's orientation and its reference),
``tracking_failed`` and, with ``info_level="full"``, ``hand_force`` (2,): the wall's
normal force on each hand (N).

Termination: the common fall rule (the wall is ground: the hands may touch it); the last
step of an episode whose CoM error (norm) or hip-orientation error, averaged over its last
0.5 s, exceeds ``com_tolerance`` / ``rot_tolerance`` ends as a failure (``fallen`` and
``tracking_failed`` set): a policy that stands but does not follow the steps fails.

Version history: v0 — initial version.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces

from wbc_bench.envs.base import EnvConfig, EnvPlanSource, MultiContactBalanceEnv, check_range
from wbc_bench.envs.scene import add_static_box
from wbc_bench.envs.thesis_scenes import _site_pose, robot_geom_within
from wbc_bench.plans.trajectory import FrameTrajectory, TaskTrajectory
from wbc_bench.wbc.robot_spec import RobotSpec

__all__ = ["WallStepConfig", "WallStepEnv", "E17_ARMS", "PreviewPlanSource"]

HANDS = ("left_hand", "right_hand")

#: Both palms on a wall in front (palm sites at (0.40, +-0.25, 1.15) m, site z axis -x:
#: the palm faces the wall; fingers up, turned 60 deg inwards about the palm normal and
#: tilted 20 deg); inverse kinematics of the palm sites
#: (:func:`~wbc_bench.envs.thesis_scenes.arm_ik` from E2's arms), residual < 1e-6 m; the
#: forearms 3.3 cm clear of the wall, every arm joint >= 0.6 rad inside its range. The
#: elbows are bent (1.31 rad) so that the CoM can move towards the wall.
E17_ARMS: dict[str, float] = {
    "right_shoulder_pitch": -0.5466, "right_shoulder_roll": -0.7073, "right_shoulder_yaw": 0.8153,
    "right_elbow": 1.3115, "right_wrist_yaw": 1.1629, "right_wrist_pitch": -0.7825,
    "left_shoulder_pitch": -0.5466, "left_shoulder_roll": 0.7073, "left_shoulder_yaw": -0.8153,
    "left_elbow": 1.3115, "left_wrist_yaw": -1.1629, "left_wrist_pitch": -0.7825,
}
#: the wall: half thickness, half width, height (m)
WALL_HALF = (0.05, 0.8, 0.9)


@dataclass
class WallStepConfig(EnvConfig):
    """WallStep-v0 kwargs (see the module docstring)."""

    allowed_contacts: tuple[str, ...] = ("left_foot", "right_foot", "left_hand", "right_hand")
    com_step: float = 0.05
    com_step_time: float = 1.0
    pitch_step: float = 5.0
    pitch_step_time: float = 3.5
    hand_force: float = 15.0
    hand_f_min: float = 5.0
    wall_friction: float = 0.8
    preview_seconds: float = 0.5
    com_tolerance: float = 0.02
    rot_tolerance: float = 3.0
    episode_seconds: float | None = None  # default: pitch_step_time + 3 s

    def _default_episode_seconds(self) -> float:
        return max(self.com_step_time, self.pitch_step_time) + 3.0

    def __post_init__(self) -> None:
        super().__post_init__()
        check_range("com_step", self.com_step, -0.1, 0.2, "m")
        check_range("com_step_time", self.com_step_time, 0.0, 600.0, "s")
        check_range("pitch_step", self.pitch_step, -15.0, 15.0, "deg")
        check_range("pitch_step_time", self.pitch_step_time, 0.0, 600.0, "s")
        check_range("hand_force", self.hand_force, 0.0, 100.0, "N")
        check_range("hand_f_min", self.hand_f_min, 0.0, 50.0, "N")
        check_range("wall_friction", self.wall_friction, 0.01, 5.0)
        check_range("preview_seconds", self.preview_seconds, 0.0, 5.0, "s")
        check_range("com_tolerance", self.com_tolerance, 1e-4, 0.5, "m")
        check_range("rot_tolerance", self.rot_tolerance, 1e-3, 45.0, "deg")


class PreviewPlanSource(EnvPlanSource):
    """An env's plan source with a preview: ``preview(dt, n)`` -> the trajectories at
    t + dt, ..., t + n dt (t: the env's time now), for an env whose ``trajectory(t)`` is
    a pure function of time."""

    __slots__ = ()

    def preview(self, dt: float, n: int) -> list[TaskTrajectory]:
        env = self._env
        t = env.data.time
        return [env.trajectory(t + k * dt) for k in range(1, int(n) + 1)]


class WallStepEnv(MultiContactBalanceEnv):
    """Hands on a wall, CoM and hip-pitch reference steps with preview (thesis E17)."""

    config_class = WallStepConfig
    description = ("hands (point contacts) on a wall, a 5 cm forward CoM step and a 5 deg hip-pitch step, "
                   "previewed (thesis E17: anticipative balancing)")

    def __init__(self, **kwargs: Any) -> None:
        self._com0 = np.zeros(3)
        self._R_b0 = np.eye(3)
        super().__init__(**kwargs)
        m = self.model
        self._origin = np.asarray(self.stance_origin, float)
        self._base_body = m.body(self.robot_spec.base_body).id
        self._hand_idx = np.array([self.contact_frame_names.index(h) for h in HANDS])
        self._err_hist = np.zeros((max(1, int(round(0.5 / self.dt))), 2))  # the last 0.5 s: CoM, rotation error
        self._err_n = 0
        d = mujoco.MjData(m)
        d.qpos[:] = m.key("stand").qpos
        mujoco.mj_kinematics(m, d)
        hit = robot_geom_within(m, d, m.geom("hand_wall").id, 0.005,
                                skip={g for h in HANDS for g in self.robot_spec.contact(h).geoms})
        if hit is not None:
            raise ValueError(f"the wall is {hit[0] * 100:.1f} cm from {hit[1]} in the stand posture")

    # ---------------------------------------------------------------- scene
    def _posture_overrides(self) -> dict[str, float]:
        return dict(E17_ARMS)

    def _robot_spec_overrides(self, spec: RobotSpec) -> dict[str, Any]:
        frames = dict(spec.contact_frames)
        for h in HANDS:
            frames[h] = dataclasses.replace(frames[h], f_min=float(self.cfg.hand_f_min), mu=float(self.cfg.wall_friction))
        return {"contact_frames": frames, "default_support": ("left_foot", "right_foot", *HANDS)}

    def _add_scene_objects(self, spec: mujoco.MjSpec) -> None:
        """The wall: a static box whose face (normal -x) passes through both palm sites."""
        x = _site_pose(E17_ARMS, "right_palm_site")[0][0]
        hx, hy, hz = WALL_HALF
        add_static_box(spec, "hand_wall", (hx, hy, hz), (x + hx, 0.0, hz), friction=self.cfg.wall_friction,
                       rgba=(0.6, 0.55, 0.5, 1))
        self.wall_x = float(x)

    # ---------------------------------------------------------------- task
    def _reference(self, t: float) -> tuple[np.ndarray, float]:
        """The desired CoM (world) and hip pitch (rad, relative to the reset) at ``t``."""
        c = self.cfg
        x = self._com0.copy()
        if t >= c.com_step_time:
            x[0] += c.com_step
        pitch = np.deg2rad(c.pitch_step) if t >= c.pitch_step_time else 0.0
        return x, float(pitch)

    def _hip_reference(self, pitch: float) -> np.ndarray:
        """The hip's reference orientation: the reset's, pitched by ``pitch`` (rad) about world y."""
        c, s = np.cos(pitch), np.sin(pitch)
        return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]]) @ self._R_b0

    def trajectory(self, t: float | None = None) -> TaskTrajectory:
        """Table 6.2: the CoM frame's reference (position, hip orientation) at ``t``
        (default: now) and the hands' default support wrenches (contact frame)."""
        t = self.data.time if t is None else t
        x, pitch = self._reference(t)
        R = self._hip_reference(pitch)
        f = np.array([0.0, 0.0, self.cfg.hand_force, 0.0, 0.0, 0.0])
        return TaskTrajectory(com=FrameTrajectory(pos=x, rot=R), F_def_support={h: f.copy() for h in HANDS},
                              support={n: True for n in ("left_foot", "right_foot", *HANDS)})

    def plan_source(self) -> PreviewPlanSource:
        """:class:`PreviewPlanSource`: ``trajectory()``, ``world_origin`` and ``preview``."""
        return PreviewPlanSource(self)

    def _extra_obs_spaces(self) -> dict[str, spaces.Box]:
        return {"com_target": spaces.Box(-np.inf, np.inf, (8,), np.float64)}

    def _extra_obs(self) -> dict[str, np.ndarray]:
        t = self.data.time
        x, p = self._reference(t)
        xp, pp = self._reference(t + self.cfg.preview_seconds)
        return {"com_target": np.r_[x - self._origin, p, xp - self._origin, pp]}

    def _on_reset(self, options: dict[str, Any] | None) -> None:
        mujoco.mj_forward(self.model, self.data)
        self._com0 = self.data.sensordata[self._com_sl].copy()
        self._R_b0 = self.data.xmat[self._base_body].reshape(3, 3).copy()
        self._err_hist[:] = 0.0
        self._err_n = 0

    def _task_info(self) -> dict[str, Any]:
        d = self.data
        x, p = self._reference(d.time)
        err = x - d.sensordata[self._com_sl]
        R_e = self._hip_reference(p).T @ d.xmat[self._base_body].reshape(3, 3)
        rot_err = float(np.arccos(np.clip(0.5 * (np.trace(R_e) - 1.0), -1.0, 1.0)))
        h = self._err_hist
        h[self._err_n % len(h)] = (float(np.linalg.norm(err)), rot_err)
        self._err_n += 1
        failed = False
        if self._steps >= self.max_steps:
            m = h[:min(self._err_n, len(h))].mean(axis=0)
            failed = bool(m[0] > self.cfg.com_tolerance or m[1] > np.deg2rad(self.cfg.rot_tolerance))
        info: dict[str, Any] = {"com_desired": x, "pitch_desired": p, "com_error": err, "rot_error": rot_err,
                                "tracking_failed": failed}
        if failed:
            info["fallen"] = True  # it stands, but did not follow the reference: the task failed
        if self._full_info:
            info["hand_force"] = -self._wrench[self._hand_idx, 0].copy()
        return info
