"""The actuators and sensors every simulated robot carries (one implementation for the
TORO-like builder and the zoo's URDF builder).

Actuators: one torque motor per torque-controlled joint (ctrl and force range +-tau_max;
optionally the hardware profile's command delay and first-order torque lag), then one
position servo per passive joint. Sensors, in this order (their names are the keys of the
envs' observation slices): ``jpos_<joint>``/``jvel_<joint>`` of every joint (torque joints
first), ``jtau_<joint>`` (actuator torque) of the torque joints, ``imu_quat``,
``imu_gyro``, ``imu_acc`` at the site ``imu_site``, ``<side>_ft_force``/``<side>_ft_torque``
at ``<side>_ft_site`` (ankle F/T), then the privileged ground truth
``priv_base_pos/quat/linvel/angvel`` of the base body (world frame) and
``priv_com_pos/vel``.
"""

from __future__ import annotations

from typing import Sequence

import mujoco

__all__ = ["add_torque_motor", "apply_actuator_dynamics", "add_servo", "add_robot_sensors"]


def apply_actuator_dynamics(a: "mujoco.MjsActuator", command_delay: float, torque_time_constant: float,
                            timestep: float) -> None:
    """A torque motor's hardware effects: its command acts ``command_delay`` s later (MuJoCo
    ``delay`` with a control history, zero-order hold) and its torque follows the command
    as a first-order lag of ``torque_time_constant`` s (``filterexact`` dynamics); 0: none."""
    if command_delay > 0.0:  # the command of physics step k acts from step k + delay / dt
        a.delay = command_delay
        a.nsample = int(round(command_delay / timestep)) + 2
    if torque_time_constant > 0.0:  # act: the lagged torque, exact for a held command
        a.dyntype = mujoco.mjtDyn.mjDYN_FILTEREXACT
        a.dynprm = [torque_time_constant] + [0.0] * 9


def add_torque_motor(spec: mujoco.MjSpec, joint: str, tau_max: float, command_delay: float = 0.0,
                     torque_time_constant: float = 0.0) -> "mujoco.MjsActuator":
    """A direct torque motor on ``joint``, ctrl and force limited to +-``tau_max``."""
    a = spec.add_actuator()
    a.name = joint
    a.target = joint
    a.trntype = mujoco.mjtTrn.mjTRN_JOINT
    a.gaintype = mujoco.mjtGain.mjGAIN_FIXED
    a.gainprm = [1.0] + [0.0] * 9
    a.biastype = mujoco.mjtBias.mjBIAS_NONE
    a.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    a.ctrlrange = [-tau_max, tau_max]
    a.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
    a.forcerange = [-tau_max, tau_max]
    apply_actuator_dynamics(a, command_delay, torque_time_constant, spec.option.timestep)
    return a


def add_servo(spec: mujoco.MjSpec, joint: str, target_range: Sequence[float], kp: float, kd: float,
              force_limit: float) -> "mujoco.MjsActuator":
    """A position servo (PD, gains ``kp``/``kd``) on a passive ``joint``."""
    a = spec.add_actuator()
    a.name = joint
    a.target = joint
    a.trntype = mujoco.mjtTrn.mjTRN_JOINT
    a.gaintype = mujoco.mjtGain.mjGAIN_FIXED
    a.gainprm = [kp] + [0.0] * 9
    a.biastype = mujoco.mjtBias.mjBIAS_AFFINE
    a.biasprm = [0.0, -kp, -kd] + [0.0] * 7
    a.ctrllimited = mujoco.mjtLimited.mjLIMITED_TRUE
    a.ctrlrange = [float(target_range[0]), float(target_range[1])]
    a.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
    a.forcerange = [-force_limit, force_limit]
    return a


def add_robot_sensors(spec: mujoco.MjSpec, torque_joints: Sequence[str], passive_joints: Sequence[str],
                      base_body: str) -> None:
    """The robot's sensors in the module's order (sites ``imu_site``, ``<side>_ft_site``)."""
    S, O = mujoco.mjtSensor, mujoco.mjtObj

    def sensor(name, stype, objtype, objname):
        s = spec.add_sensor()
        s.name = name
        s.type = stype
        s.objtype = objtype
        s.objname = objname

    all_joints = list(torque_joints) + list(passive_joints)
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
    # privileged (ground-truth) state: not part of the robot's sensors, opt-in in the envs
    sensor("priv_base_pos", S.mjSENS_FRAMEPOS, O.mjOBJ_XBODY, base_body)
    sensor("priv_base_quat", S.mjSENS_FRAMEQUAT, O.mjOBJ_XBODY, base_body)
    sensor("priv_base_linvel", S.mjSENS_FRAMELINVEL, O.mjOBJ_XBODY, base_body)
    sensor("priv_base_angvel", S.mjSENS_FRAMEANGVEL, O.mjOBJ_XBODY, base_body)
    sensor("priv_com_pos", S.mjSENS_SUBTREECOM, O.mjOBJ_BODY, base_body)
    sensor("priv_com_vel", S.mjSENS_SUBTREELINVEL, O.mjOBJ_BODY, base_body)
