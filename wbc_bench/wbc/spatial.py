"""Rigid-body transformations of twists and wrenches (thesis Section 3.1).

Conventions (``DESIGN.md``): a twist is ``v = (v_lin, omega)`` [m/s, rad/s] and
a wrench is ``F = (f, tau)`` [N, N m], both expressed in world-aligned
coordinates at the origin of the frame they belong to (Pinocchio's
``LOCAL_WORLD_ALIGNED``), as in thesis (3.6)-(3.8).  Rotation matrices ``R``
map frame coordinates to world coordinates (``x_W = R x_local``).
Quaternions are ``(w, x, y, z)`` (MuJoCo) unless a name says ``xyzw``
(Pinocchio, SciPy).

Functions that take ``out=`` write into a preallocated array and return it, so
the 1 kHz loop can avoid allocations; without ``out`` a new array is returned.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from numpy.typing import ArrayLike, NDArray

from wbc_bench.jit import inline_kernel, kernel

__all__ = [
    "skew",
    "vee",
    "adjoint",
    "adjoint_inv",
    "adjoint_world",
    "shift_wrench",
    "shift_twist",
    "blockdiag_rotation",
    "rotate_wrench",
    "exp_so3",
    "rotation_error",
    "quat_wxyz_to_xyzw",
    "quat_xyzw_to_wxyz",
    "quat_to_rotation",
    "rotation_to_quat",
    "mat2quat_kernel",
    "quat2mat_kernel",
    "exp_so3_kernel",
    "shift_wrench_kernel",
    "shift_twist_kernel",
    "rotate_wrench_kernel",
    "shift_wrenches",
]

Array = NDArray[np.float64]


def skew(v: ArrayLike, out: Array | None = None) -> Array:
    """Cross-product matrix ``S(v)`` of Definition 3.1, ``S(v) @ w == v x w``.

    Args:
        v: vector (3,).
        out: optional (3, 3) array to write into.
    Returns:
        (3, 3) skew-symmetric matrix.
    """
    if out is None:
        out = np.empty((3, 3))
    x, y, z = v[0], v[1], v[2]
    out[0, 0] = 0.0
    out[0, 1] = -z
    out[0, 2] = y
    out[1, 0] = z
    out[1, 1] = 0.0
    out[1, 2] = -x
    out[2, 0] = -y
    out[2, 1] = x
    out[2, 2] = 0.0
    return out


def vee(M: ArrayLike, out: Array | None = None) -> Array:
    """Inverse of :func:`skew` applied to the skew part: ``vee(S(v)) == v``.

    For a general (3, 3) matrix this returns the vector of ``as(M) = (M - M^T)/2``
    (the asymmetric part used in thesis (4.21)-(4.30)).
    """
    M = np.asarray(M)
    if out is None:
        out = np.empty(3)
    out[0] = 0.5 * (M[2, 1] - M[1, 2])
    out[1] = 0.5 * (M[0, 2] - M[2, 0])
    out[2] = 0.5 * (M[1, 0] - M[0, 1])
    return out


def adjoint(R: ArrayLike, x: ArrayLike, out: Array | None = None) -> Array:
    """Adjoint matrix ``Ad(R, x) = [[R, S(x) R], [0, R]]`` of Definition 3.2.

    With ``R = R_AB`` and ``x = ^A x_AB`` it maps the twist of F_B (in B) to
    the twist of F_A (in A), (3.4); its transpose maps wrenches from A to B,
    (3.5).

    Args:
        R: rotation (3, 3).
        x: position [m] (3,).
        out: optional (6, 6) array.
    """
    R = np.asarray(R)
    if out is None:
        out = np.empty((6, 6))
    out[:3, :3] = R
    skew(x, out[3:, 3:])  # scratch: S(x) in the lower-right block
    np.matmul(out[3:, 3:], R, out=out[:3, 3:])
    out[3:, :3] = 0.0
    out[3:, 3:] = R
    return out


def adjoint_inv(R: ArrayLike, x: ArrayLike, out: Array | None = None) -> Array:
    """Inverse adjoint ``Ad(R, x)^-1 = Ad(R^T, -R^T x)`` (Definition 3.2)."""
    R = np.asarray(R)
    x = np.asarray(x)
    return adjoint(R.T, -(R.T @ x), out)


def adjoint_world(x_ab: ArrayLike, out: Array | None = None) -> Array:
    """World-coordinate adjoint ``Ad(I, x_AB) = [[I, S(x_AB)], [0, I]]``, (3.7).

    ``x_AB = x_B - x_A`` [m] (world coordinates).  Maps twists
    ``v_A = Ad(I, x_AB) v_B``, (3.7), and wrenches ``F_B = Ad(I, x_AB)^T F_A``,
    (3.8).
    """
    if out is None:
        out = np.empty((6, 6))
    out[:3, :3] = 0.0
    out[0, 0] = out[1, 1] = out[2, 2] = 1.0
    skew(x_ab, out[:3, 3:])
    out[3:, :3] = 0.0
    out[3:, 3:] = 0.0
    out[3, 3] = out[4, 4] = out[5, 5] = 1.0
    return out


@inline_kernel
def shift_wrench_kernel(F, x_from, x_to, out):  # pragma: no cover - compiled
    """(3.8): ``out = Ad(I, x_to - x_from)^T F``: f unchanged, tau + (x_from - x_to) x f
    (``out`` must not alias ``F``)."""
    d0 = x_from[0] - x_to[0]
    d1 = x_from[1] - x_to[1]
    d2 = x_from[2] - x_to[2]
    out[0], out[1], out[2] = F[0], F[1], F[2]
    out[3] = F[3] + d1 * F[2] - d2 * F[1]
    out[4] = F[4] + d2 * F[0] - d0 * F[2]
    out[5] = F[5] + d0 * F[1] - d1 * F[0]


@inline_kernel
def shift_twist_kernel(v, x_from, x_to, out):  # pragma: no cover - compiled
    """(3.7): ``out = Ad(I, x_from - x_to) v``: v_lin + omega x (x_to - x_from), omega
    (``out`` must not alias ``v``)."""
    d0 = x_to[0] - x_from[0]
    d1 = x_to[1] - x_from[1]
    d2 = x_to[2] - x_from[2]
    out[0] = v[0] + v[4] * d2 - v[5] * d1
    out[1] = v[1] + v[5] * d0 - v[3] * d2
    out[2] = v[2] + v[3] * d1 - v[4] * d0
    out[3], out[4], out[5] = v[3], v[4], v[5]


@inline_kernel
def rotate_wrench_kernel(R, F, out):  # pragma: no cover - compiled
    """``out = diag(R, R) F``: a wrench (or twist) from frame to world-aligned coordinates."""
    for i in range(3):
        out[i] = R[i, 0] * F[0] + R[i, 1] * F[1] + R[i, 2] * F[2]
        out[3 + i] = R[i, 0] * F[3] + R[i, 1] * F[4] + R[i, 2] * F[5]


def shift_wrench(
    F: ArrayLike, x_from: ArrayLike, x_to: ArrayLike, out: Array | None = None
) -> Array:
    """Move a world-aligned wrench acting at ``x_from`` to the equivalent one at ``x_to``.

    Thesis (3.8) with A = from, B = to: ``F_to = Ad(I, x_AB)^T F_from`` and
    ``x_AB = x_B - x_A = x_to - x_from``.  Written out::

        f_to   = f
        tau_to = tau - S(x_to - x_from) f = tau + (x_from - x_to) x f

    i.e. the torque about the new point, so ``v_to^T F_to == v_from^T F_from``
    for twists of one rigid body (power invariance).

    Args:
        F: wrench (f [N], tau [N m]) (6,), world-aligned, at ``x_from``.
        x_from, x_to: points [m] in world coordinates (3,).
        out: optional (6,) array (must not alias ``F``).
    """
    if out is None:
        out = np.empty(6)
    shift_wrench_kernel(np.asarray(F, float), np.asarray(x_from, float), np.asarray(x_to, float), out)
    return out


def shift_wrenches(F: ArrayLike, x_from: ArrayLike, x_to: ArrayLike) -> Array:
    """:func:`shift_wrench` batched: wrenches ``F`` (..., 6) at ``x_from`` moved to
    ``x_to`` (each (3,) or broadcastable to (..., 3)); returns a new array."""
    F = np.asarray(F, dtype=float)
    d = np.asarray(x_from, dtype=float) - np.asarray(x_to, dtype=float)
    out = np.array(F, dtype=float, copy=True)
    out[..., 3:] += np.cross(np.broadcast_to(d, F[..., :3].shape), F[..., :3])
    return out


def shift_twist(
    v: ArrayLike, x_from: ArrayLike, x_to: ArrayLike, out: Array | None = None
) -> Array:
    """Twist of the point ``x_to`` of the rigid body whose twist at ``x_from`` is ``v``.

    Thesis (3.7) with A = to, B = from: ``v_to = Ad(I, x_from - x_to) v_from``,
    i.e. ``v_lin_to = v_lin + omega x (x_to - x_from)``, ``omega_to = omega``.
    """
    if out is None:
        out = np.empty(6)
    shift_twist_kernel(np.asarray(v, float), np.asarray(x_from, float), np.asarray(x_to, float), out)
    return out


def blockdiag_rotation(R: ArrayLike, out: Array | None = None) -> Array:
    """``diag(R, R)`` (6, 6): rotates a twist or wrench from frame to world coordinates.

    Used for the damping matrix of Table 4.2 and for contact rows
    (``A_local @ diag(R, R)^T``).  Does not move the reference point.
    """
    if out is None:
        out = np.zeros((6, 6))
    else:
        out[:3, 3:] = 0.0
        out[3:, :3] = 0.0
    out[:3, :3] = R
    out[3:, 3:] = R
    return out


def rotate_wrench(R: ArrayLike, F: ArrayLike, out: Array | None = None) -> Array:
    """``diag(R, R) @ F``: re-express a wrench (or twist) given in frame coordinates in world ones.

    Use ``R.T`` for the opposite direction (world -> frame).  Same point.
    """
    if out is None:
        out = np.empty(6)
    rotate_wrench_kernel(np.asarray(R, float), np.asarray(F, float), out)
    return out


@kernel
def exp_so3_kernel(w, out):  # pragma: no cover - compiled
    th2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2]
    if th2 < 1e-12:
        a = 1.0 - th2 / 6.0
        b = 0.5 - th2 / 24.0
    else:
        th = math.sqrt(th2)
        a = math.sin(th) / th
        b = (1.0 - math.cos(th)) / th2
    x, y, z = w[0], w[1], w[2]
    # I + a S + b S^2, S^2 = w w^T - th2 I
    out[0, 0] = 1.0 + b * (x * x - th2)
    out[1, 1] = 1.0 + b * (y * y - th2)
    out[2, 2] = 1.0 + b * (z * z - th2)
    out[0, 1] = -a * z + b * x * y
    out[1, 0] = a * z + b * x * y
    out[0, 2] = a * y + b * x * z
    out[2, 0] = -a * y + b * x * z
    out[1, 2] = -a * x + b * y * z
    out[2, 1] = a * x + b * y * z


def exp_so3(w: ArrayLike, out: Array | None = None) -> Array:
    """Rodrigues' formula ``exp(S(w)) = I + sin(t)/t S + (1 - cos t)/t^2 S^2`` for a
    rotation vector ``w`` [rad] (3,), t = |w| (series below t^2 = 1e-12)."""
    if out is None:
        out = np.empty((3, 3))
    exp_so3_kernel(np.asarray(w, dtype=float), out)
    return out


def rotation_to_quat(R: ArrayLike) -> Array:
    """Unit quaternion ``(w, x, y, z)`` with ``w >= 0`` of a rotation matrix (MuJoCo's C
    ``mju_mat2Quat``, which runs once or more per control tick)."""
    q = np.empty(4)
    mujoco.mju_mat2Quat(q, np.ascontiguousarray(R, dtype=float).reshape(9))
    if q[0] < 0.0:
        np.negative(q, out=q)
    return q


@kernel
def mat2quat_kernel(R, q):  # pragma: no cover - compiled
    """Unit quaternion (w, x, y, z) of rotation R (Shepperd's branches, as mju_mat2Quat)."""
    tr = R[0, 0] + R[1, 1] + R[2, 2]
    if tr > 0.0:
        s = 2.0 * math.sqrt(tr + 1.0)
        q[0], q[1], q[2], q[3] = 0.25 * s, (R[2, 1] - R[1, 2]) / s, (R[0, 2] - R[2, 0]) / s, (R[1, 0] - R[0, 1]) / s
    elif R[0, 0] > R[1, 1] and R[0, 0] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[0, 0] - R[1, 1] - R[2, 2])
        q[0], q[1], q[2], q[3] = (R[2, 1] - R[1, 2]) / s, 0.25 * s, (R[0, 1] + R[1, 0]) / s, (R[0, 2] + R[2, 0]) / s
    elif R[1, 1] > R[2, 2]:
        s = 2.0 * math.sqrt(1.0 + R[1, 1] - R[0, 0] - R[2, 2])
        q[0], q[1], q[2], q[3] = (R[0, 2] - R[2, 0]) / s, (R[0, 1] + R[1, 0]) / s, 0.25 * s, (R[1, 2] + R[2, 1]) / s
    else:
        s = 2.0 * math.sqrt(1.0 + R[2, 2] - R[0, 0] - R[1, 1])
        q[0], q[1], q[2], q[3] = (R[1, 0] - R[0, 1]) / s, (R[0, 2] + R[2, 0]) / s, (R[1, 2] + R[2, 1]) / s, 0.25 * s
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    for i in range(4):
        q[i] /= n


@kernel
def quat2mat_kernel(q, R):  # pragma: no cover - compiled
    """Rotation matrix of quaternion q (w, x, y, z), normalised first (mju_quat2Mat)."""
    n = math.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    w, x, y, z = q[0] / n, q[1] / n, q[2] / n, q[3] / n
    R[0, 0] = w * w + x * x - y * y - z * z
    R[1, 1] = w * w - x * x + y * y - z * z
    R[2, 2] = w * w - x * x - y * y + z * z
    R[0, 1] = 2.0 * (x * y - w * z)
    R[1, 0] = 2.0 * (x * y + w * z)
    R[0, 2] = 2.0 * (x * z + w * y)
    R[2, 0] = 2.0 * (x * z - w * y)
    R[1, 2] = 2.0 * (y * z - w * x)
    R[2, 1] = 2.0 * (y * z + w * x)


@kernel
def _rotation_error(R, R_d, out):  # pragma: no cover - compiled
    M = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            M[i, j] = R[i, 0] * R_d[j, 0] + R[i, 1] * R_d[j, 1] + R[i, 2] * R_d[j, 2]
    q = np.empty(4)
    mat2quat_kernel(M, q)
    w, x, y, z = q[0], q[1], q[2], q[3]
    if w < 0.0:
        w, x, y, z = -w, -x, -y, -z
    n = math.sqrt(x * x + y * y + z * z)
    s = 2.0 / w if n < 1e-12 else 2.0 * math.atan2(n, w) / n
    out[0], out[1], out[2] = s * x, s * y, s * z


def rotation_error(R: ArrayLike, R_d: ArrayLike) -> Array:
    """World-frame rotation vector ``theta`` [rad] with ``R = exp(S(theta)) R_d``.

    ``theta = log(R R_d^T)``, ``|theta| <= pi``.  The thesis' error
    ``R_DA = R_D^T R_A`` (4.2) has the rotation vector ``R_d^T theta`` (in the
    coordinates of the desired frame).
    """
    out = np.empty(3)
    _rotation_error(np.asarray(R, dtype=float), np.asarray(R_d, dtype=float), out)
    return out


def quat_wxyz_to_xyzw(q: ArrayLike) -> Array:
    """MuJoCo ``(w, x, y, z)`` -> Pinocchio/SciPy ``(x, y, z, w)``."""
    q = np.asarray(q)
    return np.array([q[1], q[2], q[3], q[0]])


def quat_xyzw_to_wxyz(q: ArrayLike) -> Array:
    """Pinocchio/SciPy ``(x, y, z, w)`` -> MuJoCo ``(w, x, y, z)``."""
    q = np.asarray(q)
    return np.array([q[3], q[0], q[1], q[2]])


def quat_to_rotation(q_wxyz: ArrayLike, out: Array | None = None) -> Array:
    """Rotation matrix of a quaternion ``(w, x, y, z)`` (normalised first; MuJoCo's
    ``mju_quat2Mat``)."""
    q = np.asarray(q_wxyz, dtype=float)
    n = math.sqrt(float(q @ q))
    if n == 0.0:
        raise ValueError("quat_to_rotation: zero quaternion")
    if out is None:
        out = np.empty((3, 3))
    mujoco.mju_quat2Mat(out.reshape(9), q / n)
    return out