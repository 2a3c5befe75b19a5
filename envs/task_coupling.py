"""``wbc_bench/TaskCoupling-v0``: the hands held in front as interaction tasks while the
CoM setpoint steps, the hand setpoints step or weights hang from the hands (thesis
7.2.3, Figs. 7.3 and 7.4: experiments E11 and E12; EUROBENCH "bearing weight" with an
unmodelled load).

The robot stands with both forearms forward, elbows bent (palms at (0.25, +-0.22, 0.90) m,
:data:`~wbc_bench.envs.thesis_scenes.E11_ARMS`: the hand step stays clear of the joint
limits), the hands free. The env commands the setpoints
of the CoM and of both hands through the trajectory interface of Table 6.2
(:meth:`TaskCouplingEnv.trajectory`): the CoM and the hands as at reset, and at
``step_time`` one ``disturbance``:

* ``"com_step"`` (E11, Fig. 7.3c): the CoM setpoint steps ``com_step`` vertically (the
  thesis: 5 cm; its direction is not given: the default -5 cm keeps the knees away from
  the stretched-leg singularity, where a raised CoM cannot follow);
* ``"hand_step"`` (E11, Fig. 7.3d): both hand setpoints step ``hand_step`` up (10 cm);
* ``"weights"`` (E12, Fig. 7.4): a weight of ``hand_mass`` hangs rigidly from each hand
  (a body at the hand's centre of mass, part of the simulated robot, unknown to the
  controllers' model and never announced as a feedforward wrench). Until ``step_time``
  a "human" holds it (an upward force equal to its weight), then lets go within
  ``release_seconds``. A controller bears the load only through its feedback: the
  thesis' question is which task's error it shows up in (MCB and "Int over CoM": the
  hands; "CoM over Int": the CoM too, 7.29).

A step is a step: the setpoints jump (no velocity or acceleration is given), as in the
thesis' simulations.

Learned agents see the setpoints relative to the stance origin (the soles' midpoint of the
``stand`` keyframe, world-aligned) in the observation key ``task_target`` (9,: CoM xyz,
left hand xyz, right hand xyz): the command, not the error (that would hand the agent its
true CoM and hand positions noise-free without ``privileged=True``).

Arguments (besides :class:`~wbc_bench.envs.base.EnvConfig`)
    ================ ====== ========= ===========================================
    name             unit   default   meaning
    ================ ====== ========= ===========================================
    disturbance      -      weights   ``"weights"``, ``"com_step"`` or ``"hand_step"``
    hand_mass        kg     5.0       weight hung from each hand (E12: 5 kg)
    com_step         m      -0.05     vertical step of the CoM setpoint (E11: 5 cm)
    hand_step        m      0.10      vertical step of both hand setpoints (E11)
    step_time        s      1.0       when the disturbance starts
    release_seconds  s      0.05      the human lets go of the weights in this time
    drop_height      m      0.20      the task fails once a hand is this far below
                                      its setpoint (the weight not borne)
    ================ ====== ========= ===========================================

Info adds ``com_desired`` (3,), ``com_error`` (3,: desired - actual CoM of the robot without
the weights, :meth:`TaskCouplingEnv.robot_com`; the common ``com_pos`` includes them),
``hand_target``
(2, 3), ``hand_error`` (2, 3: target - actual palm position), ``hand_load`` (N: the
weights' load the robot bears, 0 before the release) and ``load_dropped``.

Termination: the common fall check; a hand more than ``drop_height`` below its setpoint
ends the episode as a failure (``fallen`` and ``load_dropped`` set): a controller whose
arms give way under the weights lets them sink onto its thighs without falling.

Version history: v0 — initial version.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np
from gymnasium import spaces

from wbc_bench.envs.base import EnvConfig, MultiContactBalanceEnv, check_range
from wbc_bench.envs.thesis_scenes import E11_ARMS
from wbc_bench.plans.trajectory import FrameTrajectory, TaskTrajectory

__all__ = ["TaskCouplingConfig", "TaskCouplingEnv", "DISTURBANCES"]

G = 9.81
DISTURBANCES = ("weights", "com_step", "hand_step")


@dataclass
class TaskCouplingConfig(EnvConfig):
    """TaskCoupling-v0 kwargs (see the module docstring)."""

    disturbance: str = "weights"
    hand_mass: float = 5.0
    com_step: float = -0.05
    hand_step: float = 0.10
    step_time: float = 1.0
    release_seconds: float = 0.05
    drop_height: float = 0.20
    episode_seconds: float | None = None  # default: step_time + 4 s

    def __post_init__(self) -> None:
        if self.disturbance not in DISTURBANCES:
            raise ValueError(f"disturbance={self.disturbance!r}; valid: {', '.join(map(repr, DISTURBANCES))}")
        if self.episode_seconds is None:
            self.episode_seconds = self.step_time + 4.0
        super().__post_init__()
        check_range("hand_mass", self.hand_mass, 0.0, 40.0, "kg")
        check_range("com_step", self.com_step, -0.15, 0.10, "m")
        check_range("hand_step", self.hand_step, -0.3, 0.3, "m")
        check_range("step_time", self.step_time, 0.0, 60.0, "s")
        check_range("release_seconds", self.release_seconds, 0.0, 10.0, "s")
        if not (0.0 < self.drop_height <= 1.0):
            raise ValueError(f"drop_height={self.drop_height} m outside (0, 1] m")


class TaskCouplingEnv(MultiContactBalanceEnv):
    """Hands forward as interaction tasks; a CoM step, a hand step or hand weights (E11, E12)."""

    config_class = TaskCouplingConfig
    description = "hands held forward: CoM step, hand step or unmodelled hand weights (thesis E11, E12)"

    HANDS = ("left_hand", "right_hand")

    def __init__(self, **kwargs: Any) -> None:
        self._hand0 = np.zeros((2, 3))
        self._hand_R0 = np.tile(np.eye(3), (2, 1, 1))
        self._com0 = np.zeros(3)
        super().__init__(**kwargs)
        m = self.model
        self._weights = np.array([m.body(f"{h}_weight").id for h in self.HANDS])
        self._weight_mass = float(m.body_mass[self._weights[0]])
        self._hand_sites = np.array([m.site(self.robot_spec.contact(h).site).id for h in self.HANDS])
        self._origin = np.asarray(self.stance_origin, float)
        self._human = 0.0

    def _posture_overrides(self) -> dict[str, float]:
        return dict(E11_ARMS)

    def _add_scene_objects(self, spec: mujoco.MjSpec) -> None:
        """A weight body rigidly attached at each hand's centre of mass (visual only: it
        collides with nothing). Its mass is ``hand_mass`` with ``disturbance="weights"``,
        else 1 g (MuJoCo needs a positive mass; the human holds it throughout)."""
        c = self.cfg
        mass = max(c.hand_mass, 1e-3) if c.disturbance == "weights" else 1e-3
        r = 0.04
        for h in self.HANDS:
            hand = spec.body(h)
            ipos = np.asarray(hand.ipos, float)
            b = hand.add_body(name=f"{h}_weight", pos=list(ipos))
            g = b.add_geom(name=f"{h}_weight_geom", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[r, 0, 0],
                           rgba=[0.2, 0.2, 0.25, 1])
            g.contype, g.conaffinity = 0, 0
            g.mass = mass

    # ------------------------------------------------------------ the task
    def human_force(self, t: float) -> float:
        """Upward force (N) of the human on each weight at time ``t``."""
        c = self.cfg
        w = self._weight_mass * G
        if c.disturbance != "weights" or t < c.step_time:
            return w
        if c.release_seconds <= 0.0 or t >= c.step_time + c.release_seconds:
            return 0.0
        return w * (1.0 - (t - c.step_time) / c.release_seconds)

    def robot_com(self) -> np.ndarray:
        """The CoM of the robot without the weights (3,): the CoM its controllers know."""
        d, m = self.data, self.model
        M = float(m.body_subtreemass[self.quantities.root])
        w = self._weight_mass
        c = M * d.sensordata[self._com_sl] - w * d.xipos[self._weights].sum(axis=0)
        return c / (M - 2.0 * w)

    def setpoints(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        """The desired CoM (3,) and hand positions (2, 3) at time ``t`` (world)."""
        c = self.cfg
        com, hands = self._com0.copy(), self._hand0.copy()
        if t >= c.step_time:
            if c.disturbance == "com_step":
                com[2] += c.com_step
            elif c.disturbance == "hand_step":
                hands[:, 2] += c.hand_step
        return com, hands

    def trajectory(self, t: float | None = None) -> TaskTrajectory:
        """Table 6.2: the CoM's desired position and both hands' desired poses (orientation:
        as at reset) at time ``t`` (default: now), world frame; no velocities (steps)."""
        t = self.data.time if t is None else t
        com, hands = self.setpoints(t)
        ee = {h: FrameTrajectory(pos=hands[k], rot=self._hand_R0[k].copy()) for k, h in enumerate(self.HANDS)}
        return TaskTrajectory(com=FrameTrajectory(pos=com), ee=ee)

    def _extra_obs_spaces(self) -> dict[str, spaces.Box]:
        return {"task_target": spaces.Box(-np.inf, np.inf, (9,), np.float64)}

    def _extra_obs(self) -> dict[str, np.ndarray]:
        """The CoM and hand setpoints relative to the stance origin (the command)."""
        com, hands = self.setpoints(self.data.time)
        return {"task_target": np.concatenate([com - self._origin, (hands - self._origin).ravel()])}

    def _before_substep(self) -> None:
        self._human = self.human_force(self.data.time)
        self.data.xfrc_applied[self._weights, 2] = self._human

    def _on_reset(self, options: dict[str, Any] | None) -> None:
        m, d = self.model, self.data
        mujoco.mj_forward(m, d)
        self._com0 = self.robot_com()
        self._hand0 = d.site_xpos[self._hand_sites].copy()
        self._hand_R0 = d.site_xmat[self._hand_sites].reshape(-1, 3, 3).copy()
        d.xfrc_applied[:] = 0.0
        self._human = self.human_force(0.0)
        d.xfrc_applied[self._weights, 2] = self._human

    def _task_info(self) -> dict[str, Any]:
        d, c = self.data, self.cfg
        com, hands = self.setpoints(d.time)
        hand_err = hands - d.site_xpos[self._hand_sites]
        dropped = bool(c.disturbance == "weights" and d.time >= c.step_time and hand_err[:, 2].max() > c.drop_height)
        load = 2.0 * (self._weight_mass * G - self._human) if c.disturbance == "weights" else 0.0
        info = {"com_desired": com, "com_error": com - self.robot_com(), "hand_target": hands,
                "hand_error": hand_err, "hand_load": load, "load_dropped": dropped}
        if dropped:
            info["fallen"] = True  # the load was not borne: the task failed
        return info
