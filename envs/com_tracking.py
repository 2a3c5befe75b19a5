"""``wbc_bench/CoMTracking-v0``: track a desired CoM sinusoid (thesis E4, 6.3.3, Fig. 6.7).

The desired CoM moves along the world y axis with frequency ``frequency`` (default 1/3
Hz); its amplitude ramps linearly from 0 to ``amplitude`` in ``ramp_seconds`` (5 s), is
held for ``hold_seconds`` (10 s) and ramps down in ``ramp_seconds``; the episode lasts
``2 ramp + hold`` (+ 1 s settle before the motion starts) unless ``episode_seconds`` is
given. The trajectory starts at the CoM of the robot at reset.

The env defines the motion and hands it to tracking controllers through the trajectory
interface of Table 6.2 (:meth:`CoMTrackingEnv.trajectory`, a
:class:`~wbc_bench.plans.trajectory.TaskTrajectory` with the CoM's desired position, velocity
and acceleration). Learned agents see the command in the observation key ``com_target``
(6,): the desired CoM position relative to the stance origin (the soles' midpoint of the
``stand`` keyframe, world-aligned) and its desired velocity. Not its error: desired minus
actual CoM would hand the agent the true CoM state, noise-free, without
``privileged=True``; its own CoM is for it to estimate from the sensors, as the
reference controllers do.

Arguments (besides :class:`~wbc_bench.envs.base.EnvConfig`)
    ============== ======= ========== ===========================================
    name           unit    default    meaning
    ============== ======= ========== ===========================================
    amplitude      m       0.06       final amplitude A (ladder: 0.02 ... 0.10)
    frequency      Hz      1/3        sinusoid frequency
    ramp_seconds   s       5.0        amplitude ramp up / down duration
    hold_seconds   s       10.0       duration at full amplitude
    start_seconds  s       1.0        quiet stance before the motion
    ============== ======= ========== ===========================================

Info adds ``com_desired`` (3,) and ``com_error`` = desired - actual CoM (3,), every step.

Version history: v0 — initial version.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from gymnasium import spaces

from wbc_bench.envs.base import EnvConfig, MultiContactBalanceEnv, check_range
from wbc_bench.plans.trajectory import FrameTrajectory, TaskTrajectory

__all__ = ["CoMTrackingConfig", "CoMTrackingEnv"]


@dataclass
class CoMTrackingConfig(EnvConfig):
    amplitude: float = 0.06
    frequency: float = 1.0 / 3.0
    ramp_seconds: float = 5.0
    hold_seconds: float = 10.0
    start_seconds: float = 1.0
    episode_seconds: float | None = None  # default: start + 2 ramp + hold + 1 s

    def _default_episode_seconds(self) -> float:
        return self.start_seconds + 2 * self.ramp_seconds + self.hold_seconds + 1.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (0.0 <= self.amplitude <= 0.3):
            raise ValueError(f"amplitude={self.amplitude} outside [0, 0.3] m")
        if not (0.0 < self.frequency <= 3.0):
            raise ValueError(f"frequency={self.frequency} outside (0, 3] Hz")
        for n in ("ramp_seconds", "hold_seconds", "start_seconds"):
            check_range(n, getattr(self, n), 0.0, 600.0, "s")


class CoMTrackingEnv(MultiContactBalanceEnv):
    """Follow a lateral CoM sinusoid with ramped amplitude (thesis E4)."""

    config_class = CoMTrackingConfig
    description = "track a lateral CoM sinusoid with ramped amplitude (thesis E4, MCB vs MCB+)"

    def __init__(self, **kwargs: Any) -> None:
        self._com0 = np.zeros(3)
        super().__init__(**kwargs)
        self._origin = np.asarray(self.stance_origin, float)

    def _extra_obs_spaces(self) -> dict[str, spaces.Box]:
        return {"com_target": spaces.Box(-np.inf, np.inf, (6,), np.float64)}

    def _extra_obs(self) -> dict[str, np.ndarray]:
        """The desired CoM position relative to the stance origin and its velocity (the command)."""
        x, v, _ = self._profile(self.data.time)
        return {"com_target": np.concatenate([self._com0 + x - self._origin, v])}

    def _profile(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Offset of the desired CoM from its start, its velocity and acceleration."""
        c = self.cfg
        w = 2.0 * math.pi * c.frequency
        T0, Tr, Th = c.start_seconds, c.ramp_seconds, c.hold_seconds
        tau = t - T0
        # amplitude a(tau) piecewise linear: up, hold, down
        if tau <= 0.0:
            return np.zeros(3), np.zeros(3), np.zeros(3)
        if tau < Tr:
            a, da = c.amplitude * tau / Tr, c.amplitude / Tr
        elif tau < Tr + Th:
            a, da = c.amplitude, 0.0
        elif tau < 2 * Tr + Th:
            a, da = c.amplitude * (2 * Tr + Th - tau) / Tr, -c.amplitude / Tr
        else:
            a, da = 0.0, 0.0
        s, co = math.sin(w * tau), math.cos(w * tau)
        y = a * s
        yd = da * s + a * w * co
        ydd = 2 * da * w * co - a * w * w * s
        return np.array([0.0, y, 0.0]), np.array([0.0, yd, 0.0]), np.array([0.0, ydd, 0.0])

    def trajectory(self, t: float | None = None) -> TaskTrajectory:
        """Table 6.2: the desired CoM at time ``t`` (default: now), world frame."""
        t = self.data.time if t is None else t
        x, v, a = self._profile(t)
        return TaskTrajectory(com=FrameTrajectory(pos=self._com0 + x, vel=np.r_[v, 0, 0, 0], acc=np.r_[a, 0, 0, 0]))

    def _on_reset(self, options: dict[str, Any] | None) -> None:
        import mujoco

        mujoco.mj_forward(self.model, self.data)
        self._com0 = self.data.sensordata[self._com_sl].copy()

    def _task_info(self) -> dict[str, Any]:
        x, _, _ = self._profile(self.data.time)
        des = self._com0 + x
        return {"com_desired": des, "com_error": des - self.data.sensordata[self._com_sl]}
