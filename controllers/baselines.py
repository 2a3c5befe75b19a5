"""Baseline policies: ``zero`` and ``pd_hold``.

``pd_hold`` is what a robot does without a balancer: joint PD about the nominal posture
plus a gravity compensation that is consistent with standing on both feet. The gravity
torques come from the floating-base statics ``gbar = S^T tau_g + J_c^T F_c`` (3.9 in
static equilibrium, with ``J_c`` the sole-frame Jacobians): the base rows give the
minimum-norm contact wrenches ``F_c`` that carry the weight, the joint rows the torques.
The base orientation comes from the chest IMU and the encoders (its yaw does not matter
for gravity), so the policy uses only the robot's own sensors.

``pd_hold`` screens the observation entries it reads before using them
(:mod:`~wbc_bench.controllers.observation_guard`: a NaN/inf entry is held at its last
valid value or raises ``ValueError`` naming the key); ``zero`` reads no observation.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import pinocchio as pin

from wbc_bench.controllers.actuation import normalized_action
from wbc_bench.controllers.observation_guard import ObservationGuard
from wbc_bench.wbc.model import RobotModel

__all__ = ["ZeroPolicy", "PDHoldPolicy"]


class ZeroPolicy:
    """Zero action: no torque in torque mode, the nominal posture in pd mode.

    It reads no observation, so none can be bad: ``on_bad_obs`` and ``max_hold_ticks``
    (the other policies' options, accepted for a uniform interface) are only validated,
    and ``diagnostics["bad_obs_ticks"]`` stays 0."""

    def __init__(self, env: Any, on_bad_obs: str = "hold", max_hold_ticks: int = 10) -> None:
        self.n = env.unwrapped.action_space.shape[0]
        self._a = np.zeros(self.n)
        self.obs_guard = ObservationGuard("zero", (), on_bad_obs, max_hold_ticks, env.unwrapped)
        self.diagnostics: dict[str, Any] = {}
        self.reset()

    def reset(self) -> None:
        self.diagnostics = {}
        self.obs_guard.reset(self.diagnostics)

    def __call__(self, obs: Any) -> np.ndarray:
        return self._a.copy()


#: pd_hold's joint PD in torque mode (Nm/rad, Nm s/rad per joint group): soft enough
#: to stay off the torque limits with the gravity compensation carrying the load.
HOLD_KP: dict[str, float] = {"leg": 400.0, "torso": 400.0, "arm": 100.0, "wrist": 20.0}
HOLD_KD: dict[str, float] = {"leg": 12.0, "torso": 12.0, "arm": 3.0, "wrist": 0.5}


class PDHoldPolicy:
    """Gravity compensation + joint PD hold of the nominal posture.

    In torque mode: tau = tau_g(q, R_b) + Kp (q_nom - q) - Kd qdot, normalized by tau_max.
    In pd mode the env's own PD does the holding; the action offsets the joint targets by
    tau_g / Kp so that the PD delivers the gravity torques at the nominal posture.

    Args:
        env: a wbc_bench env.
        kp, kd: gains per joint group (Nm/rad, Nm s/rad); default: in torque mode
            :data:`HOLD_KP` / :data:`HOLD_KD`, in pd mode the env's pd gains.
        gravity_compensation: add the two-feet gravity torques.
        on_bad_obs, max_hold_ticks: the handling of a non-finite entry (or a zero-norm
            quaternion) among the entries it reads — ``joint_pos`` (all with the gravity
            compensation, else the torque joints'), the torque joints' ``joint_vel``
            (torque mode), ``imu_quat`` (gravity compensation): as in
            :class:`~wbc_bench.controllers.mcb.MCB` (default ``"hold"``: the last valid
            value, counted in ``diagnostics["bad_obs_ticks"]``; ``"raise"``:
            ``ValueError`` naming the key and indices).

    Torques that come out non-finite from a valid observation raise
    :class:`FloatingPointError` instead of returning an action.
    """

    def __init__(self, env: Any, kp: dict[str, float] | None = None, kd: dict[str, float] | None = None,
                 gravity_compensation: bool = True, on_bad_obs: str = "hold", max_hold_ticks: int = 10) -> None:
        from wbc_bench.robots.toro_like import JOINTS

        self.env = env.unwrapped
        self.spec = self.env.robot_spec
        self.torque_mode = self.env.cfg.control == "torque"
        kp = kp or (HOLD_KP if self.torque_mode else self.env.cfg.pd_kp)
        kd = kd or (HOLD_KD if self.torque_mode else self.env.cfg.pd_kd)
        self._groups = [j.group for j in JOINTS]
        self._env_kp = np.array([self.env.cfg.pd_kp[g] for g in self._groups])  # the env's PD (pd mode)
        self._pd_scale = self.env.action_scale  # pd mode: rad per unit action
        self.kp = np.array([kp[j.group] for j in JOINTS])
        self.kd = np.array([kd[j.group] for j in JOINTS])
        self.tau_max = self.spec.tau_max
        self._all_idx = np.arange(len(JOINTS))  # the action indices (normalized_action)
        self.q_nom = self.spec.nominal_joint_vector()
        self.gravity_compensation = gravity_compensation
        self.model = RobotModel(self.spec, frames=self.spec.default_support)
        pm = self.model.pin_model
        self._pm, self._pd = pm, self.model.data
        self._imu = pm.getFrameId(self.spec.imu_site)
        self._act = self.model.actuated_idx
        self._pas = self.model.passive_idx
        self._sole_ids = [pm.getFrameId(self.spec.contact(n).site) for n in self.spec.default_support]
        self._q = pin.neutral(pm)
        self._J = np.zeros((6 * len(self._sole_ids), pm.nv))
        self.tau_g = np.zeros(len(JOINTS))
        na = len(self._act)
        reads: list[tuple[str, int | None]] = []
        if gravity_compensation:
            reads += [("joint_pos", None), ("imu_quat", None)]
        elif self.torque_mode:
            reads += [("joint_pos", na)]
        if self.torque_mode:
            reads += [("joint_vel", na)]
        self.obs_guard = ObservationGuard("pd_hold", reads, on_bad_obs, max_hold_ticks, self.env)
        self.diagnostics: dict[str, Any] = {}
        self.reset()

    def reset(self) -> None:
        self.diagnostics = {}
        self.obs_guard.reset(self.diagnostics)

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
        o = self.obs_guard(o, o is not obs)  # held entries, or ValueError (before the lstsq)
        if self.gravity_compensation:
            qj = np.empty(self.model.n)
            qj[self._act] = o["joint_pos"][: len(self._act)]
            qj[self._pas] = o["joint_pos"][len(self._act):]
            self.tau_g = self.gravity_torques(qj, o["imu_quat"])
        if not self.torque_mode:  # target offsets tau_g / Kp, in units of the env's action scale
            x, scale = self.tau_g / self._env_kp, self._pd_scale
        else:
            q = o["joint_pos"][: len(self._act)]
            dq = o["joint_vel"][: len(self._act)]
            x, scale = self.kp * (self.q_nom - q) - self.kd * dq + self.tau_g, self.tau_max
        action = np.empty(x.shape[0])
        if not normalized_action(x, self._all_idx, scale, action):
            raise FloatingPointError(f"pd_hold: non-finite torques at action indices "
                                     f"{np.flatnonzero(~np.isfinite(x)).tolist()} from a valid observation")
        return action
