"""MCB: the passivity-based multi-contact balancer of thesis 6.1, with the null-space
posture controller of 6.2 and the support compliances of 6.7.1.

Per control tick (1 kHz):

1. state: base estimation (5.2, :class:`~wbc_bench.wbc.estimation.BaseEstimator`) from the
   encoders and the IMU, or the privileged base state as an ablation;
2. model terms: one :meth:`~wbc_bench.wbc.model.RobotModel.update` (M, CoM frame C, Ad_i, J'_i);
3. compliances (ch. 4): the CoM compliance at C — CoM position x_c and hip orientation
   R_c = R_b — (6.1), interaction compliances (6.3, 6.4) and support compliances (6.107);
4. the wrench distribution cQP (6.108)-(6.112): residuum of the underactuation condition
   (6.6) with weight Q_c, per end-effector reference wrenches — support:
   F_def - F_cpl, interaction: -F_cpl (6.12) — with weights Q_sup << Q_int << Q_c
   (Table 6.1), contact models (3.42, 3.44) for the support end-effectors and the torque
   limits (6.14);
5. torques tau = -J'^T F_opt (6.17) + N_null tau_pose (6.31)-(6.33).

Sign conventions: every QP variable F_i is the wrench the environment exerts on the
robot at end-effector i (ground reaction for supports, 6.1.1, Fig. 6.2). A compliance
wrench F_cpl (4.10) is the wrench to be applied *on* the end-effector by the actuators,
so its reference as a QP variable is -F_cpl.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any, ClassVar, Mapping, Sequence

import numpy as np

from wbc_bench.controllers.observation_guard import ObservationGuard
from wbc_bench.jit import kernel
from wbc_bench.wbc.compliance import CartesianCompliance, _reference_diagonal_kernel
from wbc_bench.wbc.contacts import (PointContact, RectangularContact, ToeOffContact, contact_model_for,
                                    toe_off_frame, world_qp_rows_kernel)
from wbc_bench.wbc.estimation import BaseEstimator, ImuFilter, LowPass, _lowpass_step
from wbc_bench.wbc.linalg import cholesky_lower, tree_ltl, tree_solve_lt
from wbc_bench.wbc.model import RobotModel, RobotState
from wbc_bench.wbc.qp import G0, QP_WEIGHTS, QPStatus, WrenchDistributionQP
from wbc_bench.plans.trajectory import PlanSource
from wbc_bench.wbc.robot_spec import RobotSpec
from wbc_bench.wbc.spatial import _rotation_error
from wbc_bench.wbc.transition import ContactTransition

__all__ = ["MCBGains", "MCB"]


@kernel
def _null_space_torque(M, anc, depth, frames, n_frames, Jc, mass, JT, tau_pose, damping, na, out):  # pragma: no cover
    """N_null tau_pose with N_null = I - J'^T (J'^{M+})^T (6.31), (6.32), written to ``out``.

    (J'^{M+})^T = (J' M_qq^-1 J'^T)^-1 J' M_qq^-1 (the dynamically consistent inverse,
    Dietrich 2016; the thesis prints (6.32) with M_qq for M_qq^-1 inside the inverse, a
    typo: that form leaves |N J'^T| ~ 1e4 on this robot instead of ~1e-15). Neither the
    projector nor a dense factorisation is formed; the kinematic tree does the work.

    M_qq = A - m J_c^T J_c (3.20), A = M_pin,qq, is the Schur complement of the
    translational block of H = [[m I, m J_c], [m J_c^T, A]], the inertia for (base
    translation (world), joints) with the base orientation held: H^-1's joint block is
    M_qq^-1. In these coordinates frame i moves with [B_i, J_i] (B_i = [I; 0], J_i its
    Jacobian's joint block, nonzero on the joints that support it), in CoM coordinates
    with [B_i, J'_i] (3.21) and inertia diag(m I, M_qq); so, coordinate invariant,

        J' M_qq^-1 J'^T = [B, J] H^-1 [B, J]^T - B B^T / m,   J' M_qq^-1 tau = [B, J] H^-1 (0, tau).

    H is the inertia of a tree (the three base coordinates ahead of the joints), so its
    L^T L factor (:func:`~wbc_bench.wbc.linalg.tree_ltl`) has no fill-in and
    X = L^-T [[B, J]^T, (0, tau)] keeps the Jacobians' sparsity: the Gram matrix X^T X is
    accumulated per row k over the column blocks of the task frames ``frames[k,
    :n_frames[k]]`` (ascending) that can be nonzero there, and tau's column.
    Then N tau = tau - J'^T Lambda^-1 J' M_qq^-1 tau with Lambda = J' M_qq^-1 J'^T + eps I.

    ``M``: Pinocchio's M (its joint block's upper triangle is read); ``anc``, ``depth``:
    the tree of H's 3 + n coordinates (:func:`~wbc_bench.wbc.linalg.tree_ancestors`);
    ``frames``, ``n_frames``, ``Jc``, ``mass``: the RobotState's ``tree_frames``,
    ``tree_n_frames``, ``J_com_q``, ``mass``; ``JT`` = J'^T (n x 6 psi). ``na``: only the
    first ``na`` joints take part (the torque-controlled ones: the position-servoed neck
    is held rigid, so the dynamics is that of their block of M_qq, and a projection over
    all joints leaks the dropped neck components into the tasks, ~0.3 %); ``out`` is 0 on
    the others (a leaf chain of the tree: the first 3 + na coordinates are a tree too).
    Returns False if H or Lambda is not positive definite. Measured (Stand-v0, 4 frames, interleaved in one
    process): 7.5-7.8 us vs 8.8-9.3 us for the dense Cholesky of M_qq and Gram of
    L^-1 J'^T it replaced."""
    m = JT.shape[1]
    n = na
    N = n + 3
    H = np.empty((N, N))  # the upper triangle of H (what tree_ltl reads)
    for r in range(3):
        for q in range(r, 3):
            H[r, q] = mass if r == q else 0.0
        for k in range(n):
            H[r, 3 + k] = mass * Jc[r, k]
    for i in range(n):
        for k in range(i, n):
            H[3 + i, 3 + k] = M[6 + i, 6 + k]
    D = np.empty(N)
    Lc = np.empty((N, anc.shape[1]))
    if not tree_ltl(H, 0, anc, depth, D, Lc):
        return False
    w = m + 1
    X = np.zeros((N, w))  # [[B, J]^T, (0, tau)]
    for f in range(0, m, 6):
        for r in range(3):
            X[r, f + r] = 1.0
    for i in range(n):
        for c in range(m):
            X[3 + i, c] = JT[i, c]
        for r in range(3):
            for f in range(r, m, 6):
                X[3 + i, f] += Jc[r, i]  # J = J' + [J_c; 0]: exact zeros stay zero
        X[3 + i, m] = tau_pose[i]
    tree_solve_lt(D, Lc, anc, depth, X)
    G = np.zeros((w, w))  # upper triangle of X^T X
    for k in range(N):
        nf = n_frames[k]
        xt = X[k, m]
        for ia in range(nf):
            a0 = 6 * frames[k, ia]
            for a in range(a0, a0 + 6):
                xa = X[k, a]
                for b in range(a, a0 + 6):  # the diagonal block
                    G[a, b] += xa * X[k, b]
                for ib in range(ia + 1, nf):
                    b0 = 6 * frames[k, ib]
                    for b in range(b0, b0 + 6):
                        G[a, b] += xa * X[k, b]
                G[a, m] += xa * xt
    inv_m = 1.0 / mass  # - B B^T / m: every pair of translational rows along the same axis
    for a in range(m):
        if a % 6 < 3:
            for b in range(a, m, 6):
                G[a, b] -= inv_m
        G[a, a] += damping
    C = np.empty((m, m))
    if not cholesky_lower(G[:m, :m], C):  # reads the upper triangle
        return False
    z = np.empty(m)  # Lambda^-1 J' M_qq^-1 tau: forward and back substitution (one vector)
    for a in range(m):
        s = G[a, m]
        for k in range(a):
            s -= C[a, k] * z[k]
        z[a] = s / C[a, a]
    for a in range(m - 1, -1, -1):
        s = z[a]
        for k in range(a + 1, m):
            s -= C[k, a] * z[k]
        z[a] = s / C[a, a]
    for i in range(n):
        s = tau_pose[i]
        for c in range(m):
            s -= JT[i, c] * z[c]
        out[i] = s
    for i in range(n, JT.shape[0]):
        out[i] = 0.0
    return True


@kernel
def _rotate_wrench(R, w, out):  # pragma: no cover - compiled
    """out = diag(R, R) w: a wrench from the contact frame to world-aligned coordinates."""
    for i in range(3):
        out[i] = R[i, 0] * w[0] + R[i, 1] * w[1] + R[i, 2] * w[2]
        out[3 + i] = R[i, 0] * w[3] + R[i, 1] * w[4] + R[i, 2] * w[5]


@kernel
def _joint_torques(JT, F, M, anc, depth, frames, n_frames, Jc, mass, q, v, q_d, K_pose, D_pose, damping, null_space,
                   na, out):  # pragma: no cover - compiled
    """tau = -J'^T F (6.17) + N_null tau_pose with the posture PD tau_pose = -K (q - q_d)
    - D qdot (6.33) projected by :func:`_null_space_torque` (if ``null_space``; its
    arguments M ... mass are the state's tree terms, see there)."""
    n, m = JT.shape
    if null_space:
        tp = np.empty(n)
        for j in range(n):
            tp[j] = -K_pose[j] * (q[7 + j] - q_d[j]) - D_pose[j] * v[6 + j]
        if not _null_space_torque(M, anc, depth, frames, n_frames, Jc, mass, JT, tp, damping, na, out):
            return False
    else:
        out[:] = 0.0
    for j in range(n):
        s = 0.0
        for c in range(m):
            s += JT[j, c] * F[c]
        out[j] -= s
    return True


@kernel
def _normalized_action(tau, act, tau_max, out):  # pragma: no cover - compiled
    """The env's action: tau[act] / tau_max clipped to [-1, 1]. Returns whether every
    tau[act] is finite (an inf would pass the clip as +-1)."""
    ok = True
    for k in range(act.shape[0]):
        t = tau[act[k]]
        ok &= math.isfinite(t)
        a = t / tau_max[k]
        out[k] = 1.0 if a > 1.0 else (-1.0 if a < -1.0 else a)
    return ok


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


@kernel
def _tick_diagnostics(F, F_c, x_c, x_cd, R_b, R_cd, AdT, F_des, out):  # pragma: no cover - compiled
    """The tick's diagnostics in one buffer: F_opt (6 psi), F_com, the CoM error x_c -
    x_cd, the hip orientation error (rotation vector of R_b R_cd^T, :func:`rotation_error`)
    and the residual of the CoM wrench AdT F - F_des (6.9)."""
    m = F.shape[0]
    for j in range(m):
        out[j] = F[j]
    for j in range(6):
        out[m + j] = F_c[j]
    for j in range(3):
        out[m + 6 + j] = x_c[j] - x_cd[j]
    _rotation_error(R_b, R_cd, out[m + 9:m + 12])
    for i in range(6):
        s = -F_des[i]
        for j in range(m):
            s += AdT[i, j] * F[j]
        out[m + 12 + i] = s


@kernel
def _carried_twist(v, x, p, out):  # pragma: no cover - compiled
    """The twist at point p of a body moving with twist v = (xdot, w) given at x:
    (xdot + w x (p - x), w)."""
    rx, ry, rz = p[0] - x[0], p[1] - x[1], p[2] - x[2]
    out[0] = v[0] + v[4] * rz - v[5] * ry
    out[1] = v[1] + v[5] * rx - v[3] * rz
    out[2] = v[2] + v[3] * ry - v[4] * rx
    out[3], out[4], out[5] = v[3], v[4], v[5]


@kernel
def _steady_references(support, Rs, P, Vf, Xd, Rd, A_loc, lb_loc, ub_loc, row_off, F_def_sup, F_def_int,
                       w_sup, w_int, p_sup, trK_sup, p_int, trK_int, sup_compliance, carried, v_cd, x_cd,
                       rows_active, A, lb, ub, W, F_def, F_ref):  # pragma: no cover - compiled
    """The end-effector part of the MCB tick when no transition, toe-off, edge support,
    feedforward or tracked interaction is active (the steady state): per end-effector its
    cQP rows (the contact model rotated to the world, supports only, 6.111), weights,
    default wrench F_def (contact frame -> world, 6.108) and reference F_ref = F_def -
    F_cpl with the support (6.107) or interaction (6.12) compliance — the latter with the
    setpoint twist carried by a moving CoM setpoint if ``carried`` (MCB-PC, 6.4.2). Returns the
    interaction compliances' potential."""
    V_int = 0.0
    vd = np.zeros(6)
    for i in range(support.shape[0]):
        sup = support[i]
        rows_active[i] = sup
        R = Rs[i]
        o = 6 * i
        for j in range(6):
            W[o + j] = w_sup[j] if sup else w_int[j]
        if sup:
            r0, r1 = row_off[i], row_off[i + 1]
            world_qp_rows_kernel(A_loc[r0:r1], lb_loc[r0:r1], ub_loc[r0:r1], R, A[r0:r1], lb[r0:r1], ub[r0:r1])
        _rotate_wrench(R, F_def_sup[i] if sup else F_def_int[i], F_def[o : o + 6])
        v = Vf[o : o + 6]
        base, ref = F_def[o : o + 6], F_ref[o : o + 6]
        if sup:
            if sup_compliance:
                _reference_diagonal_kernel(P[i], R, v, Xd[i], Rd[i], vd, False, False, p_sup, trK_sup, base, ref)
            else:
                ref[:] = base
        else:
            if carried:  # the setpoint rides with the CoM setpoint: its twist at x_d
                _carried_twist(v_cd, x_cd, Xd[i], vd)
            V_int += _reference_diagonal_kernel(P[i], R, v, Xd[i], Rd[i], vd, carried, False, p_int, trK_int,
                                                base, ref)
    return V_int


class _Targets(dict):
    """``MCB.ee_target`` (name -> (x_d, R_d)), its entries mirrored into stacked arrays
    (the steady-state kernel's input): the stored tuple holds views of the arrays."""

    def __init__(self, names: Sequence[str] = (), X: np.ndarray | None = None, R: np.ndarray | None = None) -> None:
        super().__init__()
        self._idx = {n: i for i, n in enumerate(names)}
        self._X, self._R = X, R

    def __setitem__(self, name: str, value: tuple[np.ndarray, np.ndarray]) -> None:
        i = self._idx[name]
        self._X[i] = value[0]
        self._R[i] = value[1]
        super().__setitem__(name, (self._X[i], self._R[i]))

    def __reduce__(self):  # pickle: rebuild around the same arrays, then set the entries
        return (_Targets, (tuple(self._idx), self._X, self._R), None, None, iter(dict.items(self)))


def _damping(K: np.ndarray, m: float, zeta: float) -> np.ndarray:
    return 2.0 * zeta * np.sqrt(np.asarray(K, float) * m)


@dataclass
class MCBGains:
    """Compliance, null-space and cQP parameters of MCB (SI units).

    Stiffnesses are diagonal (world frame "W" for the CoM; "D" for end-effectors);
    damping follows from the damping ratio ``zeta`` with the robot mass (translation)
    and ``hip_inertia`` (rotation) unless given. Weights: diagonal of Q_c, Q_int, Q_sup
    (force and torque entries), Table 6.1: Q_c >> Q_int >> Q_sup.
    """

    com_K: tuple[float, float, float] = (2000.0, 2000.0, 3000.0)  # N/m
    hip_K: tuple[float, float, float] = (400.0, 400.0, 200.0)  # Nm/rad
    zeta: float = 0.7
    hip_inertia: float = 6.0  # kg m^2, for the hip damping
    int_K: tuple[float, float] = (300.0, 20.0)  # N/m, Nm/rad
    int_D: tuple[float, float] = (30.0, 1.0)  # Ns/m, Nms/rad
    sup_K: tuple[float, float] = (1000.0, 20.0)  # support compliance (6.107)
    sup_D: tuple[float, float] = (20.0, 0.5)
    toe_K: tuple[float, float] = (300.0, 150.0)  # toe-off: the five interaction DoFs (9.1.2)
    toe_D: tuple[float, float] = (30.0, 4.0)
    pose_K: float = 30.0  # Nm/rad, null space (6.33)
    pose_D: float = 3.0  # Nms/rad
    Q_c: tuple[float, float] = QP_WEIGHTS["Q_c"]
    Q_int: tuple[float, float] = QP_WEIGHTS["Q_int"]
    Q_sup: tuple[float, float] = QP_WEIGHTS["Q_sup"]
    null_damping: float = 1e-6  # damping of the projector's inverse


class MCB:
    """Multi-contact balancer (thesis 6.1) as a reference policy for a wbc_bench env.

    Args:
        env: a wbc_bench env (torque mode).
        end_effectors: the psi task frames of the fixed-size cQP (default: the robot
            spec's ``end_effectors``; TORO-like: feet, hands).
        support: those used for support (default: the robot's ``default_support``).
        gains: :class:`MCBGains`.
        solver: cQP backend ("daqp", "quadprog", "osqp").
        privileged: use the true base state from the observation (env must have
            ``privileged=True``) instead of the estimator — an ablation.
        model_mass_scale: mass the controller's *model* assumes (1 = nominal).
        alpha_imu: estimator trust in the IMU (thesis experiments: 1).
        null_space: add the null-space posture controller (6.31).
        support_compliance: add the support compliances (6.107).
        follow_trajectory: take setpoints from the plan's ``trajectory()`` (Table 6.2) when the
            env has a trajectory interface (e.g. CoMTracking-v0).
        hold_support_pose: a supporting end-effector's compliance keeps its contact pose
            at the switch (6.107: it counteracts slip from that pose) and ignores the
            env plan's targets for it. Default False: the plan may move it — the stairs
            reference keeps a landed foot's press target 1 cm inside the tread, a ~10 N
            preload of its support compliance that the three 18 cm steps with the rail
            need (with True they fall; E18's single 18 cm steps, with and without the
            rail, and one and three 5 cm steps climb either way).
        estimator_weights: alpha_i of the base estimation (Table 5.1) per contact frame;
            default: the supporting feet (else knees), equally weighted.
        imu_filter_tau: time constant (s) of the complementary filter on the IMU's
            orientation (:class:`~wbc_bench.wbc.estimation.ImuFilter`, gyro low-passed at
            ``velocity_filter_hz``); None feeds the raw IMU to the estimator.
        velocity_filter_hz: first-order low-pass cut-off of the joint velocities; None:
            unfiltered. With sensor noise, unfiltered velocities and IMU samples make the
            contact wrenches chatter (``benchmarks/bench_noise.py``).
        cop_margin: the cQP keeps each rectangular contact's CoP this far (m) inside the
            sole (a safety margin against tipping; the thesis uses the full rectangle, 0).
        null_space_actuated: project the posture torque (6.31) with the dynamics of the
            torque-controlled joints only - the position-servoed neck held rigid, their
            block of M_qq - so that dropping the neck's torques leaks nothing into the
            tasks (measured |J' M^-1 N tau| / |J' M^-1 tau| ~1e-7 instead of ~3e-3).
            Default False (all 27 joints): with True the 18 cm stair climbs with the rail
            fall (every other stairs test climbs).
        on_bad_obs: what a non-finite entry (or a zero-norm quaternion) of the
            observation keys MCB reads does (``joint_pos``, ``joint_vel``, ``imu_quat``,
            ``imu_gyro``, and with ``privileged`` the ``base_*`` keys;
            :mod:`~wbc_bench.controllers.observation_guard`): ``"hold"`` (default) uses
            each bad entry's last valid value for the tick (a sensor dropout, counted in
            ``diagnostics["bad_obs_ticks"]`` and ``["bad_obs_keys"]``), ``"raise"``
            raises :class:`ValueError` naming the key(s) and indices. Either way no bad
            value reaches the filters, the estimator or the cQP, and a raising call
            changes none of them.
        max_hold_ticks: with ``"hold"``, the most consecutive ticks held; the next
            raises (also the first tick after ``reset``, with nothing to hold).
        plan: the :class:`~wbc_bench.plans.trajectory.PlanSource` MCB follows (setpoints
            of Table 6.2, the contact plan, the world anchor of the base estimation;
            default: the env's ``plan_source()``).
        spec: the robot description MCB controls with (default: the env's
            ``robot_spec``): its frames, joints, limits and the MJCF of its dynamics model.
            MCB uses names only through it (e.g. a spec of the same robot with other body
            and frame names gives the same torques).

    A tick whose joint torques come out non-finite from a valid observation raises
    :class:`FloatingPointError` instead of returning an action.
    """

    #: whether the interaction compliances damp towards the twist a moving CoM setpoint
    #: carries to their setpoints (MCB-PC's group motion, 6.4.2). MCB+ inherits it: 6.3 has
    #: v_int,d = 0, but the stairs reference's 18 cm climbs (with toe-off and the rail) and
    #: the toe-off knee test need it (with False: falls / front-knee p99 0.91 > 0.85;
    #: E4's MCB+ error 0.556 vs 0.577 cm) — a deviation kept on purpose
    carries_setpoints: ClassVar[bool] = True

    def __init__(self, env: Any, end_effectors: Sequence[str] | None = None, support: Sequence[str] | None = None,
                 gains: MCBGains | None = None, solver: str = "daqp", privileged: bool = False,
                 alpha_imu: float = 1.0, null_space: bool = True, support_compliance: bool = True,
                 follow_trajectory: bool = True, estimator_weights: dict[str, float] | None = None,
                 imu_filter_tau: float | None = 0.1, velocity_filter_hz: float | None = 100.0,
                 cop_margin: float = 0.0, hold_support_pose: bool = False,
                 null_space_actuated: bool = False, on_bad_obs: str = "hold", max_hold_ticks: int = 10,
                 spec: RobotSpec | None = None, plan: PlanSource | None = None) -> None:
        self.env = env.unwrapped
        self.hold_support_pose = bool(hold_support_pose)
        if self.env.cfg.control != "torque":
            raise ValueError("MCB commands joint torques: create the env with control='torque'")
        self.spec = spec if spec is not None else self.env.robot_spec
        self.plan: PlanSource = plan if plan is not None else self.env.plan_source()
        self.gains = gains or MCBGains()
        self.ee: tuple[str, ...] = tuple(end_effectors or self.spec.end_effectors)
        if not self.ee:
            raise ValueError(f"MCB: no end-effectors (robot spec {self.spec.name!r} lists none; pass end_effectors=)")
        sup = tuple(support or self.spec.default_support)
        unknown = set(sup) - set(self.ee)
        if unknown:
            raise ValueError(f"support frames {sorted(unknown)} are not end-effectors {self.ee}")
        self._support0 = np.array([n in sup for n in self.ee])
        self.privileged = privileged
        if privileged and "base_pos" not in self.env.obs_keys:
            raise ValueError("privileged=True needs an env created with privileged=True")
        self.null_space = null_space
        self.support_compliance = support_compliance
        self.follow_trajectory = follow_trajectory
        self._est_weights = dict(estimator_weights) if estimator_weights else None
        self.model = RobotModel(frames=self.ee, spec=self.spec)
        self._weight = self.model.mass * G0  # m g0, the gravity part of the CoM wrench (6.6)
        self.estimator = BaseEstimator(self.model, self.spec.imu_site, alpha_imu=alpha_imu)
        dt = float(self.env.dt)
        self.imu_filter = ImuFilter(dt, imu_filter_tau, velocity_filter_hz) if imu_filter_tau else None
        self.vel_filter = LowPass.from_cutoff(velocity_filter_hz, dt) if velocity_filter_hz else None
        self.n = self.model.n
        self.act = self.model.actuated_idx
        self.tau_max = self.spec.tau_max
        psi = len(self.ee)
        if not 0.0 <= cop_margin < 0.04:
            raise ValueError(f"cop_margin={cop_margin} m outside [0, 0.04)")
        self.contact_models = [contact_model_for(self.spec.contact(n), cop_margin=cop_margin) for n in self.ee]
        # toe-off (9.1.2, Fig. 9.6b): a foot's edge as a point contact, z for balancing
        self._toe_models = {i: ToeOffContact(cm.mu, cm.f_min) for i, cm in enumerate(self.contact_models)
                            if isinstance(cm, RectangularContact)}
        # edge supports (9.1.2's toe-off model at a point-contact frame, e.g. a hand on a rail)
        self._toe_models.update({i: ToeOffContact(self.spec.contact(n).mu, cm.f_min)
                                 for i, (n, cm) in enumerate(zip(self.ee, self.contact_models))
                                 if isinstance(cm, PointContact)})
        rows = [cm.n_qp_rows for cm in self.contact_models]  # two-sided rows (3.44 equalities)
        self._row_off = np.r_[0, np.cumsum(rows)]
        self.qp = WrenchDistributionQP(psi, rows, len(self.act), solver=solver)
        g = self.gains
        m = self.model.mass
        self.com_cpl = CartesianCompliance(
            np.array(g.com_K), np.array(g.hip_K), _damping(np.array(g.com_K), m, g.zeta),
            _damping(np.array(g.hip_K), g.hip_inertia, g.zeta), frame="W")
        self.int_cpl = CartesianCompliance(g.int_K[0], g.int_K[1], g.int_D[0], g.int_D[1], frame="D")
        self.sup_cpl = CartesianCompliance(g.sup_K[0], g.sup_K[1], g.sup_D[0], g.sup_D[1], frame="D")
        self.toe_cpl = CartesianCompliance(g.toe_K[0], g.toe_K[1], g.toe_D[0], g.toe_D[1], frame="D")
        #: the steady-state kernel needs the diagonal fast path of both end-effector compliances
        self._steady_ok = self.sup_cpl._p_fast is not None and self.int_cpl._p_fast is not None \
            and self.sup_cpl.frame != "W" and self.int_cpl.frame != "W"
        self._w_sup = np.r_[np.full(3, g.Q_sup[0]), np.full(3, g.Q_sup[1])]
        self._w_int = np.r_[np.full(3, g.Q_int[0]), np.full(3, g.Q_int[1])]
        self.Q_c = np.r_[np.full(3, g.Q_c[0]), np.full(3, g.Q_c[1])]
        self._w_toe = self._w_int.copy()
        self._w_toe[2] = self._w_sup[2]  # toe-off: f_z balances, the other five DoFs interact
        self.q_d = np.array([self.spec.nominal_posture.get(nm, 0.0) for nm in self.model.joint_names])
        self._q_d0 = self.q_d.copy()
        self._joint_idx = {nm: k for k, nm in enumerate(self.model.joint_names)}
        # RobotModel builds its own nominal spec; controllers use the env's (scene posture)
        self.K_pose = np.full(self.n, g.pose_K)
        self.D_pose = np.full(self.n, g.pose_D)
        # preallocated per-tick arrays
        self._act_is_prefix = bool(np.array_equal(self.act, np.arange(len(self.act))))
        # the joints of the null space: all, or the torque-controlled ones (they lead
        # Pinocchio's order on this robot; the neck is servoed, held rigid)
        if null_space_actuated and not self._act_is_prefix:
            raise ValueError("null_space_actuated needs the torque-controlled joints first in Pinocchio's order")
        self.null_space_actuated = bool(null_space_actuated)
        self._n_null = len(self.act) if null_space_actuated else self.n
        self._F_ref = np.zeros(6 * psi)
        self._F_def = np.zeros(6 * psi)
        self._W = np.zeros(6 * psi)
        self._A = np.zeros((int(self._row_off[-1]), 6))
        self._b = np.zeros(int(self._row_off[-1]))
        self._lb = np.full(int(self._row_off[-1]), -np.inf)
        self._A_loc = np.vstack([cm._qp_local()[0] for cm in self.contact_models])  # contact-frame rows
        self._lb_loc = np.concatenate([cm._qp_local()[1] for cm in self.contact_models])
        self._ub_loc = np.concatenate([cm._qp_local()[2] for cm in self.contact_models])
        self._row_off_i = self._row_off.astype(np.int64)
        self._Xd, self._Rd = np.zeros((psi, 3)), np.tile(np.eye(3), (psi, 1, 1))  # ee_target, stacked
        reads = ["joint_pos", "joint_vel", "imu_quat", "imu_gyro"]
        if privileged:
            reads += ["base_pos", "base_quat", "base_linvel", "base_angvel"]
        self.obs_guard = ObservationGuard(type(self).__name__, [(k, None) for k in reads], on_bad_obs,
                                          max_hold_ticks, self.env)
        self._bind_views()
        self.reset()

    def _bind_views(self) -> None:
        """Per end-effector views on the stacked QP data (its rows of A, lb, ub; its blocks
        of F_def and F_ref). Pickling copies views apart from their base, so
        :meth:`__setstate__` binds them again."""
        ro, psi = [int(r) for r in self._row_off], len(self.ee)
        self._row_views = [(self._A[ro[i]:ro[i + 1]], self._lb[ro[i]:ro[i + 1]], self._b[ro[i]:ro[i + 1]])
                           for i in range(psi)]
        self._F_def_v = [self._F_def[6 * i:6 * i + 6] for i in range(psi)]
        self._F_ref_v = [self._F_ref[6 * i:6 * i + 6] for i in range(psi)]

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._bind_views()  # the unpickled views are copies: bind them to the buffers again

    # ------------------------------------------------------------- interface
    def reset(self) -> None:
        self._initialized = False
        self.support = self._support0.copy()
        self._use_sup_cpl = [bool(x) for x in self.support]  # Python bools: compared with `is`
        self._rows_active = self.support.copy()
        self._F_def_local = np.zeros((len(self.ee), 6))  # of the interaction task (6.12)
        self._F_def_sup = np.zeros((len(self.ee), 6))  # support default wrenches (6.108)
        self._F_ff = np.zeros((len(self.ee), 6))
        self._has_ff = np.zeros(len(self.ee), dtype=bool)
        self._any_ff = False
        self.transitions: dict[str, ContactTransition] = {}
        self.time = 0.0
        self.sigma_g = 1.0
        self.x_cd: np.ndarray | None = None
        self.R_cd: np.ndarray | None = None
        self.v_cd = np.zeros(6)
        self.ee_target: dict[str, tuple[np.ndarray, np.ndarray]] = _Targets(self.ee, self._Xd, self._Rd)
        self.q_d[:] = self._q_d0  # the nominal posture until a trajectory gives q_d (Table 6.2)
        self.toe_off: dict[str, float] = {}  # end-effector -> inclination (rad) in toe-off
        self._ee_vd: dict[str, np.ndarray] = {}  # desired twists of tracked interaction frames (MCB+)
        self.edge_support: frozenset[str] = frozenset()  # point contacts with the 9.1.2 model
        self._edge_names: tuple[str, ...] = ()
        self._edge_on: set[str] = set()
        self._toe_restart: dict[str, str] = {}  # "start"/"end" of a toe-off: reset the setpoint
        for name in self.ee:
            if self.model.frame_offset(name) is not None:
                self.model.set_frame_offset(name)
        self.diagnostics: dict[str, Any] = {}
        self.obs_guard.reset(self.diagnostics)
        self.qp.reset()
        for f in (self.imu_filter, self.vel_filter):
            if f is not None:
                f.reset()

    def set_com_target(self, x_c: Sequence[float] | None = None, R_c: np.ndarray | None = None) -> None:
        """Move the CoM compliance setpoint (position, hip orientation)."""
        self._require_init()
        if x_c is not None:
            self.x_cd = np.asarray(x_c, float).copy()
        if R_c is not None:
            self.R_cd = np.asarray(R_c, float).copy()

    def set_ee_target(self, name: str, x: Sequence[float] | None = None, R: np.ndarray | None = None) -> None:
        """Move the setpoint of an end-effector compliance (interaction or support)."""
        self._require_init()
        if name not in self.ee_target:
            raise KeyError(f"unknown end-effector {name!r}; known: {self.ee}")
        x0, R0 = self.ee_target[name]
        self.ee_target[name] = (x0 if x is None else np.asarray(x, float).copy(), R0 if R is None else np.asarray(R, float).copy())

    def set_ee_feedforward(self, name: str, wrench: Sequence[float]) -> None:
        """Feedforward wrench (f, tau), world-aligned, that end-effector ``name`` applies on
        the environment in addition to its compliance (Table 6.2: F_def of an interaction
        end-effector; e.g. +62 N up per hand to carry a box, E2)."""
        i = self.ee.index(name) if name in self.ee else None
        if i is None:
            raise KeyError(f"unknown end-effector {name!r}; known: {self.ee}")
        self._F_ff[i] = np.asarray(wrench, float)
        self._has_ff[i] = bool(np.any(self._F_ff[i]))
        self._any_ff = bool(self._has_ff.any())

    def set_toe_off(self, name: str, angle: float) -> None:
        """Toe-off of foot ``name`` (thesis 9.1.2, Fig. 9.6b): for ``angle`` > 0 (rad) its
        end-effector frame moves by d_toe to the front edge of the sole and is rotated by
        beta_toe = -angle about its y-axis; the edge is a point contact (3.44) whose f_z
        belongs to the balancing task (support weight, f_z >= f_min, friction), while the
        other five DoFs are interaction DoFs under a compliance (``MCBGains.toe_K``: the
        interaction compliance's 20 Nm/rad does not lift the heel), whose
        setpoint is the edge where the toe-off began with the sole's flat orientation: the
        compliance inclines the foot by ``angle`` (heel up). The foot leaves the base
        estimation while it is inclined. ``angle`` = 0 ends the toe-off (the frame returns
        to the sole, the compliance restarts at the current pose). Called every tick with
        the planned inclination by the trajectory interface (``TaskTrajectory.toe_off``);
        it takes effect from the next tick's kinematics."""
        i = self.ee.index(name) if name in self.ee else None
        if i is None or not isinstance(self.contact_models[i], RectangularContact):
            raise KeyError(f"toe-off needs a foot end-effector with a rectangular contact; got {name!r}")
        angle = float(angle)
        if not 0.0 <= angle < 0.8:
            raise ValueError(f"toe-off angle={angle} rad outside [0, 0.8)")
        if angle > 0.0:
            self.model.set_frame_offset(name, *toe_off_frame(self.spec.contact(name).px[1], angle))
            if name not in self.toe_off:
                self._toe_restart[name] = "start"
                if self.support[i] and name not in self.transitions:
                    self._update_estimator_weights(exclude=name)
            self.toe_off[name] = angle
        elif name in self.toe_off:
            del self.toe_off[name]
            self.model.set_frame_offset(name)
            self._toe_restart[name] = "end"

    def set_support_default(self, name: str, wrench_local: Sequence[float]) -> None:
        """Default wrench F_def_i of end-effector ``name`` as a support (6.108; contact frame,
        the wrench the environment exerts on the robot, e.g. (0, 0, 100, 0, 0, 0) for a hand
        that should carry 100 N): the fader (6.7.3) ramps to it when the end-effector
        becomes a support and from it when it is released; a change while it supports
        takes effect at once. Default: zero (the cQP distributes freely). Set by the
        trajectory interface (``TaskTrajectory.F_def_support``)."""
        i = self.ee.index(name) if name in self.ee else None
        if i is None:
            raise KeyError(f"unknown end-effector {name!r}; known: {self.ee}")
        w = np.asarray(wrench_local, float)
        if w.shape != (6,) or not np.isfinite(w).all():
            raise ValueError(f"support default wrench of {name} must be 6 finite numbers, got {wrench_local!r}")
        self._F_def_sup[i] = w

    def set_edge_support(self, names: Sequence[str]) -> None:
        """Point-contact end-effectors (hands) whose support follows the toe-off model of
        9.1.2 instead of (3.44): the normal force f_z belongs to the balancing task (support
        weight, f_z >= f_min, friction cone rows of :class:`ToeOffContact`), the other five
        DoFs are interaction DoFs under the edge compliance (``MCBGains.toe_K``/``toe_D``)
        that holds the pose where the support began. With (3.44) a supporting hand's
        torques and tangential forces are zero and nothing holds its orientation (its
        DoFs leave the null space), so a hand pressing on a rail rolls off; a hand that
        grips the rail (TORO's fingers, 9.1.2) holds its pose. Set by the trajectory
        interface (``TaskTrajectory.edge_support``)."""
        unknown = [n for n in names if n not in self.ee]
        if unknown:
            raise KeyError(f"unknown end-effectors {unknown}; known: {self.ee}")
        bad = [n for n in names if not isinstance(self.contact_models[self.ee.index(n)], PointContact)]
        if bad:
            raise ValueError(f"edge support needs a point-contact end-effector; got {bad}")
        self.edge_support = frozenset(names)
        self._edge_names = tuple(names)

    def _toe_block(self, i: int, name: str, st: RobotState, fs: Any) -> float:
        """Rows, weights and reference of end-effector block i in toe-off (9.1.2); ``fs``:
        the fader state of a transition in progress (or None). Returns the potential of
        the toe compliance."""
        s = slice(6 * i, 6 * i + 6)
        R_i = st.frame_rot[name]
        if self._toe_restart.get(name) == "start":  # edge where it began, flat sole orientation
            off = self.model.frame_offset(name)  # (none for an edge support)
            self.ee_target[name] = (st.frame_pos[name].copy(), R_i if off is None else R_i @ off[1].T)
            del self._toe_restart[name]
        if self._rows_active[i]:
            r0, r1 = int(self._row_off[i]), int(self._row_off[i + 1])
            tm = self._toe_models[i]
            k = tm.n_qp_rows
            tm.world_qp_rows(R_i, self._A[r0 : r0 + k], self._lb[r0 : r0 + k], self._b[r0 : r0 + k])
            self._A[r0 + k : r1] = 0.0
            self._lb[r0 + k : r1] = -np.inf
            self._b[r0 + k : r1] = np.inf
        self._W[s] = self._w_toe
        if fs is not None:  # fader on f_z only; the other DoFs stay interaction
            self._W[6 * i + 2] = fs.weight[2]
        x_d, R_d = self.ee_target[name]
        V_i = self.toe_cpl.reference_wrench(self._F_def[s], st.frame_pos[name], R_i, st.frame_vel[name],
                                            x_d, R_d, None, self._F_ref[s])
        self._F_ref[6 * i + 2] = self._F_def[6 * i + 2]
        return V_i

    def _require_init(self) -> None:
        if not self._initialized:
            raise RuntimeError("MCB: setpoints exist after the first call (the first observation)")

    def start_transition(self, name: str, to: str, durations: tuple[float, float, float] = (0.5, 0.5, 0.5),
                         delay: float = 0.0) -> ContactTransition:
        """Move end-effector ``name`` to the ``"support"`` or ``"interaction"`` task with the
        fader of 6.7.3 (starting ``delay`` s from now). Returns the transition."""
        if to not in ("support", "interaction"):
            raise ValueError(f"to={to!r}; valid: 'support', 'interaction'")
        i = self.ee.index(name) if name in self.ee else None
        if i is None:
            raise KeyError(f"unknown end-effector {name!r}; known: {self.ee}")
        to_sup = to == "support"
        if bool(self.support[i]) == to_sup or name in self.transitions:
            raise ValueError(f"{name} is already {to} or in transition")
        tr = ContactTransition(to_sup, self.contact_models[i].f_min, self._w_int, self._w_sup,
                               F_def_support=self._F_def_sup[i].copy(), durations=durations,
                               start_time=self.time + delay)
        self.transitions[name] = tr
        if not to_sup:  # a releasing contact no longer anchors the base estimate
            self.support[i] = True
            self._update_estimator_weights(exclude=name)
        return tr

    def _estimator_weights(self, exclude: str | None = None) -> dict[str, float]:
        """Table 5.1: feet if any foot supports, else knees; hands never (alpha = 0). A
        contact in toe-off or being released (and ``exclude``) has no weight until it is
        anchored again (5.2). ``estimator_weights`` given to the constructor override this
        (e.g. E5: the right foot only, because the left one stands on a rocker)."""
        skip = set(self.toe_off) | {n for n, tr in self.transitions.items() if not tr.to_support}
        if exclude is not None:
            skip.add(exclude)
        if self._est_weights is not None:
            return {n: w for n, w in self._est_weights.items() if n not in skip}
        sup = [n for n, s in zip(self.ee, self.support) if s and n not in skip]
        feet = [n for n in sup if self.spec.contact(n).role == "sole"]
        knees = [n for n in sup if self.spec.contact(n).role == "knee_pad"]
        use = feet or knees
        if not use:
            raise ValueError("MCB: the base estimator needs a supporting foot or knee")
        return {n: 1.0 / len(use) for n in use}

    def _reanchor(self, name: str, R: np.ndarray, x: np.ndarray) -> None:
        """A contact that supports again (placed, or flat after a toe-off): anchor its pose
        in the base estimation (5.2) and give it its weight back."""
        if not self.privileged:
            self.estimator.anchor(name, R, x)
        self._update_estimator_weights()

    def _update_estimator_weights(self, exclude: str | None = None) -> None:
        if not self.privileged and self._initialized:
            self.estimator.set_weights(self._estimator_weights(exclude))

    # ----------------------------------------------------------------- state
    def _state(self, o: Mapping[str, np.ndarray]) -> RobotState:
        qj = np.empty(self.n)
        vf = self.vel_filter
        if vf is not None and vf.y is not None:  # joint vectors and the velocity low-pass in one call
            dqj = vf.y
            _joint_vectors_lowpass(o["joint_pos"], o["joint_vel"], self.act, self.model.passive_idx, qj, dqj, vf.beta)
        else:
            dqj = np.empty(self.n)
            _joint_vectors(o["joint_pos"], o["joint_vel"], self.act, self.model.passive_idx, qj, dqj)
            if vf is not None:
                dqj = vf(dqj)
        imu_q, imu_w = o["imu_quat"], o["imu_gyro"]
        if self.imu_filter is not None:
            imu_q, imu_w = self.imu_filter(imu_q, imu_w)
        if self.privileged:
            from wbc_bench.wbc.spatial import quat_to_rotation
            from wbc_bench.wbc.estimation import BaseEstimate

            R = quat_to_rotation(o["base_quat"])
            est = BaseEstimate(R, o["base_angvel"].copy(), o["base_pos"].copy(), o["base_linvel"].copy())
        elif not self._initialized:
            stance = self.plan.world_origin
            est = self.estimator.reset(qj, imu_q, self._estimator_weights(), stance)
        elif self.estimator.fast_path and self.estimator.alpha_imu >= 1.0:  # one Pinocchio pass, both
            est, q, v = self.estimator.update_from_model_pinocchio(qj, dqj, imu_q, imu_w)
            self.base_estimate = est
            return self.model.update_from_relative(q, v, est.R_b, est.x_b)
        else:
            est = self.estimator.update(qj, dqj, imu_q, imu_w)
        self.base_estimate = est
        q, v = self.estimator.to_pinocchio(est, qj, dqj)
        return self.model.update(q, v)

    # ------------------------------------------------------------------ tick
    def __call__(self, obs: Any) -> np.ndarray:
        t0 = time.perf_counter()
        o = self.env.obs_as_dict(obs)
        o = self.obs_guard(o, o is not obs)  # before anything reads it (held entries, or ValueError)
        if self._initialized:  # setpoints and contact plan first: a toe-off moves a task frame
            self._follow_plan()
        st = self._state(o)
        t_state = time.perf_counter()
        if not self._initialized:
            self.x_cd = st.x_c.copy()
            self.R_cd = st.R_b.copy()
            self.ee_target = _Targets(self.ee, self._Xd, self._Rd)
            for n in self.ee:
                self.ee_target[n] = (st.frame_pos[n], st.frame_rot[n])  # copied into the arrays
            self._initialized = True
            self._follow_plan()
        tau, F = self._control(st)
        self.time += self.env.dt
        t1 = time.perf_counter()
        self.diagnostics["tick_time_s"] = t1 - t0
        self.diagnostics["state_time_s"] = t_state - t0
        action = np.empty(len(self.act))
        if not _normalized_action(tau, self.act, self.tau_max, action):
            bad = np.flatnonzero(~np.isfinite(tau[self.act]))
            raise FloatingPointError(f"{type(self).__name__}: non-finite joint torques at action indices "
                                     f"{bad.tolist()} from a valid observation")
        return action

    def _control(self, st: RobotState) -> tuple[np.ndarray, np.ndarray]:
        g, psi = self.gains, len(self.ee)
        # (6.1): CoM compliance at C (x_c, R_c = R_b), v_c = (xdot_c, omega_b)
        v_c = st.nu[0:6]
        moving = self.v_cd.dot(self.v_cd) != 0.0  # a moving CoM setpoint (MCB+, MCB-PC); NaN counts as moving
        v_cd = self.v_cd if moving else None  # None: the fixed-setpoint short path
        carry = moving and self.carries_setpoints  # the interaction setpoints ride along (MCB-PC)
        F_c, V_c = self.com_cpl.wrench(st.x_c, st.R_b, v_c, self.x_cd, self.R_cd, v_cd)
        V_int = 0.0
        self._AdT = st.AdT_stack
        self._JT = st.Jp_stack.T
        rows_active = self._rows_active
        steady = self._steady_ok and not (self.transitions or self.toe_off or self._edge_on or self.edge_support
                                          or self._toe_restart or self._ee_vd or self._any_ff) \
            and self._use_sup_cpl == self.support.tolist()
        if steady:  # one kernel for every end-effector (the loop below handles the rest)
            V_int = _steady_references(
                self.support, st.frame_rot_stack, st.frame_pos_stack, st.frame_vel_stack, self._Xd, self._Rd,
                self._A_loc, self._lb_loc, self._ub_loc, self._row_off_i, self._F_def_sup, self._F_def_local,
                self._w_sup, self._w_int, self.sup_cpl._p_fast, self.sup_cpl._tr_K_co, self.int_cpl._p_fast,
                self.int_cpl._tr_K_co, self.support_compliance, carry, self.v_cd, self.x_cd, rows_active,
                self._A, self._lb, self._b, self._W, self._F_def, self._F_ref)
        for i, name in enumerate(() if steady else self.ee):
            s = slice(6 * i, 6 * i + 6)
            R_i = st.frame_rot[name]
            if self._toe_restart.get(name) == "end":  # toe-off over: the frame is the sole again
                del self._toe_restart[name]
                self.ee_target[name] = (st.frame_pos[name].copy(), R_i.copy())
                if self.support[i] and name not in self.transitions:
                    self._reanchor(name, R_i, st.frame_pos[name])
            tr = self.transitions.get(name)
            # toe-off foot, or an edge support (hand on a rail) while it supports or fades
            edge = name in self.edge_support and i in self._toe_models and (self.support[i] or tr is not None)
            if edge != (name in self._edge_on):
                if edge:
                    self._edge_on.add(name)
                    self._toe_restart[name] = "start"  # hold the pose where the support began
                else:
                    self._edge_on.discard(name)
            toe = name in self.toe_off or edge
            fs = None
            if tr is None:
                rows_active[i] = self.support[i]
                use_sup = bool(self.support[i])
                self._W[s] = self._w_sup if use_sup else self._w_int
                F_def_local = self._F_def_sup[i] if use_sup else self._F_def_local[i]
            else:  # fader (6.7.3)
                fs = tr.state(self.time)
                rows_active[i] = fs.rows_active
                use_sup = bool(fs.support_phase)
                self._W[s] = fs.weight
                F_def_local = fs.F_def_local
                if fs.done:
                    self.support[i] = tr.to_support
                    del self.transitions[name]
                    if tr.to_support:
                        self._reanchor(name, R_i, st.frame_pos[name])
                    else:
                        self._update_estimator_weights()
            if use_sup is not self._use_sup_cpl[i]:  # compliance switch: restart at the current pose
                if not toe:  # (a toe-off / edge keeps its setpoint: its five DoFs interact throughout)
                    self.ee_target[name] = (st.frame_pos[name].copy(), R_i.copy())
                self._use_sup_cpl[i] = use_sup
            x_d, R_d = self.ee_target[name]
            if rows_active[i] and not toe:
                self.contact_models[i].world_qp_rows(R_i, *self._row_views[i])
            # default wrench: contact frame -> world-aligned
            F_def_i = self._F_def_v[i]
            _rotate_wrench(R_i, F_def_local, F_def_i)
            if self._has_ff[i]:  # feedforward wrench applied by the robot (world-aligned)
                self._F_def[s] -= self._F_ff[i]
            if toe:
                V_int += self._toe_block(i, name, st, fs)
                continue
            if use_sup:
                if self.support_compliance:
                    self.sup_cpl.reference_wrench(F_def_i, st.frame_pos[name], R_i, st.frame_vel[name], x_d, R_d,
                                                  None, self._F_ref_v[i])
                else:
                    self._F_ref[s] = self._F_def[s]
            else:  # interaction compliance, reference -F_cpl (6.12)
                v_d = self._ee_vd.get(name)  # a tracked interaction trajectory (MCB+, 6.3: Delta v_int)
                if v_d is None and carry:  # setpoints moving with the CoM setpoint (MCB-PC, 6.4.2)
                    v_d = np.empty(6)
                    _carried_twist(self.v_cd, self.x_cd, x_d, v_d)
                V_int += self.int_cpl.reference_wrench(F_def_i, st.frame_pos[name], R_i, st.frame_vel[name],
                                                       x_d, R_d, v_d, self._F_ref_v[i])
        F_c = self._com_wrench(st, F_c, v_c)
        F_ff, tau_ff = self._feedforward(st)
        # (6.6); sigma_g of MCB-PC (6.65)
        F_des = F_c + self._weight if self.sigma_g == 1.0 else F_c + (self.sigma_g * st.mass) * G0
        if F_ff is not None:
            F_des = F_des + F_ff  # (6.45)
        JT_act = self._JT[self.act] if self._act_is_prefix is False else self._JT[: len(self.act)]
        self.qp.update(self._AdT, F_des, self._F_ref, self._W, self.Q_c, self._A, self._b, rows_active,
                       JT_act, self.tau_max, lb_contact=self._lb, check=False)  # our own arrays
        sol = self.qp.solve()
        F = sol.F
        tau = np.empty(self.n)  # -J'^T F (6.17) + N_null tau_pose (6.31), (6.33)
        if not _joint_torques(self._JT, F, *self._tree_terms(st), st.q, st.v, self.q_d, self.K_pose, self.D_pose,
                              self.gains.null_damping, self.null_space, self._n_null, tau):
            raise np.linalg.LinAlgError("the inertia (or Lambda of the null-space projection) is not positive definite")
        if tau_ff is not None:
            tau += tau_ff  # (6.50)
        # diagnostics: the tick's numbers in one fresh buffer (the arrays are views)
        buf = np.empty(6 * psi + 18)
        _tick_diagnostics(F, F_c, st.x_c, self.x_cd, st.R_b, self.R_cd, self._AdT, F_des, buf)
        V = st.kinetic_energy + V_c + V_int  # storage function (6.23); 1/2 nu^T M nu = 1/2 v^T M_pin v
        o = 6 * psi
        self.diagnostics.update(
            F_opt=buf[:o].reshape(psi, 6), F_com=buf[o:o + 6], com_error=buf[o + 6:o + 9],
            hip_error=buf[o + 9:o + 12], qp_status=sol.status, qp_ok=sol.status is QPStatus.OPTIMAL,
            solve_time_s=sol.solve_time_s, n_fallbacks=sol.n_fallbacks, V=float(V),
            com_residual=buf[o + 12:],
        )
        return tau, F

    def _com_wrench(self, st: RobotState, F_c: np.ndarray, v_c: np.ndarray) -> np.ndarray:
        """The CoM wrench of (6.6) from the CoM compliance (6.1); MCB-ACT mixes in the
        automatic CoM task (6.101). Called after the end-effector loop, so the support
        flags (``self._use_sup_cpl``) and references (``self._F_ref``) of this tick exist."""
        return F_c

    def _feedforward(self, st: RobotState) -> tuple[np.ndarray | None, np.ndarray | None]:
        """Tracking terms (F_ff, tau_ff) of MCB+ (6.43), (6.51); none in MCB (regulation)."""
        return None, None

    def _follow_plan(self) -> None:
        """Take the setpoints of the plan (Table 6.2), if it prescribes any.

        MCB is a regulation controller: it uses the desired poses only (v_d = 0, 6.1.1).
        """
        if not self.follow_trajectory:
            return
        tr = self.plan.trajectory()
        if tr is None:
            return
        if tr.com is not None:
            self.x_cd = np.asarray(tr.com.pos, float).copy()
            if tr.com.rot is not None:
                self.R_cd = np.asarray(tr.com.rot, float).copy()
            self._track_com(tr.com)
        self._track_ee(tr.ee)
        for name, ft in tr.ee.items():
            i = self.ee.index(name) if name in self.ee else -1
            if (self.hold_support_pose and i >= 0 and self._use_sup_cpl[i] and name not in self.toe_off
                    and name not in self._edge_on):
                # a support's setpoint is its contact pose at the switch (6.107), not the
                # plan's (e.g. a landed foot's press target 1 cm inside the tread: ~10 N bias)
                continue
            self.set_ee_target(name, ft.pos, ft.rot)
        for name, w in tr.F_def.items():  # Table 6.2: default wrench of an interaction task
            self.set_ee_feedforward(name, w)
        for name, angle in tr.toe_off.items():  # toe-off of a supporting foot (9.1.2)
            self.set_toe_off(name, angle)
        if tr.edge_support is not None and tr.edge_support != self._edge_names:
            self.set_edge_support(tr.edge_support)
        for name, w in tr.F_def_support.items():  # support default wrenches (6.108)
            self.set_support_default(name, w)
        if tr.q_d is not None:  # Table 6.2: the posture of the null-space controller (6.33)
            idx = self._joint_idx
            for name, val in tr.q_d.items():
                self.q_d[idx[name]] = val
        for name, sup in tr.support.items():  # contact plan: start the fader (6.7.3)
            i = self.ee.index(name)
            if bool(self.support[i]) != bool(sup) and name not in self.transitions:
                self.start_transition(name, "support" if sup else "interaction")

    def _track_com(self, ft) -> None:
        """MCB+ stores the desired CoM twist and its derivative; MCB ignores them."""

    def _track_ee(self, ee: Mapping[str, Any]) -> None:
        """MCB+ stores the desired twists of the listed end-effectors; MCB ignores them."""

    @staticmethod
    def _tree_terms(st: RobotState) -> tuple:
        """The state's arguments of :func:`_null_space_torque` (M ... mass)."""
        return st.M_pin_upper, st.tree_anc, st.tree_depth, st.tree_frames, st.tree_n_frames, st.J_com_q, st.mass

    def _null_projected(self, st: RobotState, tau_pose: np.ndarray) -> np.ndarray:
        """N_null tau_pose (6.31), (6.32) without forming N_null (:func:`_null_space_torque`)."""
        out = np.empty(self.n)
        if not _null_space_torque(*self._tree_terms(st), self._JT, tau_pose, self.gains.null_damping, self._n_null,
                                  out):
            raise np.linalg.LinAlgError("the inertia (or Lambda of the null-space projection) is not positive definite")
        return out

    def null_projector(self, st: RobotState) -> np.ndarray:
        """The full matrix N_null (6.31) on the joints of the null space (all, or with
        ``null_space_actuated`` the torque-controlled ones, the neck held rigid), zero
        elsewhere (for tests and analysis; the tick uses :meth:`_null_projected`)."""
        k = self._n_null
        JT = self._JT[:k]
        Minv_JT = np.linalg.solve(st.M[6:6 + k, 6:6 + k], JT)
        Lam = JT.T @ Minv_JT
        Lam[np.diag_indices_from(Lam)] += self.gains.null_damping
        N = np.zeros((self.n, self.n))
        N[:k, :k] = np.eye(k) - JT @ np.linalg.solve(Lam, Minv_JT.T)
        return N
