"""The robots an env can simulate (its ``robot=`` kwarg): one interface over the TORO-like
model (:mod:`wbc_bench.robots.toro_like`) and the zoo's URDF humanoids
(:mod:`wbc_bench.robots.zoo`).

A :class:`Robot` tells an env what it needs to build a scene and drive the robot: its
torque joints (name, group, limit, range) in action order, the position-servoed passive
joints, a builder of the robot's MuJoCo spec (sensors and actuators included) for
:class:`~wbc_bench.robots.toro_like.RobotParams`, the ``stand`` configuration, and the
controllers' :class:`~wbc_bench.wbc.robot_spec.RobotSpec`.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass
from typing import Callable, Mapping, Sequence

import mujoco
import numpy as np

from wbc_bench.robots.toro_like import RobotParams
from wbc_bench.wbc.robot_spec import RobotSpec

__all__ = ["RobotJoint", "Robot", "get_robot", "list_robots", "DEFAULT_ROBOT"]

#: The envs' default robot.
DEFAULT_ROBOT = "toro_like"


@dataclass(frozen=True)
class RobotJoint:
    """A torque-controlled joint: ``group`` selects its pd-mode gains and its default
    armature/damping/friction; ``tau_max`` (N m) its torque limit; ``range`` (rad)."""

    name: str
    group: str
    tau_max: float
    range: tuple[float, float]


@dataclass(frozen=True)
class Robot:
    """One simulated robot (see the module docstring).

    Attributes:
        name: the ``robot=`` name.
        title: human-readable name.
        joints: torque joints in action (and actuator) order.
        passive: the position-servoed joints (name, range), not in the action.
        base_body: the floating base's body.
        build: ``build(params)``: the robot alone as a MuJoCo spec (sensors, actuators).
        stand_qpos: ``stand_qpos(model, offset, posture)``: the robot's ``qpos`` in
            ``posture`` (default: nominal), soles at ``offset`` (other free bodies keep
            their ``qpos0``).
        spec: ``spec()``: the controllers' nominal :class:`RobotSpec`.
        mass: nominal mass (kg).
        stance_width: lateral distance of the two sole sites in the stand posture (m).
        height: standing height (m; TORO-like: TORO's 1.74, zoo: its geometry's top in the
            nominal posture).
    """

    name: str
    title: str
    joints: tuple[RobotJoint, ...]
    passive: tuple[tuple[str, tuple[float, float]], ...]
    base_body: str
    build: Callable[[RobotParams], mujoco.MjSpec]
    stand_qpos: Callable[..., np.ndarray]
    spec: Callable[[], RobotSpec]
    mass: float
    stance_width: float
    height: float

    @property
    def joint_names(self) -> tuple[str, ...]:
        return tuple(j.name for j in self.joints)

    @property
    def tau_max(self) -> np.ndarray:
        return np.array([j.tau_max for j in self.joints])

    @property
    def com_height(self) -> float:
        """Nominal CoM height above the soles (m), in the stand configuration."""
        return _com_height(self.name)

    @property
    def groups(self) -> tuple[str, ...]:
        """The joint groups, in order of first appearance."""
        return tuple(dict.fromkeys(j.group for j in self.joints))


def _toro() -> Robot:
    from wbc_bench.robots import toro_like as t

    def stand(model: mujoco.MjModel, offset: Sequence[float] = (0.0, 0.0, 0.0),
              posture: Mapping[str, float] | None = None) -> np.ndarray:
        return t.stand_qpos(model, offset, posture)

    return Robot(
        name="toro_like", title="TORO-like (the thesis' robot facts)",
        joints=tuple(RobotJoint(j.name, j.group, j.tau_max, j.range) for j in t.JOINTS),
        passive=tuple((n, r) for n, _, r in t.NECK_JOINTS), base_body="pelvis",
        build=lambda params: t.build_robot_spec(params), stand_qpos=stand, spec=t.toro_like_spec, mass=t.TORO_MASS,
        stance_width=2 * t.HIP_Y, height=t.TORO_HEIGHT)


def _zoo_robot(name: str) -> Robot:
    from wbc_bench.robots import zoo

    spec = zoo.zoo_robot_spec(name)
    model = mujoco.MjModel.from_xml_string(spec.mjcf)
    joints = tuple(RobotJoint(n, zoo.joint_group(name, n), float(tau),
                              tuple(float(x) for x in model.jnt_range[model.joint(n).id]))
                   for n, tau in zip(spec.joint_names, spec.tau_max))
    passive = tuple((n, tuple(float(x) for x in model.jnt_range[model.joint(n).id])) for n in spec.passive_joint_names)
    data = mujoco.MjData(model)
    data.qpos[:] = zoo.zoo_stand_qpos(name, model)
    mujoco.mj_kinematics(model, data)
    width = float(data.site_xpos[model.site("left_sole_site").id][1] - data.site_xpos[model.site("right_sole_site").id][1])
    return Robot(
        name=name, title=zoo.ZOO[name].title, joints=joints, passive=passive, base_body=spec.base_body,
        build=lambda params: zoo.build_zoo_robot(name, params),
        stand_qpos=lambda model, offset=(0.0, 0.0, 0.0), posture=None: zoo.zoo_stand_qpos(name, model, posture, offset),
        spec=lambda: zoo.zoo_robot_spec(name), mass=spec.mass, stance_width=width, height=zoo.robot_height(name))


@functools.lru_cache(maxsize=None)
def _com_height(name: str) -> float:
    robot = get_robot(name)
    model = robot.build(RobotParams()).compile()
    data = mujoco.MjData(model)
    data.qpos[:] = robot.stand_qpos(model)
    mujoco.mj_forward(model, data)
    return float(data.subtree_com[model.body(robot.base_body).id][2])


def list_robots() -> list[str]:
    """The ``robot=`` names: the TORO-like robot and the zoo's humanoids (whose files need
    the ``robots`` extra)."""
    from wbc_bench.robots.zoo import list_zoo_robots

    return [DEFAULT_ROBOT, *list_zoo_robots()]


@functools.lru_cache(maxsize=None)
def get_robot(name: str) -> Robot:
    """The :class:`Robot` called ``name``; ``ValueError`` naming the valid ones otherwise
    (a zoo robot without its files: :class:`~wbc_bench.robots.zoo.RobotDataMissing`)."""
    if name == DEFAULT_ROBOT:
        return _toro()
    from wbc_bench.robots.zoo import ZOO

    if name not in ZOO:
        raise ValueError(f"robot={name!r}; valid: {', '.join(map(repr, list_robots()))}")
    return _zoo_robot(name)
