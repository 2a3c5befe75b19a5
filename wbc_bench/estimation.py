"""Base-frame estimation from support-contact kinematics and the IMU (thesis 5.2, Fig. 5.2).

Lag-free, no filter: each support contact i with known world pose (x_i, R_i) gives one
estimate of the base (hip) state through the encoders; the estimates are averaged with
weights alpha_i (Table 5.1) in the order of Fig. 5.2:

1. ``R_b``: quaternion average (11.8) of the contact estimates; then the *horizontal*
   parts of this kinematic estimate and of the IMU estimate are averaged with weight
   ``alpha_imu`` and composed with the *vertical* (yaw) part of the kinematic estimate.
   The IMU's yaw is never used (it drifts, 5.2).
2. ``omega_b``: the contacts' estimates (rigid contacts, v_i = 0) averaged, then averaged
   with the IMU's gyro estimate with weight ``alpha_imu``.
3. ``x_b`` and 4. ``xdot_b`` from the contacts only, using the averaged R_b, omega_b.

A rotation is split as ``R = R_ver R_hor`` with R_ver about the world z axis and R_hor
about a horizontal axis (swing-twist; Fritsch et al. 2013): the yaw of R_ver is
``atan2(R10 - R01, R00 + R11)``.

The contact poses are anchored at :meth:`BaseEstimator.reset` from the encoders, the
IMU orientation and the known location of the stance (the world frame is "chosen
arbitrarily but fixed to the environment", 5.2); a contact that is (re)placed must be
re-anchored with :meth:`anchor` while its weight is 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Mapping, Sequence

import mujoco
import numpy as np
import pinocchio as pin

from wbc_bench.model import RobotModel
from wbc_bench.spatial import quat_to_rotation, rotation_to_quat, skew

__all__ = ["BaseEstimate", "BaseEstimator", "ImuFilter", "LowPass", "split_vertical_horizontal", "average_rotations"]


def _yaw(R: np.ndarray) -> float:
    """Angle of R_ver in ``R = R_ver R_hor`` (swing-twist about the world z axis)."""
    return math.atan2(R[1, 0] - R[0, 1], R[0, 0] + R[1, 1])


def split_vertical_horizontal(R: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``R = R_ver @ R_hor``: R_ver about world z, R_hor about a horizontal axis."""
    psi = _yaw(R)
    c, s = math.cos(psi), math.sin(psi)
    R_ver = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    return R_ver, R_ver.T @ R


def average_rotations(Rs: Sequence[np.ndarray], weights: Sequence[float]) -> np.ndarray:
    """Weighted rotation average via unit quaternions (11.8), on one hemisphere."""
    q0 = None
    acc = np.zeros(4)
    for R, w in zip(Rs, weights):
        if w <= 0:
            continue
        q = rotation_to_quat(R)
        if q0 is None:
            q0 = q
        elif q @ q0 < 0:
            q = -q
        acc += w * q
    n = np.linalg.norm(acc)
    if n == 0:
        raise ValueError("average_rotations: all weights are zero")
    return quat_to_rotation(acc / n)


class LowPass:
    """First-order low-pass ``y += beta (x - y)`` on a preallocated array (in place).

    Build it from a cut-off frequency (:meth:`from_cutoff`, exact discretisation
    beta = 1 - exp(-2 pi f_c dt)) or a time constant (:meth:`from_tau`, forward Euler
    beta = min(1, dt / tau)). Without an initial value (:meth:`reset`), the first sample
    initialises it."""

    def __init__(self, beta: float) -> None:
        if not 0.0 < beta <= 1.0:
            raise ValueError(f"LowPass: beta={beta} outside (0, 1]")
        self.beta = float(beta)
        self.y: np.ndarray | None = None

    @classmethod
    def from_cutoff(cls, cutoff_hz: float, dt: float) -> "LowPass":
        if cutoff_hz <= 0 or dt <= 0:
            raise ValueError(f"LowPass: cutoff_hz={cutoff_hz} and dt={dt} must be > 0")
        return cls(1.0 - math.exp(-2.0 * math.pi * cutoff_hz * dt))

    @classmethod
    def from_tau(cls, tau: float, dt: float) -> "LowPass":
        if tau <= 0 or dt <= 0:
            raise ValueError(f"LowPass: tau={tau} and dt={dt} must be > 0")
        return cls(min(1.0, dt / tau))

    def reset(self, y0: np.ndarray | None = None) -> None:
        self.y = None if y0 is None else np.array(y0, float)

    def __call__(self, x: np.ndarray) -> np.ndarray:
        if self.y is None:
            self.y = np.array(x, float)
        else:
            self.y += self.beta * (x - self.y)
        return self.y


class ImuFilter:
    """Complementary filter of the IMU orientation (and a low-pass on its gyro) before the
    estimator of 5.2: the orientation is propagated with the gyro (body rates) and pulled
    towards the measured quaternion with time constant ``tau`` (s). An IMU's orientation
    output is such a fused estimate; white noise on each 1 kHz sample (the env's
    ``sensor_noise``) otherwise reaches the base orientation, and through it the CoM
    compliance, unfiltered (measured on Stand-v0: it was most of MCB's contact-wrench
    chatter, see ``benchmarks/bench_noise.py``).

    Args:
        dt: sample time (s).
        tau: orientation time constant (s): the correction gain per sample is dt/(tau+dt).
        gyro_cutoff_hz: low-pass cut-off of the angular rate (None: unfiltered).
    """

    def __init__(self, dt: float, tau: float = 0.1, gyro_cutoff_hz: float | None = 100.0) -> None:
        if dt <= 0 or tau <= 0:
            raise ValueError(f"ImuFilter: dt={dt} and tau={tau} must be > 0")
        self.dt = float(dt)
        self.k = dt / (tau + dt)
        self.gyro_lp = LowPass.from_cutoff(gyro_cutoff_hz, dt) if gyro_cutoff_hz else None
        self.q: np.ndarray | None = None

    def reset(self) -> None:
        self.q = None
        if self.gyro_lp is not None:
            self.gyro_lp.reset()

    def __call__(self, quat_wxyz: np.ndarray, gyro: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        qm = np.asarray(quat_wxyz, float)
        if self.q is None:
            self.q = qm / np.linalg.norm(qm)
        else:
            mujoco.mju_quatIntegrate(self.q, np.asarray(gyro, float), self.dt)  # body rates
            if self.q @ qm < 0:
                qm = -qm
            self.q += self.k * (qm - self.q)  # normalised lerp: small steps
            self.q /= np.linalg.norm(self.q)
        w = self.gyro_lp(np.asarray(gyro, float)) if self.gyro_lp is not None else gyro
        return self.q, w


@dataclass
class BaseEstimate:
    """Estimated floating-base state, world frame (thesis 3.2.1)."""

    R_b: np.ndarray
    omega_b: np.ndarray
    x_b: np.ndarray
    xdot_b: np.ndarray


class BaseEstimator:
    """The estimator of thesis 5.2 for a :class:`~wbc_bench.model.RobotModel`.

    Args:
        model: the robot model (its frames must include every contact that is weighted).
        imu_frame: Pinocchio frame name of the IMU (a site of the robot).
        alpha_imu: trust in the IMU's horizontal orientation and gyro, in [0, 1]; the
            thesis experiments use 1 (robust against uneven floors, Fig. 6.5).
    """

    def __init__(self, model: RobotModel, imu_frame: str = "imu_site", alpha_imu: float = 1.0) -> None:
        if not 0.0 <= alpha_imu <= 1.0:
            raise ValueError(f"alpha_imu={alpha_imu} outside [0, 1]")
        self.model = model
        self.pm = model.pin_model
        self.pd = self.pm.createData()
        self.alpha_imu = float(alpha_imu)
        self.imu_id = self.pm.getFrameId(imu_frame)
        self.contact_pose: dict[str, tuple[np.ndarray, np.ndarray]] = {}
        self.weights: dict[str, float] = {}
        self._q = pin.neutral(self.pm)
        self._v = np.zeros(self.pm.nv)
        #: alpha_IMU = 1 uses :meth:`_update_full_imu` (same estimate, fewer operations;
        #: False runs the general steps of Fig. 5.2, for tests)
        self.fast_path = True

    # ----------------------------------------------------------- relative FK
    def _relative_kinematics(self, q_joints: np.ndarray, qdot: np.ndarray) -> None:
        """FK with the base at the origin: frame poses/velocities relative to the base."""
        self._q[0:7] = [0, 0, 0, 0, 0, 0, 1]
        self._q[7:] = q_joints
        self._v[0:6] = 0.0
        self._v[6:] = qdot
        pin.forwardKinematics(self.pm, self.pd, self._q, self._v)
        pin.updateFramePlacements(self.pm, self.pd)

    def _rel(self, name: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        fid = self.model._frame_ids[name]
        M = self.pd.oMf[fid]
        vel = pin.getFrameVelocity(self.pm, self.pd, fid, pin.LOCAL_WORLD_ALIGNED).vector
        return M.rotation, M.translation, vel

    def _imu_base_rotation(self, imu_quat_wxyz: np.ndarray) -> np.ndarray:
        R_imu = quat_to_rotation(np.asarray(imu_quat_wxyz, float))
        return R_imu @ self.pd.oMf[self.imu_id].rotation.T

    # ------------------------------------------------------------- anchoring
    def reset(self, q_joints: np.ndarray, imu_quat_wxyz: np.ndarray, weights: Mapping[str, float],
              stance_origin: Sequence[float] = (0.0, 0.0, 0.0)) -> BaseEstimate:
        """Anchor the weighted contacts: orientation from the IMU (full, incl. yaw, at t=0),
        position such that the weighted contacts' mean lies at ``stance_origin``."""
        self.set_weights(weights)
        self._relative_kinematics(q_joints, np.zeros(self.model.n))
        R_b = self._imu_base_rotation(imu_quat_wxyz)
        rel = {n: self._rel(n) for n in self.model.frames}
        mean = sum(w * (R_b @ rel[n][1]) for n, w in self.weights.items() if w > 0)
        x_b = np.asarray(stance_origin, float) - mean
        self.contact_pose = {n: (R_b @ rel[n][0], x_b + R_b @ rel[n][1]) for n in self.model.frames}
        return BaseEstimate(R_b, np.zeros(3), x_b, np.zeros(3))

    def anchor(self, name: str, R: np.ndarray, x: np.ndarray) -> None:
        """Set the world pose of contact ``name`` (after it was placed)."""
        self.contact_pose[name] = (np.asarray(R, float).copy(), np.asarray(x, float).copy())

    def set_weights(self, weights: Mapping[str, float]) -> None:
        w = {k: float(v) for k, v in weights.items() if v > 0}
        s = sum(w.values())
        if s <= 0:
            raise ValueError("BaseEstimator: at least one contact needs a positive weight")
        unknown = set(w) - set(self.model.frames)
        if unknown:
            raise KeyError(f"BaseEstimator: unknown contact frames {sorted(unknown)}")
        self.weights = {k: v / s for k, v in w.items()}

    # -------------------------------------------------------------- the tick
    def update(self, q_joints: np.ndarray, qdot: np.ndarray, imu_quat_wxyz: np.ndarray,
               imu_gyro: np.ndarray) -> BaseEstimate:
        """One estimation step (Fig. 5.2) from encoders and IMU."""
        self._relative_kinematics(q_joints, qdot)
        if self.alpha_imu >= 1.0 and self.fast_path:
            return self._update_full_imu(imu_quat_wxyz, imu_gyro)
        rel = {n: self._rel(n) for n in self.weights}
        # 1. orientation
        Rs = [self.contact_pose[n][0] @ rel[n][0].T for n in self.weights]
        R_kin = average_rotations(Rs, list(self.weights.values())) if len(Rs) > 1 else Rs[0]
        a = self.alpha_imu
        if a >= 1.0:
            # R_b = R_ver(kin) R_hor(imu) = R_z(psi_kin - psi_imu) R_imu (same as the general
            # branch, without forming the horizontal parts)
            R_imu = self._imu_base_rotation(imu_quat_wxyz)
            dpsi = _yaw(R_kin) - _yaw(R_imu)
            c, s_ = math.cos(dpsi), math.sin(dpsi)
            Rz = np.array([[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]])
            R_b = Rz @ R_imu
        elif a > 0:
            R_imu = self._imu_base_rotation(imu_quat_wxyz)
            ver_k, hor_k = split_vertical_horizontal(R_kin)
            _, hor_i = split_vertical_horizontal(R_imu)
            R_b = ver_k @ average_rotations([hor_k, hor_i], [1.0 - a, a])
        else:
            R_b = R_kin
        # 2. angular velocity: rigid contacts omega_i = omega_b + R_b ^b omega_i = 0
        w_kin = -sum(w * (R_b @ rel[n][2][3:6]) for n, w in self.weights.items())
        if a > 0:
            R_bi = self.pd.oMf[self.imu_id].rotation
            w_rel_imu = pin.getFrameVelocity(self.pm, self.pd, self.imu_id, pin.LOCAL_WORLD_ALIGNED).vector[3:6]
            w_imu = R_b @ (R_bi @ np.asarray(imu_gyro, float) - w_rel_imu)
            omega_b = (1.0 - a) * w_kin + a * w_imu
        else:
            omega_b = w_kin
        # 3. position and 4. linear velocity, from the contacts
        x_b = np.zeros(3)
        xdot_b = np.zeros(3)
        wx, wy, wz = omega_b
        for n, w in self.weights.items():
            r = R_b @ rel[n][1]
            x_b += w * (self.contact_pose[n][1] - r)
            # xdot_i = 0 = xdot_b + omega_b x r + R_b ^b v_i
            xdot_b -= w * (R_b @ rel[n][2][0:3])
            xdot_b[0] -= w * (wy * r[2] - wz * r[1])
            xdot_b[1] -= w * (wz * r[0] - wx * r[2])
            xdot_b[2] -= w * (wx * r[1] - wy * r[0])
        return BaseEstimate(R_b, omega_b, x_b, xdot_b)

    def _update_full_imu(self, imu_quat_wxyz: np.ndarray, imu_gyro: np.ndarray) -> BaseEstimate:
        """:meth:`update` for alpha_IMU = 1 (the thesis experiments), the same estimate in
        fewer operations: only the yaw of the kinematic orientation average is used, and
        the yaw of a quaternion (w, x, y, z) is atan2(2 w z, w^2 - z^2) for any scale, so
        the weighted quaternion sum (11.8) needs no normalisation; omega_b is the IMU's."""
        pd, fids = self.pd, self.model._frame_ids
        acc = np.zeros(4)
        qk = np.empty(4)
        q0 = None
        n = len(self.weights)
        X = np.empty((n, 3))  # anchored contact positions
        P = np.empty((n, 3))  # contact positions relative to the base, base coordinates
        Vl = np.empty((n, 3))  # their linear velocities (base-aligned)
        w = np.empty(n)
        for k, (name, wk) in enumerate(self.weights.items()):
            fid = fids[name]
            M = pd.oMf[fid]
            R_c, x_c = self.contact_pose[name]
            mujoco.mju_mat2Quat(qk, (R_c @ M.rotation.T).ravel())
            if q0 is None:
                q0 = qk.copy()
            elif qk @ q0 < 0.0:
                qk *= -1.0
            acc += wk * qk
            X[k] = x_c
            P[k] = M.translation
            Vl[k] = pin.getFrameVelocity(self.pm, pd, fid, pin.LOCAL_WORLD_ALIGNED).linear
            w[k] = wk
        qw, qz = acc[0], acc[3]
        psi_kin = math.atan2(2.0 * qw * qz, qw * qw - qz * qz)
        R_imu = self._imu_base_rotation(imu_quat_wxyz)
        dpsi = psi_kin - _yaw(R_imu)
        c, s_ = math.cos(dpsi), math.sin(dpsi)
        Rz = np.array([[c, -s_, 0.0], [s_, c, 0.0], [0.0, 0.0, 1.0]])
        R_b = Rz @ R_imu
        R_bi = pd.oMf[self.imu_id].rotation
        w_rel_imu = pin.getFrameVelocity(self.pm, pd, self.imu_id, pin.LOCAL_WORLD_ALIGNED).angular
        omega_b = R_b @ (R_bi @ np.asarray(imu_gyro, float) - w_rel_imu)
        # x_b = sum w (x_i - R_b p_i); xdot_b = -sum w (R_b v_i + omega_b x R_b p_i)
        r = P @ R_b.T
        x_b = w @ (X - r)
        xdot_b = -(w @ (Vl @ R_b.T + r @ skew(omega_b).T))
        return BaseEstimate(R_b, omega_b, x_b, xdot_b)

    # ------------------------------------------------------ pin conversion
    def to_pinocchio(self, est: BaseEstimate, q_joints: np.ndarray, qdot: np.ndarray,
                     q_out: np.ndarray | None = None, v_out: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Pinocchio (q, v) of the estimated state (base velocity rotated into the body frame)."""
        q = np.empty(self.pm.nq) if q_out is None else q_out
        v = np.empty(self.pm.nv) if v_out is None else v_out
        q[0:3] = est.x_b
        q[3:7] = pin.Quaternion(est.R_b).coeffs()
        q[7:] = q_joints
        v[0:3] = est.R_b.T @ est.xdot_b
        v[3:6] = est.R_b.T @ est.omega_b
        v[6:] = qdot
        return q, v
