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
from typing import Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from wbc_bench.robot import RobotParams, RobotSpec, robot_xml, toro_like_spec
from wbc_bench.spatial import skew

__all__ = ["RobotModel", "RobotState", "StaleState", "UnknownFrame"]


class UnknownFrame(KeyError):
    """A frame name that the model does not know."""


class StaleState(RuntimeError):
    """A lazily computed quantity of a :class:`RobotState` was read after the model's
    next update (the state's buffers belong to the newer tick)."""


class RobotState:
    """Quantities of one tick, all world-aligned (thesis 3.1.2). Treat as read-only:
    the arrays are the model's buffers and are overwritten by the next update.

    The quantities the 1 kHz tick needs are computed by :meth:`RobotModel.update`; the
    others (``M_bar``, ``M``, ``h_bar``, ``T_bc``, ``J_bar``, ``J_bar_stack``,
    ``M_pin``, ``Tw_inv``) are computed on first access and must be read before the
    model's next update (else :class:`StaleState`).

    Attributes:
        q, v: Pinocchio configuration and velocity.
        R_b, x_b: base (hip) orientation and position.
        v_bar: (xdot_b, omega_b, qdot) in world coordinates, shape (6+n,).
        x_c, xdot_c: CoM position and velocity.
        nu: (xdot_c, omega_c, qdot), the generalized velocity of (3.20).
        M_bar: inertia matrix for ``v_bar`` (3.9).
        M: inertia matrix in CoM coordinates (3.20).
        M_qq: its joint block ``M[6:, 6:]``, computed as ``M_pin,qq - P^T P / m`` with
            ``P = M_pin[0:3, 6:]`` (the free-flyer's linear block of M_pin is m I); only
            the upper triangle is filled (what LAPACK's ``dpotrf(lower=0)`` reads).
        kinetic_energy: 1/2 v^T M_pin v (= 1/2 nu^T M nu, coordinate invariant).
        h_bar: bias forces C v + g for ``v_bar``.
        T_bc: the transformation (3.19), ``v_bar = T_bc nu``.
        J_com_q: J_bc = d x_bc / dq (3 x n).
        frame_pos, frame_rot: per task frame (name -> (3,), (3, 3)).
        J_bar: per frame, the world-aligned Jacobian w.r.t. ``v_bar`` (6 x (6+n)).
        Ad: per frame, Ad_i = Ad(I, x_c - x_i) (6 x 6), the CoM block of (3.21).
        Jp: per frame, J'_i (6 x n), the joint block of (3.21).
        frame_vel: per frame, the world-aligned twist (6,).
        frame_pos_stack, frame_rot_stack: (psi, 3), (psi, 3, 3) in the order of
            ``RobotModel.frames``.
        J_bar_stack, Jp_stack, frame_vel_stack: the same, stacked in the order of
            ``RobotModel.frames`` ((6 psi, 6+n), (6 psi, n), (6 psi,)).
        AdT_stack: the contact map Ad^T = [Ad_1^T ... Ad_psi^T] (6, 6 psi) of (3.24).
        M_pin: the inertia matrix in Pinocchio's coordinates (symmetric).
        Tw_inv: T_w^-1 with v_pin = T_w^-1 v_bar (block-diagonal R_b^T, R_b^T, I).
        mass: total mass of the model.
    """

    _LAZY = ("M_pin", "Tw_inv", "M_bar", "M", "h_bar", "T_bc", "J_bar_stack", "J_bar")

    def __init__(self, model: "RobotModel", **fields: np.ndarray | dict | float) -> None:
        self._model = model
        self._gen = model._gen
        self.__dict__.update(fields)

    def __getattr__(self, name: str):  # only called for attributes not yet set
        if name in RobotState._LAZY:
            if self._gen != self._model._gen:
                raise StaleState(f"RobotState.{name} read after the model's next update()")
            self._model._fill_lazy(self)
            return self.__dict__[name]
        raise AttributeError(name)

    def __repr__(self) -> str:
        return f"RobotState(x_c={self.x_c}, x_b={self.x_b})"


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
        self._offsets: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        nf = len(self.frames)
        self._gen = 0  # update counter (stale-state check of the lazy quantities)
        # does crba/computeAllTerms fill the whole symmetric M (pin 4) or its upper part?
        rng = np.random.default_rng(0)
        pin.computeAllTerms(self.pin_model, self.data, pin.neutral(self.pin_model), rng.normal(size=nv))
        self._M_full = bool(np.array_equal(self.data.M, self.data.M.T))
        self._buf = {
            "M_pin": np.zeros((nv, nv)), "tmp": np.zeros((nv, nv)), "M_bar": np.zeros((nv, nv)),
            "M": np.zeros((nv, nv)), "M_qq": np.zeros((nv - 6, nv - 6)), "h_bar": np.zeros(nv),
            "v_bar": np.zeros(nv), "nu": np.zeros(nv), "x_c": np.zeros(3), "xdot_c": np.zeros(3),
            "Jcom_bar": np.zeros((3, nv)),
            "J_stack": np.zeros((6 * nf, nv)), "J_bar_stack": np.zeros((6 * nf, nv)),
            "Jp_stack": np.zeros((6 * nf, nv - 6)), "AdT_stack": np.tile(np.eye(6), (1, nf)),
            "frame_vel_stack": np.zeros(6 * nf), "frame_pos": np.zeros((nf, 3)), "frame_rot": np.zeros((nf, 3, 3)),
        }
        # AdT_stack entries of the S(x_i - x_c) blocks: rows 3..5, per frame k the columns
        # 6k + (1, 2, 0, 2, 0, 1), filled from r = x_i - x_c with the signs below
        k = np.repeat(np.arange(nf), 6)
        self._adt_rows = np.tile([3, 3, 4, 4, 5, 5], nf)
        self._adt_cols = 6 * k + np.tile([1, 2, 0, 2, 0, 1], nf)
        self._adt_src = 3 * k + np.tile([2, 1, 2, 0, 1, 0], nf)  # index into r.ravel()
        self._adt_sign = np.tile([-1.0, 1.0, 1.0, -1.0, -1.0, 1.0], nf)
        b = self._buf
        # per-frame views on the stacked buffers (the dict interface of RobotState)
        self._views = {
            "pos": {n: b["frame_pos"][k] for k, n in enumerate(self.frames)},
            "rot": {n: b["frame_rot"][k] for k, n in enumerate(self.frames)},
            "Ad": {n: b["AdT_stack"][:, 6 * k : 6 * k + 6].T for k, n in enumerate(self.frames)},
            "Jp": {n: b["Jp_stack"][6 * k : 6 * k + 6] for k, n in enumerate(self.frames)},
            "vel": {n: b["frame_vel_stack"][6 * k : 6 * k + 6] for k, n in enumerate(self.frames)},
        }

    # ------------------------------------------------------------ task-frame offsets
    def set_frame_offset(self, name: str, d: ArrayLike | None = None, R_off: ArrayLike | None = None) -> None:
        """Move task frame ``name`` by ``d`` (m, in the frame) and rotate it by ``R_off``
        (frame -> moved frame) from the next :meth:`update` on; ``None`` for both removes
        the offset. The toe-off of thesis 9.1.2 (Fig. 9.6b) moves a sole frame by d_toe to
        the front edge and inclines it by beta_toe. The moved frame's Jacobian is the
        shifted-point Jacobian [J_v - S(R d) J_w; J_w] (3.21)."""
        k = self.frames.index(name) if name in self.frames else None
        if k is None:
            raise UnknownFrame(f"unknown task frame {name!r}; known: {self.frames}")
        if d is None and R_off is None:
            self._offsets.pop(k, None)
            return
        self._offsets[k] = (np.zeros(3) if d is None else np.asarray(d, float).copy(),
                            np.eye(3) if R_off is None else np.asarray(R_off, float).copy())

    def frame_offset(self, name: str) -> tuple[np.ndarray, np.ndarray] | None:
        """The offset (d, R_off) of task frame ``name`` set by :meth:`set_frame_offset`."""
        return self._offsets.get(self.frames.index(name))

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
        Coordinate-invariant shortcuts keep the tick small: frame twists are J_i v (any
        coordinates), the joint block of the Jacobians w.r.t. v_bar equals Pinocchio's,
        and xdot_c is Pinocchio's CoM velocity.
        """
        model, data = self.pin_model, self.data
        pin.computeAllTerms(model, data, q, v)  # FK, joint Jacobians, M (crba), nle, CoM, Jcom
        pin.updateFramePlacements(model, data)
        self._gen += 1
        b = self._buf
        oMb = data.oMi[1]
        R_b = oMb.rotation
        x_b = oMb.translation
        v_bar = b["v_bar"]
        v_bar[6:] = v[6:]
        np.matmul(R_b, v[0:3], out=v_bar[0:3])
        np.matmul(R_b, v[3:6], out=v_bar[3:6])
        x_c = b["x_c"]
        x_c[:] = data.com[0]
        xdot_c = b["xdot_c"]
        xdot_c[:] = data.vcom[0]
        Jcom = data.Jcom
        J_bc = Jcom[:, 6:]  # the joint block is the same w.r.t. v_pin and v_bar
        nu = b["nu"]
        nu[:] = v_bar
        nu[0:3] = xdot_c
        # locked joint inertia in CoM coordinates, upper triangle: M_qq = M_pin,qq - P^T P / m
        Mp = data.M  # crba fills the upper triangle
        P = Mp[0:3, 6:]
        M_qq = b["M_qq"]
        np.matmul(P.T, P, out=M_qq)
        M_qq *= -1.0 / self.mass
        M_qq += Mp[6:, 6:]
        if self._M_full:
            kin = 0.5 * float(v @ (Mp @ v))
        else:  # upper triangle U only: v^T (U + U^T - diag) v = 2 v^T U v - v^T diag v
            U = np.triu(Mp)
            kin = float(v @ (U @ v)) - 0.5 * float((Mp.diagonal() * v) @ v)
        # task frames, stacked in the order of ``self.frames`` (3.21)-(3.23)
        Jst = b["J_stack"]
        Pf, Rs = b["frame_pos"], b["frame_rot"]
        oMf = data.oMf
        for k, fid in enumerate(self._fids):
            M = oMf[fid]
            Pf[k] = M.translation
            Rs[k] = M.rotation
            Jst[6 * k : 6 * k + 6] = pin.getFrameJacobian(model, data, fid, pin.LOCAL_WORLD_ALIGNED)
        for k, (d, R_off) in self._offsets.items():  # moved frames (toe-off, 9.1.2)
            r = Rs[k] @ d
            Pf[k] += r
            Jk = Jst[6 * k : 6 * k + 6]
            Jk[0:3] -= skew(r) @ Jk[3:6]
            Rs[k] = Rs[k] @ R_off
        # J_i T_bc = [Ad(I, x_c - x_i), J'_i] with J'_i = Jbar'_i - [J_bc; 0]
        Jp = b["Jp_stack"]
        np.copyto(Jp, Jst[:, 6:])
        Jp.reshape(-1, 6, self.n)[:, 0:3] -= J_bc
        AdT = b["AdT_stack"]  # (6, 6 psi): blocks Ad_i^T = [[I, 0], [S(x_i - x_c), I]]
        r = (Pf - x_c).ravel()  # x_i - x_c
        AdT[self._adt_rows, self._adt_cols] = r.take(self._adt_src) * self._adt_sign
        fvel = np.matmul(Jst, v, out=b["frame_vel_stack"])  # world-aligned twists
        return RobotState(
            self, q=q, v=v, R_b=R_b, x_b=x_b, v_bar=v_bar, x_c=x_c, xdot_c=xdot_c, nu=nu,
            M_qq=M_qq, kinetic_energy=kin, J_com_q=J_bc,
            frame_pos=self._views["pos"], frame_rot=self._views["rot"],
            Ad=self._views["Ad"], Jp=self._views["Jp"], frame_vel=self._views["vel"],
            frame_pos_stack=Pf, frame_rot_stack=Rs,
            Jp_stack=Jp, AdT_stack=AdT, frame_vel_stack=fvel, mass=self.mass,
        )

    def _fill_lazy(self, st: RobotState) -> None:
        """Compute the quantities of ``st`` that the tick does not need (see RobotState)."""
        data, b = self.data, self._buf
        R_b = st.R_b
        M_pin = b["M_pin"]
        M_pin[:] = data.M
        np.copyto(M_pin, data.M.T, where=self._lower)  # crba fills the upper triangle only
        # T_w: v_bar = T_w v_pin,  T_w = blockdiag(R_b, R_b, I);  Tw_inv = T_w^-1
        Tw_inv = self._Tw_inv
        Tw_inv[0:3, 0:3] = R_b.T
        Tw_inv[3:6, 3:6] = R_b.T
        M_bar = np.matmul(Tw_inv.T, np.matmul(M_pin, Tw_inv, out=b["tmp"]), out=b["M_bar"])
        h_bar = np.matmul(Tw_inv.T, data.nle, out=b["h_bar"])
        x_bc = st.x_c - st.x_b
        # (3.19): v_bar = T_bc nu
        T_bc = self._T_bc
        T_bc[0, 4], T_bc[0, 5], T_bc[1, 3] = -x_bc[2], x_bc[1], x_bc[2]
        T_bc[1, 5], T_bc[2, 3], T_bc[2, 4] = -x_bc[0], -x_bc[1], x_bc[0]
        np.negative(st.J_com_q, out=T_bc[0:3, 6:])
        M = np.matmul(T_bc.T, np.matmul(M_bar, T_bc, out=b["tmp"]), out=b["M"])
        J = np.matmul(b["J_stack"], Tw_inv, out=b["J_bar_stack"])  # w.r.t. v_bar
        nf = len(self.frames)
        st.__dict__.update(
            M_pin=M_pin, Tw_inv=Tw_inv, M_bar=M_bar, M=M, h_bar=h_bar, T_bc=T_bc, J_bar_stack=J,
            J_bar={n: J[6 * k : 6 * k + 6] for k, n in zip(range(nf), self.frames)},
        )

    def neutral_stand(self) -> np.ndarray:
        """Pinocchio configuration of the ``stand`` posture (base at its stand height)."""
        from wbc_bench.robot import stand_qpos, build_robot_spec

        mj = build_robot_spec().compile()
        self.bind_mujoco(mj)
        return self.q_from_mujoco(stand_qpos(mj))
