"""``wbc_bench/TablePush-v0``: push a heavy table with both hands (EUROBENCH "high-force
interaction"; thesis E9, 6.5.3, Fig. 6.16).

A table (a free rigid body sliding on the floor with Coulomb friction) stands in front of
the robot; both hands touch the near face of its top at reset (arms as in the box scene
of E2, hands at about 0.95 m). The env commands the *hand setpoints* through the
trajectory interface of Table 6.2 (:meth:`TablePushEnv.trajectory`): after
``start_seconds`` they move forward by ``push_distance`` (thesis: 25 cm) with a smooth
(minimum-jerk) profile of ``push_seconds``, then hold. A compliant controller therefore
presses on the table with a force that grows with the setpoint offset; the table slides
once the hand forces exceed its static friction ``table_friction * table_mass * g``.
With the default 40 kg and friction 0.35 that is 137 N, about the 80 N + 61 N the thesis
measured. Balancing such a push needs the robot to lean against the table: the hand
forces' moment about the feet exceeds what the feet's CoP can take at a fixed CoM
(thesis: the CoM moves 16.8 cm forward, beyond the support polygon).

Learned agents see the hand targets relative to the stance origin (the soles' midpoint,
world-aligned) in the observation key ``hand_target`` (6,: left xyz, right xyz): the
command. Not relative to the hands: that would hand the agent their true positions,
noise-free, without ``privileged=True``.

Arguments (besides :class:`~wbc_bench.envs.base.EnvConfig`)
    ================ ====== ======= =============================================
    name             unit   default meaning
    ================ ====== ======= =============================================
    table_mass       kg     40.0    table incl. the extra weight on it
    table_friction   -      0.35    table legs / floor Coulomb friction
    push_distance    m      0.25    forward motion of the hand setpoints (E9)
    push_seconds     s      4.0     duration of the setpoint motion
    start_seconds    s      1.0     quiet stance before the push
    ================ ====== ======= =============================================

Info adds ``table_pos`` (3,), ``table_displacement`` (m, forward motion of the table
since reset), ``hand_target`` (2, 3) and ``hand_force`` (2, 3): the force the table
exerts on each hand (world frame; the push force is its negative).

Termination: the common fall check; the hands may touch the table (it is not ground).

Version history: v0 — initial version.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces

from wbc_bench.envs.base import EnvConfig, MultiContactBalanceEnv, check_range
from wbc_bench.envs.thesis_scenes import E2_ARMS, _site_pose
from wbc_bench.plans.contact_sequence import min_jerk
from wbc_bench.plans.trajectory import FrameTrajectory, TaskTrajectory

__all__ = ["TablePushConfig", "TablePushEnv"]

#: Table geometry (m): top half sizes (depth, width, thickness), leg half size, and the
#: gap between the near face of the top and the palms' front at reset.
TOP_HALF = (0.40, 0.45, 0.025)  # deep enough that a 40 kg table slides before it tips
LEG_HALF = 0.025


@dataclass
class TablePushConfig(EnvConfig):
    """TablePush-v0 kwargs: the hands may touch the table; the episode covers the push."""

    table_mass: float = 40.0
    table_friction: float = 0.35
    push_distance: float = 0.25
    push_seconds: float = 4.0
    start_seconds: float = 1.0
    episode_seconds: float | None = None  # default: start + push + 3 s

    def __post_init__(self) -> None:
        if self.episode_seconds is None:
            self.episode_seconds = self.start_seconds + self.push_seconds + 3.0
        super().__post_init__()
        if not (1.0 <= self.table_mass <= 500.0):
            raise ValueError(f"table_mass={self.table_mass} outside [1, 500] kg")
        if not (0.0 < self.table_friction <= 2.0):
            raise ValueError(f"table_friction={self.table_friction} outside (0, 2]")
        if not (0.0 <= self.push_distance <= 0.6):
            raise ValueError(f"push_distance={self.push_distance} outside [0, 0.6] m")
        check_range("push_seconds", self.push_seconds, 0.05, 60.0, "s")
        check_range("start_seconds", self.start_seconds, 0.0, 60.0, "s")


class TablePushEnv(MultiContactBalanceEnv):
    """Push a table of configurable mass forward with both hands (thesis E9)."""

    config_class = TablePushConfig
    description = "push a heavy table forward with both hands: hand setpoints +25 cm (thesis E9; high-force interaction)"

    HANDS = ("left_hand", "right_hand")

    def __init__(self, **kwargs: Any) -> None:
        self._hand0 = np.zeros((2, 3))
        super().__init__(**kwargs)
        m = self.model
        self._table = m.body("table").id
        self._table_qadr = m.jnt_qposadr[m.joint("table_free").id]
        self._hand_bodies = np.array([m.body(h).id for h in self.HANDS])
        self._hand_sites = np.array([m.site(self.robot_spec.contact(h).site).id for h in self.HANDS])
        self._hand_idx = np.array([self.contact_frame_names.index(h) for h in self.HANDS])
        self._table_x0 = 0.0

    def _posture_overrides(self) -> dict[str, float]:
        return dict(E2_ARMS)

    def _add_scene_objects(self, spec: mujoco.MjSpec) -> None:
        c = self.cfg
        # front of the hand boxes (the palms face inwards in this posture; the hand
        # boxes' front faces touch the table): palm site + the hand box's half depth
        front = -np.inf
        for side in ("left", "right"):
            p, R = _site_pose(E2_ARMS, f"{side}_palm_site")
            # the hand box (half sizes 0.02, 0.045, 0.08) around the hand origin; its
            # extent along world x from the palm site: at most the box's half diagonal
            front = max(front, p[0] + self._hand_box_front_offset(side))
            z_hand = p[2]
        top_z = z_hand  # the table top's mid-plane at hand height
        x_near = front + 0.002
        dx, dy, dz = TOP_HALF
        table = spec.worldbody.add_body(name="table", pos=[x_near + dx, 0.0, top_z])
        table.add_freejoint(name="table_free")
        top = table.add_geom(name="table_top", type=mujoco.mjtGeom.mjGEOM_BOX, size=[dx, dy, dz],
                             rgba=[0.55, 0.42, 0.3, 1])
        legs_mass = 0.2 * c.table_mass
        top.mass = c.table_mass - legs_mass
        top.friction = [0.6, 0.005, 0.0001]
        leg_h = 0.5 * (top_z - dz)
        for k, (sx, sy) in enumerate(((1, 1), (1, -1), (-1, 1), (-1, -1))):
            g = table.add_geom(name=f"table_leg{k}", type=mujoco.mjtGeom.mjGEOM_BOX,
                               size=[LEG_HALF, LEG_HALF, leg_h - 0.001],
                               pos=[sx * (dx - LEG_HALF), sy * (dy - LEG_HALF), -dz - leg_h],
                               rgba=[0.4, 0.3, 0.22, 1])
            g.mass = legs_mass / 4
            g.friction = [c.table_friction, 0.005, 0.0001]
            g.condim = 3
            g.priority = 3  # MuJoCo otherwise takes the larger friction (the floor's)
        self.table_near_x = x_near

    @staticmethod
    def _hand_box_front_offset(side: str) -> float:
        """World-x distance from the palm site to the front of the hand box at reset."""
        from wbc_bench.robots.toro_like import STAND_POSTURE, build_robot_spec, stand_qpos

        m = build_robot_spec().compile()
        d = mujoco.MjData(m)
        d.qpos[:] = stand_qpos(m, posture={**STAND_POSTURE, **E2_ARMS})
        mujoco.mj_kinematics(m, d)
        g = m.geom(f"{side}_hand_geom").id
        R = d.geom_xmat[g].reshape(3, 3)
        half = m.geom_size[g]
        front = d.geom_xpos[g][0] + float(np.abs(R[0]) @ half)
        return front - d.site_xpos[m.site(f"{side}_palm_site").id][0]

    # ---------------------------------------------------------------- task
    def _offset(self, t: float) -> tuple[float, float, float]:
        c = self.cfg
        s, ds, dds = min_jerk((t - c.start_seconds) / c.push_seconds)
        T = c.push_seconds
        return c.push_distance * s, c.push_distance * ds / T, c.push_distance * dds / (T * T)

    def trajectory(self, t: float | None = None) -> TaskTrajectory:
        """Table 6.2: desired hand positions (orientation: as at reset), velocities and
        accelerations at time ``t`` (default: now), world frame."""
        t = self.data.time if t is None else t
        x, v, a = self._offset(t)
        ee = {}
        for k, h in enumerate(self.HANDS):
            p = self._hand0[k] + np.array([x, 0.0, 0.0])
            ee[h] = FrameTrajectory(pos=p, rot=self._hand_R0[k].copy(), vel=np.r_[v, 0, 0, 0, 0, 0],
                                    acc=np.r_[a, 0, 0, 0, 0, 0])
        return TaskTrajectory(ee=ee)

    def _extra_obs_spaces(self) -> dict[str, spaces.Box]:
        return {"hand_target": spaces.Box(-np.inf, np.inf, (6,), np.float64)}

    def _extra_obs(self) -> dict[str, np.ndarray]:
        """The desired hand positions relative to the stance origin (the command; not minus
        the actual hands, which would hand the agent their true positions noise-free)."""
        x, _, _ = self._offset(self.data.time)
        target = self._hand0 + np.array([x, 0.0, 0.0])
        return {"hand_target": (target - np.asarray(self.stance_origin, float)).ravel()}

    def _on_reset(self, options: dict[str, Any] | None) -> None:
        m, d = self.model, self.data
        mujoco.mj_kinematics(m, d)
        self._hand0 = d.site_xpos[self._hand_sites].copy()
        self._hand_R0 = d.site_xmat[self._hand_sites].reshape(-1, 3, 3).copy()
        self._table_x0 = float(d.qpos[self._table_qadr])

    def _task_info(self) -> dict[str, Any]:
        d = self.data
        x, _, _ = self._offset(d.time)
        info = {
            "table_pos": d.xpos[self._table].copy(),
            "table_displacement": float(d.qpos[self._table_qadr]) - self._table_x0,
            "hand_target": self._hand0 + np.array([x, 0.0, 0.0]),
        }
        if self._full_info:
            info["hand_force"] = self._wrench[self._hand_idx, 0:3].copy()
        return info
