"""Scene assembly with MjSpec: floor, light, cameras, the robot and its ``stand`` key.

Category envs call :func:`build_scene` and add their objects (platforms, mats, boxes)
to the returned spec before :func:`finalize_scene` compiles it and adds the keyframe.
Scene objects that should collide with everything use ``contype = conaffinity = 3``;
static ground-like objects use the world's collision bits (see :mod:`wbc_bench.robots.toro_like`).
"""

from __future__ import annotations

from typing import Callable, Mapping, Sequence

import mujoco
import numpy as np

from wbc_bench.robots.catalog import Robot, get_robot
from wbc_bench.robots.toro_like import WORLD_CONAFFINITY, WORLD_CONTYPE, RobotParams

__all__ = ["build_scene", "finalize_scene", "add_static_box"]


def build_scene(params: RobotParams | None = None, ground_friction: float = 1.0, floor: bool = True,
                robot: Robot | None = None) -> mujoco.MjSpec:
    """Spec of the robot in a scene: checker floor, light, tracking camera.

    Args:
        params: the physical robot (mass scale, joint friction, ...).
        robot: which robot (default: the TORO-like one).
        ground_friction: sliding friction coefficient of the floor (MuJoCo combines
            geom frictions by the maximum; robot geoms use 1.0, so values < 1 are
            applied through the floor's contact ``priority``).
        floor: add the infinite floor plane at z = 0.
    """
    if not (0.0 < ground_friction <= 5.0):
        raise ValueError(f"ground_friction={ground_friction} outside (0, 5]")
    robot = robot or get_robot("toro_like")
    spec = robot.build(params or RobotParams())
    spec.visual.global_.offwidth = 1280
    spec.visual.global_.offheight = 960
    spec.visual.headlight.ambient = [0.35, 0.35, 0.35]
    spec.stat.extent = 2.0
    spec.stat.center = [0, 0, 0.9]
    tex = spec.add_texture(name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D,
                           builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
                           rgb1=[0.82, 0.84, 0.86], rgb2=[0.70, 0.72, 0.75], width=512, height=512)
    mat = spec.add_material(name="grid")
    mat.texrepeat = [8, 8]
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = tex.name
    spec.add_texture(name="sky", type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
                     builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
                     rgb1=[0.55, 0.65, 0.8], rgb2=[0.1, 0.1, 0.15], width=256, height=256)
    wb = spec.worldbody
    light = wb.add_light(name="sun", pos=[1.5, -1.5, 4.0], dir=[-0.3, 0.3, -1.0])
    light.castshadow = True
    if floor:
        g = wb.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[8, 8, 0.1], material="grid")
        g.contype, g.conaffinity = WORLD_CONTYPE, WORLD_CONAFFINITY
        g.friction = [ground_friction, 0.005, 0.0001]
        g.priority = 1  # the floor's friction wins over the robot geoms'
    cam = wb.add_camera(name="track", pos=[2.6, -2.6, 1.6])
    cam.mode = mujoco.mjtCamLight.mjCAMLIGHT_TARGETBODYCOM
    cam.targetbody = robot.base_body
    side = wb.add_camera(name="side", pos=[0.0, -3.2, 1.0], xyaxes=[1, 0, 0, 0, 0.3, 1])
    del side
    return spec


def add_static_box(spec: mujoco.MjSpec, name: str, size: Sequence[float], pos: Sequence[float],
                   quat: Sequence[float] = (1, 0, 0, 0), friction: float = 1.0,
                   rgba: Sequence[float] = (0.55, 0.5, 0.45, 1)) -> None:
    """A static box (half sizes ``size``) that counts as ground for the fall check."""
    g = spec.worldbody.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=list(size), pos=list(pos),
                                quat=list(quat), rgba=list(rgba))
    g.contype, g.conaffinity = WORLD_CONTYPE, WORLD_CONAFFINITY
    g.friction = [friction, 0.005, 0.0001]
    g.priority = 1


def finalize_scene(spec: mujoco.MjSpec, stand_offset: Sequence[float] = (0.0, 0.0, 0.0),
                   posture: Mapping[str, float] | None = None,
                   keyframe: Callable[[mujoco.MjModel], np.ndarray] | None = None,
                   robot: Robot | None = None) -> mujoco.MjModel:
    """Compile the scene and add the ``stand`` keyframe (soles at ``stand_offset``,
    joint angles ``posture``, default the robot's nominal stand posture; or the qpos that
    ``keyframe(model)`` returns for the compiled scene, e.g. a kneeling one)."""
    model = spec.compile()
    robot = robot or get_robot("toro_like")
    q = robot.stand_qpos(model, stand_offset, posture) if keyframe is None else np.asarray(keyframe(model), float)
    ctrl = np.zeros(model.nu)
    spec.add_key(name="stand", qpos=q.tolist(), ctrl=ctrl.tolist())
    return spec.compile()
