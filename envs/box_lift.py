"""``wbc_bench/BoxLift-v0``: carry a box with both hands (EUROBENCH "bearing weight";
thesis E2, 6.1.3, Fig. 6.4, and E8, 6.5.3, Fig. 6.15).

The box is held at its sides by both palms; the grasp is a pair of weld constraints
(hand <-> box) with the relative pose of the ``stand`` keyframe (arms as in E2: palms at
about (0.30, +-0.18, 0.95) m). Two modes:

* ``mode="table"`` (E2): the box rests on a table; a controller lifts it (the E2 script
  raises the hand setpoints by 10 cm with 62 N feedforward per hand).
* ``mode="handover"`` (E8): no table; a "human" holds the box and hands its weight over:
  an upward force on the box equal to its weight until ``handover_start``, ramped
  linearly to 0 at ``handover_end`` (thesis: 3.3 s and 6.5 s, 25 kg).

Arguments (besides :class:`~wbc_bench.envs.base.EnvConfig`)
    ================ ====== ======= =============================================
    name             unit   default meaning
    ================ ====== ======= =============================================
    mode             -      table   ``"table"`` (E2) or ``"handover"`` (E8)
    box_mass         kg     12.2    box mass (E2 12.2, E8 25)
    box_height       m      0.20    box height (its width: the palm distance)
    table_friction   -      0.8     box / table friction (table mode)
    handover_start   s      3.3     handover: the human starts to let go
    handover_end     s      6.5     handover: the box weight is on the hands
    drop_height      m      0.10    the task fails (episode terminated, ``fallen``
                                    and ``box_dropped`` set) once the box is this far
                                    below its reset height while the robot bears it
                                    (handover mode: from ``handover_start``), in (0, 1]
    ================ ====== ======= =============================================

Info adds ``box_pos`` (3,), ``box_drop`` (m, reset height minus box height, > 0 when it
sags), ``box_dropped``, ``human_force`` (N, upward force of the human on the box) and
``hand_force`` (2, 3): the force the box exerts on each hand (world frame).

Termination: besides the base env's fall rule, a box that sinks ``drop_height`` below
where it started has not been borne: the episode ends as a failure (a controller that
cannot hold a 60 kg box lets it sag onto its thighs, 20 cm lower, without falling).

Version history: v0 — initial version.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from wbc_bench.envs.thesis_scenes import BoxLiftConfig, BoxLiftScene
from wbc_bench.plans.trajectory import TaskTrajectory

__all__ = ["BoxLiftEnvConfig", "BoxLiftEnv"]

G = 9.81


@dataclass
class BoxLiftEnvConfig(BoxLiftConfig):
    mode: str = "table"
    handover_start: float = 3.3
    handover_end: float = 6.5
    drop_height: float = 0.10
    episode_seconds: float | None = None  # default: 10 s (handover: handover_end + 3.5 s)

    def __post_init__(self) -> None:
        if self.mode not in ("table", "handover"):
            raise ValueError(f"mode={self.mode!r}; valid: 'table', 'handover'")
        if self.episode_seconds is None:
            self.episode_seconds = self.handover_end + 3.5 if self.mode == "handover" else 10.0
        super().__post_init__()
        if not (0.0 <= self.handover_start < self.handover_end):
            raise ValueError(f"handover_start={self.handover_start} must be >= 0 and < handover_end={self.handover_end}")
        if not (0.0 < self.drop_height <= 1.0):
            raise ValueError(f"drop_height={self.drop_height} m outside (0, 1] m")


class BoxLiftEnv(BoxLiftScene):
    """A box held by both hands: lifted from a table (E2) or handed over (E8)."""

    config_class = BoxLiftEnvConfig
    description = "carry a box with both hands: lift it from a table (E2) or take it over from a human (E8); bearing weight"

    HANDS = ("left_hand", "right_hand")

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        m = self.model
        self._box = m.body("box").id
        self._hand_idx = np.array([self.contact_frame_names.index(h) for h in self.HANDS])
        self._human = 0.0
        self._box_z0 = 0.0

    def human_force(self, t: float) -> float:
        """Upward force (N) of the human on the box at time t (handover mode)."""
        c = self.cfg
        if c.mode != "handover":
            return 0.0
        w = c.box_mass * G
        if t <= c.handover_start:
            return w
        if t >= c.handover_end:
            return 0.0
        return w * (c.handover_end - t) / (c.handover_end - c.handover_start)

    def trajectory(self, t: float | None = None) -> TaskTrajectory:
        """Table 6.2 (handover mode): F_def of both hands = half of the box weight the
        human has released (the task-level load, world frame, applied by the hands on the
        box); no pose targets (the hands hold their reset setpoints)."""
        t = self.data.time if t is None else t
        share = 0.5 * (self.cfg.box_mass * G - self.human_force(t))
        w = np.array([0.0, 0.0, share, 0.0, 0.0, 0.0])
        return TaskTrajectory(F_def={h: w.copy() for h in self.HANDS})

    def _before_substep(self) -> None:
        if self.cfg.mode == "handover":
            self._human = self.human_force(self.data.time)
            self.data.xfrc_applied[self._box, 2] = self._human

    def _on_reset(self, options: dict[str, Any] | None) -> None:
        super()._on_reset(options)
        self.data.xfrc_applied[:] = 0.0
        self._human = self.human_force(0.0)
        if self.cfg.mode == "handover":
            self.data.xfrc_applied[self._box, 2] = self._human
        self._box_z0 = float(self.data.xpos[self._box, 2])

    def _task_info(self) -> dict[str, Any]:
        info = super()._task_info()
        drop = self._box_z0 - float(self.data.xpos[self._box, 2])
        info["box_drop"] = drop
        c = self.cfg
        # the robot bears the load from the start of the handover (before it, the human
        # holds the box); in table mode the table keeps it from sinking below the start
        bearing = c.mode != "handover" or self.data.time >= c.handover_start
        info["box_dropped"] = dropped = bool(bearing and drop > c.drop_height)
        if dropped:
            info["fallen"] = True  # the load was not borne: the task failed
        info["human_force"] = float(self._human)
        if self._full_info:
            info["hand_force"] = self._wrench[self._hand_idx, 0:3].copy()
        return info
