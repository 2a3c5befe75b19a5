"""The momentum-based disturbance observer of thesis 8.1.2 (De Luca et al. 2006).

The generalized momentum chi = M nu of the whole robot (6 + n DoF) obeys (8.5)

    chi_dot = C^T nu - g + (0, tau) + J_sup^T F_sup^ext + tau_dist

(M_dot = C + C^T). With the measured joint torques tau, the measured support wrenches
F_sup^ext and the velocity nu, the observer (8.7)

    tau_dist^obsv = K_obsv (M nu - int_0^t (C^T nu - g + (0, tau) + J_sup^T F_sup^ext
                    + tau_dist^obsv) dt - chi(0))

has the first-order error dynamics d/dt tau_dist^obsv = K_obsv (tau_dist - tau_dist^obsv):
a low-pass estimate of the external disturbances. If they act on the interaction
end-effectors only (8.8), the weighted pseudoinverse of J_int^T gives their wrenches (8.9);
(8.16) maps those to the LIPM's disturbance torque about the world origin.

Coordinates: Pinocchio's free-flyer velocity (base twist in the base frame, then the
joint rates) — (8.5) holds in any generalized coordinates; the Jacobians are the frames'
``LOCAL_WORLD_ALIGNED`` ones, so a wrench is (force, torque about the frame's origin) in
world axes. The model is the controller's (:class:`~wbc_bench.wbc.model.RobotModel`): the
observer estimates everything the model does not explain, unmodelled joint friction and
rotor inertia included.
"""

from __future__ import annotations

from typing import Mapping, Sequence

import numpy as np
import pinocchio as pin

__all__ = ["MomentumObserver", "lipm_disturbance"]

_LWA = pin.ReferenceFrame.LOCAL_WORLD_ALIGNED


class MomentumObserver:
    """The observer (8.5)-(8.7) and the wrench estimate (8.9).

    Args:
        pin_model: the Pinocchio model of the robot (``RobotModel.pin_model``).
        actuated: the joint-velocity indices (0..n-1) of the measured joint torques, in
            the order of the ``tau`` passed to :meth:`update`.
        gain: K_obsv (1/s), a scalar or one per DoF (6 + n,).
        dt: the update period (s).
    """

    def __init__(self, pin_model: pin.Model, actuated: Sequence[int], gain: float | np.ndarray = 50.0,
                 dt: float = 1e-3) -> None:
        self.model = pin_model
        self.data = pin_model.createData()
        nv = pin_model.nv
        self.K = np.broadcast_to(np.asarray(gain, float), (nv,)).copy()
        if np.any(self.K <= 0) or not dt > 0:
            raise ValueError(f"gain must be > 0 and dt > 0 (got {gain}, {dt})")
        self.dt = float(dt)
        self.actuated = 6 + np.asarray(actuated, int)
        self.tau_dist = np.zeros(nv)
        self._integral = np.zeros(nv)
        self._p0 = np.zeros(nv)
        self._rhs = np.zeros(nv)
        self._started = False
        self._fid: dict[str, int] = {}
        self._foot: dict[int, tuple[int, np.ndarray, np.ndarray]] = {}
        #: the support wrenches of the last update (frame -> (6,), world axes)
        self.support_wrenches: dict[str, np.ndarray] = {}
        self._zero = np.zeros(nv)
        self._jac: dict[str, np.ndarray] = {}

    def frame_id(self, name: str) -> int:
        fid = self._fid.get(name)
        if fid is None:
            if not self.model.existFrame(name):
                raise KeyError(f"frame {name!r} not in the Pinocchio model")
            fid = self._fid[name] = self.model.getFrameId(name)
        return fid

    def reset(self) -> None:
        """Start over: the next :meth:`update` takes chi(0) = M nu of its state."""
        self.tau_dist[:] = 0.0
        self._integral[:] = 0.0
        self._started = False

    def _momentum_terms(self, q: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """chi = M nu and C^T nu - g (RNEA with zero velocity and nu as acceleration: M nu + g)."""
        m, d = self.model, self.data
        g = pin.computeGeneralizedGravity(m, d, q).copy()
        p = pin.rnea(m, d, q, self._zero, v) - g
        C = pin.computeCoriolisMatrix(m, d, q, v)
        return p, C.T @ v - g

    def ground_wrench_from_ft(self, site: str, sensor: np.ndarray) -> np.ndarray:
        """The ground's wrench on a foot (6,: force, torque about the sensor's site, world
        axes) from an ankle F/T reading ``sensor`` (6,: the force and torque that the
        ankle exerts on the foot, in the site's frame: MuJoCo's force/torque sensors), the
        foot's weight compensated with the model's foot inertia (the supporting foot at
        rest). Uses the placements of the last kinematics (:meth:`update` calls it)."""
        m, d = self.model, self.data
        fid = self.frame_id(site)
        foot = self._foot.get(fid)
        if foot is None:  # the foot's inertia: the body of the sensor frame's joint
            j = m.frames[fid].parentJoint
            foot = self._foot[fid] = (j, m.inertias[j].mass * m.gravity.linear, m.inertias[j].lever.copy())
        j, w, lever = foot  # w: the foot's weight (N, world)
        oMf, oMi = d.oMf[fid], d.oMi[j]
        R, p = oMf.rotation, oMf.translation
        r = oMi.rotation @ lever + oMi.translation - p
        s = np.asarray(sensor, float)
        out = np.empty(6)
        out[0:3] = -R @ s[0:3] - w
        out[3:6] = -R @ s[3:6] - _cross(r, w)
        return out

    def update(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray, ft: Mapping[str, np.ndarray] | None = None,
               wrenches: Mapping[str, np.ndarray] | None = None) -> np.ndarray:
        """One step of (8.7): ``q``, ``v`` Pinocchio's configuration and velocity, ``tau``
        the measured joint torques (the ``actuated`` joints), the measured support wrenches
        F_sup^ext as ankle F/T readings ``ft`` (site name -> (6,), see
        :meth:`ground_wrench_from_ft`) and/or ``wrenches`` (frame name -> (6,): force,
        torque about the frame's origin, world axes). Returns tau_dist^obsv (6 + n,)."""
        m, d = self.model, self.data
        p, b = self._momentum_terms(q, v)
        pin.computeJointJacobians(m, d, q)  # (after crba and C: they reuse the buffers)
        pin.updateFramePlacements(m, d)
        rhs = self._rhs
        rhs[:] = b
        rhs[self.actuated] += tau
        sup = dict(wrenches or {})
        for site, s in (ft or {}).items():
            sup[site] = self.ground_wrench_from_ft(site, s)
        self.support_wrenches = sup
        self._jac.clear()
        for name, F in sup.items():
            rhs += self.jacobian(name).T @ np.asarray(F, float)
        if not self._started:
            self._p0[:] = p
            self._started = True
        else:
            self._integral += (rhs + self.tau_dist) * self.dt
        self.tau_dist[:] = self.K * (p - self._integral - self._p0)
        return self.tau_dist

    def jacobian(self, name: str) -> np.ndarray:
        """The frame's ``LOCAL_WORLD_ALIGNED`` Jacobian (6, 6 + n) at the last :meth:`update`
        (computed once per update)."""
        J = self._jac.get(name)
        if J is None:
            J = self._jac[name] = pin.getFrameJacobian(self.model, self.data, self.frame_id(name), _LWA)
        return J

    def interaction_wrenches(self, frames: Sequence[str], Q: np.ndarray | None = None) -> np.ndarray:
        """(8.9): the interaction wrenches (k, 6; force, torque about each frame's origin,
        world axes) that explain tau_dist^obsv by (8.8), with the weighted pseudoinverse
        J^{Q+} = Q^-1 J^T (J Q^-1 J^T)^-1 of J_int^T (``Q``: (6 + n,) weights, default 1).
        Call after :meth:`update` (its kinematics)."""
        J = np.vstack([self.jacobian(f) for f in frames])
        JW = J if Q is None else J / np.asarray(Q, float)  # J Q^-1
        A = JW @ J.T
        A.flat[:: A.shape[0] + 1] += 1e-9
        F = np.linalg.solve(A, JW @ self.tau_dist)
        return F.reshape(len(frames), 6)

    def frame_positions(self, frames: Sequence[str]) -> np.ndarray:
        """The frames' world positions (k, 3) of the last :meth:`update`."""
        return np.array([self.data.oMf[self.frame_id(f)].translation for f in frames])


def lipm_disturbance(wrenches: np.ndarray, points: np.ndarray, origin: np.ndarray) -> np.ndarray:
    """(8.16): the torque (tau_x, tau_y) about the world point ``origin`` of the wrenches
    (k, 6: force, torque about ``points`` (k, 3), world axes) — the disturbance input of
    the LIPM (8.4)."""
    W = np.asarray(wrenches, float)
    r = np.asarray(points, float) - origin
    f = W[:, 0:3]
    tx = W[:, 3] + r[:, 1] * f[:, 2] - r[:, 2] * f[:, 1]
    ty = W[:, 4] + r[:, 2] * f[:, 0] - r[:, 0] * f[:, 2]
    return np.array([tx.sum(), ty.sum()])


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """a x b of two 3-vectors (numpy's cross costs ~20 us a call)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])
