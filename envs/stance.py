"""Stand postures on non-level support (shared by ``Slope-v0``, ``Ridge-v0``, ``RoughTerrain-v0``).

The default ``stand`` keyframe (:func:`wbc_bench.robots.toro_like.stand_qpos`) puts both soles flat
on level ground at the same height. On inclined or uneven support the legs must be
re-posed so that each sole lies *flat on its surface* at t = 0 (no initial penetration
or gap, no initial tilt transient). The posture used here keeps the pelvis upright and
each ankle vertically below its hip (in the leg's roll plane) and sets, per leg:

=================  ======  ==========================================================
field              unit    meaning
=================  ======  ==========================================================
``length``         m       vertical hip-pitch-axis to ankle distance; the pitch chain
                           is hip = -phi, knee = 2 phi, ankle = -phi + foot pitch with
                           cos phi = length / (THIGH + SHANK) (equal 0.4 m links, so
                           the ankle stays below the hip). Nominal: 0.8 cos 0.3.
``foot_pitch``     rad     foot rotation about y (through the ankle pitch joint)
``foot_roll``      rad     foot rotation about x, total (hip roll + ankle roll)
``hip_roll``       rad     part of ``foot_roll`` taken by the hip (abduction > 0 for the
                           left leg); only allowed with ``foot_pitch = 0``
=================  ======  ==========================================================

The foot orientation is then R = Ry(foot_pitch) Rx(foot_roll) (hip yaw 0), so the sole
normal is ``R e_z``. :func:`sole_poses` evaluates the sole sites by forward kinematics
of the robot-only model (MuJoCo), which the envs use to place their terrain through the
soles and the root so that the soles' midpoint is the stance origin.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Mapping

import mujoco
import numpy as np

from wbc_bench.robots.toro_like import JOINTS, SHANK, STAND_POSTURE, THIGH, build_robot_spec

__all__ = ["LegPose", "NOMINAL_LEG_LENGTH", "leg_joint_angles", "stand_posture", "sole_poses",
           "check_joint_limits", "stance_width_posture", "set_root_in_key", "foot_angles_for_normal", "use_exact_friction",
           "NOSLIP_ITERATIONS", "IMPRATIO"]

#: MuJoCo noslip iterations of the stairs' long quasi-static stance phases (see
#: :func:`use_exact_friction`).
NOSLIP_ITERATIONS = 2
#: ratio of frictional to normal constraint impedance (MuJoCo ``opt.impratio``) of the
#: scenes with a sustained tangential contact load (see :func:`use_exact_friction`).
IMPRATIO = 100.0

#: Hip-pitch-axis to ankle distance of the nominal ``stand`` posture (m).
NOMINAL_LEG_LENGTH = (THIGH + SHANK) * math.cos(-STAND_POSTURE["left_hip_pitch"])
_JOINT_RANGE = {j.name: j.range for j in JOINTS}


@dataclass(frozen=True)
class LegPose:
    """Pose of one leg relative to an upright pelvis (see the module docstring)."""

    length: float = NOMINAL_LEG_LENGTH
    foot_pitch: float = 0.0
    foot_roll: float = 0.0
    hip_roll: float = 0.0

    def __post_init__(self) -> None:
        if not (0.3 < self.length < THIGH + SHANK):
            raise ValueError(f"leg length={self.length:.4f} m outside (0.3, {THIGH + SHANK}) m")
        if self.hip_roll != 0.0 and self.foot_pitch != 0.0:
            raise ValueError("LegPose: hip_roll needs foot_pitch = 0 (the roll angles would not add up)")


def leg_joint_angles(side: str, pose: LegPose) -> dict[str, float]:
    """Joint angles (rad) of one leg for ``pose``."""
    phi = math.acos(pose.length / (THIGH + SHANK))
    return {
        f"{side}_hip_yaw": 0.0,
        f"{side}_hip_roll": pose.hip_roll,
        f"{side}_hip_pitch": -phi,
        f"{side}_knee": 2.0 * phi,
        f"{side}_ankle_pitch": -phi + pose.foot_pitch,
        f"{side}_ankle_roll": pose.foot_roll - pose.hip_roll,
    }


def stand_posture(left: LegPose, right: LegPose) -> dict[str, float]:
    """The full ``stand`` posture (arms as in :data:`STAND_POSTURE`) with these legs."""
    return {**STAND_POSTURE, **leg_joint_angles("left", left), **leg_joint_angles("right", right)}


def stance_width_posture(width: float) -> dict[str, float]:
    """The ``stand`` posture with level soles whose sites lie ``width`` apart (m): both
    hips abducted symmetrically (hip roll), the ankles rolled back so the soles stay level
    (:func:`leg_joint_angles`). The default width is the hips' spacing, 2 ``HIP_Y``."""
    def half_width(theta: float) -> float:
        p = stand_posture(LegPose(hip_roll=theta), LegPose(hip_roll=-theta))
        return float(sole_poses(p)["left"][0][1])

    target = 0.5 * width
    # secant on the hip-roll angle (the map is ~ (hip-to-sole height) sin(theta))
    t0, t1 = 0.0, 0.05
    y0, y1 = half_width(t0), half_width(t1)
    for _ in range(8):
        if abs(y1 - target) < 1e-7:
            break
        t0, t1 = t1, t1 + (target - y1) * (t1 - t0) / (y1 - y0)
        y0, y1 = y1, half_width(t1)
    posture = stand_posture(LegPose(hip_roll=t1), LegPose(hip_roll=-t1))
    check_joint_limits(posture, f"stance_width={width} m")
    return posture


def check_joint_limits(posture: Mapping[str, float], what: str, margin: float = 0.02) -> None:
    """Raise ``ValueError`` naming ``what`` if a joint of ``posture`` is outside its range."""
    for name, q in posture.items():
        if name not in _JOINT_RANGE:
            continue
        lo, hi = _JOINT_RANGE[name]
        if not (lo + margin <= q <= hi - margin):
            raise ValueError(f"{what}: the stand posture needs {name} = {q:.3f} rad, outside its range "
                             f"[{lo}, {hi}] rad (margin {margin})")


def foot_angles_for_normal(n: np.ndarray) -> tuple[float, float]:
    """(foot_pitch, foot_roll) such that Ry(pitch) Rx(roll) e_z = n (unit normal, n_z > 0)."""
    n = np.asarray(n, float) / np.linalg.norm(n)
    roll = math.asin(-n[1])
    pitch = math.atan2(n[0], n[2])
    return pitch, roll


@functools.lru_cache(maxsize=1)
def _robot_model() -> mujoco.MjModel:
    return build_robot_spec().compile()


def sole_poses(posture: Mapping[str, float], root_pos=(0.0, 0.0, 0.0)) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """World (position, rotation) of both sole sites, pelvis upright at ``root_pos``."""
    m = _robot_model()
    d = mujoco.MjData(m)
    for jn, val in posture.items():
        d.qpos[m.jnt_qposadr[m.joint(jn).id]] = val
    r = m.jnt_qposadr[m.joint("root").id]
    d.qpos[r : r + 3] = root_pos
    d.qpos[r + 3 : r + 7] = [1.0, 0.0, 0.0, 0.0]
    mujoco.mj_kinematics(m, d)
    out = {}
    for side in ("left", "right"):
        s = m.site(f"{side}_sole_site").id
        out[side] = (d.site_xpos[s].copy(), d.site_xmat[s].reshape(3, 3).copy())
    return out


def set_root_in_key(model: mujoco.MjModel, key: int, root_pos) -> None:
    """Set the robot's root position (upright) in keyframe ``key`` of ``model``."""
    r = model.jnt_qposadr[model.joint("root").id]
    model.key_qpos[key, r : r + 3] = root_pos
    model.key_qpos[key, r + 3 : r + 7] = [1.0, 0.0, 0.0, 0.0]


def use_exact_friction(model: mujoco.MjModel, noslip_iterations: int = 0, impratio: float | None = None) -> None:
    """Contact options of the scenes whose task is a sustained tangential contact load
    (the one place that sets them: quiet stance, pushes, slopes, the ridge, the platforms,
    the rocker, the body-sway plate, the stairs).

    * elliptic friction cones: MuJoCo's default pyramidal cone of condim 3 bounds
      |f_t1| + |f_t2| <= mu f_n in the contact's (arbitrarily oriented) tangent axes, so
      the effective Coulomb coefficient along the slope is between mu/sqrt(2) and mu
      depending on the collision pair's tangent frame — on the ridge a foot slipped at
      |f_t|/f_n = 0.354 with mu = 0.5 (measured);
    * ``impratio`` (default :data:`IMPRATIO` = 100 when no noslip iterations are asked
      for, else 1): MuJoCo's soft friction lets a loaded foot creep (~1 cm/s downhill on
      a 20 deg slope at |f_t|/f_n = 0.36 with mu = 1; 6 mm/s with elliptic cones alone,
      measured with ``pd_hold``); a frictional impedance 100 x the normal one makes the
      friction constraints "harder" without stiffening the normal contact and reduces the
      creep to 0.05-0.07 mm/s (impratio 10: 0.5-0.65 mm/s; a sole on the rocker board at
      its 15 deg stop under MCB: 0.04 mm/s). The alternative, noslip iterations
      (``noslip_iterations=2``: 0.01-0.03 mm/s), costs ~25 us more per physics step
      (1.54-1.65 x Stand-v0's raw step against 0.96-1.02 x with impratio 100, measured on
      Slope, Ridge and Rocker); the stairs use them (see ``envs/stairs.py``).
    """
    model.opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    model.opt.noslip_iterations = int(noslip_iterations)
    model.opt.impratio = float(impratio if impratio is not None else (IMPRATIO if noslip_iterations == 0 else 1.0))
