"""``wbc_bench/TablePress-v0``: both hands press into a fixed table while the feet balance
(thesis 8.1.5, Fig. 8.4: experiment E16, the interaction-aware balancer).

A rigid, fixed table (a static box, its near face 60 cm tall around the hands' height)
stands in front of the robot; both palms' hand boxes touch its near face at reset (the
arms of E2, hands at about 0.95 m, as in TablePush-v0). The env gives the hands'
setpoints through the trajectory interface (Table 6.2): from ``start_seconds`` they move
``press_depth`` forwards (thesis: 9 cm) in ``press_seconds`` (minimum jerk), hold for
``hold_seconds`` (thesis: 5 s) and move back. A compliant controller presses on the
table with a force that grows with the setpoint's depth; the table pushes the robot back.
A balancer that knows the hands' forces (MCB's wrench distribution, or LIPM-MPC with
its disturbance input K_e) keeps the CoM or leans into the table; one that does not is
pushed back (thesis: the CoM 1.5 cm forwards with K_e, 3.0 cm back with K_e = 0).

Arguments (besides :class:`~wbc_bench.envs.base.EnvConfig`)
    ================ ====== ======= =============================================
    name             unit   default meaning
    ================ ====== ======= =============================================
    press_depth      m      0.09    forward motion of the hand setpoints, [0, 0.3]
    press_seconds    s      1.0     duration of the motion in (and out)
    hold_seconds     s      5.0     the hold between
    start_seconds    s      1.0     quiet stance before the press
    table_friction   -      0.6     friction of the table's near face
    min_press_force  N      10.0    the press check's bound, [0, 500]
    ================ ====== ======= =============================================

The episode lasts ``start + 2 press + hold + 1 s`` unless ``episode_seconds`` is given.
Info adds ``hand_target`` (2, 3: the hands' setpoints, world), ``press_phase`` (0 before,
1 in, 2 hold, 3 out, 4 after), ``press_failed`` and, with ``info_level="full"``,
``hand_force`` (2, 3: the table's force on each hand, world).

Termination: the common fall rule (the table is ground: a hand touching it is allowed);
the last step of an episode whose hands pressed on the table with less than
``min_press_force`` in total (the table's normal force, averaged over the hold) ends as a
failure (``fallen`` and ``press_failed`` set): a policy that stands without pressing fails.

Version history: v0 — initial version.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from wbc_bench.envs.base import EnvConfig, MultiContactBalanceEnv, check_range
from wbc_bench.envs.scene import add_static_box
from wbc_bench.envs.table_push import TablePushEnv
from wbc_bench.envs.thesis_scenes import E2_ARMS, _site_pose
from wbc_bench.plans.contact_sequence import min_jerk
from wbc_bench.plans.trajectory import FrameTrajectory, TaskTrajectory

__all__ = ["TablePressConfig", "TablePressEnv"]

HANDS = ("left_hand", "right_hand")
#: the table: depth, half width (m); its near face from TABLE_BELOW below to TABLE_ABOVE
#: above the palms' height
TABLE_DEPTH, TABLE_HALF_WIDTH, TABLE_BELOW, TABLE_ABOVE = 0.5, 0.45, 0.35, 0.25


@dataclass
class TablePressConfig(EnvConfig):
    """TablePress-v0 kwargs (see the module docstring)."""

    allowed_contacts: tuple[str, ...] = ("left_foot", "right_foot", "left_hand", "right_hand")
    press_depth: float = 0.09
    press_seconds: float = 1.0
    hold_seconds: float = 5.0
    start_seconds: float = 1.0
    table_friction: float = 0.6
    min_press_force: float = 10.0
    episode_seconds: float | None = None  # default: start + 2 press + hold + 1 s

    def _default_episode_seconds(self) -> float:
        return self.start_seconds + 2 * self.press_seconds + self.hold_seconds + 1.0

    def __post_init__(self) -> None:
        super().__post_init__()
        check_range("press_depth", self.press_depth, 0.0, 0.3, "m")
        check_range("press_seconds", self.press_seconds, 0.05, 60.0, "s")
        check_range("hold_seconds", self.hold_seconds, 0.0, 600.0, "s")
        check_range("start_seconds", self.start_seconds, 0.0, 60.0, "s")
        check_range("table_friction", self.table_friction, 0.01, 5.0)
        check_range("min_press_force", self.min_press_force, 0.0, 500.0, "N")


class TablePressEnv(MultiContactBalanceEnv):
    """Both hands pressed into a fixed table (thesis E16)."""

    config_class = TablePressConfig
    description = "both hands pressed 9 cm into a fixed table, held 5 s, released (thesis E16: interaction-aware balancing)"

    def __init__(self, **kwargs: Any) -> None:
        self._hand0 = np.zeros((2, 3))
        self._hand_R0 = np.tile(np.eye(3), (2, 1, 1))
        self._press_sum, self._press_n = 0.0, 0  # the hold's summed press force, its samples
        super().__init__(**kwargs)
        m = self.model
        self._hand_sites = np.array([m.site(self.robot_spec.contact(h).site).id for h in HANDS])
        self._hand_idx = np.array([self.contact_frame_names.index(h) for h in HANDS])

    def _posture_overrides(self) -> dict[str, float]:
        return dict(E2_ARMS)

    def _add_scene_objects(self, spec: mujoco.MjSpec) -> None:
        """The table: a static box whose near face is 2 mm ahead of the hand boxes' front at
        the stand keyframe, from 35 cm below to 25 cm above the palms."""
        front, z = -np.inf, 0.0
        for side in ("left", "right"):
            p, _ = _site_pose(E2_ARMS, f"{side}_palm_site")
            front = max(front, p[0] + TablePushEnv._hand_box_front_offset(side))
            z = p[2]
        x_near = front + 0.002
        lo, hi = z - TABLE_BELOW, z + TABLE_ABOVE
        half = (0.5 * TABLE_DEPTH, TABLE_HALF_WIDTH, 0.5 * (hi - lo))
        add_static_box(spec, "table", half, (x_near + half[0], 0.0, 0.5 * (lo + hi)),
                       friction=self.cfg.table_friction, rgba=(0.55, 0.42, 0.3, 1))
        self.table_near_x = float(x_near)

    # ---------------------------------------------------------------- task
    def press_phase(self, t: float) -> int:
        c = self.cfg
        return sum(int(t >= s) for s in (c.start_seconds, c.start_seconds + c.press_seconds,
                                          c.start_seconds + c.press_seconds + c.hold_seconds,
                                          c.start_seconds + 2 * c.press_seconds + c.hold_seconds))

    def _offset(self, t: float) -> tuple[float, float, float]:
        """The setpoints' forward displacement (m), velocity and acceleration at ``t``."""
        c = self.cfg
        T, D = c.press_seconds, c.press_depth
        t_out = c.start_seconds + c.press_seconds + c.hold_seconds
        if t < t_out:
            s, ds, dds = min_jerk((t - c.start_seconds) / T)
            return D * s, D * ds / T, D * dds / T ** 2
        s, ds, dds = min_jerk((t - t_out) / T)
        return D * (1.0 - s), -D * ds / T, -D * dds / T ** 2

    def trajectory(self, t: float | None = None) -> TaskTrajectory:
        """Table 6.2: the hands' setpoints (orientation as at reset), world frame."""
        t = self.data.time if t is None else t
        x, v, a = self._offset(t)
        ee = {h: FrameTrajectory(pos=self._hand0[k] + np.array([x, 0.0, 0.0]), rot=self._hand_R0[k].copy(),
                                 vel=np.r_[v, 0, 0, 0, 0, 0], acc=np.r_[a, 0, 0, 0, 0, 0])
              for k, h in enumerate(HANDS)}
        return TaskTrajectory(ee=ee)

    def _on_reset(self, options: dict[str, Any] | None) -> None:
        m, d = self.model, self.data
        mujoco.mj_kinematics(m, d)
        self._hand0 = d.site_xpos[self._hand_sites].copy()
        self._hand_R0 = d.site_xmat[self._hand_sites].reshape(-1, 3, 3).copy()
        self._press_sum, self._press_n = 0.0, 0

    def _task_info(self) -> dict[str, Any]:
        t = self.data.time
        x, _, _ = self._offset(t)
        phase = self.press_phase(t)
        if phase == 2:  # the hold: the table's normal force on both hands (world -x)
            self._press_sum += float(-self._wrench[self._hand_idx, 0].sum())
            self._press_n += 1
        failed = False
        if self._steps >= self.max_steps and self._press_n:
            failed = self._press_sum / self._press_n < self.cfg.min_press_force
        info: dict[str, Any] = {"hand_target": self._hand0 + np.array([x, 0.0, 0.0]), "press_phase": phase,
                                "press_failed": failed}
        if failed:
            info["fallen"] = True  # it stands, but did not press: the task failed
        if self._full_info:
            info["hand_force"] = self._wrench[self._hand_idx, 0:3].copy()
        return info
