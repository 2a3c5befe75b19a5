"""A TORO-like torque-controlled humanoid, built from a Python spec with MuJoCo's MjSpec.

No public model of DLR's TORO exists, so this is a *TORO-like* robot: it keeps the
facts that the thesis (Henze 2019, ch. 5 and Table 5.1; Englsberger et al., "Overview
of the torque-controlled humanoid robot TORO", Humanoids 2014) states about the
hardware and fills the rest with anthropometric data:

* 76.4 kg, 1.74 m; 25 torque-controlled joints (legs 2 x 6, arms 2 x 6, one hip/torso
  joint about the vertical axis) plus 2 neck joints held by position servos;
* feet 0.21 m x 0.095 m with the CoP range p_x in [-0.08, 0.13] m, p_y in
  [-0.045, 0.045] m about the sole site (thesis 3.4.2 / 5.1); knee pads 0.03 m x 0.18 m
  on top of the shins (thesis 7.3.2, E15); hands as unilateral point contacts;
* elbow torque limit 40 Nm (thesis 6.5.3: ~100 N arm force).

Segment masses follow de Leva (1996), "Adjustments to Zatsiorsky-Seluyanov's segment
inertia parameters", J. Biomech. 29(9) (male: head 6.94 %, trunk 43.46 %, upper arm
2.71 %, forearm 1.62 %, hand 0.61 %, thigh 14.16 %, shank 4.33 %, foot 1.37 %), scaled to
76.4 kg. Segment lengths are rounded from Drillis & Contini (1966) proportions of a
1.74 m stature (thigh/shank 0.40 m, upper arm 0.30 m, forearm 0.26 m) and adjusted to
TORO's larger ankle height (0.09 m). Torque limits other than the elbow are estimates
for DLR ILM/harmonic-drive joints of TORO's size (documented in :data:`JOINTS`).
Segment inertias are those of solid boxes/cylinders of the segment's size and mass.

The module exposes

* :func:`add_robot` / :func:`build_robot_spec`: the MuJoCo model (robot only, or into a
  scene spec), with sensors, actuators and the ``stand`` keyframe;
* the :class:`~wbc_bench.wbc.robot_spec.RobotSpec` (:func:`toro_like_spec`): what controllers need to know (contact
  frames with their contact geometry, interaction frames, torque limits, nominal
  posture), so that no controller hard-codes body names.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal, Mapping

import functools
import math
from typing import TYPE_CHECKING

import mujoco
import numpy as np

from wbc_bench.wbc.robot_spec import ContactFrame, RobotSpec

if TYPE_CHECKING:
    from wbc_bench.wbc.model import RobotModel

__all__ = [
    "stand_configuration",
    "JointDef",
    "JOINTS",
    "NECK_JOINTS",
    "RobotParams",
    "add_robot",
    "build_robot_spec",
    "robot_xml",
    "toro_like_spec",
    "STAND_POSTURE",
    "stand_qpos",
    "add_robot_sensors_actuators",
]

# Geometry constants (m) -----------------------------------------------------
ANKLE_HEIGHT = 0.09  # ankle joint centre above the sole
THIGH = 0.40
SHANK = 0.40
HIP_Y = 0.10  # lateral offset of the hip joints (feet 0.2 m apart)
HIP_Z = -0.10  # hip joints below the pelvis origin
WAIST_Z = 0.08  # torso (waist) joint above the pelvis origin
SHOULDER_Y = 0.21
SHOULDER_Z = 0.40  # above the waist joint
NECK_Z = 0.47
UPPER_ARM = 0.30
FOREARM = 0.26
FOOT_LENGTH = 0.21
FOOT_WIDTH = 0.095
FOOT_THICKNESS = 0.03
SOLE_PX = (-0.08, 0.13)  # CoP range along the sole x axis, thesis 3.4.2
SOLE_PY = (-0.045, 0.045)
KNEE_PAD = (0.03, 0.18)  # width x length (thesis E15)

#: Total mass of TORO (thesis ch. 5), kg.
TORO_MASS = 76.4
#: Height of TORO, m.
TORO_HEIGHT = 1.74

# Collision groups: robot geoms collide with the world/scene (bit 1) but not with
# each other; scene objects use contype = conaffinity = 3 (collide with everything).
ROBOT_CONTYPE, ROBOT_CONAFFINITY = 2, 1
WORLD_CONTYPE, WORLD_CONAFFINITY = 1, 2


@dataclass(frozen=True)
class JointDef:
    """One torque-controlled joint: name, axis in its body frame, range (rad), limits.

    ``tau_max`` is the torque limit (Nm) used by the actuator ctrl range and by the
    controllers' torque-limit constraint (thesis 6.14). ``group`` selects the default
    armature/damping/friction of :class:`RobotParams`.
    """

    name: str
    axis: tuple[float, float, float]
    range: tuple[float, float]
    tau_max: float
    group: Literal["leg", "arm", "wrist", "torso"]


def _leg(side: str) -> list[JointDef]:
    s = 1.0 if side == "left" else -1.0
    roll = (-0.5, 0.8) if s > 0 else (-0.8, 0.5)
    yaw = (-0.6, 0.8) if s > 0 else (-0.8, 0.6)
    aroll = (-0.4, 0.6) if s > 0 else (-0.6, 0.4)
    return [
        JointDef(f"{side}_hip_yaw", (0, 0, 1), yaw, 60.0, "leg"),
        JointDef(f"{side}_hip_roll", (1, 0, 0), roll, 176.0, "leg"),
        JointDef(f"{side}_hip_pitch", (0, 1, 0), (-2.0, 0.7), 176.0, "leg"),
        JointDef(f"{side}_knee", (0, 1, 0), (0.0, 2.4), 176.0, "leg"),
        JointDef(f"{side}_ankle_pitch", (0, 1, 0), (-1.0, 0.8), 130.0, "leg"),
        JointDef(f"{side}_ankle_roll", (1, 0, 0), aroll, 60.0, "leg"),
    ]


def _arm(side: str) -> list[JointDef]:
    s = 1.0 if side == "left" else -1.0
    roll = (-0.5, 2.6) if s > 0 else (-2.6, 0.5)
    yaw = (-2.6, 2.6)
    return [
        JointDef(f"{side}_shoulder_pitch", (0, 1, 0), (-3.0, 1.2), 100.0, "arm"),
        JointDef(f"{side}_shoulder_roll", (1, 0, 0), roll, 100.0, "arm"),
        JointDef(f"{side}_shoulder_yaw", (0, 0, 1), yaw, 60.0, "arm"),
        # elbow axis -y: positive angle = flexion (forearm forward/up)
        JointDef(f"{side}_elbow", (0, -1, 0), (0.0, 2.4), 40.0, "arm"),
        JointDef(f"{side}_wrist_yaw", (0, 0, 1), (-2.6, 2.6), 20.0, "wrist"),
        JointDef(f"{side}_wrist_pitch", (0, 1, 0), (-1.4, 1.4), 20.0, "wrist"),
    ]


#: The 25 torque-controlled joints in kinematic (depth-first) order, which is also the
#: actuator order and the order of the action vector.
JOINTS: tuple[JointDef, ...] = tuple(
    _leg("left")
    + _leg("right")
    + [JointDef("torso_yaw", (0, 0, 1), (-1.0, 1.0), 60.0, "torso")]
    + _arm("left")
    + _arm("right")
)
#: Neck joints (position servos, not part of the action).
NECK_JOINTS: tuple[tuple[str, tuple[float, float, float], tuple[float, float]], ...] = (
    ("neck_yaw", (0, 0, 1), (-1.2, 1.2)),
    ("neck_pitch", (0, 1, 0), (-0.6, 0.9)),
)

#: The nominal ``stand`` posture (rad): feet 0.2 m apart, knees bent 0.6 rad, arms
#: slightly abducted with bent elbows. Joints not listed are 0.
STAND_POSTURE: dict[str, float] = {
    "left_hip_pitch": -0.3,
    "left_knee": 0.6,
    "left_ankle_pitch": -0.3,
    "right_hip_pitch": -0.3,
    "right_knee": 0.6,
    "right_ankle_pitch": -0.3,
    "left_shoulder_pitch": 0.1,
    "left_shoulder_roll": 0.2,
    "left_elbow": 0.5,
    "right_shoulder_pitch": 0.1,
    "right_shoulder_roll": -0.2,
    "right_elbow": 0.5,
}


@dataclass
class RobotParams:
    """Configurable physical parameters of the TORO-like robot.

    Attributes:
        mass_scale: multiplies every link mass and inertia (robustness studies: the
            controllers' model can keep the nominal mass).
        armature: reflected rotor inertia per joint group (kg m^2).
        damping: viscous joint damping per joint group (N m s/rad).
        frictionloss: dry joint friction per joint group (N m).
        friction_scale: multiplies ``frictionloss`` (robustness kwarg of the envs).
        neck_kp, neck_kd: gains of the neck position servos (N m/rad, N m s/rad).
        command_delay: seconds until a torque joint's command acts (MuJoCo actuator
            ``delay``, zero-order hold; 0: the same physics step). A hardware profile's
            (:mod:`wbc_bench.envs.hardware`).
        torque_time_constant: time constant (s) of a first-order lag from a torque
            joint's command to its torque (MuJoCo ``filterexact`` dynamics; 0: none).
    """

    mass_scale: float = 1.0
    armature: Mapping[str, float] = field(
        default_factory=lambda: {"leg": 0.10, "torso": 0.10, "arm": 0.05, "wrist": 0.01}
    )
    damping: Mapping[str, float] = field(
        default_factory=lambda: {"leg": 0.5, "torso": 0.5, "arm": 0.2, "wrist": 0.05}
    )
    frictionloss: Mapping[str, float] = field(
        default_factory=lambda: {"leg": 0.3, "torso": 0.3, "arm": 0.1, "wrist": 0.05}
    )
    friction_scale: float = 1.0
    neck_kp: float = 50.0
    neck_kd: float = 2.0
    command_delay: float = 0.0
    torque_time_constant: float = 0.0

    def __post_init__(self) -> None:
        if not (0.5 <= self.mass_scale <= 2.0):
            raise ValueError(f"mass_scale={self.mass_scale} outside [0.5, 2.0]")
        if self.friction_scale < 0:
            raise ValueError(f"friction_scale={self.friction_scale} must be >= 0")
        for name in ("command_delay", "torque_time_constant"):
            v = getattr(self, name)
            if not (math.isfinite(v) and 0.0 <= v <= 0.1):
                raise ValueError(f"{name}={v} s outside [0, 0.1]")


# --------------------------------------------------------------------------- inertia
def _box_inertia(m: float, sx: float, sy: float, sz: float) -> list[float]:
    """Principal inertia of a solid box with full side lengths s (kg m^2)."""
    return [m * (sy**2 + sz**2) / 12, m * (sx**2 + sz**2) / 12, m * (sx**2 + sy**2) / 12]


def _cyl_inertia(m: float, r: float, h: float) -> list[float]:
    """Principal inertia of a solid cylinder along z (kg m^2)."""
    ixx = m * (3 * r**2 + h**2) / 12
    return [ixx, ixx, m * r**2 / 2]


def _set_inertial(body, mass: float, pos, inertia, scale: float) -> None:
    body.explicitinertial = True
    body.mass = mass * scale
    body.ipos = list(pos)
    body.inertia = [i * scale for i in inertia]


def _geom(body, name: str, gtype, size, pos=(0, 0, 0), quat=None, rgba=(0.7, 0.7, 0.75, 1), fromto=None):
    g = body.add_geom()
    g.name = name
    g.type = gtype
    g.size = list(size) + [0.0] * (3 - len(size))
    if fromto is not None:
        g.fromto = list(fromto)
    else:
        g.pos = list(pos)
    if quat is not None:
        g.quat = list(quat)
    g.rgba = list(rgba)
    g.contype = ROBOT_CONTYPE
    g.conaffinity = ROBOT_CONAFFINITY
    g.condim = 3
    g.friction = [1.0, 0.005, 0.0001]
    return g


def _site(body, name: str, pos, quat=(1, 0, 0, 0), size=0.01):
    s = body.add_site()
    s.name = name
    s.pos = list(pos)
    s.quat = list(quat)
    s.size = [size, size, size]
    s.rgba = [1, 0.2, 0.2, 0.6]
    return s


#: Quaternion (w,x,y,z) of a +90 deg rotation about y: site z = body +x, site x = body -z.
_RY90 = (np.sqrt(0.5), 0.0, np.sqrt(0.5), 0.0)
#: A -90 deg rotation about y: site z = body -x, site x = body +z.
_RYM90 = (np.sqrt(0.5), 0.0, -np.sqrt(0.5), 0.0)

# de Leva (1996) male fractions x 76.4 kg, split into the links of each segment.
_M = {
    "pelvis": 11.2,  # lower trunk incl. hip housings
    "torso": 21.88,  # middle + upper trunk incl. electronics
    "neck_link": 0.6,
    "head": 4.7,
    "hip_yaw_link": 0.9,
    "hip_roll_link": 0.9,
    "thigh": 9.02,
    "shank": 3.01,
    "ankle_link": 0.3,
    "foot": 1.05,
    "shoulder_pitch_link": 0.4,
    "shoulder_roll_link": 0.4,
    "upper_arm": 1.27,
    "forearm": 1.04,
    "wrist_link": 0.2,
    "hand": 0.47,
}


def _add_joint(body, jd: JointDef, params: RobotParams) -> None:
    j = body.add_joint()
    j.name = jd.name
    j.type = mujoco.mjtJoint.mjJNT_HINGE
    j.axis = list(jd.axis)
    j.range = list(jd.range)
    j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
    j.armature = params.armature[jd.group]
    j.damping = [params.damping[jd.group], 0.0, 0.0]
    j.frictionloss = params.frictionloss[jd.group] * params.friction_scale


def _add_leg(pelvis, side: str, params: RobotParams, sc: float) -> None:
    s = 1.0 if side == "left" else -1.0
    jd = {j.name.removeprefix(side + "_"): j for j in JOINTS if j.name.startswith(side + "_")}
    yaw = pelvis.add_body(name=f"{side}_hip_yaw_link", pos=[0, s * HIP_Y, HIP_Z])
    _add_joint(yaw, jd["hip_yaw"], params)
    _set_inertial(yaw, _M["hip_yaw_link"], (0, 0, 0.02), _cyl_inertia(_M["hip_yaw_link"], 0.05, 0.06), sc)
    roll = yaw.add_body(name=f"{side}_hip_roll_link")
    _add_joint(roll, jd["hip_roll"], params)
    _set_inertial(roll, _M["hip_roll_link"], (0, 0, 0), _box_inertia(_M["hip_roll_link"], 0.1, 0.08, 0.08), sc)
    thigh = roll.add_body(name=f"{side}_thigh")
    _add_joint(thigh, jd["hip_pitch"], params)
    _set_inertial(thigh, _M["thigh"], (0, 0, -0.17), _cyl_inertia(_M["thigh"], 0.07, THIGH), sc)
    _geom(thigh, f"{side}_thigh_geom", mujoco.mjtGeom.mjGEOM_CAPSULE, [0.06], fromto=[0, 0, -0.05, 0, 0, -THIGH + 0.04])
    shank = thigh.add_body(name=f"{side}_shank", pos=[0, 0, -THIGH])
    _add_joint(shank, jd["knee"], params)
    _set_inertial(shank, _M["shank"], (0, 0, -0.16), _cyl_inertia(_M["shank"], 0.05, SHANK), sc)
    _geom(shank, f"{side}_shank_geom", mujoco.mjtGeom.mjGEOM_CAPSULE, [0.045], fromto=[0, 0, -0.04, 0, 0, -SHANK + 0.06])
    # knee pad: 0.03 m (y) x 0.18 m (along the shin) on the front of the shank, 1 cm proud of
    # the shank's capsule; the site on its face, z into the shin (the contact frame's
    # convention: from the surface into the robot), x up the shin towards the knee
    pad_x, pad_z = 0.05, -0.13
    _geom(shank, f"{side}_knee_pad", mujoco.mjtGeom.mjGEOM_BOX, [0.005, KNEE_PAD[0] / 2, KNEE_PAD[1] / 2],
          pos=(pad_x, 0, pad_z), rgba=(0.2, 0.2, 0.2, 1))
    _site(shank, f"{side}_knee_site", (pad_x + 0.005, 0, pad_z), _RYM90)
    ankle = shank.add_body(name=f"{side}_ankle_link", pos=[0, 0, -SHANK])
    _add_joint(ankle, jd["ankle_pitch"], params)
    _set_inertial(ankle, _M["ankle_link"], (0, 0, 0), _box_inertia(_M["ankle_link"], 0.06, 0.06, 0.06), sc)
    aroll = ankle.add_body(name=f"{side}_ankle_roll_link")
    _add_joint(aroll, jd["ankle_roll"], params)
    _set_inertial(aroll, 0.05, (0, 0, -0.02), _box_inertia(0.05, 0.05, 0.05, 0.02), sc)
    # The foot is welded to the ankle-roll link through the 6-axis F/T sensor.
    foot = aroll.add_body(name=f"{side}_foot", pos=[0, 0, -0.04])
    _set_inertial(foot, _M["foot"], (0.025, 0, -0.03), _box_inertia(_M["foot"], FOOT_LENGTH, FOOT_WIDTH, 0.04), sc)
    zs = -(ANKLE_HEIGHT - 0.04)  # sole height in the foot frame
    _geom(foot, f"{side}_foot_geom", mujoco.mjtGeom.mjGEOM_BOX,
          [FOOT_LENGTH / 2, FOOT_WIDTH / 2, FOOT_THICKNESS / 2],
          pos=(sum(SOLE_PX) / 2, 0, zs + FOOT_THICKNESS / 2), rgba=(0.25, 0.25, 0.3, 1))
    _site(foot, f"{side}_ft_site", (0, 0, 0))
    _site(foot, f"{side}_sole_site", (0, 0, zs))


def _add_arm(torso, side: str, params: RobotParams, sc: float) -> None:
    s = 1.0 if side == "left" else -1.0
    jd = {j.name.removeprefix(side + "_"): j for j in JOINTS if j.name.startswith(side + "_")}
    sp = torso.add_body(name=f"{side}_shoulder_pitch_link", pos=[0, s * SHOULDER_Y, SHOULDER_Z])
    _add_joint(sp, jd["shoulder_pitch"], params)
    _set_inertial(sp, _M["shoulder_pitch_link"], (0, 0, 0), _box_inertia(_M["shoulder_pitch_link"], 0.08, 0.08, 0.08), sc)
    sr = sp.add_body(name=f"{side}_shoulder_roll_link")
    _add_joint(sr, jd["shoulder_roll"], params)
    _set_inertial(sr, _M["shoulder_roll_link"], (0, 0, -0.03), _box_inertia(_M["shoulder_roll_link"], 0.08, 0.08, 0.08), sc)
    ua = sr.add_body(name=f"{side}_upper_arm")
    _add_joint(ua, jd["shoulder_yaw"], params)
    _set_inertial(ua, _M["upper_arm"], (0, 0, -0.14), _cyl_inertia(_M["upper_arm"], 0.045, UPPER_ARM), sc)
    _geom(ua, f"{side}_upper_arm_geom", mujoco.mjtGeom.mjGEOM_CAPSULE, [0.045], fromto=[0, 0, -0.05, 0, 0, -UPPER_ARM + 0.04])
    fa = ua.add_body(name=f"{side}_forearm", pos=[0, 0, -UPPER_ARM])
    _add_joint(fa, jd["elbow"], params)
    _set_inertial(fa, _M["forearm"], (0, 0, -0.12), _cyl_inertia(_M["forearm"], 0.04, FOREARM), sc)
    _geom(fa, f"{side}_forearm_geom", mujoco.mjtGeom.mjGEOM_CAPSULE, [0.04], fromto=[0, 0, -0.04, 0, 0, -FOREARM + 0.03])
    wr = fa.add_body(name=f"{side}_wrist_link", pos=[0, 0, -FOREARM])
    _add_joint(wr, jd["wrist_yaw"], params)
    _set_inertial(wr, _M["wrist_link"], (0, 0, 0), _cyl_inertia(_M["wrist_link"], 0.035, 0.04), sc)
    hand = wr.add_body(name=f"{side}_hand")
    _add_joint(hand, jd["wrist_pitch"], params)
    _set_inertial(hand, _M["hand"], (0, 0, -0.08), _box_inertia(_M["hand"], 0.04, 0.09, 0.16), sc)
    _geom(hand, f"{side}_hand_geom", mujoco.mjtGeom.mjGEOM_BOX, [0.02, 0.045, 0.08], pos=(0, 0, -0.08), rgba=(0.3, 0.3, 0.35, 1))
    # palm: outward normal -x of the hand; site z points into the hand (+x), like the sole.
    _site(hand, f"{side}_palm_site", (-0.02, 0, -0.08), _RY90)


def add_robot(parent, params: RobotParams | None = None, pos=(0.0, 0.0, 0.99), name_prefix: str = ""):
    """Add the TORO-like robot (bodies, joints, geoms, sites) under ``parent``.

    ``parent`` is an ``MjSpec`` body (normally the worldbody). The root body is
    ``pelvis`` with a free joint ``root``. Returns the pelvis ``MjsBody``. Sensors and
    actuators are added by :func:`add_robot_sensors_actuators` (they live on the spec).
    """
    if name_prefix:
        raise NotImplementedError("name prefixes are not supported yet")
    params = params or RobotParams()
    sc = params.mass_scale
    pelvis = parent.add_body(name="pelvis", pos=list(pos))
    pelvis.add_freejoint(name="root")
    _set_inertial(pelvis, _M["pelvis"], (0, 0, -0.02), _box_inertia(_M["pelvis"], 0.18, 0.30, 0.16), sc)
    _geom(pelvis, "pelvis_geom", mujoco.mjtGeom.mjGEOM_BOX, [0.09, 0.15, 0.08], pos=(0, 0, -0.02))
    _site(pelvis, "pelvis_site", (0, 0, 0))
    _add_leg(pelvis, "left", params, sc)
    _add_leg(pelvis, "right", params, sc)
    torso = pelvis.add_body(name="torso", pos=[0, 0, WAIST_Z])
    _add_joint(torso, next(j for j in JOINTS if j.name == "torso_yaw"), params)
    _set_inertial(torso, _M["torso"], (-0.02, 0, 0.22), _box_inertia(_M["torso"], 0.22, 0.34, 0.45), sc)
    _geom(torso, "torso_geom", mujoco.mjtGeom.mjGEOM_BOX, [0.11, 0.17, 0.2], pos=(-0.02, 0, 0.24))
    _site(torso, "imu_site", (0, 0, 0.30))
    _add_arm(torso, "left", params, sc)
    _add_arm(torso, "right", params, sc)
    neck = torso.add_body(name="neck_link", pos=[0, 0, NECK_Z])
    for jname, axis, rng in NECK_JOINTS[:1]:
        j = neck.add_joint(name=jname, axis=list(axis), range=list(rng))
        j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        j.armature, j.damping = 0.01, [0.1, 0.0, 0.0]
    _set_inertial(neck, _M["neck_link"], (0, 0, 0.03), _cyl_inertia(_M["neck_link"], 0.04, 0.06), sc)
    head = neck.add_body(name="head", pos=[0, 0, 0.05])
    jname, axis, rng = NECK_JOINTS[1]
    j = head.add_joint(name=jname, axis=list(axis), range=list(rng))
    j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
    j.armature, j.damping = 0.01, [0.1, 0.0, 0.0]
    _set_inertial(head, _M["head"], (0.02, 0, 0.05), _box_inertia(_M["head"], 0.2, 0.18, 0.22), sc)
    _geom(head, "head_geom", mujoco.mjtGeom.mjGEOM_SPHERE, [0.10], pos=(0.02, 0, 0.05))
    return pelvis


def add_robot_sensors_actuators(spec: mujoco.MjSpec, params: RobotParams | None = None) -> None:
    """Add motors (one per torque-controlled joint), neck servos and the robot's sensors.

    Sensors, in this order (names are the keys of the observation dict):
    ``jpos_<joint>``/``jvel_<joint>`` for all 27 joints, ``jtau_<joint>`` (actuator
    torque) for the 25 torque joints, ``imu_quat``, ``imu_gyro``, ``imu_acc`` at the chest
    IMU, and ``<side>_ft_force`` / ``<side>_ft_torque`` between each ankle and foot; then
    the privileged ground truth ``priv_base_pos/quat/linvel/angvel`` of the pelvis (world
    frame) and ``priv_com_pos/vel``.
    """
    params = params or RobotParams()
    for jd in JOINTS:
        a = spec.add_actuator()
        a.name = jd.name
        a.target = jd.name
        a.trntype = mujoco.mjtTrn.mjTRN_JOINT
        a.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        a.gainprm = [1.0] + [0.0] * 9
        a.biastype = mujoco.mjtBias.mjBIAS_NONE
        a.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        a.ctrlrange = [-jd.tau_max, jd.tau_max]
        a.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        a.forcerange = [-jd.tau_max, jd.tau_max]
        if params.command_delay > 0.0:  # the command of physics step k acts from step k + delay / dt
            a.delay = params.command_delay
            a.nsample = int(round(params.command_delay / spec.option.timestep)) + 2
        if params.torque_time_constant > 0.0:  # act: the lagged torque, exact for a held command
            a.dyntype = mujoco.mjtDyn.mjDYN_FILTEREXACT
            a.dynprm = [params.torque_time_constant] + [0.0] * 9
    for jname, _, rng in NECK_JOINTS:
        a = spec.add_actuator()
        a.name = jname
        a.target = jname
        a.trntype = mujoco.mjtTrn.mjTRN_JOINT
        a.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        a.gainprm = [params.neck_kp] + [0.0] * 9
        a.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        a.biasprm = [0.0, -params.neck_kp, -params.neck_kd] + [0.0] * 7
        a.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
        a.ctrlrange = list(rng)
        a.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        a.forcerange = [-10.0, 10.0]

    def sensor(name, stype, objtype, objname):
        s = spec.add_sensor()
        s.name = name
        s.type = stype
        s.objtype = objtype
        s.objname = objname

    S, O = mujoco.mjtSensor, mujoco.mjtObj
    all_joints = [j.name for j in JOINTS] + [n for n, _, _ in NECK_JOINTS]
    for jn in all_joints:
        sensor(f"jpos_{jn}", S.mjSENS_JOINTPOS, O.mjOBJ_JOINT, jn)
    for jn in all_joints:
        sensor(f"jvel_{jn}", S.mjSENS_JOINTVEL, O.mjOBJ_JOINT, jn)
    for jd in JOINTS:
        sensor(f"jtau_{jd.name}", S.mjSENS_ACTUATORFRC, O.mjOBJ_ACTUATOR, jd.name)
    sensor("imu_quat", S.mjSENS_FRAMEQUAT, O.mjOBJ_SITE, "imu_site")
    sensor("imu_gyro", S.mjSENS_GYRO, O.mjOBJ_SITE, "imu_site")
    sensor("imu_acc", S.mjSENS_ACCELEROMETER, O.mjOBJ_SITE, "imu_site")
    for side in ("left", "right"):
        sensor(f"{side}_ft_force", S.mjSENS_FORCE, O.mjOBJ_SITE, f"{side}_ft_site")
        sensor(f"{side}_ft_torque", S.mjSENS_TORQUE, O.mjOBJ_SITE, f"{side}_ft_site")
    # privileged (ground-truth) state: not part of the robot's sensors, opt-in in the envs
    sensor("priv_base_pos", S.mjSENS_FRAMEPOS, O.mjOBJ_XBODY, "pelvis")
    sensor("priv_base_quat", S.mjSENS_FRAMEQUAT, O.mjOBJ_XBODY, "pelvis")
    sensor("priv_base_linvel", S.mjSENS_FRAMELINVEL, O.mjOBJ_XBODY, "pelvis")
    sensor("priv_base_angvel", S.mjSENS_FRAMEANGVEL, O.mjOBJ_XBODY, "pelvis")
    sensor("priv_com_pos", S.mjSENS_SUBTREECOM, O.mjOBJ_BODY, "pelvis")
    sensor("priv_com_vel", S.mjSENS_SUBTREELINVEL, O.mjOBJ_BODY, "pelvis")


def stand_qpos(model: mujoco.MjModel, offset=(0.0, 0.0, 0.0), posture: Mapping[str, float] | None = None) -> np.ndarray:
    """The ``stand`` configuration for ``model``: nominal posture, soles at z = offset[2].

    ``posture`` (default :data:`STAND_POSTURE`) gives the joint angles; the legs' pitch
    angles must keep the soles flat (hip + knee + ankle pitch = 0). Other free bodies of
    a scene keep their ``qpos0``.
    """
    posture = STAND_POSTURE if posture is None else posture
    q = model.qpos0.copy()
    for jn, val in posture.items():
        q[model.jnt_qposadr[model.joint(jn).id]] = val
    r = model.jnt_qposadr[model.joint("root").id]
    c = np.cos(posture.get("left_hip_pitch", 0.0))
    ck = np.cos(posture.get("left_hip_pitch", 0.0) + posture.get("left_knee", 0.0))
    q[r : r + 3] = np.asarray(offset, float) + [0.0, 0.0, -HIP_Z + THIGH * c + SHANK * ck + ANKLE_HEIGHT]
    q[r + 3 : r + 7] = [1.0, 0.0, 0.0, 0.0]
    return q


def build_robot_spec(params: RobotParams | None = None, with_floor: bool = False) -> mujoco.MjSpec:
    """A spec of the robot alone (plus, optionally, a floor).

    The spec is round-tripped through its MJCF text, so that MuJoCo and Pinocchio
    (which reads :func:`robot_xml`) see bit-identical numbers.
    """
    spec = mujoco.MjSpec.from_string(_raw_robot_spec(params).to_xml())
    if with_floor:
        g = spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[5, 5, 0.1])
        g.contype, g.conaffinity = WORLD_CONTYPE, WORLD_CONAFFINITY
    return spec


def _raw_robot_spec(params: RobotParams | None = None) -> mujoco.MjSpec:
    params = params or RobotParams()
    spec = mujoco.MjSpec()
    spec.modelname = "toro_like"
    spec.compiler.degree = False
    spec.option.timestep = 0.001
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    add_robot(spec.worldbody, params)
    add_robot_sensors_actuators(spec, params)
    return spec


def robot_xml(params: RobotParams | None = None) -> str:
    """MJCF text of the robot alone (no floor) — the input of the Pinocchio model."""
    if params is None or params == RobotParams():
        return _nominal_robot_xml()
    return _raw_robot_spec(params).to_xml()


@functools.lru_cache(maxsize=1)
def _nominal_robot_xml() -> str:
    return _raw_robot_spec(RobotParams()).to_xml()


def stand_configuration(model: "RobotModel") -> np.ndarray:
    """Pinocchio configuration of the ``stand`` posture (base at its stand height) for a
    :class:`~wbc_bench.wbc.model.RobotModel` of the TORO-like robot."""
    mj = build_robot_spec().compile()
    model.bind_mujoco(mj)
    return model.q_from_mujoco(stand_qpos(mj))


def toro_like_spec(params: RobotParams | None = None) -> RobotSpec:
    """The :class:`RobotSpec` of the TORO-like robot (nominal, i.e. for the controllers)."""
    del params  # the spec describes the nominal robot the controllers believe in
    frames = {}
    for side in ("left", "right"):
        frames[f"{side}_foot"] = ContactFrame(
            f"{side}_foot", f"{side}_sole_site", f"{side}_foot", "rectangular",
            SOLE_PX, SOLE_PY, f_min=50.0, mu=0.5, geoms=(f"{side}_foot_geom",), role="sole")
        frames[f"{side}_knee"] = ContactFrame(
            f"{side}_knee", f"{side}_knee_site", f"{side}_shank", "rectangular",
            (-KNEE_PAD[1] / 2, KNEE_PAD[1] / 2), (-KNEE_PAD[0] / 2, KNEE_PAD[0] / 2),
            f_min=50.0, mu=0.5, geoms=(f"{side}_knee_pad",), role="knee_pad")  # f_min: thesis 7.3.2
        frames[f"{side}_hand"] = ContactFrame(
            f"{side}_hand", f"{side}_palm_site", f"{side}_hand", "point", f_min=20.0, mu=0.5,
            geoms=(f"{side}_hand_geom",), role="palm")
    names = tuple(j.name for j in JOINTS)
    passive = tuple(n for n, _, _ in NECK_JOINTS)
    return RobotSpec(
        name="toro_like",
        base_body="pelvis",
        joint_names=names,
        passive_joint_names=passive,
        tau_max=np.array([j.tau_max for j in JOINTS]),
        nominal_posture=dict(STAND_POSTURE),
        contact_frames=frames,
        interaction_frames=("left_hand", "right_hand", "left_foot", "right_foot"),
        default_support=("left_foot", "right_foot"),
        imu_site="imu_site",
        ft_sites={"left_foot": "left_ft_site", "right_foot": "right_ft_site"},
        mass=TORO_MASS,
        end_effectors=("left_foot", "right_foot", "left_hand", "right_hand"),
        mjcf=robot_xml(),
    )
