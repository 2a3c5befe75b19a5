"""Published humanoids from the ``example-robot-data`` package, as MuJoCo models
and :class:`~wbc_bench.wbc.robot_spec.RobotSpec` s built from their URDF.

``example-robot-data`` ships the URDF, SRDF and meshes of each robot (nothing is downloaded
at run time); install it with the ``robots`` extra (``pip install "wbc-bench[robots]"``).
:data:`ZOO` lists the humanoids; :func:`build_zoo_robot` turns one into

* a MuJoCo spec of the robot alone (MuJoCo's URDF importer: links, inertias, joint limits
  and effort limits of the file), with a floating base, a sole box under each foot whose
  size is the foot's collision geometry (the mesh's footprint at the sole, from the file),
  torque actuators limited to the URDF's efforts, position servos on the joints that the
  controllers do not command (head, grippers) and the TORO-like robot's sensors (joint
  encoders, joint torques, chest IMU, ankle F/T);
* its :class:`RobotSpec`: torque-controlled joints in URDF order, their effort limits,
  contact frames (feet: rectangular, hands: point contacts), the nominal posture (the
  SRDF's reference state when the file has one, else the bent-knee rule of
  :func:`bent_knee_posture`), mass, and the robot-only MJCF the controllers' Pinocchio
  model is built from (the same numbers as MuJoCo's, as for the TORO-like robot).

The file's collision meshes stay on the robot, colliding with the world only (a robot
geom other than an allowed contact touching the ground is a fall); visual meshes are
drawn and never collide. Joint damping, armature and dry friction are not in the URDFs;
they follow one rule for every zoo robot (:data:`JOINT_DAMPING`, :data:`ARMATURE`,
:data:`FRICTION_FRACTION`).
"""

from __future__ import annotations

import functools
import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from importlib import metadata
from pathlib import Path
from typing import TYPE_CHECKING, Mapping, Sequence

import mujoco
import numpy as np

from wbc_bench.wbc.robot_spec import ContactFrame, RobotSpec

if TYPE_CHECKING:
    from wbc_bench.robots.toro_like import RobotParams

__all__ = ["ZooRobot", "ZOO", "list_zoo_robots", "robot_data_dir", "RobotDataMissing", "build_zoo_robot",
           "zoo_robot_spec", "zoo_robot_xml", "zoo_stand_qpos", "bent_knee_posture", "ARMATURE", "JOINT_DAMPING",
           "FRICTION_FRACTION"]

#: The pip extra that installs the robot files.
EXTRA = "robots"
#: Joint damping (N m s / rad) of every zoo joint (URDFs give none or simulator-specific values).
JOINT_DAMPING = 0.1
#: Reflected rotor inertia (kg m^2) of every zoo joint: a harmonic-drive joint's order of magnitude.
ARMATURE = 0.01
#: Dry joint friction as a fraction of the joint's effort limit (the TORO-like ideal profile's ~0.2 %).
FRICTION_FRACTION = 0.002
#: Collision filters (the TORO-like robot's): robot geoms collide with the world, not with each other.
ROBOT_CONTYPE, ROBOT_CONAFFINITY = 2, 1
#: Mesh formats MuJoCo reads; geometry in another format (COLLADA ``.dae``) is left out.
MESH_FORMATS = (".stl", ".obj", ".msh")
#: Neck/gripper servo gains (N m / rad, N m s / rad) of the passive joints.
SERVO_KP, SERVO_KD = 50.0, 2.0


class RobotDataMissing(ModuleNotFoundError):
    """``example-robot-data`` is not installed (the message names the extra)."""


@dataclass(frozen=True)
class ZooRobot:
    """Where a humanoid's files are and which of its links play which role.

    Attributes:
        name: the ``robot=`` name.
        title: human-readable name and maker.
        package: directory under example-robot-data's ``robots/``.
        urdf: the URDF, relative to ``package``.
        srdf: the SRDF with the reference posture (``None``: none shipped).
        reference_state: the SRDF ``group_state`` used as nominal posture.
        base_link: the floating base (the pelvis).
        feet: (left, right) ankle links, which carry the soles.
        soles: (left, right) links at the sole (``None``: the foot link's lowest collision point).
        hands: (left, right) links whose origins are the hands' point contacts.
        imu_link: the link of the chest IMU.
        passive: joints held by position servos, not in the action (head, grippers).
        groups: (substring, group) rules naming each torque joint's group (``leg``,
            ``torso``, ``arm``, ``wrist``): the first rule whose substring is in the joint's
            name (pd-mode gains and the hardware profile's friction are per group).
        source: where the model comes from.
        licence: the files' licence.
    """

    name: str
    title: str
    package: str
    urdf: str
    srdf: str | None
    reference_state: str | None
    base_link: str
    feet: tuple[str, str]
    soles: tuple[str, str] | None
    hands: tuple[str, str]
    imu_link: str
    passive: tuple[str, ...]
    groups: tuple[tuple[str, str], ...]
    source: str
    licence: str


#: The zoo's humanoids by name.
ZOO: dict[str, ZooRobot] = {
    "talos": ZooRobot(
        name="talos", title="PAL Robotics TALOS", package="talos_data", urdf="robots/talos_reduced.urdf",
        srdf="srdf/talos.srdf", reference_state="half_sitting", base_link="base_link",
        feet=("leg_left_6_link", "leg_right_6_link"), soles=("left_sole_link", "right_sole_link"),
        hands=("gripper_left_base_link", "gripper_right_base_link"), imu_link="torso_2_link",
        passive=("head_1_joint", "head_2_joint", "gripper_left_joint", "gripper_right_joint"),
        groups=(("leg_", "leg"), ("torso_", "torso"), ("_5_joint", "wrist"), ("_6_joint", "wrist"),
                ("_7_joint", "wrist"), ("arm_", "arm")),
        source="example-robot-data talos_data (upstream: github.com/pal-robotics/talos_robot), reduced model",
        licence="Apache-2.0 (talos_data/README.md)"),
    "g1": ZooRobot(
        name="g1", title="Unitree G1 (29 DoF)", package="g1_description", urdf="urdf/g1_29dof_rev_1_0.urdf",
        srdf=None, reference_state=None, base_link="pelvis",
        feet=("left_ankle_roll_link", "right_ankle_roll_link"), soles=None,
        hands=("left_wrist_yaw_link", "right_wrist_yaw_link"), imu_link="torso_link",
        passive=(), groups=(("hip", "leg"), ("knee", "leg"), ("ankle", "leg"), ("waist", "torso"),
                            ("wrist", "wrist"), ("shoulder", "arm"), ("elbow", "arm")),
        source="example-robot-data g1_description (upstream: github.com/unitreerobotics/unitree_ros)",
        licence="BSD-3-Clause (g1_description/README.md)"),
}


def list_zoo_robots() -> list[str]:
    """Names of the zoo's humanoids."""
    return sorted(ZOO)


def robot_data_dir() -> Path:
    """example-robot-data's ``robots/`` directory; :class:`RobotDataMissing` (naming the
    extra) when the package is not installed."""
    try:
        dist = metadata.distribution("example-robot-data")
    except metadata.PackageNotFoundError:
        raise RobotDataMissing(
            f"the robot zoo needs the example-robot-data package: pip install \"wbc-bench[{EXTRA}]\"") from None
    p = Path(str(dist.locate_file("cmeel.prefix/share/example-robot-data/robots")))
    if not p.is_dir():
        raise RobotDataMissing(f"example-robot-data is installed but has no robots/ directory at {p}")
    return p


def joint_group(name: str, joint: str) -> str:
    """The group of the zoo robot ``name``'s torque joint ``joint`` (:attr:`ZooRobot.groups`)."""
    for sub, group in _zoo(name).groups:
        if sub in joint:
            return group
    raise ValueError(f"{name}: joint {joint!r} matches no group rule")


def _zoo(name: str) -> ZooRobot:
    try:
        return ZOO[name]
    except KeyError:
        raise ValueError(f"robot={name!r}; zoo robots: {', '.join(map(repr, list_zoo_robots()))}") from None


# --------------------------------------------------------------------------- URDF
def _urdf_text(robot: ZooRobot) -> tuple[str, dict[str, float]]:
    """The URDF as MuJoCo should read it, and the effort limit per joint.

    ``package://`` paths become absolute; geometry in a format MuJoCo cannot read and the
    simulator-specific ``gazebo``/``transmission`` elements are removed; a ``<mujoco>``
    element keeps the fixed links as bodies (sole frames), the file's mesh paths, and the
    visual geometry."""
    root_dir = robot_data_dir()
    path = root_dir / robot.package / robot.urdf
    tree = ET.parse(path)
    urdf = tree.getroot()
    for tag in ("gazebo", "transmission"):
        for el in urdf.findall(tag):
            urdf.remove(el)
    efforts: dict[str, float] = {}
    for j in urdf.findall("joint"):
        lim = j.find("limit")
        if j.get("type") in ("revolute", "continuous", "prismatic") and lim is not None and lim.get("effort"):
            efforts[j.get("name")] = float(lim.get("effort"))
    for link in urdf.findall("link"):
        for kind in ("visual", "collision"):
            for el in link.findall(kind):
                mesh = el.find("geometry/mesh")
                if mesh is None:
                    continue
                fn = mesh.get("filename", "")
                fn = re.sub(r"^package://example-robot-data/robots/", str(root_dir) + "/", fn)
                fn = re.sub(r"^package://", str(root_dir) + "/", fn)
                if Path(fn).suffix.lower() not in MESH_FORMATS:
                    link.remove(el)
                    continue
                mesh.set("filename", fn)
    mj = ET.SubElement(urdf, "mujoco")
    ET.SubElement(mj, "compiler", strippath="false", fusestatic="false", discardvisual="false",
                  balanceinertia="true")
    urdf.remove(mj)
    urdf.insert(0, mj)
    return ET.tostring(urdf, encoding="unicode"), efforts


def _reference_posture(robot: ZooRobot) -> dict[str, float] | None:
    """The SRDF ``group_state`` :attr:`ZooRobot.reference_state` (joint angles, rad)."""
    if robot.srdf is None:
        return None
    srdf = ET.parse(robot_data_dir() / robot.package / robot.srdf).getroot()
    for gs in srdf.findall("group_state"):
        if gs.get("name") == robot.reference_state:
            out = {}
            for j in gs.findall("joint"):
                vals = j.get("value", "").split()
                if len(vals) == 1:
                    out[j.get("name")] = float(vals[0])
            return out
    raise ValueError(f"{robot.srdf}: no group_state {robot.reference_state!r}")


def bent_knee_posture(model: mujoco.MjModel, robot: ZooRobot, knee: float = 0.6) -> dict[str, float]:
    """Nominal posture of a robot whose files give none: arms hanging, each knee bent by
    ``knee`` rad (flexion direction from the joint range) and the hip and ankle pitch
    joints taking half of it back each, so the soles stay parallel to the pelvis (the
    pitch joints of these legs are parallel). Joint names are found by the conventions
    of the zoo's URDFs (``*hip_pitch*``, ``*knee*``, ``*ankle_pitch*``)."""
    out: dict[str, float] = {}
    for side in ("left", "right"):
        names = [model.joint(i).name for i in range(model.njnt) if model.joint(i).name.startswith(side)]
        kn = [n for n in names if "knee" in n]
        hp = [n for n in names if "hip_pitch" in n]
        ap = [n for n in names if "ankle_pitch" in n]
        if not (kn and hp and ap):
            raise ValueError(f"{robot.name}: no hip pitch / knee / ankle pitch joints on the {side} leg")
        lo, hi = model.jnt_range[model.joint(kn[0]).id]
        q_knee = knee if hi >= knee else -knee  # flexion is the side of the range that holds the angle
        out[kn[0]] = q_knee
        out[hp[0]] = -q_knee / 2
        out[ap[0]] = -q_knee / 2
    return out


def _sole_rectangle(model: mujoco.MjModel, data: mujoco.MjData, foot: int,
                    sole_frame: tuple[np.ndarray, np.ndarray] | None) -> tuple[np.ndarray, np.ndarray, float]:
    """The foot's footprint: (sole origin in the foot frame, (x_min, x_max, y_min, y_max)
    about it, sole height below the foot origin). From the vertices of the foot body's
    collision meshes and boxes (a sphere: its lowest point) within 5 mm of their lowest
    point, in the foot frame at the zero configuration (the ankle's frame is level there
    in these URDFs)."""
    pts = []
    for g in range(model.ngeom):
        if model.geom_bodyid[g] != foot or model.geom_contype[g] == 0 and model.geom_conaffinity[g] == 0:
            continue
        R = data.geom_xmat[g].reshape(3, 3)
        Rb = data.xmat[foot].reshape(3, 3)
        p_rel = Rb.T @ (data.geom_xpos[g] - data.xpos[foot])
        R_rel = Rb.T @ R
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
            mid = model.geom_dataid[g]
            a, n = model.mesh_vertadr[mid], model.mesh_vertnum[mid]
            v = model.mesh_vert[a : a + n]
        elif model.geom_type[g] == mujoco.mjtGeom.mjGEOM_BOX:
            s = model.geom_size[g]
            v = np.array([[sx, sy, sz] for sx in (-s[0], s[0]) for sy in (-s[1], s[1]) for sz in (-s[2], s[2])])
        elif model.geom_type[g] == mujoco.mjtGeom.mjGEOM_SPHERE:  # a contact point: its lowest point
            v = np.array([[0.0, 0.0, -model.geom_size[g][0]]])
            R_rel = np.eye(3)
        else:
            continue
        pts.append(v @ R_rel.T + p_rel)
    if not pts:
        raise ValueError(f"foot body {model.body(foot).name!r} has no collision mesh or box to take its sole from")
    P = np.vstack(pts)
    z0 = P[:, 2].min()
    low = P[P[:, 2] <= z0 + 0.005]
    if sole_frame is not None:
        origin = sole_frame[0].copy()
    else:
        origin = np.array([0.0, 0.0, z0])
    # x: the footprint's extent; y: the narrower of its back and front halves, so that the
    # rectangle lies inside the footprint of a tapered foot (corner points, a trapezoid)
    xm = 0.5 * (low[:, 0].min() + low[:, 0].max())
    halves = [h for h in (low[low[:, 0] < xm], low[low[:, 0] >= xm]) if len(h)]
    y_lo = max(h[:, 1].min() for h in halves)
    y_hi = min(h[:, 1].max() for h in halves)
    rect = np.array([low[:, 0].min() - origin[0], low[:, 0].max() - origin[0], y_lo - origin[1], y_hi - origin[1]])
    return origin, rect, float(z0)


def _on_moving_body(model: mujoco.MjModel, data: mujoco.MjData, link: str) -> tuple[str, list, list]:
    """(the nearest body at or above ``link`` that has a joint, ``link``'s position and
    orientation in it) at the kinematics of ``data``."""
    b = model.body(link).id
    a = b
    while model.body_jntnum[a] == 0 and model.body_parentid[a] > 0:
        a = int(model.body_parentid[a])
    Ra = data.xmat[a].reshape(3, 3)
    pos = Ra.T @ (data.xpos[b] - data.xpos[a])
    R = Ra.T @ data.xmat[b].reshape(3, 3)
    quat = np.empty(4)
    mujoco.mju_mat2Quat(quat, R.reshape(-1))
    return model.body(a).name, pos.tolist(), quat.tolist()


@functools.lru_cache(maxsize=8)
def zoo_robot_xml(name: str) -> str:
    """MJCF text of the zoo robot ``name`` alone (no floor), with its sensors and
    actuators: the input of both the simulated robot and the controllers' Pinocchio model."""
    return _build(name)[0]


def build_zoo_robot(name: str, params: "RobotParams | None" = None, with_floor: bool = False) -> mujoco.MjSpec:
    """A MuJoCo spec of the zoo robot ``name`` (plus, optionally, a floor) with the
    physical parameters ``params`` (:class:`~wbc_bench.robots.toro_like.RobotParams`:
    mass scale; per-group armature, damping, dry friction, else this module's rule;
    friction scale; command delay and torque lag of the torque actuators)."""
    from wbc_bench.robots.toro_like import RobotParams

    params = params or RobotParams()
    spec = mujoco.MjSpec.from_string(zoo_robot_xml(name))
    if params != RobotParams():
        _apply_params(name, spec, params)
    if with_floor:
        g = spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[5, 5, 0.1])
        g.contype, g.conaffinity = ROBOT_CONAFFINITY, ROBOT_CONTYPE
    return spec


def _apply_params(name: str, spec: mujoco.MjSpec, params: "RobotParams") -> None:
    facts = _build(name)[1]
    sc = params.mass_scale
    if sc != 1.0:
        for b in spec.bodies:
            if b.name == "world":
                continue
            b.mass = b.mass * sc
            b.inertia = np.asarray(b.inertia) * sc
    torque = set(facts["torque_joints"])
    for j in spec.joints:
        if j.name not in torque:
            continue
        g = joint_group(name, j.name)
        if params.armature is not None:
            j.armature = params.armature[g]
        if params.damping is not None:
            j.damping = [params.damping[g], 0.0, 0.0]
        f = params.frictionloss[g] if params.frictionloss is not None else FRICTION_FRACTION * facts["efforts"][j.name]
        j.frictionloss = f * params.friction_scale
    for a in spec.actuators:
        if a.name not in torque:
            continue
        if params.command_delay > 0.0:
            a.delay = params.command_delay
            a.nsample = int(round(params.command_delay / spec.option.timestep)) + 2
        if params.torque_time_constant > 0.0:
            a.dyntype = mujoco.mjtDyn.mjDYN_FILTEREXACT
            a.dynprm = [params.torque_time_constant] + [0.0] * 9


@functools.lru_cache(maxsize=8)
def _build(name: str) -> tuple[str, dict]:
    robot = _zoo(name)
    text, efforts = _urdf_text(robot)
    spec = mujoco.MjSpec.from_string(text)
    spec.modelname = name
    spec.compiler.degree = False
    spec.option.timestep = 0.001
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    base = spec.body(robot.base_link)
    if base is None:
        raise ValueError(f"{robot.urdf}: no link {robot.base_link!r}")
    for j in list(base.joints):
        if j.type == mujoco.mjtJoint.mjJNT_FREE:
            spec.delete(j)
    base.add_freejoint(name="root")
    # geoms: collision ones collide with the world only, visual ones never
    for g in spec.geoms:
        if g.contype == 0 and g.conaffinity == 0:
            g.group = 1
        else:
            g.contype, g.conaffinity = ROBOT_CONTYPE, ROBOT_CONAFFINITY
            g.group = 3
    joints = [j for j in spec.joints if j.type != mujoco.mjtJoint.mjJNT_FREE]
    passive = set(robot.passive)
    unknown = passive - {j.name for j in joints}
    if unknown:
        raise ValueError(f"{robot.name}: passive joints {sorted(unknown)} not in {robot.urdf}")
    torque_joints = [j.name for j in joints if j.name not in passive]
    missing = [n for n in torque_joints if n not in efforts]
    if missing:
        raise ValueError(f"{robot.urdf}: joints without an effort limit: {missing}")
    for j in joints:
        j.damping = [JOINT_DAMPING, 0.0, 0.0]
        j.armature = ARMATURE
        j.frictionloss = FRICTION_FRACTION * efforts.get(j.name, 0.0)
    # the zero configuration: foot geometry and the sole frames
    m0 = spec.compile()
    d0 = mujoco.MjData(m0)
    mujoco.mj_kinematics(m0, d0)
    soles = {}
    for k, side in enumerate(("left", "right")):
        foot = m0.body(robot.feet[k]).id
        sole_frame = None
        if robot.soles is not None:
            sb = m0.body(robot.soles[k]).id
            Rb = d0.xmat[foot].reshape(3, 3)
            sole_frame = (Rb.T @ (d0.xpos[sb] - d0.xpos[foot]), None)
        origin, rect, z0 = _sole_rectangle(m0, d0, foot, sole_frame)
        soles[side] = (origin, rect, z0)
    hands: dict[str, str] = {}
    for k, side in enumerate(("left", "right")):
        origin, rect, z0 = soles[side]
        foot = spec.body(robot.feet[k])
        sx, sy = (rect[1] - rect[0]) / 2, (rect[3] - rect[2]) / 2
        cx, cy = origin[0] + (rect[0] + rect[1]) / 2, origin[1] + (rect[2] + rect[3]) / 2
        thick = 0.005
        g = foot.add_geom(name=f"{side}_sole_geom", type=mujoco.mjtGeom.mjGEOM_BOX, size=[sx, sy, thick],
                          pos=[cx, cy, z0 + thick], rgba=[0.3, 0.3, 0.35, 1])
        g.contype, g.conaffinity, g.group = ROBOT_CONTYPE, ROBOT_CONAFFINITY, 0
        g.mass = 0.0  # inertia comes from the URDF's <inertial>
        g.density = 0.0
        for other in foot.geoms:  # the foot's own collision meshes: the sole box replaces them
            if other.name != g.name and other.group == 3:
                other.contype = other.conaffinity = 0
        foot.add_site(name=f"{side}_sole_site", pos=[origin[0], origin[1], z0], size=[0.01] * 3)
        foot.add_site(name=f"{side}_ft_site", pos=[0.0, 0.0, 0.0], size=[0.01] * 3)
        # the palm site on the hand's moving body (the nearest with a joint), at the hand link's
        # pose: Pinocchio's MJCF parser places a site of a jointless child body at that body's
        # own offset only, so sites go on jointed bodies
        body, pos, quat = _on_moving_body(m0, d0, robot.hands[k])
        hands[side] = body
        spec.body(body).add_site(name=f"{side}_palm_site", pos=pos, quat=quat, size=[0.01] * 3)
    body, pos, quat = _on_moving_body(m0, d0, robot.imu_link)
    spec.body(body).add_site(name="imu_site", pos=pos, quat=quat, size=[0.01] * 3)
    for jn in torque_joints:
        a = spec.add_actuator()
        a.name, a.target, a.trntype = jn, jn, mujoco.mjtTrn.mjTRN_JOINT
        a.gaintype, a.gainprm = mujoco.mjtGain.mjGAIN_FIXED, [1.0] + [0.0] * 9
        a.biastype = mujoco.mjtBias.mjBIAS_NONE
        a.ctrllimited, a.ctrlrange = mujoco.mjtLimited.mjLIMITED_TRUE, [-efforts[jn], efforts[jn]]
        a.forcelimited, a.forcerange = mujoco.mjtLimited.mjLIMITED_TRUE, [-efforts[jn], efforts[jn]]
    for jn in robot.passive:
        rng = m0.jnt_range[m0.joint(jn).id]
        a = spec.add_actuator()
        a.name, a.target, a.trntype = jn, jn, mujoco.mjtTrn.mjTRN_JOINT
        a.gaintype, a.gainprm = mujoco.mjtGain.mjGAIN_FIXED, [SERVO_KP] + [0.0] * 9
        a.biastype, a.biasprm = mujoco.mjtBias.mjBIAS_AFFINE, [0.0, -SERVO_KP, -SERVO_KD] + [0.0] * 7
        a.ctrllimited, a.ctrlrange = mujoco.mjtLimited.mjLIMITED_TRUE, [float(rng[0]), float(rng[1])]
        eff = efforts.get(jn, 10.0)
        a.forcelimited, a.forcerange = mujoco.mjtLimited.mjLIMITED_TRUE, [-eff, eff]
    S, O = mujoco.mjtSensor, mujoco.mjtObj

    def sensor(sname, stype, objtype, objname):
        s = spec.add_sensor()
        s.name, s.type, s.objtype, s.objname = sname, stype, objtype, objname

    all_joints = torque_joints + list(robot.passive)
    for jn in all_joints:
        sensor(f"jpos_{jn}", S.mjSENS_JOINTPOS, O.mjOBJ_JOINT, jn)
    for jn in all_joints:
        sensor(f"jvel_{jn}", S.mjSENS_JOINTVEL, O.mjOBJ_JOINT, jn)
    for jn in torque_joints:
        sensor(f"jtau_{jn}", S.mjSENS_ACTUATORFRC, O.mjOBJ_ACTUATOR, jn)
    sensor("imu_quat", S.mjSENS_FRAMEQUAT, O.mjOBJ_SITE, "imu_site")
    sensor("imu_gyro", S.mjSENS_GYRO, O.mjOBJ_SITE, "imu_site")
    sensor("imu_acc", S.mjSENS_ACCELEROMETER, O.mjOBJ_SITE, "imu_site")
    for side in ("left", "right"):
        sensor(f"{side}_ft_force", S.mjSENS_FORCE, O.mjOBJ_SITE, f"{side}_ft_site")
        sensor(f"{side}_ft_torque", S.mjSENS_TORQUE, O.mjOBJ_SITE, f"{side}_ft_site")
    sensor("priv_base_pos", S.mjSENS_FRAMEPOS, O.mjOBJ_XBODY, robot.base_link)
    sensor("priv_base_quat", S.mjSENS_FRAMEQUAT, O.mjOBJ_XBODY, robot.base_link)
    sensor("priv_base_linvel", S.mjSENS_FRAMELINVEL, O.mjOBJ_XBODY, robot.base_link)
    sensor("priv_base_angvel", S.mjSENS_FRAMEANGVEL, O.mjOBJ_XBODY, robot.base_link)
    sensor("priv_com_pos", S.mjSENS_SUBTREECOM, O.mjOBJ_BODY, robot.base_link)
    sensor("priv_com_vel", S.mjSENS_SUBTREELINVEL, O.mjOBJ_BODY, robot.base_link)
    xml = spec.to_xml()
    facts = {"torque_joints": tuple(torque_joints), "efforts": {k: efforts[k] for k in torque_joints},
             "soles": {s: (tuple(o), tuple(r)) for s, (o, r, _) in soles.items()}, "hands": hands}
    return xml, facts


def _nominal_posture(name: str, model: mujoco.MjModel) -> dict[str, float]:
    robot = _zoo(name)
    ref = _reference_posture(robot)
    if ref is None:
        ref = bent_knee_posture(model, robot)
    names = {model.joint(i).name for i in range(model.njnt)}
    return {k: v for k, v in ref.items() if k in names}


def zoo_stand_qpos(name: str, model: mujoco.MjModel, posture: Mapping[str, float] | None = None,
                   offset: Sequence[float] = (0.0, 0.0, 0.0)) -> np.ndarray:
    """``qpos`` of the robot ``name`` in ``posture`` (default: its nominal posture), base
    level, the lower sole at ``offset`` (other free bodies of a scene keep their ``qpos0``)."""
    posture = _nominal_posture(name, model) if posture is None else posture
    q = model.qpos0.copy()
    for jn, v in posture.items():
        q[model.jnt_qposadr[model.joint(jn).id]] = v
    r = model.jnt_qposadr[model.joint("root").id]
    q[r : r + 7] = [0, 0, 0, 1, 0, 0, 0]
    d = mujoco.MjData(model)
    d.qpos[:] = q
    mujoco.mj_kinematics(model, d)
    soles = [d.site_xpos[model.site(f"{s}_sole_site").id] for s in ("left", "right")]
    z = min(p[2] for p in soles)
    mid = 0.5 * (soles[0] + soles[1])
    q[r : r + 3] = np.asarray(offset, float) + [-mid[0], -mid[1], -z]
    return q


@functools.lru_cache(maxsize=8)
def zoo_robot_spec(name: str) -> RobotSpec:
    """The :class:`RobotSpec` of the zoo robot ``name``: joints, effort limits and sole
    rectangles from its files, f_min and friction as the thesis' (50 N feet, 20 N hands,
    mu 0.5)."""
    robot = _zoo(name)
    xml, facts = _build(name)
    model = mujoco.MjModel.from_xml_string(xml)
    frames = {}
    for k, side in enumerate(("left", "right")):
        _, rect = facts["soles"][side]
        frames[f"{side}_foot"] = ContactFrame(
            f"{side}_foot", f"{side}_sole_site", robot.feet[k], "rectangular", (rect[0], rect[1]), (rect[2], rect[3]),
            f_min=50.0, mu=0.5, geoms=(f"{side}_sole_geom",), role="sole")
        frames[f"{side}_hand"] = ContactFrame(
            f"{side}_hand", f"{side}_palm_site", facts["hands"][side], "point", f_min=20.0, mu=0.5, geoms=(),
            role="palm")
    tj = facts["torque_joints"]
    return RobotSpec(
        name=name,
        base_body=robot.base_link,
        joint_names=tj,
        passive_joint_names=tuple(robot.passive),
        tau_max=np.array([facts["efforts"][j] for j in tj]),
        nominal_posture=_nominal_posture(name, model),
        contact_frames=frames,
        interaction_frames=("left_hand", "right_hand", "left_foot", "right_foot"),
        default_support=("left_foot", "right_foot"),
        imu_site="imu_site",
        ft_sites={"left_foot": "left_ft_site", "right_foot": "right_ft_site"},
        mass=float(model.body_mass.sum()),
        end_effectors=("left_foot", "right_foot", "left_hand", "right_hand"),
        mjcf=xml,
    )


def robot_height(name: str) -> float:
    """Standing height (m, rounded to cm): the highest vertex of the robot's geometry
    (meshes; primitives: their bounding sphere) in the nominal posture, soles on z = 0."""
    model = mujoco.MjModel.from_xml_string(zoo_robot_xml(name))
    d = mujoco.MjData(model)
    d.qpos[:] = zoo_stand_qpos(name, model)
    mujoco.mj_forward(model, d)
    top = -np.inf
    for g in range(model.ngeom):
        R, p = d.geom_xmat[g].reshape(3, 3), d.geom_xpos[g]
        if model.geom_type[g] == mujoco.mjtGeom.mjGEOM_MESH:
            mid = model.geom_dataid[g]
            v = model.mesh_vert[model.mesh_vertadr[mid] : model.mesh_vertadr[mid] + model.mesh_vertnum[mid]]
            top = max(top, float((v @ R.T + p)[:, 2].max()))
        else:
            top = max(top, float(p[2] + model.geom_rbound[g]))
    return round(top, 2)
