"""Rigid-body model of the robot in Pinocchio, in the thesis' coordinates (3.2).

:class:`RobotModel` loads the robot-only MJCF of a :class:`~wbc_bench.wbc.robot_spec.RobotSpec` (``spec.mjcf``) with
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
from typing import Any, Sequence

import numpy as np
import pinocchio as pin
from numpy.typing import ArrayLike

from wbc_bench.jit import kernel
from wbc_bench.wbc.linalg import tree_ancestors
from wbc_bench.wbc.robot_spec import RobotSpec

__all__ = ["RobotModel", "RobotState", "StaleState", "UnknownFrame"]

_WORLD = pin.Convention.WORLD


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
            ``P = M_pin[0:3, 6:]`` (the free-flyer's linear block of M_pin is m I); both
            triangles are filled (for analysis and tests: MCB's null-space kernel works on
            ``M_pin_upper`` and the tree instead).
        kinetic_energy: 1/2 v^T M_pin v (= 1/2 nu^T M nu, coordinate invariant).
        h_bar: bias forces C v + g for ``v_bar`` (with the term of the time-varying map
            from Pinocchio's base velocities to ``v_bar``).
        T_bc: the transformation (3.19), ``v_bar = T_bc nu``.
        J_com_q: J_bc = d x_bc / dq (3 x n).
        M_pin_upper: Pinocchio's inertia matrix, upper triangle only (crba's buffer: it
            changes with the model's next kinematics pass, ``update`` or
            ``relative_kinematics``; no StaleState check); M_qq = its joint block -
            m J_com_q^T J_com_q.
        tree_anc, tree_depth, tree_frames, tree_n_frames: the tree of (base translation,
            joints) (:func:`~wbc_bench.wbc.linalg.tree_ancestors` of
            ``RobotModel.tree_parent``) and the sparsity of the task-frame Jacobians
            through it (constants of the model, for the null-space kernel of MCB).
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
            self._model._fill_lazy(self, name)
            return self.__dict__[name]
        raise AttributeError(name)

    def __repr__(self) -> str:
        return f"RobotState(x_c={self.x_c}, x_b={self.x_b})"


@kernel
def _tick_terms(M, J, Jcom, com, R_b, v, inv_mass, support, H, P, Rs, has_off, off_d, off_R,
                v_bar, nu, x_c, xdot_c, M_qq, J_stack, Jp, AdT, fvel):  # pragma: no cover - compiled
    """The arithmetic of :meth:`RobotModel.update` after Pinocchio's kinematic terms
    (M upper triangle, joint Jacobians ``J`` in the WORLD convention, CoM and its
    Jacobian). Writes the output arrays and returns the kinetic energy 1/2 v^T M v.

    * ``v_bar`` = (R_b v_lin, R_b v_ang, qdot) (3.9); ``xdot_c`` = J_com v;
      ``nu`` = (xdot_c, omega_b, qdot) (3.20);
    * ``M_qq`` = M_pin,qq - P^T P / m with P = M_pin[0:3, 6:] (both triangles);
    * task-frame Jacobians, LOCAL_WORLD_ALIGNED: the columns of the frame's supporting
      joints (``support[k]``) of ``J`` shifted to the frame's origin p, v_p = v_o + w x p;
      a moved frame (toe-off, 9.1.2) adds r = R d: J_v -= S(r) J_w (3.21), p += r,
      R = R R_off;
    * J'_i = Jbar'_i - [J_bc; 0] and Ad_i^T = [[I, 0], [S(x_i - x_c), I]] (3.21)-(3.24);
    * frame twists J_i v.
    """
    nv = v.shape[0]
    n = nv - 6
    for i in range(3):
        a = 0.0
        w = 0.0
        for j in range(3):
            a += R_b[i, j] * v[j]
            w += R_b[i, j] * v[3 + j]
        v_bar[i] = a
        v_bar[3 + i] = w
        x_c[i] = com[i]
        c = 0.0
        for j in range(nv):
            c += Jcom[i, j] * v[j]
        xdot_c[i] = c
        nu[i] = c
        nu[3 + i] = w
    for j in range(6, nv):
        v_bar[j] = v[j]
        nu[j] = v[j]
    # locked joint inertia in CoM coordinates; kinetic energy from the upper triangle
    for i in range(n):
        for j in range(i, n):
            m = M[6 + i, 6 + j] - inv_mass * (M[0, 6 + i] * M[0, 6 + j] + M[1, 6 + i] * M[1, 6 + j]
                                              + M[2, 6 + i] * M[2, 6 + j])
            M_qq[i, j] = m
            M_qq[j, i] = m
    kin = 0.0
    for i in range(nv):
        s = 0.0
        for j in range(i + 1, nv):
            s += M[i, j] * v[j]
        kin += v[i] * (0.5 * M[i, i] * v[i] + s)
    psi = P.shape[0]
    for k in range(psi):
        r0 = 6 * k
        for i in range(3):  # frame placement (homogeneous H) -> P, Rs
            P[k, i] = H[k, i, 3]
            for j in range(3):
                Rs[k, i, j] = H[k, i, j]
        if has_off[k]:
            d0, d1, d2 = off_d[k, 0], off_d[k, 1], off_d[k, 2]
            rx = Rs[k, 0, 0] * d0 + Rs[k, 0, 1] * d1 + Rs[k, 0, 2] * d2
            ry = Rs[k, 1, 0] * d0 + Rs[k, 1, 1] * d1 + Rs[k, 1, 2] * d2
            rz = Rs[k, 2, 0] * d0 + Rs[k, 2, 1] * d1 + Rs[k, 2, 2] * d2
            P[k, 0] += rx
            P[k, 1] += ry
            P[k, 2] += rz
            R0 = Rs[k].copy()
            for i in range(3):
                for j in range(3):
                    Rs[k, i, j] = R0[i, 0] * off_R[k, 0, j] + R0[i, 1] * off_R[k, 1, j] + R0[i, 2] * off_R[k, 2, j]
        px, py, pz = P[k, 0], P[k, 1], P[k, 2]
        for c in range(nv):
            if support[k, c]:
                wx, wy, wz = J[3, c], J[4, c], J[5, c]
                J_stack[r0, c] = J[0, c] + wy * pz - wz * py
                J_stack[r0 + 1, c] = J[1, c] + wz * px - wx * pz
                J_stack[r0 + 2, c] = J[2, c] + wx * py - wy * px
                J_stack[r0 + 3, c] = wx
                J_stack[r0 + 4, c] = wy
                J_stack[r0 + 5, c] = wz
            else:
                for i in range(6):
                    J_stack[r0 + i, c] = 0.0
        for i in range(6):
            s = 0.0
            for c in range(nv):
                s += J_stack[r0 + i, c] * v[c]
            fvel[r0 + i] = s
        for c in range(n):
            for i in range(3):
                Jp[r0 + i, c] = J_stack[r0 + i, 6 + c] - Jcom[i, 6 + c]
                Jp[r0 + 3 + i, c] = J_stack[r0 + 3 + i, 6 + c]
        ex, ey, ez = px - com[0], py - com[1], pz - com[2]
        AdT[3, r0 + 1] = -ez
        AdT[3, r0 + 2] = ey
        AdT[4, r0 + 0] = ez
        AdT[4, r0 + 2] = -ex
        AdT[5, r0 + 0] = -ey
        AdT[5, r0 + 1] = ex
    return kin


@kernel
def _relative_to_world(R_b, x_b, J, Jcom, com, H, J_w, Jcom_w, com_w, H_w):  # pragma: no cover
    """Kinematics computed with the base at the origin (``J``, ``Jcom``, ``com``, frame
    placements ``H``) moved to the base pose (R_b, x_b): the spatial Jacobian at the world
    origin (v_O = R_b v_B - (R_b w) x x_b, w_O = R_b w), J_com and the CoM, the frame
    placements. M is the same (base velocity in body coordinates)."""
    nv = J.shape[1]
    for c in range(nv):
        w0 = R_b[0, 0] * J[3, c] + R_b[0, 1] * J[4, c] + R_b[0, 2] * J[5, c]
        w1 = R_b[1, 0] * J[3, c] + R_b[1, 1] * J[4, c] + R_b[1, 2] * J[5, c]
        w2 = R_b[2, 0] * J[3, c] + R_b[2, 1] * J[4, c] + R_b[2, 2] * J[5, c]
        for i in range(3):
            J_w[i, c] = R_b[i, 0] * J[0, c] + R_b[i, 1] * J[1, c] + R_b[i, 2] * J[2, c]
            Jcom_w[i, c] = R_b[i, 0] * Jcom[0, c] + R_b[i, 1] * Jcom[1, c] + R_b[i, 2] * Jcom[2, c]
        J_w[0, c] -= w1 * x_b[2] - w2 * x_b[1]
        J_w[1, c] -= w2 * x_b[0] - w0 * x_b[2]
        J_w[2, c] -= w0 * x_b[1] - w1 * x_b[0]
        J_w[3, c], J_w[4, c], J_w[5, c] = w0, w1, w2
    for i in range(3):
        com_w[i] = x_b[i] + R_b[i, 0] * com[0] + R_b[i, 1] * com[1] + R_b[i, 2] * com[2]
    for k in range(H.shape[0]):
        for i in range(3):
            for j in range(3):
                H_w[k, i, j] = R_b[i, 0] * H[k, 0, j] + R_b[i, 1] * H[k, 1, j] + R_b[i, 2] * H[k, 2, j]
            H_w[k, i, 3] = x_b[i] + R_b[i, 0] * H[k, 0, 3] + R_b[i, 1] * H[k, 1, 3] + R_b[i, 2] * H[k, 2, 3]
            H_w[k, 3, i] = 0.0
        H_w[k, 3, 3] = 1.0


@kernel
def _frame_placements(oMi, parent, local, fids, H, oMf):  # pragma: no cover - compiled
    """Pinocchio's ``updateFramePlacement`` for the frames ``fids`` in one call: oMf =
    oMi[parent] * placement (R = R_i R_l, p = p_i + R_i p_l, Pinocchio's order of
    operations: bit for bit its result), written as homogeneous matrices into ``H`` and
    into Pinocchio's own ``data.oMf`` (``oMf``: a view, one row per frame, R column-major
    then p, as :func:`placement_views` lays them out). ``local``: the frames' placements
    in their parent joints (homogeneous)."""
    for k in range(fids.shape[0]):
        j = parent[k]
        f = fids[k]
        for r in range(3):
            for c in range(3):
                x = oMi[j, r] * local[k, 0, c] + oMi[j, r + 3] * local[k, 1, c] + oMi[j, r + 6] * local[k, 2, c]
                H[k, r, c] = x
                oMf[f, r + 3 * c] = x
            t = oMi[j, 9 + r] + (oMi[j, r] * local[k, 0, 3] + oMi[j, r + 3] * local[k, 1, 3]
                                 + oMi[j, r + 6] * local[k, 2, 3])
            H[k, r, 3] = t
            oMf[f, 9 + r] = t
            H[k, 3, r] = 0.0
        H[k, 3, 3] = 1.0


def placement_views(vec: Any, n: int) -> np.ndarray | None:
    """An (n, 12) float64 view of a Pinocchio ``data.oMi`` / ``data.oMf`` vector (per entry
    the rotation column-major, then the translation: the layout of ``pin.SE3``, 96 bytes
    apart), or None where the vector is not laid out so (checked entry by entry). The view
    does not keep the Pinocchio data alive: its owner must."""
    import ctypes

    def addr(a: np.ndarray) -> int:
        return a.__array_interface__["data"][0]

    if n == 0:
        return None
    a0 = addr(vec[0].rotation)
    for i in range(n):
        R, p = vec[i].rotation, vec[i].translation
        if addr(R) != a0 + 96 * i or addr(p) != a0 + 96 * i + 72 or R.strides != (8, 24):
            return None
    view = np.ctypeslib.as_array((ctypes.c_double * (12 * n)).from_address(a0)).reshape(n, 12)
    for i in range(n):  # the same numbers through both doors
        if not (np.array_equal(view[i, :9].reshape(3, 3, order="F"), vec[i].rotation)
                and np.array_equal(view[i, 9:], vec[i].translation)):
            return None
    return view


@kernel
def _tick_terms_from_relative(R_b, x_b, J, Jcom, com, H_rel, J_w, Jcom_w, com_w, H, M, v, inv_mass, support, P, Rs,
                              has_off, off_d, off_R, v_bar, nu, x_c, xdot_c, M_qq, J_stack, Jp, AdT,
                              fvel):  # pragma: no cover - compiled
    """:func:`_relative_to_world` then :func:`_tick_terms` on the world kinematics (one
    call for :meth:`RobotModel.update_from_relative`)."""
    _relative_to_world(R_b, x_b, J, Jcom, com, H_rel, J_w, Jcom_w, com_w, H)
    return _tick_terms(M, J_w, Jcom_w, com_w, R_b, v, inv_mass, support, H, P, Rs, has_off, off_d, off_R,
                       v_bar, nu, x_c, xdot_c, M_qq, J_stack, Jp, AdT, fvel)


class RobotModel:
    """Pinocchio model of a robot with MuJoCo <-> Pinocchio conversions.

    Args:
        spec: the controller-facing robot description; the model is built from its
            robot-only MJCF (``spec.mjcf``: the nominal robot the controllers believe in —
            a robustness study gives the env another ``mass_scale`` and keeps this one).
        frames: task frames (names of :class:`~wbc_bench.wbc.robot_spec.ContactFrame`) whose
            kinematics :meth:`update` computes; default: all contact frames of the spec.
    """

    def __init__(self, spec: RobotSpec, frames: Sequence[str] | None = None) -> None:
        if not spec.mjcf:
            raise ValueError(f"RobotModel: robot spec {spec.name!r} has no MJCF (spec.mjcf) to build the model from")
        self.spec = spec
        xml = spec.mjcf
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
        self.actuated_idx = np.array([self.joint_index(n) for n in self.spec.joint_names], dtype=np.int64)
        self.passive_idx = np.array([self.joint_index(n) for n in self.spec.passive_joint_names], dtype=np.int64)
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
        self._frame_parent, self._frame_local, self._fids_arr = self._frames_arrays(self._fids)
        self._extra_frames_of: dict[tuple[int, ...], tuple[np.ndarray, np.ndarray, np.ndarray]] = {}
        self._offsets: dict[int, tuple[np.ndarray, np.ndarray]] = {}
        nf = len(self.frames)
        self._q_rel = pin.neutral(self.pin_model)  # base at the origin (relative_kinematics)
        self._has_off = np.zeros(nf, dtype=np.bool_)
        self._off_d = np.zeros((nf, 3))
        self._off_R = np.tile(np.eye(3), (nf, 1, 1))
        # per task frame: the velocity columns of the joints that move it (its Jacobian's
        # nonzero columns)
        self._support_cols = np.stack([self.support_columns(fid) for fid in self._fids])
        self.tree_parent = self._tree_parents()
        self._tree_anc, self._tree_depth = tree_ancestors(self.tree_parent)
        self._tree_frames_of, self._tree_n_frames = self._tree_frames()
        self._gen = 0  # update counter (stale-state check of the lazy quantities)
        self._buf = {
            "M_pin": np.zeros((nv, nv)), "tmp": np.zeros((nv, nv)), "M_bar": np.zeros((nv, nv)),
            "M": np.zeros((nv, nv)), "M_qq": np.zeros((nv - 6, nv - 6)), "h_bar": np.zeros(nv),
            "v_bar": np.zeros(nv), "nu": np.zeros(nv), "x_c": np.zeros(3), "xdot_c": np.zeros(3),
            "Jcom_bar": np.zeros((3, nv)),
            "J_stack": np.zeros((6 * nf, nv)), "J_bar_stack": np.zeros((6 * nf, nv)),
            "Jp_stack": np.zeros((6 * nf, nv - 6)), "AdT_stack": np.tile(np.eye(6), (1, nf)),
            "frame_vel_stack": np.zeros(6 * nf), "frame_pos": np.zeros((nf, 3)), "frame_rot": np.zeros((nf, 3, 3)),
            "frame_H": np.zeros((nf, 4, 4)), "frame_H_rel": np.zeros((nf, 4, 4)),
            "J_w": np.zeros((6, nv)), "Jcom_w": np.zeros((3, nv)), "com_w": np.zeros(3),
        }
        self._inv_mass = 1.0 / self.mass
        self._bind_views()

    def _bind_views(self) -> None:
        """The views on the buffers ``_buf`` (per-frame dicts of RobotState, the state's
        fields, the tick kernel's outputs). Pickling copies views apart from their base,
        so :meth:`__setstate__` binds them again (and the views of Pinocchio's buffers,
        :attr:`pin_arrays`, are made anew)."""
        self._pin_arrays_of = None
        self._placement_views_of = None
        self._placement_views_val = None
        b = self._buf
        # per-frame views on the stacked buffers (the dict interface of RobotState)
        self._views = {
            "pos": {n: b["frame_pos"][k] for k, n in enumerate(self.frames)},
            "rot": {n: b["frame_rot"][k] for k, n in enumerate(self.frames)},
            "Ad": {n: b["AdT_stack"][:, 6 * k : 6 * k + 6].T for k, n in enumerate(self.frames)},
            "Jp": {n: b["Jp_stack"][6 * k : 6 * k + 6] for k, n in enumerate(self.frames)},
            "vel": {n: b["frame_vel_stack"][6 * k : 6 * k + 6] for k, n in enumerate(self.frames)},
        }
        self._state_fields = dict(
            v_bar=b["v_bar"], x_c=b["x_c"], xdot_c=b["xdot_c"], nu=b["nu"], M_qq=b["M_qq"],
            frame_pos=self._views["pos"], frame_rot=self._views["rot"], Ad=self._views["Ad"],
            Jp=self._views["Jp"], frame_vel=self._views["vel"], frame_pos_stack=b["frame_pos"],
            frame_rot_stack=b["frame_rot"], Jp_stack=b["Jp_stack"], AdT_stack=b["AdT_stack"],
            frame_vel_stack=b["frame_vel_stack"], mass=self.mass, tree_anc=self._tree_anc,
            tree_depth=self._tree_depth, tree_frames=self._tree_frames_of,
            tree_n_frames=self._tree_n_frames)
        #: the tick kernel's arguments after the frame placements H: outputs and the
        #: frame offsets (all updated in place)
        self._tick_outputs = (b["frame_pos"], b["frame_rot"], self._has_off, self._off_d, self._off_R, b["v_bar"],
                              b["nu"], b["x_c"], b["xdot_c"], b["M_qq"], b["J_stack"], b["Jp_stack"], b["AdT_stack"],
                              b["frame_vel_stack"])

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
        else:
            self._offsets[k] = (np.zeros(3) if d is None else np.asarray(d, float).copy(),
                                np.eye(3) if R_off is None else np.asarray(R_off, float).copy())
        self._pack_offsets()

    def _pack_offsets(self) -> None:
        """The offsets as the arrays of the tick kernel."""
        self._has_off[:] = False
        for k, (d, R_off) in self._offsets.items():
            self._has_off[k] = True
            self._off_d[k] = d
            self._off_R[k] = R_off

    def support_columns(self, frame_id: int) -> np.ndarray:
        """Boolean mask of the velocity coordinates that move Pinocchio frame ``frame_id``
        (the nonzero columns of its Jacobian: the joints supporting its parent joint)."""
        cols = np.zeros(self.nv, dtype=np.bool_)
        for j in self.pin_model.supports[self.pin_model.frames[frame_id].parentJoint]:
            if j > 0:
                jm = self.pin_model.joints[j]
                cols[jm.idx_v : jm.idx_v + jm.nv] = True
        return cols

    def _tree_parents(self) -> np.ndarray:
        """The tree of the inertia H for (base translation, joints) of MCB's null-space
        kernel (6.31): parent of each of its 3 + n coordinates (-1: the root), the three
        base coordinates a chain ahead of the joints in Pinocchio's depth-first order
        (parent[i] < i; the coordinates of a multi-DoF joint form a chain) - the sparsity
        that :func:`~wbc_bench.wbc.linalg.tree_ltl` exploits."""
        pm = self.pin_model
        parent = np.full(self.n + 3, -1, dtype=np.int64)
        parent[1], parent[2] = 0, 1
        for j in range(2, pm.njoints):
            jm, jp = pm.joints[j], pm.parents[j]
            i0 = jm.idx_v - 3  # (idx_v - 6) + 3
            parent[i0] = pm.joints[jp].idx_v - 3 + pm.joints[jp].nv - 1 if jp >= 2 else 2
            for t in range(1, jm.nv):
                parent[i0 + t] = i0 + t - 1
        return parent

    def _tree_frames(self) -> tuple[np.ndarray, np.ndarray]:
        """Per coordinate k of the tree of :meth:`_tree_parents`: the task frames (indices,
        ascending, padded) whose Jacobian columns can be nonzero in row k of L^-T [B, J]^T
        - every frame in the three base rows, in joint row k those the joint moves - and
        their count (the sparsity used by MCB's null-space kernel, 6.31)."""
        nf, n = len(self._fids), self.n
        frames = np.zeros((n + 3, max(1, nf)), dtype=np.int64)
        count = np.zeros(n + 3, dtype=np.int64)
        for k in range(n + 3):
            fs = list(range(nf)) if k < 3 else [f for f in range(nf) if self._support_cols[f, 3 + k]]
            frames[k, : len(fs)] = fs
            count[k] = len(fs)
        return frames, count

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
    @property
    def pin_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(data.M, data.J, data.Jcom, data.com[0]) as NumPy views of Pinocchio's buffers
        (each attribute access builds a new view, ~0.4-1.2 us; these are made once per
        ``data``; rebuilt after unpickling, whose copies are no views)."""
        if self._pin_arrays_of is not self.data:
            d = self.data
            self._pin_arrays = (d.M, d.J, d.Jcom, d.com[0])
            self._pin_arrays_of = d
        return self._pin_arrays

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._bind_views()  # the unpickled views are copies: bind them to the buffers again

    def update(self, q: np.ndarray, v: np.ndarray) -> RobotState:
        """Run the Pinocchio computations for (q, v) once and return the tick's state.

        The returned arrays are buffers of this model, overwritten by the next call.
        Coordinate-invariant shortcuts keep the tick small: frame twists are J_i v (any
        coordinates), the joint block of the Jacobians w.r.t. v_bar equals Pinocchio's,
        and xdot_c = J_com v. The bias forces (``data.nle``, ``h_bar``) are computed only
        when a lazy quantity is read.
        """
        data = self.data
        # what the tick needs of computeAllTerms, without its velocity pass (nle is lazy,
        # see _fill_lazy; xdot_c = J_com v in the kernel): M (upper triangle), the joint
        # placements and Jacobians, the CoM and its Jacobian
        H = self._buf["frame_H"]
        self._kinematics(q, H)
        oMb = data.oMi[1]
        _, J, Jcom, com = self.pin_arrays
        return self._finish(q, v, oMb.rotation, oMb.translation, J, Jcom, com, H)

    def _kinematics(self, q: np.ndarray, H: np.ndarray, extra_frames: Sequence[int] = (),
                    H_extra: np.ndarray | None = None) -> None:
        """Pinocchio's terms for configuration q — M (crba, upper triangle), the joint
        placements and Jacobians, the CoM and its Jacobian, the frame placements — and the
        task frames' (and ``extra_frames``') placements gathered into ``H`` (``H_extra``)."""
        model, data = self.pin_model, self.data
        # crba in the WORLD convention leaves the joint placements and the joint Jacobians
        # (data.J, world frame) of computeJointJacobians behind: one pass for M and J
        pin.crba(model, data, q, _WORLD)
        pin.jacobianCenterOfMass(model, data, False)
        self._gen += 1
        # only the frames the tick reads (data.oMf of the others is stale)
        pv = self._placement_views()
        if pv is not None:  # one compiled call on views of data.oMi / data.oMf
            oMi, oMf = pv
            _frame_placements(oMi, self._frame_parent, self._frame_local, self._fids_arr, H, oMf)
            if extra_frames:
                ex = self._extra_frames(extra_frames)
                _frame_placements(oMi, ex[0], ex[1], ex[2], H_extra, oMf)
            return
        place = pin.updateFramePlacement
        for k, fid in enumerate(self._fids):
            H[k] = place(model, data, fid).homogeneous
        for k, fid in enumerate(extra_frames):
            H_extra[k] = place(model, data, fid).homogeneous

    def _placement_views(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(oMi, oMf) views of this ``data``'s placements (:func:`placement_views`), made
        once per ``data`` (after unpickling anew); None: the loop over Pinocchio's calls."""
        if self._placement_views_of is not self.data:
            d, pm = self.data, self.pin_model
            oMi, oMf = placement_views(d.oMi, pm.njoints), placement_views(d.oMf, pm.nframes)
            self._placement_views_val = None if oMi is None or oMf is None else (oMi, oMf)
            self._placement_views_of = d
        return self._placement_views_val

    def _extra_frames(self, fids: Sequence[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(parents, placements, ids) of Pinocchio frames ``fids`` for :func:`_frame_placements`."""
        key = tuple(fids)
        ex = self._extra_frames_of.get(key)
        if ex is None:
            ex = self._extra_frames_of[key] = self._frames_arrays(key)
        return ex

    def _frames_arrays(self, fids: Sequence[int]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Per Pinocchio frame of ``fids``: its parent joint, its placement in that joint
        (homogeneous, 4 x 4) and its id, as the arrays of :func:`_frame_placements`."""
        fr = self.pin_model.frames
        return (np.array([fr[f].parentJoint for f in fids], dtype=np.int64),
                np.array([fr[f].placement.homogeneous for f in fids]).reshape(len(fids), 4, 4),
                np.array(fids, dtype=np.int64))

    def relative_kinematics(self, q_joints: np.ndarray, extra_frames: Sequence[int] = (),
                            H_extra: np.ndarray | None = None) -> None:
        """The kinematic terms of :meth:`update` with the base at the origin (no base
        state needed: what the base estimator of 5.2 works on) for the joint angles
        ``q_joints``; the placements of the task frames (and of the Pinocchio frames
        ``extra_frames``, into ``H_extra``) are gathered. :meth:`update_from_relative`
        then moves them to an estimated base pose — one Pinocchio pass per tick for
        estimator and model together."""
        q = self._q_rel
        q[7:] = q_joints
        self._kinematics(q, self._buf["frame_H_rel"], extra_frames, H_extra)

    @property
    def relative_frame_placements(self) -> np.ndarray:
        """(psi, 4, 4) task-frame placements of the last :meth:`relative_kinematics`."""
        return self._buf["frame_H_rel"]

    def update_from_relative(self, q: np.ndarray, v: np.ndarray, R_b: np.ndarray, x_b: np.ndarray) -> RobotState:
        """:meth:`update` for the state (q, v) whose joint angles were given to the last
        :meth:`relative_kinematics` and whose base pose is (R_b, x_b) (= q's base)."""
        b = self._buf
        M, J, Jcom, com = self.pin_arrays
        Jcom_w = b["Jcom_w"]
        kin = _tick_terms_from_relative(R_b, x_b, J, Jcom, com, b["frame_H_rel"], b["J_w"], Jcom_w,
                                        b["com_w"], b["frame_H"], M, v, self._inv_mass, self._support_cols,
                                        *self._tick_outputs)
        return self._state(q, v, R_b, x_b, Jcom_w, kin)

    def _finish(self, q, v, R_b, x_b, J, Jcom, com, H) -> RobotState:
        """The tick kernel and the RobotState of :meth:`update` from world kinematics."""
        kin = _tick_terms(self.pin_arrays[0], J, Jcom, com, R_b, v, self._inv_mass, self._support_cols, H,
                          *self._tick_outputs)
        return self._state(q, v, R_b, x_b, Jcom, kin)

    def _state(self, q, v, R_b, x_b, Jcom, kin) -> RobotState:
        """The tick's :class:`RobotState` (its buffers, this update's (q, v) and base pose)."""
        st = RobotState.__new__(RobotState)
        d = st.__dict__
        d.update(self._state_fields)  # the buffers (same arrays every tick)
        d["_model"], d["_gen"] = self, self._gen
        d["q"], d["v"], d["R_b"], d["x_b"], d["kinetic_energy"] = q, v, R_b, x_b, kin
        d["J_com_q"] = Jcom[:, 6:]  # the joint block is the same w.r.t. v_pin and v_bar
        d["M_pin_upper"] = self._pin_arrays[0]  # crba's upper triangle (Pinocchio's buffer; the joint block is coordinate-free)
        return st

    def _fill_lazy(self, st: RobotState, name: str) -> None:
        """Compute the quantity ``name`` of ``st`` that the tick does not need (see
        RobotState), and what it depends on, on first access."""
        data, b = self.data, self._buf
        d = st.__dict__
        if name == "M_pin":
            M_pin = b["M_pin"]
            M_pin[:] = data.M
            np.copyto(M_pin, data.M.T, where=self._lower)  # crba fills the upper triangle only
            d["M_pin"] = M_pin
        elif name == "Tw_inv":  # T_w: v_bar = T_w v_pin, T_w = blockdiag(R_b, R_b, I); T_w^-1
            Tw_inv = self._Tw_inv
            Tw_inv[0:3, 0:3] = st.R_b.T
            Tw_inv[3:6, 3:6] = st.R_b.T
            d["Tw_inv"] = Tw_inv
        elif name == "T_bc":  # (3.19): v_bar = T_bc nu
            x_bc = st.x_c - st.x_b
            T_bc = self._T_bc
            T_bc[0, 4], T_bc[0, 5], T_bc[1, 3] = -x_bc[2], x_bc[1], x_bc[2]
            T_bc[1, 5], T_bc[2, 3], T_bc[2, 4] = -x_bc[0], -x_bc[1], x_bc[0]
            np.negative(st.J_com_q, out=T_bc[0:3, 6:])
            d["T_bc"] = T_bc
        elif name == "M_bar":
            Tw_inv = st.Tw_inv
            d["M_bar"] = np.matmul(Tw_inv.T, np.matmul(st.M_pin, Tw_inv, out=b["tmp"]), out=b["M_bar"])
        elif name == "M":
            T_bc = st.T_bc
            d["M"] = np.matmul(T_bc.T, np.matmul(st.M_bar, T_bc, out=b["tmp"]), out=b["M"])
        elif name == "h_bar":
            pin.nonLinearEffects(self.pin_model, data, st.q, st.v)  # C v + g (Pinocchio velocities)
            # v_pin = Tw^-1 v_bar with Tw^-1 time-varying: h_bar = Tw^-T (nle + M_pin d(Tw^-1)/dt v_bar),
            # d(Tw^-1)/dt v_bar = (-omega x v, 0, 0) in the base's (local) coordinates
            corr = np.zeros(self.nv)
            corr[0:3] = -np.cross(st.v[3:6], st.v[0:3])
            d["h_bar"] = np.matmul(st.Tw_inv.T, data.nle + st.M_pin @ corr, out=b["h_bar"])
        elif name in ("J_bar_stack", "J_bar"):
            J = np.matmul(b["J_stack"], st.Tw_inv, out=b["J_bar_stack"])  # w.r.t. v_bar
            d["J_bar_stack"] = J
            d["J_bar"] = {n: J[6 * k : 6 * k + 6] for k, n in enumerate(self.frames)}

