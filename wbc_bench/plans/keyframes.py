"""Whole-body keyframes of a contact sequence: inverse kinematics and static checks.

The thesis' stair-climbing pipeline (9.1.2, Fig. 9.3) plans quasi-static whole-body
postures "accounting for joint limitations, self-collisions, environment-collisions,
kinematic singularities, and static balance" before MCB executes them, and analyses the
front-knee torque of those postures (Fig. 9.5: without toe-off 96 % of the knee's
maximum torque, with toe-off 76 %). This module provides the two parts of that check:

* :class:`WholeBodyIK`: differential inverse kinematics on the Pinocchio model with
  `pink <https://github.com/stephane-caron/pink>`_: the contact frames of a keyframe are
  hard equality constraints, the CoM target and the free end-effectors are costs, a
  posture task (the nominal ``stand`` posture) resolves the redundancy, and pink's
  configuration limits keep every joint inside its range.
* :func:`static_check`: the static wrench distribution of MCB at that posture — the
  cQP (6.108)-(6.112) of :class:`~wbc_bench.wbc.qp.WrenchDistributionQP` with the
  CoM wrench ``m g0`` (6.6 with v = 0 and no compliance error), the contact models of
  the supporting frames (3.42, 3.44; the toe-off edge of 9.1.2) and
  MCB's weights (:data:`~wbc_bench.wbc.qp.QP_WEIGHTS`, Table 6.1) — and the joint torques it needs,
  ``tau = -J'^T F`` (6.17; in the CoM coordinates of (3.20) gravity acts on the CoM
  only, so these are the full static torques). The torque ratio is reported without the
  torque-limit rows (6.14), what the posture *requires*; a second solve with the rows
  tells whether some distribution stays within the limits.

:func:`stair_keyframes` applies both to every phase of a
:func:`~wbc_bench.plans.contact_sequence.stair_climb_sequence`.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Mapping, Sequence

import numpy as np
import pinocchio as pin

from wbc_bench.wbc.contacts import ContactModel, ToeOffContact, contact_model_for, toe_off_frame, toe_off_sole_pose
from wbc_bench.wbc.model import RobotModel
from wbc_bench.wbc.qp import QP_WEIGHTS, WrenchDistributionQP

if TYPE_CHECKING:
    from wbc_bench.plans.contact_sequence import ContactSequence

__all__ = ["IKResult", "StaticCheck", "Keyframe", "WholeBodyIK", "static_check", "stair_keyframes"]

G0 = np.array([0.0, 0.0, 9.81, 0.0, 0.0, 0.0])


@dataclass
class IKResult:
    """A keyframe posture. ``q`` is Pinocchio's configuration; errors in m (position)
    and rad (orientation); ``converged``: every constraint and the CoM within tolerance."""

    q: np.ndarray
    converged: bool
    iterations: int
    contact_error: float
    com_error: float
    com: np.ndarray
    limit_margin: float  #: smallest distance (rad) of a joint to its range limits


@dataclass
class StaticCheck:
    """Static balance and joint torques of a posture (see :func:`static_check`).

    ``balanced``: the supports carry the CoM wrench ``m g0`` within their contact models
    (CoM residuum below ``residual_tol``); ``tau``: required torques of the actuated
    joints (Nm, order of ``RobotSpec.joint_names``); ``tau_ratio`` = |tau| / tau_max;
    ``within_limits``: some distribution balances the robot with every |tau| <= tau_max.
    """

    balanced: bool
    residual: float
    wrenches: dict[str, np.ndarray]
    tau: np.ndarray
    tau_ratio: np.ndarray
    max_tau_ratio: float
    worst_joint: str
    within_limits: bool
    joint_names: tuple[str, ...] = ()

    def ratio(self, joint: str) -> float:
        """|tau| / tau_max of one joint."""
        return float(self.tau_ratio[self.joint_names.index(joint)])


@dataclass
class Keyframe:
    """The posture at the end of one phase of a contact sequence, and its checks."""

    phase: str
    t: float
    support: tuple[str, ...]
    toe_off: dict[str, float]
    ik: IKResult
    static: StaticCheck
    #: sole-site positions of the feet on the ground (the IK's targets)
    feet: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def feasible(self) -> bool:
        """IK converged, statically balanced and within the joint-torque limits."""
        return self.ik.converged and self.static.balanced and self.static.within_limits


class WholeBodyIK:
    """Keyframe postures by differential IK (pink) on a :class:`RobotModel`.

    Args:
        model: the robot model (its Pinocchio model; frames by contact name).
        posture: joint angles (rad, Pinocchio joint order) of the posture task; default:
            the spec's nominal ``stand`` posture.
        com_cost, posture_cost, free_cost, contact_cost: task costs (pink units: cost per
            m or rad; ``contact_cost`` for soft contacts).
        dt: integration step of the differential IK (s).
        max_iter: iterations per solve; tol: convergence tolerance (m, rad).
        solver: a qpsolvers backend (``daqp`` by default, the suite's QP solver).
    """

    def __init__(self, model: RobotModel, posture: np.ndarray | None = None, com_cost: float = 10.0,
                 posture_cost: float = 1e-2, free_cost: float = 1.0, dt: float = 0.1, max_iter: int = 300,
                 tol: float = 1e-3, solver: str = "daqp", contact_cost: float = 10.0) -> None:
        import pink  # noqa: F401  (a core dependency; imported here to keep the import light)
        from pink.limits import ConfigurationLimit

        self.model = model
        self.pm = pin.Model(model.pin_model)  # a copy: the free flyer's position is unbounded
        lo, hi = self.pm.lowerPositionLimit, self.pm.upperPositionLimit
        lo[0:3], hi[0:3] = -1e22, 1e22  # (the MJCF parser bounds all 7 coordinates by 1.01)
        self.pm.lowerPositionLimit, self.pm.upperPositionLimit = lo, hi
        self.data = self.pm.createData()
        if posture is None:
            posture = model.spec.nominal_joint_vector(model.joint_names)
        self.posture = np.asarray(posture, float).copy()
        if self.posture.shape != (model.n,):
            raise ValueError(f"posture has shape {self.posture.shape}, expected ({model.n},)")
        self.com_cost, self.posture_cost, self.free_cost = float(com_cost), float(posture_cost), float(free_cost)
        self.contact_cost = float(contact_cost)
        self.dt, self.max_iter, self.tol, self.solver = float(dt), int(max_iter), float(tol), solver
        self._limits = [ConfigurationLimit(self.pm, config_limit_gain=0.5)]
        lo, hi = self.pm.lowerPositionLimit[7:], self.pm.upperPositionLimit[7:]
        self._bounded = (hi < 1e10) & (hi > lo)
        self._base_frame = self.pm.getFrameId(model.spec.base_body)

    def _site(self, name: str) -> str:
        return self.model.spec.contact(name).site

    def solve(self, q0: np.ndarray, contacts: Mapping[str, tuple[np.ndarray, np.ndarray]], com: np.ndarray | None = None,
              free: Mapping[str, np.ndarray] | None = None,
              soft_contacts: Mapping[str, tuple[np.ndarray, np.ndarray]] | None = None,
              base_rot: np.ndarray | None = None) -> IKResult:
        """A posture with the ``contacts`` frames at their poses (position, rotation;
        hard constraints), the ``soft_contacts`` at theirs (costs ``contact_cost``; e.g. a
        hand, whose unreachable grip should not make the feet infeasible; position and
        contact normal, the rotation about the normal only weakly), the CoM at
        ``com`` and the ``free`` frames near their positions (costs). Starts from ``q0``
        (Pinocchio configuration). ``base_rot``: the hip orientation (cost ``contact_cost``)
        (MCB controls it with the CoM frame's rotational compliance, 6.1: R_c = R_b); default:
        that of ``q0``. ``converged`` needs every contact within ``tol``."""
        from pink import Configuration, solve_ik
        from pink.exceptions import NoSolutionFound
        from pink.tasks import ComTask, FrameTask, PostureTask

        conf = Configuration(self.pm, self.data, np.asarray(q0, float).copy())
        if base_rot is None:
            base_rot = pin.Quaternion(np.asarray(q0, float)[3:7]).toRotationMatrix()
        # (a cost, not a constraint: pink's equality constraints ignore the zero position cost)
        base = FrameTask(self.pm.frames[self._base_frame].name, position_cost=0.0, orientation_cost=self.contact_cost)
        base.set_target(pin.SE3(np.asarray(base_rot, float), np.zeros(3)))
        constraints = []
        for name, (p, R) in contacts.items():
            t = FrameTask(self._site(name), position_cost=1.0, orientation_cost=1.0)
            t.set_target(pin.SE3(np.asarray(R, float), np.asarray(p, float)))
            constraints.append(t)
        tasks = [base]
        soft = []
        for name, (p, R) in (soft_contacts or {}).items():
            # a point contact (3.44): position and contact normal; the rotation about the
            # normal (the hand's yaw on the rail) is only weakly held
            t = FrameTask(self._site(name), position_cost=self.contact_cost,
                          orientation_cost=self.contact_cost * np.array([1.0, 1.0, 0.01]))
            t.set_target(pin.SE3(np.asarray(R, float), np.asarray(p, float)))
            soft.append(t)
        tasks.extend(soft)
        com_task = None
        if com is not None:
            com_task = ComTask(cost=self.com_cost)
            com_task.set_target(np.asarray(com, float))
            tasks.append(com_task)
        for name, p in (free or {}).items():
            t = FrameTask(self._site(name), position_cost=self.free_cost, orientation_cost=0.0)
            t.set_target(pin.SE3(np.eye(3), np.asarray(p, float)))
            tasks.append(t)
        post = PostureTask(cost=self.posture_cost)
        q_post = conf.q.copy()
        q_post[7:] = self.posture
        post.set_target(q_post)
        tasks.append(post)

        def errors() -> tuple[float, float]:
            ce = max((float(np.abs(c.compute_error(conf)).max()) for c in constraints), default=0.0)
            ce = max(ce, float(np.abs(base.compute_error(conf)[3:6]).max()))
            for c in soft:  # position and normal (rotation error about x, y)
                ce = max(ce, float(np.abs(c.compute_error(conf)[0:5]).max()))
            me = float(np.linalg.norm(com_task.compute_error(conf))) if com_task is not None else 0.0
            return ce, me

        it = 0
        ce, me = errors()
        prev = np.inf
        for it in range(1, self.max_iter + 1):
            try:
                v = solve_ik(conf, tasks, self.dt, solver=self.solver, damping=1e-8, limits=self._limits,
                             constraints=constraints, safety_break=False)
            except NoSolutionFound:  # the hard contacts and the joint ranges conflict
                break
            conf.integrate_inplace(v, self.dt)
            ce, me = errors()
            if ce < self.tol and me < self.tol:
                break
            step = float(np.abs(v).max()) * self.dt
            if step < 1e-7 and abs(prev - me) < 1e-9:  # stalled (unreachable target)
                break
            prev = me
        q = conf.q.copy()
        pin.centerOfMass(self.pm, self.data, q)
        qj = q[7:]
        lo, hi = self.pm.lowerPositionLimit[7:], self.pm.upperPositionLimit[7:]
        margin = float(np.min(np.minimum(qj - lo, hi - qj)[self._bounded])) if self._bounded.any() else np.inf
        return IKResult(q=q, converged=bool(ce < self.tol and me < self.tol and margin >= -1e-6), iterations=it,
                        contact_error=ce, com_error=me, com=self.data.com[0].copy(), limit_margin=margin)


def static_check(model: RobotModel, q: np.ndarray, support: Sequence[str],
                 toe_off: Mapping[str, float] | None = None, residual_tol: float = 1.0,
                 solver: str = "daqp", edge_support: Sequence[str] = (),
                 F_def: Mapping[str, np.ndarray] | None = None) -> StaticCheck:
    """Static balance and joint torques of MCB's wrench distribution at posture ``q``.

    ``support``: the supporting contact frames (of ``model.frames``); ``toe_off``: feet in
    toe-off with their inclination (rad): their task frame is the front edge of the sole
    (:meth:`RobotModel.set_frame_offset`, 9.1.2) with the edge contact
    :class:`~wbc_bench.wbc.contacts.ToeOffContact`, weighted as in MCB (f_z supports, the other
    five DoFs are interaction DoFs at their setpoint). ``edge_support``: supports with the
    same model at their own frame (e.g. a hand on a rail: normal force and friction, the
    other DoFs under compliance). ``F_def``: support default wrenches (contact frame) that
    the cQP's reference holds (6.108; default zero). See the module docstring.
    """
    toe_off = dict(toe_off or {})
    support = tuple(support)
    unknown = (set(support) | set(toe_off)) - set(model.frames)
    if unknown:
        raise KeyError(f"static_check: frames {sorted(unknown)} not in the model's frames {model.frames}")
    if not support:
        raise ValueError("static_check: no supporting contact")
    g = QP_WEIGHTS
    names = [n for n in model.frames if n in support]
    models: list[ContactModel] = []
    W, F_ref = [], np.zeros(6 * len(names))
    w_sup = np.r_[np.full(3, g["Q_sup"][0]), np.full(3, g["Q_sup"][1])]
    w_int = np.r_[np.full(3, g["Q_int"][0]), np.full(3, g["Q_int"][1])]
    saved = {n: model.frame_offset(n) for n in toe_off}
    try:
        for n in names:
            frame = model.spec.contact(n)
            if (n in toe_off and toe_off[n] > 0.0) or n in edge_support:
                if n not in edge_support:
                    model.set_frame_offset(n, *toe_off_frame(frame.px[1], toe_off[n]))
                models.append(ToeOffContact(frame.mu, frame.f_min))
                w = w_int.copy()
                w[2] = w_sup[2]
                W.append(w)
            else:
                models.append(contact_model_for(frame))
                W.append(w_sup)
        st = model.update(np.asarray(q, float), np.zeros(model.nv))
        idx = [model.frames.index(n) for n in names]
        cols = np.concatenate([np.arange(6 * k, 6 * k + 6) for k in idx])
        AdT = st.AdT_stack[:, cols]
        Jp = st.Jp_stack[cols]  # (6 psi, n)
        R = st.frame_rot_stack[idx]
    finally:
        for n, off in saved.items():
            if off is None:
                model.set_frame_offset(n)
            else:
                model.set_frame_offset(n, *off)
    for k, n in enumerate(names):
        if F_def and n in F_def:
            w = np.asarray(F_def[n], float)
            F_ref[6 * k:6 * k + 3], F_ref[6 * k + 3:6 * k + 6] = R[k] @ w[0:3], R[k] @ w[3:6]
    rows = [m.n_qp_rows for m in models]
    A = np.zeros((sum(rows), 6))
    lb = np.full(sum(rows), -np.inf)
    b = np.zeros(sum(rows))
    off = np.r_[0, np.cumsum(rows)]
    for k, m in enumerate(models):
        m.world_qp_rows(R[k], A[off[k]:off[k + 1]], lb[off[k]:off[k + 1]], b[off[k]:off[k + 1]])
    Wv = np.concatenate(W)
    Q_c = np.r_[np.full(3, g["Q_c"][0]), np.full(3, g["Q_c"][1])]
    F_des = model.mass * G0
    act = model.actuated_idx
    tau_max = np.asarray(model.spec.tau_max, float)
    JT = Jp.T[act]
    sup = np.ones(len(names), dtype=bool)

    def solve(with_limits: bool) -> tuple[np.ndarray, float]:
        qp = WrenchDistributionQP(len(names), rows, len(act) if with_limits else 0, solver=solver)
        qp.update(AdT, F_des, F_ref, Wv, Q_c, A, b, sup, JT if with_limits else None,
                  tau_max if with_limits else None, lb_contact=lb)
        sol = qp.solve()
        return sol.F, float(np.linalg.norm(AdT @ sol.F - F_des)) if sol.ok else np.inf

    F, res = solve(False)
    tau = -(JT @ F)
    ratio = np.abs(tau) / tau_max
    k = int(np.argmax(ratio))
    within = bool(ratio.max() <= 1.0)
    if not within and res < residual_tol:
        _, res_lim = solve(True)
        within = res_lim < residual_tol
    jn = tuple(model.spec.joint_names)
    return StaticCheck(balanced=bool(res < residual_tol), residual=res,
                       wrenches={n: F[6 * i:6 * i + 6].copy() for i, n in enumerate(names)}, tau=tau,
                       tau_ratio=ratio, max_tau_ratio=float(ratio[k]), worst_joint=jn[k],
                       within_limits=within and res < residual_tol, joint_names=jn)


def stair_keyframes(seq: "ContactSequence", model: RobotModel, q0: np.ndarray, feet_rot: Mapping[str, np.ndarray],
                    ik: WholeBodyIK | None = None, phases: Sequence[str] | None = None) -> list[Keyframe]:
    """The keyframe at the end of each phase of a stair-climb sequence, IK-solved from
    the previous one (starting at ``q0``) and checked by :func:`static_check`.

    Feet: the planned sole positions of each phase (``Phase.feet``; a swinging foot at
    its last waypoint, a foot in toe-off rolled about its front edge by
    :func:`~wbc_bench.wbc.contacts.toe_off_sole_pose`) with the orientations ``feet_rot``, as hard constraints;
    CoM: the phase's target; a hand on the rail (``Phase.hands``) at its grip, palm on the
    rail, as a hard constraint and an edge support (``ContactSequence.edge_support``); free
    hands: the carried setpoints of :meth:`ContactSequence.trajectory`. ``phases``: names
    to check (default: all).
    """
    ik = ik or WholeBodyIK(model)
    q0 = np.asarray(q0, float)
    q = q0.copy()
    seq_rot = {n: r for ph in seq.phases for n, r in ph.rot.items()}  # e.g. the palm on the rail
    R_hip = pin.Quaternion(q[3:7]).toRotationMatrix()  # MCB holds the hip orientation (R_cd)
    out = []
    for ph in seq.phases:
        t = ph.t1 - 1e-9
        tr = seq.trajectory(t)
        toe = {n: a for n, a in tr.toe_off.items() if a > 0.0}
        contacts = {}
        for n, p in ph.feet.items():
            R = np.asarray(feet_rot[n], float)
            if n in toe:
                edge = np.asarray(p, float) + R @ np.array([model.spec.contact(n).px[1], 0.0, 0.0])
                contacts[n] = toe_off_sole_pose(edge, R, toe[n], model.spec.contact(n).px[1])
            else:
                contacts[n] = (np.asarray(p, float), R)
        soft = {n: (np.asarray(g, float), np.asarray(ph.rot.get(n, seq_rot.get(n)), float))
                for n, g in ph.hands.items()}  # a hand gripping the rail: its grip, palm on the rail
        for n, ft in tr.ee.items():  # swinging foot or moving hand: its target; other hands: free
            if n in ph.swing and n not in contacts and n not in soft:
                target = (np.asarray(ph.swing[n][-1], float), np.asarray(ph.rot.get(n, feet_rot.get(n)), float))
                (contacts if n in feet_rot else soft)[n] = target
        free = {n: ft.pos for n, ft in tr.ee.items() if n not in contacts and n not in soft}
        if phases is not None and ph.name not in phases:
            continue
        base_rot = R_hip if tr.com.rot is None else tr.com.rot
        res = ik.solve(q, contacts, tr.com.pos, free, soft, base_rot=base_rot)
        if not res.converged and not np.array_equal(q, q0):  # a local minimum: retry from the start posture
            again = ik.solve(q0, contacts, tr.com.pos, free, soft, base_rot=base_rot)
            if again.converged or again.contact_error + again.com_error < res.contact_error + res.com_error:
                res = again
        q = res.q if res.converged else q  # a failed keyframe does not seed the next one
        sup = tuple(n for n, s in tr.support.items() if s)
        chk = static_check(model, res.q, sup, toe_off=toe, edge_support=[n for n in seq.edge_support if n in sup],
                           F_def=tr.F_def_support)
        out.append(Keyframe(ph.name, ph.t1, sup, toe, res, chk, {n: np.asarray(p, float).copy() for n, p in ph.feet.items()}))
    return out
