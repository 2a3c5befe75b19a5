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

import numpy as np
import pinocchio as pin

from wbc_bench.jit import kernel
from wbc_bench.wbc.model import RobotModel
from wbc_bench.wbc.spatial import mat2quat_kernel as _mat2quat, quat2mat_kernel as _quat2mat, quat_to_rotation, rotation_to_quat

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


@kernel
def _estimate_full_imu(Hc, idx, J, cols, v, Rc, X, w, H_imu, imu_cols, imu_quat, gyro,
                       R_b, omega_b, x_b, xdot_b):  # pragma: no cover - compiled
    """The steps of Fig. 5.2 with alpha_IMU = 1 (:meth:`BaseEstimator._update_full_imu`).

    Inputs: frame placements relative to the base ``Hc`` of which the weighted contacts
    are ``Hc[idx]``, and the relative joint Jacobians ``J`` (WORLD convention, base at the
    origin) with each contact's moving columns ``cols``; their anchored world poses
    ``Rc``, ``X`` and weights ``w``; the IMU's relative placement ``H_imu``, columns,
    quaternion and gyro.
    """
    n = idx.shape[0]
    nv = v.shape[0]
    acc = np.zeros(4)
    q0 = np.zeros(4)
    qk = np.zeros(4)
    Rk = np.zeros((3, 3))
    for k in range(n):
        h = idx[k]
        for i in range(3):  # R_c R_rel^T: the base orientation this contact implies
            for j in range(3):
                Rk[i, j] = Rc[k, i, 0] * Hc[h, j, 0] + Rc[k, i, 1] * Hc[h, j, 1] + Rc[k, i, 2] * Hc[h, j, 2]
        _mat2quat(Rk, qk)
        if k == 0:
            q0[:] = qk
        elif qk[0] * q0[0] + qk[1] * q0[1] + qk[2] * q0[2] + qk[3] * q0[3] < 0.0:
            qk *= -1.0
        acc += w[k] * qk
    # the yaw of the weighted quaternion sum (any scale): the kinematic R_ver
    psi_kin = math.atan2(2.0 * acc[0] * acc[3], acc[0] * acc[0] - acc[3] * acc[3])
    Rq = np.zeros((3, 3))
    _quat2mat(imu_quat, Rq)
    R_imu = np.zeros((3, 3))  # base orientation from the IMU: R_imu,world R_bi^T
    for i in range(3):
        for j in range(3):
            R_imu[i, j] = Rq[i, 0] * H_imu[j, 0] + Rq[i, 1] * H_imu[j, 1] + Rq[i, 2] * H_imu[j, 2]
    dpsi = psi_kin - math.atan2(R_imu[1, 0] - R_imu[0, 1], R_imu[0, 0] + R_imu[1, 1])
    c, s = math.cos(dpsi), math.sin(dpsi)
    for j in range(3):  # R_b = R_z(dpsi) R_imu
        R_b[0, j] = c * R_imu[0, j] - s * R_imu[1, j]
        R_b[1, j] = s * R_imu[0, j] + c * R_imu[1, j]
        R_b[2, j] = R_imu[2, j]
    # omega_b = R_b (R_bi gyro - omega_imu,rel)
    wr = np.zeros(3)
    for c_ in range(nv):
        if imu_cols[c_]:
            for i in range(3):
                wr[i] += J[3 + i, c_] * v[c_]
    t = np.zeros(3)
    for i in range(3):
        t[i] = H_imu[i, 0] * gyro[0] + H_imu[i, 1] * gyro[1] + H_imu[i, 2] * gyro[2] - wr[i]
    for i in range(3):
        omega_b[i] = R_b[i, 0] * t[0] + R_b[i, 1] * t[1] + R_b[i, 2] * t[2]
    ox, oy, oz = omega_b[0], omega_b[1], omega_b[2]
    # x_b = sum w (x_i - R_b p_i); xdot_b = -sum w (R_b v_i + omega_b x R_b p_i)
    x_b[:] = 0.0
    xdot_b[:] = 0.0
    vl = np.zeros(3)
    r = np.zeros(3)
    for k in range(n):
        h = idx[k]
        px, py, pz = Hc[h, 0, 3], Hc[h, 1, 3], Hc[h, 2, 3]
        vl[:] = 0.0
        for c_ in range(nv):
            if cols[k, c_]:
                wx, wy, wz = J[3, c_], J[4, c_], J[5, c_]
                vc = v[c_]
                vl[0] += (J[0, c_] + wy * pz - wz * py) * vc
                vl[1] += (J[1, c_] + wz * px - wx * pz) * vc
                vl[2] += (J[2, c_] + wx * py - wy * px) * vc
        for i in range(3):
            r[i] = R_b[i, 0] * px + R_b[i, 1] * py + R_b[i, 2] * pz
        for i in range(3):
            x_b[i] += w[k] * (X[k, i] - r[i])
            xdot_b[i] -= w[k] * (R_b[i, 0] * vl[0] + R_b[i, 1] * vl[1] + R_b[i, 2] * vl[2])
        xdot_b[0] -= w[k] * (oy * r[2] - oz * r[1])
        xdot_b[1] -= w[k] * (oz * r[0] - ox * r[2])
        xdot_b[2] -= w[k] * (ox * r[1] - oy * r[0])


@kernel
def _to_pinocchio(R_b, x_b, xdot_b, omega_b, qj, dqj, q, v):  # pragma: no cover - compiled
    """Pinocchio (q, v) of a base estimate: quaternion (x, y, z, w), body-frame velocities."""
    qw = np.zeros(4)
    _mat2quat(R_b, qw)
    q[0], q[1], q[2] = x_b[0], x_b[1], x_b[2]
    q[3], q[4], q[5], q[6] = qw[1], qw[2], qw[3], qw[0]
    for i in range(3):
        v[i] = R_b[0, i] * xdot_b[0] + R_b[1, i] * xdot_b[1] + R_b[2, i] * xdot_b[2]
        v[3 + i] = R_b[0, i] * omega_b[0] + R_b[1, i] * omega_b[1] + R_b[2, i] * omega_b[2]
    for j in range(qj.shape[0]):
        q[7 + j] = qj[j]
        v[6 + j] = dqj[j]


@kernel
def _estimate_full_imu_pinocchio(Hc, idx, J, cols, v, Rc, X, w, H_imu, imu_cols, imu_quat, gyro, R_b, omega_b,
                                 x_b, xdot_b, qj, q_pin, v_pin):  # pragma: no cover - compiled
    """:func:`_estimate_full_imu`, then the estimate's Pinocchio state (:func:`_to_pinocchio`
    with the joint velocities ``v[6:]``)."""
    _estimate_full_imu(Hc, idx, J, cols, v, Rc, X, w, H_imu, imu_cols, imu_quat, gyro, R_b, omega_b, x_b, xdot_b)
    _to_pinocchio(R_b, x_b, xdot_b, omega_b, qj, v[6:], q_pin, v_pin)


@kernel
def _lowpass_step(y, x, beta):  # pragma: no cover - compiled
    for i in range(y.shape[0]):
        y[i] += beta * (x[i] - y[i])


@kernel
def _imu_filter_step(q, qm, gyro, dt, k):  # pragma: no cover - compiled
    """Propagate q (w, x, y, z) with the body rates ``gyro`` over dt (mju_quatIntegrate),
    then a normalised lerp by k towards the measurement ``qm`` (on its hemisphere)."""
    wx, wy, wz = gyro[0] * dt, gyro[1] * dt, gyro[2] * dt
    ang = math.sqrt(wx * wx + wy * wy + wz * wz)
    if ang > 0.0:
        s = math.sin(0.5 * ang) / ang
        a, b, c, d = math.cos(0.5 * ang), s * wx, s * wy, s * wz
        w0, x0, y0, z0 = q[0], q[1], q[2], q[3]
        q[0] = w0 * a - x0 * b - y0 * c - z0 * d
        q[1] = w0 * b + x0 * a + y0 * d - z0 * c
        q[2] = w0 * c - x0 * d + y0 * a + z0 * b
        q[3] = w0 * d + x0 * c - y0 * b + z0 * a
    sgn = 1.0 if q[0] * qm[0] + q[1] * qm[1] + q[2] * qm[2] + q[3] * qm[3] >= 0.0 else -1.0
    for i in range(4):
        q[i] += k * (sgn * qm[i] - q[i])
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    for i in range(4):
        q[i] /= n


@kernel
def _imu_filter_gyro_step(q, qm, gyro, dt, k, w, beta):  # pragma: no cover - compiled
    """:func:`_imu_filter_step`, then the gyro's low-pass ``w += beta (gyro - w)``."""
    _imu_filter_step(q, qm, gyro, dt, k)
    _lowpass_step(w, gyro, beta)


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
            _lowpass_step(self.y, x, self.beta)
        return self.y


class ImuFilter:
    """Complementary filter of the IMU orientation (and a low-pass on its gyro) before the
    estimator of 5.2: the orientation is propagated with the gyro (body rates) and pulled
    towards the measured quaternion with time constant ``tau`` (s). An IMU's orientation
    output is such a fused estimate; white noise on each 1 kHz sample (the env's
    ``sensor_noise``) otherwise reaches the base orientation, and through it the CoM
    compliance, unfiltered (measured on Stand-v0: unfiltered, it is most of MCB's
    contact-wrench chatter, see ``benchmarks/bench_noise.py``).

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
        gyro = np.asarray(gyro, float)
        if self.q is None:
            self.q = qm / np.linalg.norm(qm)
        else:  # propagate with the body rates, then a normalised lerp (small steps)
            lp = self.gyro_lp
            if lp is not None and lp.y is not None:  # both filters in one call
                _imu_filter_gyro_step(self.q, qm, gyro, self.dt, self.k, lp.y, lp.beta)
                return self.q, lp.y
            _imu_filter_step(self.q, qm, gyro, self.dt, self.k)
        w = self.gyro_lp(gyro) if self.gyro_lp is not None else gyro
        return self.q, w


@dataclass
class BaseEstimate:
    """Estimated floating-base state, world frame (thesis 3.2.1)."""

    R_b: np.ndarray
    omega_b: np.ndarray
    x_b: np.ndarray
    xdot_b: np.ndarray


class BaseEstimator:
    """The estimator of thesis 5.2 for a :class:`~wbc_bench.wbc.model.RobotModel`.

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
        self._imu_cols = model.support_columns(self.imu_id)
        self._H_imu = np.zeros((4, 4))
        self._H_imu_x = np.zeros((1, 4, 4))  # the IMU placement gathered by the model
        self._packed = False  # weights / anchored poses as the kernel's arrays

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
        self._packed = False
        return BaseEstimate(R_b, np.zeros(3), x_b, np.zeros(3))

    def anchor(self, name: str, R: np.ndarray, x: np.ndarray) -> None:
        """Set the world pose of contact ``name`` (after it was placed)."""
        self.contact_pose[name] = (np.asarray(R, float).copy(), np.asarray(x, float).copy())
        self._packed = False

    def set_weights(self, weights: Mapping[str, float]) -> None:
        w = {k: float(v) for k, v in weights.items() if v > 0}
        s = sum(w.values())
        if s <= 0:
            raise ValueError("BaseEstimator: at least one contact needs a positive weight")
        unknown = set(w) - set(self.model.frames)
        if unknown:
            raise KeyError(f"BaseEstimator: unknown contact frames {sorted(unknown)}")
        self.weights = {k: v / s for k, v in w.items()}
        self._packed = False

    def _pack(self) -> None:
        """The weighted contacts (frame ids, moving columns, anchored poses, weights) as the
        arrays of :func:`_estimate_full_imu`."""
        names = list(self.weights)
        fids = [self.model._frame_ids[n] for n in names]
        self._w_fids = fids
        self._w = np.array([self.weights[n] for n in names])
        self._cols = np.stack([self.model.support_columns(f) for f in fids])
        self._Rc = np.array([self.contact_pose[n][0] for n in names])
        self._X = np.array([self.contact_pose[n][1] for n in names])
        self._Hc = np.zeros((len(names), 4, 4))
        self._Hc_idx = np.arange(len(names), dtype=np.int64)
        #: the weighted contacts' indices among the model's task frames (update_from_model)
        self._frame_idx = np.array([self.model.frames.index(n) for n in names], dtype=np.int64)
        self._packed = True

    # -------------------------------------------------------------- the tick
    def update(self, q_joints: np.ndarray, qdot: np.ndarray, imu_quat_wxyz: np.ndarray,
               imu_gyro: np.ndarray) -> BaseEstimate:
        """One estimation step (Fig. 5.2) from encoders and IMU."""
        if self.alpha_imu >= 1.0 and self.fast_path:
            return self._update_full_imu(q_joints, qdot, imu_quat_wxyz, imu_gyro)
        self._relative_kinematics(q_joints, qdot)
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

    def _update_full_imu(self, q_joints: np.ndarray, qdot: np.ndarray, imu_quat_wxyz: np.ndarray,
                         imu_gyro: np.ndarray) -> BaseEstimate:
        """:meth:`update` for alpha_IMU = 1 (the thesis experiments), the same estimate in
        fewer operations (:func:`_estimate_full_imu`): only the yaw of the kinematic
        orientation average is used, and the yaw of a quaternion (w, x, y, z) is
        atan2(2 w z, w^2 - z^2) for any scale, so the weighted quaternion sum (11.8) needs
        no normalisation; omega_b is the IMU's. The frames' relative velocities come
        from the joint Jacobians (one Pinocchio pass, no per-frame velocity calls)."""
        if not self._packed:
            self._pack()
        pm, pd = self.pm, self.pd
        q, v = self._q, self._v
        q[7:] = q_joints
        v[6:] = qdot
        pin.computeJointJacobians(pm, pd, q)  # base at the origin (q[0:7] stays neutral)
        pin.updateFramePlacements(pm, pd)
        oMf, Hc = pd.oMf, self._Hc
        for k, fid in enumerate(self._w_fids):
            Hc[k] = oMf[fid].homogeneous
        self._H_imu[:] = oMf[self.imu_id].homogeneous
        return self._estimate(Hc, self._Hc_idx, pd.J, self._H_imu, imu_quat_wxyz, imu_gyro)

    def _estimate(self, Hc: np.ndarray, idx: np.ndarray, J: np.ndarray, H_imu: np.ndarray,
                  imu_quat_wxyz: np.ndarray, imu_gyro: np.ndarray) -> BaseEstimate:
        """:func:`_estimate_full_imu` on relative kinematics (``self._v`` holds qdot)."""
        est = BaseEstimate(np.empty((3, 3)), np.empty(3), np.empty(3), np.empty(3))
        _estimate_full_imu(Hc, idx, J, self._cols, self._v, self._Rc, self._X, self._w, H_imu, self._imu_cols,
                           np.asarray(imu_quat_wxyz, float), np.asarray(imu_gyro, float),
                           est.R_b, est.omega_b, est.x_b, est.xdot_b)
        return est

    def update_from_model(self, q_joints: np.ndarray, qdot: np.ndarray, imu_quat_wxyz: np.ndarray,
                          imu_gyro: np.ndarray) -> BaseEstimate:
        """:meth:`update` (alpha_IMU = 1) on the kinematics of the model's own
        :meth:`~wbc_bench.wbc.model.RobotModel.relative_kinematics` for these joint angles
        (run here), so that the model then only moves them to the estimate
        (:meth:`~wbc_bench.wbc.model.RobotModel.update_from_relative`): one Pinocchio pass per
        tick. Same estimate as :meth:`update`."""
        return self.update_from_model_pinocchio(q_joints, qdot, imu_quat_wxyz, imu_gyro)[0]

    def update_from_model_pinocchio(self, q_joints: np.ndarray, qdot: np.ndarray, imu_quat_wxyz: np.ndarray,
                                    imu_gyro: np.ndarray) -> tuple[BaseEstimate, np.ndarray, np.ndarray]:
        """:meth:`update_from_model` and :meth:`to_pinocchio` of its estimate in one
        call (the tick's path): returns (estimate, q, v), fresh arrays."""
        if not (self.alpha_imu >= 1.0 and self.fast_path):
            raise ValueError("update_from_model is the alpha_IMU = 1 fast path")
        if not self._packed:
            self._pack()
        m = self.model
        m.relative_kinematics(q_joints, (self.imu_id,), self._H_imu_x)
        self._v[6:] = qdot
        est = BaseEstimate(np.empty((3, 3)), np.empty(3), np.empty(3), np.empty(3))
        q, v = np.empty(self.pm.nq), np.empty(self.pm.nv)
        _estimate_full_imu_pinocchio(m.relative_frame_placements, self._frame_idx, m.pin_arrays[1], self._cols, self._v,
                                     self._Rc, self._X, self._w, self._H_imu_x[0], self._imu_cols,
                                     np.asarray(imu_quat_wxyz, float), np.asarray(imu_gyro, float),
                                     est.R_b, est.omega_b, est.x_b, est.xdot_b, q_joints, q, v)
        return est, q, v

    # ------------------------------------------------------ pin conversion
    def to_pinocchio(self, est: BaseEstimate, q_joints: np.ndarray, qdot: np.ndarray,
                     q_out: np.ndarray | None = None, v_out: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Pinocchio (q, v) of the estimated state (base velocity rotated into the body frame)."""
        q = np.empty(self.pm.nq) if q_out is None else q_out
        v = np.empty(self.pm.nv) if v_out is None else v_out
        _to_pinocchio(np.asarray(est.R_b, float), np.asarray(est.x_b, float), np.asarray(est.xdot_b, float),
                      np.asarray(est.omega_b, float), np.asarray(q_joints, float), np.asarray(qdot, float), q, v)
        return q, v
