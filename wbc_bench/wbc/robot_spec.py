"""What a controller knows about a robot: :class:`RobotSpec` and its :class:`ContactFrame` s.

The library and the controllers read a robot only through this description (frames,
joints, limits, posture, the robot-only MJCF of its dynamics model); the builders in
:mod:`wbc_bench.robots` produce it.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Mapping

import numpy as np

__all__ = ["ContactFrame", "RobotSpec"]


@dataclass(frozen=True)
class ContactFrame:
    """A frame at which the robot may touch the environment.

    ``kind`` is ``"rectangular"`` (thesis 3.4.2; ``px``/``py`` is the CoP rectangle in
    the frame, x along the longer side) or ``"point"`` (thesis 3.4.3). ``f_min`` is the
    thesis' default minimum normal force (N): 50 N for feet, 20 N for hands.
    The frame's z axis points from the surface into the robot, so that a support
    wrench (the one the environment exerts on the robot) has f_z >= f_min > 0.
    ``role`` says what the frame is on the body: ``"sole"`` (a foot's sole: the base
    estimation (5.2, Table 5.1) anchors on soles first), ``"knee_pad"`` (anchored when no
    sole supports), ``"palm"`` (a hand: never anchored).
    """

    name: str
    site: str
    body: str
    kind: Literal["rectangular", "point"]
    px: tuple[float, float] = (0.0, 0.0)
    py: tuple[float, float] = (0.0, 0.0)
    f_min: float = 0.0
    mu: float = 0.5
    geoms: tuple[str, ...] = ()
    role: Literal["sole", "knee_pad", "palm", ""] = ""


@dataclass(frozen=True)
class RobotSpec:
    """Controller-facing description of a robot (no controller hard-codes body names).

    Attributes:
        name: robot name.
        base_body: body of the floating base (the thesis' hip frame B).
        joint_names: the torque-controlled joints, in action order.
        passive_joint_names: joints not in the action (position-servoed neck).
        tau_max: torque limit per torque-controlled joint (Nm), thesis 6.14.
        nominal_posture: the ``stand`` joint angles (rad), per name in ``joint_names``
            and ``passive_joint_names``.
        contact_frames: candidate support frames, by name.
        interaction_frames: names (of ``contact_frames``) usable as interaction frames.
        default_support: the support frames of the ``stand`` configuration.
        imu_site: site of the chest IMU.
        ft_sites: F/T sensor site per foot contact frame.
        mass: nominal total mass (kg).
        end_effectors: the default task frames of the whole-body controllers (names of
            ``contact_frames``, in the order of their stacked wrenches).
        mjcf: the robot-only MJCF (no floor) of the nominal robot, from which the
            controllers' dynamics model (:class:`~wbc_bench.wbc.model.RobotModel`) is built.
    """

    name: str
    base_body: str
    joint_names: tuple[str, ...]
    passive_joint_names: tuple[str, ...]
    tau_max: np.ndarray
    nominal_posture: Mapping[str, float]
    contact_frames: Mapping[str, ContactFrame]
    interaction_frames: tuple[str, ...]
    default_support: tuple[str, ...]
    imu_site: str
    ft_sites: Mapping[str, str]
    mass: float
    end_effectors: tuple[str, ...] = ()
    mjcf: str = field(default="", repr=False)

    def contact(self, name: str) -> ContactFrame:
        try:
            return self.contact_frames[name]
        except KeyError:
            raise KeyError(f"unknown contact frame {name!r}; known: {sorted(self.contact_frames)}") from None

    def nominal_joint_vector(self, names: tuple[str, ...] | None = None) -> np.ndarray:
        names = self.joint_names if names is None else names
        return np.array([self.nominal_posture.get(n, 0.0) for n in names])
