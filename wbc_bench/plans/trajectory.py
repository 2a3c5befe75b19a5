"""The trajectory interface of thesis Table 6.2, shared by every controller that tracks.

An env that prescribes a motion (e.g. ``CoMTracking-v0``) exposes
``env.trajectory(t) -> TaskTrajectory``; a regulation controller (MCB) uses only the
setpoints, a tracking controller (MCB+) also the velocities and accelerations. All
quantities are in the world frame (positions m, velocities m/s, accelerations m/s^2,
angular quantities rad, rad/s, rad/s^2); ``None`` means "keep the current setpoint".
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

__all__ = ["TaskTrajectory", "FrameTrajectory"]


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
