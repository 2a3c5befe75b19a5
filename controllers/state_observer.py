"""The controller's view of the robot from its sensors: joint vectors, filters and the base
estimation (thesis 5.2), one :class:`~wbc_bench.wbc.model.RobotState` per tick.
"""

from __future__ import annotations

from typing import Callable, Mapping

import numpy as np

from wbc_bench.jit import kernel
from wbc_bench.wbc.estimation import BaseEstimate, BaseEstimator, ImuFilter, LowPass, _lowpass_step
from wbc_bench.wbc.model import RobotModel, RobotState
from wbc_bench.wbc.robot_spec import RobotSpec
from wbc_bench.wbc.spatial import quat_to_rotation

__all__ = ["StateObserver"]


@kernel
def _joint_vectors(joint_pos, joint_vel, act, passive, qj, dqj):  # pragma: no cover - compiled
    """The model's joint angles and velocities from the env's sensors (the torque joints
    ``act`` first, then the position-servoed ``passive`` ones)."""
    na = act.shape[0]
    for k in range(na):
        qj[act[k]] = joint_pos[k]
        dqj[act[k]] = joint_vel[k]
    for k in range(passive.shape[0]):
        qj[passive[k]] = joint_pos[na + k]
        dqj[passive[k]] = joint_vel[na + k]


@kernel
def _joint_vectors_lowpass(joint_pos, joint_vel, act, passive, qj, y, beta):  # pragma: no cover - compiled
    """:func:`_joint_vectors` with the joint velocities low-passed into ``y``
    (:class:`~wbc_bench.wbc.estimation.LowPass`'s step ``y += beta (qdot - y)``)."""
    dqj = np.empty(y.shape[0])
    _joint_vectors(joint_pos, joint_vel, act, passive, qj, dqj)
    _lowpass_step(y, dqj, beta)



class StateObserver:
    """Sensors -> :class:`~wbc_bench.wbc.model.RobotState` (one model update per tick).

    Args:
        model: the controller's dynamics model.
        spec: the robot description (its IMU site).
        dt: the control period (s).
        privileged: use the true base state of the observation (``base_*`` keys) instead
            of the estimator (an ablation).
        alpha_imu: the estimator's trust in the IMU (5.2).
        imu_filter_tau: time constant (s) of the complementary filter on the IMU's
            orientation (:class:`~wbc_bench.wbc.estimation.ImuFilter`, its gyro low-passed
            at ``velocity_filter_hz``); None: the raw IMU.
        velocity_filter_hz: first-order low-pass cut-off of the joint velocities; None:
            unfiltered.
    """

    def __init__(self, model: RobotModel, spec: RobotSpec, dt: float, privileged: bool = False,
                 alpha_imu: float = 1.0, imu_filter_tau: float | None = 0.1,
                 velocity_filter_hz: float | None = 100.0) -> None:
        self.model, self.privileged = model, bool(privileged)
        self.estimator = BaseEstimator(model, spec.imu_site, alpha_imu=alpha_imu)
        self.imu_filter = ImuFilter(dt, imu_filter_tau, velocity_filter_hz) if imu_filter_tau else None
        self.vel_filter = LowPass.from_cutoff(velocity_filter_hz, dt) if velocity_filter_hz else None
        self.base_estimate: BaseEstimate | None = None

    def reset(self) -> None:
        for f in (self.imu_filter, self.vel_filter):
            if f is not None:
                f.reset()

    def __call__(self, o: Mapping[str, np.ndarray], first: bool, weights: Callable[[], dict[str, float]],
                 world_origin: np.ndarray | None) -> RobotState:
        """The state of this tick from the observation dict ``o``; on the ``first`` tick the
        estimator starts with ``weights()`` (Table 5.1) and anchors its world frame at
        ``world_origin`` (the plan's)."""
        model = self.model
        qj = np.empty(model.n)
        vf = self.vel_filter
        if vf is not None and vf.y is not None:  # joint vectors and the velocity low-pass in one call
            dqj = vf.y
            _joint_vectors_lowpass(o["joint_pos"], o["joint_vel"], model.actuated_idx, model.passive_idx, qj, dqj,
                                   vf.beta)
        else:
            dqj = np.empty(model.n)
            _joint_vectors(o["joint_pos"], o["joint_vel"], model.actuated_idx, model.passive_idx, qj, dqj)
            if vf is not None:
                dqj = vf(dqj)
        imu_q, imu_w = o["imu_quat"], o["imu_gyro"]
        if self.imu_filter is not None:
            imu_q, imu_w = self.imu_filter(imu_q, imu_w)
        est_ = self.estimator
        if self.privileged:
            est = BaseEstimate(quat_to_rotation(o["base_quat"]), o["base_angvel"].copy(), o["base_pos"].copy(),
                               o["base_linvel"].copy())
        elif first:
            est = est_.reset(qj, imu_q, weights(), world_origin)
        elif est_.fast_path and est_.alpha_imu >= 1.0:  # one Pinocchio pass, both
            est, q, v = est_.update_from_model_pinocchio(qj, dqj, imu_q, imu_w)
            self.base_estimate = est
            return model.update_from_relative(q, v, est.R_b, est.x_b)
        else:
            est = est_.update(qj, dqj, imu_q, imu_w)
        self.base_estimate = est
        q, v = est_.to_pinocchio(est, qj, dqj)
        return model.update(q, v)
