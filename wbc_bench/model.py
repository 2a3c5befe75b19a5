"""Rigid-body model of the robot in Pinocchio, in the thesis' coordinates (3.2).

:class:`RobotModel` loads the robot-only MJCF (:func:`wbc_bench.robot.robot_xml`) with
``pinocchio.buildModelFromMJCF`` and converts states between MuJoCo and Pinocchio:

* configuration: MuJoCo free joint ``(x, y, z, qw, qx, qy, qz)``, Pinocchio
  ``(x, y, z, qx, qy, qz, qw)``;
* velocity: MuJoCo free joint linear velocity in the *world* frame, angular in the
  *body* frame; Pinocchio both in the body frame;
* joint order: matched by name (both are depth-first, but nothing relies on it).

:meth:`RobotModel.update` runs the Pinocchio computations once per tick and fills a
:class:`RobotState` with read-only arrays in the thesis' world-aligned convention:

* ``v_bar = (xdot_b, omega_b, qdot)`` with base velocities in world coordinates (3.9);
* the CoM frame C (position x_c, orientation R_c = R_b) and the transformation
  ``T_bc`` of (3.19), mapping ``nu = (xdot_c, omega_c, qdot)`` to ``v_bar``;
* the inertia matrix in CoM coordinates ``M = T_bc^T Mbar T_bc`` (3.20), the joint-
  space bias forces, the task-frame Jacobians ``J_i = [Ad_i, J'_i]`` of (3.21)–(3.23) with
  ``Ad_i = Ad(I, x_c - x_i)``.
"""

from __future__ import annotations

import os
import tempfile
from dataclasses import dataclass
from typing import Sequence

import numpy as np
import pinocchio as pin

from wbc_bench.robot import RobotParams, RobotSpec, robot_xml, toro_like_spec
from wbc_bench.spatial import skew

__all__ = ["RobotModel", "RobotState", "UnknownFrame"]


class UnknownFrame(KeyError):
    """A frame name that the model does not know."""


@dataclass
class RobotState:
    """Quantities of one tick, all world-aligned (thesis 3.1.2). Treat as read-only:
    the arrays are the model's buffers and are overwritten by the next update.

    Attributes:
        q, v: Pinocchio configuration and velocity.
        R_b, x_b: base (hip) orientation and position.
        v_bar: (xdot_b, omega_b, qdot) in world coordinates, shape (6+n,).
        x_c, xdot_c: CoM position and velocity.
        nu: (xdot_c, omega_c, qdot), the generalized velocity of (3.20).
        M_bar: inertia matrix for ``v_bar`` (3.9).
        M: inertia matrix in CoM coordinates (3.20).
        h_bar: bias forces C v + g for ``v_bar``.
        T_bc: the transformation (3.19), ``v_bar = T_bc nu``.
        J_com_q: J_bc = d x_bc / dq (3 x n).
        frame_pos, frame_rot: per task frame (name -> (3,), (3, 3)).
        J_bar: per frame, the world-aligned Jacobian w.r.t. ``v_bar`` (6 x (6+n)).
        Ad: per frame, Ad_i = Ad(I, x_c - x_i) (6 x 6), the CoM block of (3.21).
        Jp: per frame, J'_i (6 x n), the joint block of (3.21).
        frame_vel: per frame, the world-aligned twist (6,).
        J_bar_stack, Jp_stack, frame_vel_stack: the same, stacked in the order of
            ``RobotModel.frames`` ((6 psi, 6+n), (6 psi, n), (6 psi,)).
        AdT_stack: the contact map Ad^T = [Ad_1^T ... Ad_psi^T] (6, 6 psi) of (3.24).
        M_pin: the inertia matrix in Pinocchio's coordinates (symmetric).
        Tw_inv: T_w^-1 with v_pin = T_w^-1 v_bar (block-diagonal R_b^T, R_b^T, I).
        mass: total mass of the model.
    """

    q: np.ndarray
    v: np.ndarray
    R_b: np.ndarray
    x_b: np.ndarray
    v_bar: np.ndarray
    x_c: np.ndarray
    xdot_c: np.ndarray
    nu: np.ndarray
    M_bar: np.ndarray
    M: np.ndarray
    h_bar: np.ndarray
    T_bc: np.ndarray
    J_com_q: np.ndarray
    frame_pos: dict[str, np.ndarray]
    frame_rot: dict[str, np.ndarray]
    J_bar: dict[str, np.ndarray]
    Ad: dict[str, np.ndarray]
    Jp: dict[str, np.ndarray]
    frame_vel: dict[str, np.ndarray]
    J_bar_stack: np.ndarray
    Jp_stack: np.ndarray
    AdT_stack: np.ndarray
    frame_vel_stack: np.ndarray
    M_pin: np.ndarray
    Tw_inv: np.ndarray
    mass: float


class RobotModel:
    """Pinocchio model of the TORO-like robot with MuJoCo <-> Pinocchio conversions.

    Args:
        params: physical parameters the *model* believes in (default: nominal robot).
            A robustness study gives the env a different ``mass_scale`` and keeps the
            model nominal.
        frames: task frames (names of :class:`~wbc_bench.robot.ContactFrame`) whose
            kinematics :meth:`update` computes; default: all contact frames of the spec.
        spec: the controller-facing robot description (default: TORO-like).
    """

    def __init__(
        self,
        params: RobotParams | None = None,
        frames: Sequence[str] | None = None,
        spec: RobotSpec | None = None,
    ) -> None:
        self.spec = spec or toro_like_spec()
        xml = robot_xml(params)
        fd, path = tempfile.mkstemp(suffix=".xml", prefix="wbc_bench_robot_")
        try:
            with os.fdopen(fd, "w") as f:
                f.write(xml)
            self.pin_model: pin.Model = pin.buildModelFromMJCF(path)
        finally:
            os.unlink(path)
        self.pin_model.gravity = pin.Motion(np.array([0, 0, -9.81, 0, 0, 0]))
        self.data = self.pin_model.createData()
        self.nq, self.nv = self.pin_model.nq, self.pin_model.nv
        self.n = self.nv - 6
        self.mass = float(sum(I.mass for I in self.pin_model.inertias))
        # joint names in Pinocchio order (excluding universe and root)
        self.joint_names: tuple[str, ...] = tuple(self.pin_model.names[2:])
        # index of each torque-controlled joint within the joint part (0..n-1)
        self.actuated_idx = np.array([self.joint_index(n) for n in self.spec.joint_names])
        self.passive_idx = np.array([self.joint_index(n) for n in self.spec.passive_joint_names])
        self.frames: tuple[str, ...] = tuple(frames) if frames is not None else tuple(self.spec.contact_frames)
        self._frame_ids = {}
        for name in self.frames:
            site = self.spec.contact(name).site
            if not self.pin_model.existFrame(site):
                raise UnknownFrame(f"frame {name!r} (site {site!r}) not in the Pinocchio model")
            self._frame_ids[name] = self.pin_model.getFrameId(site)
        self._mj_qadr: np.ndarray | None = None
        self._mj_dadr: np.ndarray | None = None
        nv = self.nv
        self._Tw_inv = np.eye(nv)
        self._T_bc = np.eye(nv)
        self._lower = np.tril(np.ones((nv, nv), dtype=bool), -1)
        self._fids = [self._frame_ids[n] for n in self.frames]
        nf = len(self.frames)
        self._buf = {
            "M_pin": np.zeros((nv, nv)), "tmp": np.zeros((nv, nv)), "M_bar": np.zeros((nv, nv)),
            "M": np.zeros((nv, nv)), "h_bar": np.zeros(nv), "v_bar": np.zeros(nv), "nu": np.zeros(nv),
            "x_c": np.zeros(3), "Jcom_bar": np.zeros((3, nv)),
            "J_stack": np.zeros((6 * nf, nv)), "J_bar_stack": np.zeros((6 * nf, nv)),
            "Jp_stack": np.zeros((6 * nf, nv - 6)), "AdT_stack": np.tile(np.eye(6), (1, nf)),
            "frame_vel_stack": np.zeros(6 * nf), "frame_pos": np.zeros((nf, 3)), "frame_rot": np.zeros((nf, 3, 3)),
        }
        b = self._buf
        # per-frame views on the stacked buffers (the dict interface of RobotState)
        self._views = {
            "pos": {n: b["frame_pos"][k] for k, n in enumerate(self.frames)},
            "rot": {n: b["frame_rot"][k] for k, n in enumerate(self.frames)},
            "J_bar": {n: b["J_bar_stack"][6 * k : 6 * k + 6] for k, n in enumerate(self.frames)},
            "Ad": {n: b["AdT_stack"][:, 6 * k : 6 * k + 6].T for k, n in enumerate(self.frames)},
            "Jp": {n: b["Jp_stack"][6 * k : 6 * k + 6] for k, n in enumerate(self.frames)},
            "vel": {n: b["frame_vel_stack"][6 * k : 6 * k + 6] for k, n in enumerate(self.frames)},
        }

    # ------------------------------------------------------------ name lookups
    def joint_index(self, name: str) -> int:
        """Index of joint ``name`` within the joint part of q/v (0..n-1)."""
        try:
            return self.joint_names.index(name)
        except ValueError:
            raise UnknownFrame(f"unknown joint {name!r}") from None

    def bind_mujoco(self, mj_model) -> None:
        """Learn the qpos/qvel addresses of the joints in a MuJoCo model (by name)."""
        import mujoco

        root = mj_model.joint("root")
        if mj_model.jnt_type[root.id] != mujoco.mjtJoint.mjJNT_FREE:
            raise ValueError("the MuJoCo model's 'root' joint is not a free joint")
        self._mj_root_q = int(mj_model.jnt_qposadr[root.id])
        self._mj_root_v = int(mj_model.jnt_dofadr[root.id])
        self._mj_qadr = np.array([mj_model.jnt_qposadr[mj_model.joint(n).id] for n in self.joint_names])
        self._mj_dadr = np.array([mj_model.jnt_dofadr[mj_model.joint(n).id] for n in self.joint_names])

    def _require_binding(self) -> None:
        if self._mj_qadr is None:
            raise RuntimeError("call bind_mujoco(mj_model) before converting MuJoCo states")

    # ------------------------------------------------------------ conversions
    def q_from_mujoco(self, qpos: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Pinocchio configuration from a MuJoCo ``qpos`` (quaternion order converted)."""
        self._require_binding()
        q = np.empty(self.nq) if out is None else out
        r = self._mj_root_q
        q[0:3] = qpos[r : r + 3]
        q[3:6] = qpos[r + 4 : r + 7]
        q[6] = qpos[r + 3]
        q[7:] = qpos[self._mj_qadr]
        return q

    def v_from_mujoco(self, qpos: np.ndarray, qvel: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
        """Pinocchio velocity from MuJoCo ``qvel``: linear part rotated world -> body."""
        self._require_binding()
        v = np.empty(self.nv) if out is None else out
        r, rv = self._mj_root_q, self._mj_root_v
        R = pin.Quaternion(qpos[r + 3], qpos[r + 4], qpos[r + 5], qpos[r + 6]).normalized().matrix()
        v[0:3] = R.T @ qvel[rv : rv + 3]
        v[3:6] = qvel[rv + 3 : rv + 6]
        v[6:] = qvel[self._mj_dadr]
        return v

    def mujoco_from_pin(self, q: np.ndarray, v: np.ndarray, qpos: np.ndarray, qvel: np.ndarray) -> None:
        """Write a Pinocchio state (q, v) into MuJoCo ``qpos``/``qvel`` (in place)."""
        self._require_binding()
        r, rv = self._mj_root_q, self._mj_root_v
        qpos[r : r + 3] = q[0:3]
        qpos[r + 3] = q[6]
        qpos[r + 4 : r + 7] = q[3:6]
        qpos[self._mj_qadr] = q[7:]
        R = pin.Quaternion(q[6], q[3], q[4], q[5]).normalized().matrix()
        qvel[rv : rv + 3] = R @ v[0:3]
        qvel[rv + 3 : rv + 6] = v[3:6]
        qvel[self._mj_dadr] = v[6:]

    def mujoco_velocity_map(self, q: np.ndarray) -> np.ndarray:
        """T with ``qvel_mj = T v_pin`` (joint part in Pinocchio order, base first)."""
        T = np.eye(self.nv)
        T[0:3, 0:3] = pin.Quaternion(q[6], q[3], q[4], q[5]).normalized().matrix()
        return T

    # ------------------------------------------------------------ the tick
    def update(self, q: np.ndarray, v: np.ndarray) -> RobotState:
        """Run the Pinocchio computations for (q, v) once and return the tick's state.

        The returned arrays are buffers of this model, overwritten by the next call.
        """
        model, data, nv = self.pin_model, self.data, self.nv
        pin.computeAllTerms(model, data, q, v)  # FK, joint Jacobians, M (crba), nle, CoM, Jcom
        pin.updateFramePlacements(model, data)
        b = self._buf
        M_pin = b["M_pin"]
        M_pin[:] = data.M
        np.copyto(M_pin, data.M.T, where=self._lower)  # crba fills the upper triangle only
        R_b = data.oMi[1].rotation
        x_b = data.oMi[1].translation
        # T_w: v_bar = T_w v_pin,  T_w = blockdiag(R_b, R_b, I);  Tw_inv = T_w^-1
        Tw_inv = self._Tw_inv
        Tw_inv[0:3, 0:3] = R_b.T
        Tw_inv[3:6, 3:6] = R_b.T
        v_bar = b["v_bar"]
        v_bar[6:] = v[6:]
        np.matmul(R_b, v[0:3], out=v_bar[0:3])
        np.matmul(R_b, v[3:6], out=v_bar[3:6])
        M_bar = np.matmul(Tw_inv.T, np.matmul(M_pin, Tw_inv, out=b["tmp"]), out=b["M_bar"])
        h_bar = np.matmul(Tw_inv.T, data.nle, out=b["h_bar"])
        x_c = b["x_c"]
        x_c[:] = data.com[0]
        Jcom_bar = np.matmul(data.Jcom, Tw_inv, out=b["Jcom_bar"])  # (3, nv) w.r.t. v_bar
        J_bc = Jcom_bar[:, 6:]
        x_bc = x_c - x_b
        # (3.19): v_bar = T_bc nu
        T_bc = self._T_bc
        T_bc[0, 4], T_bc[0, 5], T_bc[1, 3] = -x_bc[2], x_bc[1], x_bc[2]
        T_bc[1, 5], T_bc[2, 3], T_bc[2, 4] = -x_bc[0], -x_bc[1], x_bc[0]
        np.negative(J_bc, out=T_bc[0:3, 6:])
        M = np.matmul(T_bc.T, np.matmul(M_bar, T_bc, out=b["tmp"]), out=b["M"])
        xdot_c = Jcom_bar @ v_bar
        nu = b["nu"]
        nu[:] = v_bar
        nu[0:3] = xdot_c
        # task frames, stacked in the order of ``self.frames`` (3.21)-(3.23)
        Jst = b["J_stack"]
        P, Rs = b["frame_pos"], b["frame_rot"]
        for k, fid in enumerate(self._fids):
            oMf = data.oMf[fid]
            P[k] = oMf.translation
            Rs[k] = oMf.rotation
            Jst[6 * k : 6 * k + 6] = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        J = np.matmul(Jst, Tw_inv, out=b["J_bar_stack"])  # w.r.t. v_bar
        # J_i T_bc = [Ad(I, x_c - x_i), J'_i] with J'_i = Jbar'_i - [J_bc; 0]
        Jp = b["Jp_stack"]
        Jp[:] = J[:, 6:]
        Jp.reshape(-1, 6, self.n)[:, 0:3] -= J_bc
        AdT = b["AdT_stack"]  # (6, 6 psi): blocks Ad_i^T = [[I, 0], [S(x_i - x_c), I]]
        r = P - x_c  # x_i - x_c
        for k in range(len(self._fids)):
            c = 6 * k
            AdT[3, c + 1], AdT[3, c + 2] = -r[k, 2], r[k, 1]
            AdT[4, c + 0], AdT[4, c + 2] = r[k, 2], -r[k, 0]
            AdT[5, c + 0], AdT[5, c + 1] = -r[k, 1], r[k, 0]
        fvel = np.matmul(J, v_bar, out=b["frame_vel_stack"])
        return RobotState(
            q=q, v=v, R_b=R_b, x_b=x_b, v_bar=v_bar, x_c=x_c, xdot_c=xdot_c, nu=nu,
            M_bar=M_bar, M=M, h_bar=h_bar, T_bc=T_bc, J_com_q=J_bc,
            frame_pos=self._views["pos"], frame_rot=self._views["rot"], J_bar=self._views["J_bar"],
            Ad=self._views["Ad"], Jp=self._views["Jp"], frame_vel=self._views["vel"],
            J_bar_stack=J, Jp_stack=Jp, AdT_stack=AdT, frame_vel_stack=fvel, M_pin=M_pin, Tw_inv=Tw_inv,
            mass=self.mass,
        )

    def neutral_stand(self) -> np.ndarray:
        """Pinocchio configuration of the ``stand`` posture (base at its stand height)."""
        from wbc_bench.robot import stand_qpos, build_robot_spec

        mj = build_robot_spec().compile()
        self.bind_mujoco(mj)
        return self.q_from_mujoco(stand_qpos(mj))
