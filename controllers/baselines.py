"""Baseline policies: ``zero`` and ``pd_hold``.

``pd_hold`` is what a robot does without a balancer: joint PD about the nominal posture
plus a gravity compensation that is consistent with standing on both feet. The gravity
torques come from the floating-base statics ``gbar = S^T tau_g + J_c^T F_c`` (3.9 in
static equilibrium, with ``J_c`` the sole-frame Jacobians): the base rows give the
minimum-norm contact wrenches ``F_c`` that carry the weight, the joint rows the torques.
The base orientation comes from the chest IMU and the encoders (its yaw does not matter
for gravity), so the policy uses only the robot's own sensors.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from wbc_bench.model import RobotModel

__all__ = ["ZeroPolicy", "PDHoldPolicy"]


class ZeroPolicy:
    """Zero action: no torque in torque mode, the nominal posture in pd mode."""

    def __init__(self, env: Any) -> None:
        self.n = env.unwrapped.action_space.shape[0]
        self._a = np.zeros(self.n)

    def reset(self) -> None:
        pass

    def __call__(self, obs: Any) -> np.ndarray:
        return self._a.copy()


class PDHoldPolicy:
    """Gravity compensation + joint PD hold of the nominal posture.

    In torque mode: tau = tau_g(q, R_b) + Kp (q_nom - q) - Kd qdot, normalized by tau_max.
    In pd mode the env's own PD does the holding; the action offsets the joint targets by
    tau_g / Kp so that the PD delivers the gravity torques at the nominal posture.

    Args:
        env: a wbc_bench env.
        kp, kd: gains per joint group (Nm/rad, Nm s/rad); default the env's pd gains.
        gravity_compensation: add the two-feet gravity torques.
    """

    def __init__(self, env: Any, kp: dict[str, float] | None = None, kd: dict[str, float] | None = None,
                 gravity_compensation: bool = True) -> None:
        from wbc_bench.robot import JOINTS

        self.env = env.unwrapped
        self.spec = self.env.robot_spec
        self.torque_mode = self.env.cfg.control == "torque"
        kp = kp or self.env.cfg.pd_kp
        kd = kd or self.env.cfg.pd_kd
        self._groups = [j.group for j in JOINTS]
        self.kp = np.array([kp[j.group] for j in JOINTS])
        self.kd = np.array([kd[j.group] for j in JOINTS])
        self.tau_max = self.spec.tau_max
        self.q_nom = self.spec.nominal_joint_vector()
        self.gravity_compensation = gravity_compensation
        self.model = RobotModel(frames=self.spec.default_support)
        pm = self.model.pin_model
        self._pm, self._pd = pm, self.model.data
        self._imu = pm.getFrameId(self.spec.imu_site)
        self._act = self.model.actuated_idx
        self._pas = self.model.passive_idx
        self._sole_ids = [pm.getFrameId(self.spec.contact(n).site) for n in self.spec.default_support]
        self._q = pin.neutral(pm)
        self._J = np.zeros((6 * len(self._sole_ids), pm.nv))
        self.tau_g = np.zeros(len(JOINTS))

    def reset(self) -> None:
        pass

    def gravity_torques(self, q_joints: np.ndarray, imu_quat_wxyz: np.ndarray) -> np.ndarray:
        """Joint torques that hold the robot's weight on both soles (Nm, action order)."""
        pm, pd, q = self._pm, self._pd, self._q
        q[0:7] = [0, 0, 0, 0, 0, 0, 1]
        q[7:] = q_joints
        pin.framesForwardKinematics(pm, pd, q)
        R_b_imu = pd.oMf[self._imu].rotation  # IMU orientation in the base frame
        w, x, y, z = imu_quat_wxyz
        R_imu = pin.Quaternion(w, x, y, z).normalized().matrix()
        R_b = R_imu @ R_b_imu.T
        q[3:7] = pin.Quaternion(R_b).coeffs()
        g = pin.computeGeneralizedGravity(pm, pd, q)
        pin.computeJointJacobians(pm, pd, q)
        pin.updateFramePlacements(pm, pd)
        for k, fid in enumerate(self._sole_ids):
            self._J[6 * k : 6 * k + 6] = pin.getFrameJacobian(pm, pd, fid, pin.LOCAL_WORLD_ALIGNED)
        Jb = self._J[:, :6]
        F = np.linalg.lstsq(Jb.T, g[:6], rcond=None)[0]  # base rows: g_b = Jb^T F
        tau = g[6:] - self._J[:, 6:].T @ F
        return tau[self._act]

    def __call__(self, obs: Any) -> np.ndarray:
        o = self.env.obs_as_dict(obs)
        n_all = self.model.n
        qj = np.empty(n_all)
        qj[self._act] = o["joint_pos"][: len(self._act)]
        qj[self._pas] = o["joint_pos"][len(self._act):]
        if self.gravity_compensation:
            self.tau_g = self.gravity_torques(qj, o["imu_quat"])
        if not self.torque_mode:
            env_kp = np.array([self.env.cfg.pd_kp[j] for j in self._groups])
            return np.clip(self.tau_g / env_kp / self.env.cfg.pd_action_scale, -1.0, 1.0)
        q = o["joint_pos"][: len(self._act)]
        dq = o["joint_vel"][: len(self._act)]
        tau = self.kp * (self.q_nom - q) - self.kd * dq + self.tau_g
        return np.clip(tau / self.tau_max, -1.0, 1.0)
