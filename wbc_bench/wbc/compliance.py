"""Cartesian compliance: a 6-D spring-damper between F_A and a desired frame F_D (thesis Chapter 4).

All vectors are world-aligned (``DESIGN.md``): positions ``x`` [m], rotations
``R`` (frame -> world), twists ``v = (xdot, omega)`` [m/s, rad/s] with
``S(omega) = Rdot R^T`` (4.1), wrenches ``F = (f, tau)`` [N, N m] at the frame
origin.  Control error (4.2): ``x_DA = x_A - x_D``, ``R_DA = R_D^T R_A``.

The stiffness and damping parameters are constant matrices given in a
reference frame F_ref (Table 4.2), chosen by ``frame``:

* ``"W"``: world, ``R_ref = I``;
* ``"A"``: the controlled frame, ``R_ref = R_A``;
* ``"D"``: the desired frame, ``R_ref = R_D``.

Implemented (wrench on F_A, Table 4.3; ``K_t = R_ref K_trans R_ref^T``):

* translation, potential (4.12) ``V_t = 1/2 x_DA^T K_t x_DA``; force
  ``-K_t x_DA``; torque ``S(x_DA) K_t x_DA`` for ``"A"`` (4.16), zero for
  ``"W"`` (4.15) and ``"D"`` (4.17);
* rotation via the co-stiffness ``Kc = 1/2 tr(K_rot) I - K_rot`` (4.22),
  ``V_r = -tr(R_A^T R_ref Kc R_ref^T R_D) + tr(Kc)``; torque
  ``S(tau) = 2 as(M)`` with ``M = Kc R_D R_A^T`` for ``"W"`` (4.28) and
  ``M = R_D Kc R_A^T`` for ``"A"`` and ``"D"`` (4.29), (4.30);
* constant viscous damping D' (6x6, in F_ref), (4.31)-(4.34):
  ``-D (v_A - Omega_AD v_D)`` with ``D = diag(R_ref, R_ref) D' diag(R_ref, R_ref)^T``
  and ``Omega_AD`` of Table 4.4.

Together ``F_A = -(grad V)^T - D (v_A - Omega_AD v_D)`` (4.10), where
``grad V = dV/dv_A`` includes the rotation of F_ref with F_A for ``"A"``.
The wrench on F_D follows from (4.9): ``F_D = -Omega_AD^T F_A``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wbc_bench.jit import kernel
from wbc_bench.wbc.spatial import adjoint_world, skew

__all__ = ["CartesianCompliance", "ReferenceFrame"]

Array = NDArray[np.float64]
ReferenceFrame = Literal["W", "A", "D"]


def _as_matrix(value: ArrayLike | float, shape: int, name: str) -> Array:
    """Scalar -> s I, vector -> diag, matrix -> copy; shape (n, n)."""
    a = np.asarray(value, dtype=float)
    if a.ndim == 0:
        return float(a) * np.eye(shape)
    if a.shape == (shape,):
        return np.diag(a)
    if a.shape == (shape, shape):
        return a.copy()
    raise ValueError(
        f"{name} must be a scalar, ({shape},) or ({shape}, {shape}); got shape {a.shape}"
    )


def _check_sym(M: Array, name: str, definite: bool) -> None:
    if not np.all(np.isfinite(M)):
        raise ValueError(f"{name} must be finite")
    if not np.allclose(M, M.T, rtol=0.0, atol=1e-9 * max(1.0, float(np.abs(M).max()))):
        raise ValueError(f"{name} must be symmetric")
    ev = np.linalg.eigvalsh(M)
    if definite and ev.min() <= 0.0:
        raise ValueError(f"{name} must be positive definite (min eigenvalue {ev.min():.3g})")
    if not definite and ev.min() < -1e-12 * max(1.0, float(ev.max())):
        raise ValueError(f"{name} must be positive semi-definite (min eigenvalue {ev.min():.3g})")


@kernel
def _wrench_diagonal_kernel(x, R, v, x_d, R_d, v_d, has_vd, frame_w, p, tr_K_co, out):  # pragma: no cover
    """(4.10) for diagonal K, D' needing no rotation (``CartesianCompliance.diagonal_fast``,
    packed in ``p`` = (k_t, kc, d_t, d_r) per axis): f = -K x_DA - D_t (xdot - (Omega_AD
    v_D)_t); M = Kc R_D R_A^T (4.28), S(tau) = M - M^T; V = 1/2 x_DA^T K x_DA + tr(Kc)
    - tr(M) (4.12), (4.22), with Omega_AD of Table 4.4 applied to a moving setpoint's twist
    ``v_d`` (if ``has_vd``). Writes ``out``, returns V."""
    m = np.empty((3, 3))  # R_D R_A^T
    for i in range(3):
        for j in range(3):
            m[i, j] = R_d[i, 0] * R[j, 0] + R_d[i, 1] * R[j, 1] + R_d[i, 2] * R[j, 2]
    ex, ey, ez = x[0] - x_d[0], x[1] - x_d[1], x[2] - x_d[2]
    vx, vy, vz, wx, wy, wz = v[0], v[1], v[2], v[3], v[4], v[5]
    if has_vd:
        ux, uy, uz, ox, oy, oz = v_d[0], v_d[1], v_d[2], v_d[3], v_d[4], v_d[5]
        if frame_w:  # diag(I, R_A R_D^T) = diag(I, m^T)
            vx, vy, vz = vx - ux, vy - uy, vz - uz
            wx -= m[0, 0] * ox + m[1, 0] * oy + m[2, 0] * oz
            wy -= m[0, 1] * ox + m[1, 1] * oy + m[2, 1] * oz
            wz -= m[0, 2] * ox + m[1, 2] * oy + m[2, 2] * oz
        else:  # Ad(I, x_AD), x_AD = x_D - x_A = -e: v_A = u + x_AD x omega_D
            vx -= ux + (-ey) * oz - (-ez) * oy
            vy -= uy + (-ez) * ox - (-ex) * oz
            vz -= uz + (-ex) * oy - (-ey) * ox
            wx, wy, wz = wx - ox, wy - oy, wz - oz
    k0, k1, k2, c0, c1, c2 = p[0], p[1], p[2], p[3], p[4], p[5]
    out[0] = -k0 * ex - p[6] * vx
    out[1] = -k1 * ey - p[7] * vy
    out[2] = -k2 * ez - p[8] * vz
    out[3] = c2 * m[2, 1] - c1 * m[1, 2] - p[9] * wx
    out[4] = c0 * m[0, 2] - c2 * m[2, 0] - p[10] * wy
    out[5] = c1 * m[1, 0] - c0 * m[0, 1] - p[11] * wz
    return 0.5 * (k0 * ex * ex + k1 * ey * ey + k2 * ez * ez) + tr_K_co - (c0 * m[0, 0] + c1 * m[1, 1] + c2 * m[2, 2])


@kernel
def _reference_diagonal_kernel(x, R, v, x_d, R_d, v_d, has_vd, frame_w, p, tr_K_co, base, out):  # pragma: no cover
    """out = base - F_cpl with F_cpl of :func:`_wrench_diagonal_kernel`; returns V."""
    V = _wrench_diagonal_kernel(x, R, v, x_d, R_d, v_d, has_vd, frame_w, p, tr_K_co, out)
    for i in range(6):
        out[i] = base[i] - out[i]
    return V


class CartesianCompliance:
    """Spring-damper of thesis Chapter 4 acting on frame F_A towards F_D.

    Args:
        K_trans: translational stiffness [N/m], SPD (3, 3) (or diagonal / scalar), in F_ref.
        K_rot: rotational stiffness [N m/rad], SPD (3, 3) (or diagonal / scalar), in F_ref.
        D_trans: translational damping [N s/m], symmetric PSD (3, 3) (default 0).
        D_rot: rotational damping [N m s/rad], symmetric PSD (3, 3) (default 0).
        frame: reference frame of the parameters, ``"W"``, ``"A"`` or ``"D"``.
        D: optional full (6, 6) damping D' in F_ref (overrides D_trans, D_rot),
            to allow translation-rotation coupling.

    Raises:
        ValueError: on a bad shape, asymmetric or non-definite matrix, or frame.
    """

    def __init__(
        self,
        K_trans: ArrayLike | float,
        K_rot: ArrayLike | float,
        D_trans: ArrayLike | float | None = None,
        D_rot: ArrayLike | float | None = None,
        frame: ReferenceFrame = "W",
        *,
        D: ArrayLike | None = None,
    ) -> None:
        if frame not in ("W", "A", "D"):
            raise ValueError(f"frame must be 'W', 'A' or 'D', got {frame!r}")
        self.frame: ReferenceFrame = frame
        self.K_trans = _as_matrix(K_trans, 3, "K_trans")
        self.K_rot = _as_matrix(K_rot, 3, "K_rot")
        _check_sym(self.K_trans, "K_trans", definite=True)
        _check_sym(self.K_rot, "K_rot", definite=True)
        #: co-stiffness matrix (4.22), in F_ref
        self.K_co = 0.5 * np.trace(self.K_rot) * np.eye(3) - self.K_rot
        self._tr_K_co = float(np.trace(self.K_co))
        if D is not None:
            self.D_prime = _as_matrix(D, 6, "D")
        else:
            self.D_prime = np.zeros((6, 6))
            if D_trans is not None:
                self.D_prime[:3, :3] = _as_matrix(D_trans, 3, "D_trans")
            if D_rot is not None:
                self.D_prime[3:, 3:] = _as_matrix(D_rot, 3, "D_rot")
        _check_sym(self.D_prime, "D", definite=False)
        for arr in (self.K_trans, self.K_rot, self.K_co, self.D_prime):
            arr.flags.writeable = False
        #: Per-axis (k_t, kc, d_t, d_r) (kc: diagonal of the co-stiffness K_co) when K
        #: and D' are diagonal and do not need rotating: reference frame "W", or scalar
        #: multiples of I in any frame (R k I R^T = k I; S(e) k e = 0; Kc = k_r/2 I
        #: commutes with R). Then :meth:`wrench` takes a short path, same result.
        self.diagonal_fast: tuple[tuple[float, ...], ...] | None = None
        D = self.D_prime
        blocks = [self.K_trans, self.K_rot, D[:3, :3], D[3:, 3:]]
        diag = all(np.array_equal(B, np.diag(np.diag(B))) for B in blocks) and not D[:3, 3:].any() \
            and not D[3:, :3].any()
        iso = diag and all(np.all(np.diag(B) == B[0, 0]) for B in blocks)
        if diag and (frame == "W" or iso):
            self.diagonal_fast = (tuple(np.diag(self.K_trans)), tuple(np.diag(self.K_co)),
                                  tuple(np.diag(D[:3, :3])), tuple(np.diag(D[3:, 3:])))
        self._p_fast = np.array(self.diagonal_fast, dtype=float).ravel() if self.diagonal_fast else None
        self._frame_w = frame == "W"
        self._no_vd = np.zeros(6)
        # scratch for the 1 kHz loop
        self._Kt = np.empty((3, 3))
        self._M = np.empty((3, 3))
        self._Rb = np.zeros((6, 6))
        self._RD = np.empty((6, 6))
        self._Dw = np.empty((6, 6))
        self._Om = np.empty((6, 6))
        self._dv = np.empty(6)
        self._S = np.empty((3, 3))

    # -- pieces -------------------------------------------------------------------------

    def _R_ref(self, R: Array, R_d: Array) -> Array | None:
        return None if self.frame == "W" else (R if self.frame == "A" else R_d)

    def _stiffness(self, x: Array, R: Array, x_d: Array, R_d: Array, F: Array) -> float:
        """Write ``-(grad V)^T`` into ``F``; return ``V`` [J]."""
        R_ref = self._R_ref(R, R_d)
        e = x - x_d  # x_DA (4.2)
        if R_ref is None:
            Kt = self.K_trans
        else:
            Kt = np.matmul(np.matmul(R_ref, self.K_trans, out=self._M), R_ref.T, out=self._Kt)
        f = Kt @ e
        V = 0.5 * float(e @ f)  # (4.12)
        F[:3] = -f
        if self.frame == "A":  # (4.16)
            np.matmul(skew(e, self._S), f, out=F[3:])
        else:  # (4.15), (4.17)
            F[3:] = 0.0
        # rotation: M = Kc R_D R_A^T ("W", 4.28) or R_D Kc R_A^T ("A"/"D", 4.29/4.30);
        # V_r = tr(Kc) - tr(M) (4.22), S(tau) = M - M^T.
        M = self._M
        if self.frame == "W":
            np.matmul(self.K_co, R_d, out=self._S)
        else:
            np.matmul(R_d, self.K_co, out=self._S)
        np.matmul(self._S, R.T, out=M)
        V += self._tr_K_co - (M[0, 0] + M[1, 1] + M[2, 2])
        F[3] += M[2, 1] - M[1, 2]
        F[4] += M[0, 2] - M[2, 0]
        F[5] += M[1, 0] - M[0, 1]
        return V

    def potential(self, x: ArrayLike, R: ArrayLike, x_d: ArrayLike, R_d: ArrayLike) -> float:
        """Elastic energy ``V = V_t + V_r`` [J], (4.12) + (4.22).

        Non-negative, zero only at ``x = x_d, R = R_d`` (up to rounding ~1e-15 tr(K_rot)).
        """
        F = np.empty(6)
        return self._stiffness(
            np.asarray(x, float), np.asarray(R, float), np.asarray(x_d, float),
            np.asarray(R_d, float), F,
        )

    def omega_ad(self, x: ArrayLike, R: ArrayLike, x_d: ArrayLike, R_d: ArrayLike,
                 out: Array | None = None) -> Array:
        """Mapping ``Omega_AD`` of Table 4.4 (6, 6).

        ``"W"``: ``diag(I, R_A R_D^T)``; ``"A"``, ``"D"``: ``Ad(I, x_AD)`` with
        ``x_AD = x_D - x_A``.  ``Omega_AD v_D`` is the twist the desired motion
        imposes at F_A; ``F_D = -Omega_AD^T F_A`` (4.9).
        """
        if out is None:
            out = np.empty((6, 6))
        if self.frame == "W":
            out[:] = 0.0
            out[0, 0] = out[1, 1] = out[2, 2] = 1.0
            np.matmul(np.asarray(R), np.asarray(R_d).T, out=out[3:, 3:])
        else:
            adjoint_world(np.asarray(x_d) - np.asarray(x), out)
        return out

    def damping_matrix(self, R: ArrayLike, R_d: ArrayLike, out: Array | None = None) -> Array:
        """World damping ``D = diag(R_ref, R_ref) D' diag(R_ref, R_ref)^T`` (Table 4.2)."""
        if out is None:
            out = np.empty((6, 6))
        R_ref = self._R_ref(np.asarray(R), np.asarray(R_d))
        if R_ref is None:
            out[:] = self.D_prime
            return out
        Rb = self._Rb
        Rb[:3, :3] = R_ref
        Rb[3:, 3:] = R_ref
        np.matmul(np.matmul(Rb, self.D_prime, out=self._RD), Rb.T, out=out)
        return out

    # -- main entry ---------------------------------------------------------------------

    def reference_wrench(self, base: Array, x: Array, R: Array, v: Array, x_d: Array, R_d: Array,
                         v_d: Array | None, out: Array) -> float:
        """``out = base - F_A`` with the compliance wrench F_A of :meth:`wrench` — the cQP
        reference of an end-effector under this compliance (6.12, 6.107: F_def - F_cpl, with
        F_cpl the wrench the robot applies; see the sign note in :mod:`wbc_bench.wbc.qp`) —
        for float64 arrays (no conversions: the control tick). Returns V."""
        if self._p_fast is None:
            F, V = self.wrench(x, R, v, x_d, R_d, v_d)
            np.subtract(base, F, out=out)
            return V
        has_vd = v_d is not None
        return _reference_diagonal_kernel(x, R, v, x_d, R_d, v_d if has_vd else self._no_vd, has_vd,
                                          self._frame_w, self._p_fast, self._tr_K_co, base, out)

    def wrench(
        self,
        x: ArrayLike,
        R: ArrayLike,
        v: ArrayLike,
        x_d: ArrayLike,
        R_d: ArrayLike,
        v_d: ArrayLike | None = None,
        out: Array | None = None,
    ) -> tuple[Array, float]:
        """Compliance wrench on F_A and elastic energy, thesis (4.10).

        ``F_A = -(grad V)^T - D (v_A - Omega_AD v_D)``.

        Args:
            x, R: position [m] (3,) and rotation (3, 3) of F_A.
            v: twist of F_A (xdot [m/s], omega [rad/s]) (6,), world-aligned.
            x_d, R_d: desired position and rotation (F_D).
            v_d: twist of F_D (6,); ``None`` means a fixed setpoint.
            out: optional (6,) array for the wrench.
        Returns:
            ``(F, V)``: world-aligned wrench (f [N], tau [N m]) at the origin
            of F_A, and ``V = V_t + V_r`` [J].
        """
        if out is None:
            out = np.empty(6)
        x = np.asarray(x, float)
        R = np.asarray(R, float)
        x_d = np.asarray(x_d, float)
        R_d = np.asarray(R_d, float)
        if self._p_fast is not None:
            has_vd = v_d is not None
            V = _wrench_diagonal_kernel(x, R, np.asarray(v, float), x_d, R_d,
                                        np.asarray(v_d, float) if has_vd else self._no_vd, has_vd,
                                        self._frame_w, self._p_fast, self._tr_K_co, out)
            return out, V
        V = self._stiffness(x, R, x_d, R_d, out)
        dv = self._dv
        dv[:] = v
        if v_d is not None:
            dv -= self.omega_ad(x, R, x_d, R_d, self._Om) @ np.asarray(v_d, float)
        out -= self.damping_matrix(R, R_d, self._Dw) @ dv
        return out, V
