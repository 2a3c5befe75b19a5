"""The plan interface: the trajectories of thesis Table 6.2 and the contact plan.

A controller follows a :class:`PlanSource`: ``trajectory()`` gives the current
:class:`TaskTrajectory` (or ``None``: nothing prescribed, keep regulating) and
``world_origin`` the world point the controller anchors its estimated world frame at.
Every env publishes one (``env.unwrapped.plan_source()``; an env that prescribes a motion,
e.g. ``CoMTracking-v0``, through its ``trajectory(t)``), and any other planner can
implement the protocol and be handed to a controller (``make_policy(..., plan=...)``;
:class:`StaticPlan` holds one fixed trajectory). A regulation controller (MCB) uses only
the setpoints, a tracking controller (MCB+) also the velocities and accelerations. All
quantities are in the world frame (positions m, velocities m/s, accelerations m/s^2,
angular quantities rad, rad/s, rad/s^2); ``None`` means "keep the current setpoint".

A plan source whose reference is known ahead may also offer ``preview(dt, n)``: the
trajectories at t + dt, ..., t + n dt (t: now), for controllers that anticipate (the
locked-inertia MPC, thesis 8.2); ``WallStep-v0``'s plan source has one. Controllers look
for it with ``getattr`` and regulate the current setpoint without it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol, runtime_checkable

import numpy as np

__all__ = ["TaskTrajectory", "FrameTrajectory", "PlanSource", "StaticPlan"]


@dataclass
class FrameTrajectory:
    """Desired pose, twist and its derivative of one frame (the CoM frame C or an
    interaction frame): x_d, R_d, v_d = (xdot_d, omega_d), vdot_d."""

    pos: np.ndarray
    rot: np.ndarray | None = None
    vel: np.ndarray = field(default_factory=lambda: np.zeros(6))
    acc: np.ndarray = field(default_factory=lambda: np.zeros(6))


@dataclass
class TaskTrajectory:
    """Table 6.2: desired CoM frame and interaction frames, q_d, F_def (all optional)."""

    com: FrameTrajectory | None = None
    ee: dict[str, FrameTrajectory] = field(default_factory=dict)
    q_d: dict[str, float] | None = None
    F_def: dict[str, np.ndarray] = field(default_factory=dict)
    #: contact plan (an extension of Table 6.2 for contact switching, 6.7.3): the task
    #: each listed end-effector should have now, True = support, False = interaction; a
    #: controller starts its transition when this differs from its current assignment
    support: dict[str, bool] = field(default_factory=dict)
    #: toe-off plan (9.1.2, Fig. 9.6b): inclination (rad, heel up) of each listed foot
    #: about the front edge of its sole; 0 = flat. Listed feet keep their entry while the
    #: sequence runs, so a controller sees the end of a toe-off as the value 0.
    toe_off: dict[str, float] = field(default_factory=dict)
    #: edge supports (9.1.2's toe-off contact model at a point-contact frame, e.g. a hand
    #: gripping a rail): the normal force balances, the other five DoFs are held by a
    #: compliance while the end-effector supports; None: keep the controller's set
    edge_support: tuple[str, ...] | None = None
    #: default wrench (contact frame, on the robot) of each listed end-effector while it
    #: supports (F_def_i of 6.108; the fader of 6.7.3 ramps it in and out), e.g. the load
    #: a hand on a rail should carry; unlisted: zero (the cQP distributes freely)
    F_def_support: dict[str, np.ndarray] = field(default_factory=dict)


@runtime_checkable
class PlanSource(Protocol):
    """What a controller follows (see the module docstring)."""

    @property
    def world_origin(self) -> tuple[float, float, float]:
        """World position (m) at which the controller anchors its estimated world frame:
        the midpoint between the soles in the scene's ``stand`` keyframe."""
        ...

    def trajectory(self) -> TaskTrajectory | None:
        """The plan now (Table 6.2 and the contact plan), or ``None``: keep regulating."""
        ...


@dataclass
class StaticPlan:
    """A :class:`PlanSource` with one fixed trajectory (``None``: none) and origin."""

    plan: TaskTrajectory | None = None
    origin: tuple[float, float, float] = (0.0, 0.0, 0.0)

    @property
    def world_origin(self) -> tuple[float, float, float]:
        return self.origin

    def trajectory(self) -> TaskTrajectory | None:
        return self.plan
