"""MCB: the passivity-based multi-contact balancer of thesis 6.1, with the null-space
posture controller of 6.2 and the support compliances of 6.7.1.

Per control tick (1 kHz), composed of the library's parts:

1. state (:class:`~wbc_bench.controllers.state_observer.StateObserver`): base estimation
   (5.2) from the encoders and the IMU, or the privileged base state as an ablation, and
   one :meth:`~wbc_bench.wbc.model.RobotModel.update` (M, CoM frame C, Ad_i, J'_i);
2. the CoM compliance at C — CoM position x_c and hip orientation R_c = R_b — (6.1);
3. the end-effectors (:class:`~wbc_bench.controllers.end_effectors.EndEffectors`): each in
   its task (:mod:`wbc_bench.wbc.tasks`: support contact with the support compliance
   6.107, interaction task with its compliance 6.3/6.4/6.12, edge contact of a toe-off or
   a gripped rail 9.1.2), faded between them by 6.7.3; one kernel fills their cQP blocks;
4. the wrench distribution cQP (6.108)-(6.112): residuum of the underactuation condition
   (6.6) with weight Q_c, the end-effectors' reference wrenches with weights
   Q_sup << Q_int << Q_c (Table 6.1), the supports' contact models (3.42, 3.44) and the
   torque limits (6.14);
5. torques tau = -J'^T F_opt (6.17) + N_null tau_pose (6.31)-(6.33)
   (:mod:`wbc_bench.wbc.nullspace`).

Sign conventions: every QP variable F_i is the wrench the environment exerts on the
robot at end-effector i (ground reaction for supports, 6.1.1, Fig. 6.2). A compliance
wrench F_cpl (4.10) is the wrench to be applied *on* the end-effector by the actuators,
so its reference as a QP variable is -F_cpl.
"""

from __future__ import annotations

import time
from typing import Any, ClassVar, Mapping, Sequence

import numpy as np

from wbc_bench.controllers.actuation import normalized_action
from wbc_bench.controllers.end_effectors import EndEffectors
from wbc_bench.controllers.gains import MCBGains, damping_for, gains_for_robot
from wbc_bench.controllers.observation_guard import ObservationGuard
from wbc_bench.controllers.state_observer import StateObserver
from wbc_bench.jit import kernel
from wbc_bench.plans.trajectory import PlanSource
from wbc_bench.wbc.compliance import CartesianCompliance
from wbc_bench.wbc.model import RobotModel, RobotState
from wbc_bench.wbc.nullspace import joint_torques, null_projector, null_space_torque, tree_terms
from wbc_bench.wbc.qp import G0, QPStatus, WrenchDistributionQP
from wbc_bench.wbc.robot_spec import RobotSpec
from wbc_bench.wbc.spatial import _rotation_error
from wbc_bench.wbc.transition import ContactTransition

__all__ = ["MCBGains", "MCB"]


@kernel
def _tick_diagnostics(F, F_c, x_c, x_cd, R_b, R_cd, AdT, F_des, out):  # pragma: no cover - compiled
    """The tick's diagnostics in one buffer: F_opt (6 psi), F_com, the CoM error x_c -
    x_cd, the hip orientation error (rotation vector of R_b R_cd^T) and the residual of
    the CoM wrench AdT F - F_des (6.9)."""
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


def _of_end_effectors(name: str) -> property:
    return property(lambda self: getattr(self.ees, name), doc=f"``EndEffectors.{name}`` (read-only)")


class MCB:
    """Multi-contact balancer (thesis 6.1) as a reference policy for a wbc_bench env.

    Args:
        env: a wbc_bench env (torque mode).
        end_effectors: the psi task frames of the fixed-size cQP (default: the robot
            spec's ``end_effectors``; TORO-like: feet, hands).
        support: those used for support (default: the robot's ``default_support``).
        gains: :class:`MCBGains`.
        solver: cQP backend ("daqp", "quadprog", "osqp").
        privileged, alpha_imu, imu_filter_tau, velocity_filter_hz: the state observer's
            (:class:`~wbc_bench.controllers.state_observer.StateObserver`): the true base
            state instead of the estimator (an ablation; env with ``privileged=True``),
            the estimator's trust in the IMU (thesis experiments: 1), the IMU's
            complementary filter, the joint-velocity low-pass (with sensor noise,
            unfiltered velocities and IMU samples make the contact wrenches chatter,
            ``benchmarks/bench_noise.py``).
        null_space: add the null-space posture controller (6.31).
        support_compliance: add the support compliances (6.107).
        follow_trajectory: take setpoints and the contact plan from the plan's ``trajectory()``.
        hold_support_pose: a supporting end-effector's compliance keeps its contact pose
            at the switch (6.107: it counteracts slip from that pose) and ignores the
            plan's targets for it. Default False: the plan may move it — the stairs
            reference keeps a landed foot's press target 1 cm inside the tread, a ~10 N
            preload of its support compliance that the three 18 cm steps with the rail
            need (with True they fall; E18's single 18 cm steps, with and without the
            rail, and one and three 5 cm steps climb either way).
        estimator_weights: alpha_i of the base estimation (Table 5.1) per contact frame;
            default: the supporting soles (else knee pads), equally weighted.
        cop_margin: the cQP keeps each rectangular contact's CoP this far (m) inside the
            sole (a safety margin against tipping; the thesis uses the full rectangle, 0).
        null_space_actuated: project the posture torque (6.31) with the dynamics of the
            torque-controlled joints only - the position-servoed neck held rigid, their
            block of M_qq - so that dropping the neck's torques leaks nothing into the
            tasks (measured |J' M^-1 N tau| / |J' M^-1 tau| ~1e-7 instead of ~3e-3).
            Default False (all 27 joints): with True the 18 cm stair climbs with the rail
            fall (every other stairs test climbs).
        on_bad_obs, max_hold_ticks: what a non-finite entry (or a zero-norm quaternion) of
            the observation keys MCB reads does
            (:class:`~wbc_bench.controllers.observation_guard.ObservationGuard`): ``"hold"``
            uses each bad entry's last valid value for the tick, at most ``max_hold_ticks``
            in a row (counted in ``diagnostics["bad_obs_ticks"]``), ``"raise"`` raises
            :class:`ValueError` naming the keys. No bad value reaches the filters, the
            estimator or the cQP.
        spec: the robot description MCB controls with (default: the env's
            ``robot_spec``): its frames, joints, limits and the MJCF of its dynamics model.
            MCB uses names only through it.
        plan: the :class:`~wbc_bench.plans.trajectory.PlanSource` MCB follows (default: the
            env's ``plan_source()``).

    A tick whose joint torques come out non-finite from a valid observation raises
    :class:`FloatingPointError` instead of returning an action.
    """

    #: whether the interaction compliances damp towards the twist a moving CoM setpoint
    #: carries to their setpoints (MCB-PC's group motion, 6.4.2). MCB+ inherits it: 6.3 has
    #: v_int,d = 0, but the stairs reference's 18 cm climbs (with toe-off and the rail) and
    #: the toe-off knee test need it (with False: falls / front-knee p99 0.91 > 0.85;
    #: E4's MCB+ error 0.556 vs 0.577 cm) — a deviation kept on purpose
    carries_setpoints: ClassVar[bool] = True

    support = _of_end_effectors("support")
    transitions = _of_end_effectors("transitions")
    ee_target = _of_end_effectors("ee_target")
    toe_off = _of_end_effectors("toe_off")
    edge_support = _of_end_effectors("edge_support")
    contact_models = _of_end_effectors("contact_models")
    estimator = property(lambda self: self.observer.estimator)
    imu_filter = property(lambda self: self.observer.imu_filter, doc="the state observer's IMU filter (or None)")
    vel_filter = property(lambda self: self.observer.vel_filter, doc="the state observer's joint-velocity low-pass (or None)")
    base_estimate = property(lambda self: self.observer.base_estimate)

    def __init__(self, env: Any, end_effectors: Sequence[str] | None = None, support: Sequence[str] | None = None,
                 gains: MCBGains | None = None, solver: str = "daqp", privileged: bool = False,
                 alpha_imu: float = 1.0, null_space: bool = True, support_compliance: bool = True,
                 follow_trajectory: bool = True, estimator_weights: dict[str, float] | None = None,
                 imu_filter_tau: float | None = 0.1, velocity_filter_hz: float | None = 100.0,
                 cop_margin: float = 0.0, hold_support_pose: bool = False,
                 null_space_actuated: bool = False, on_bad_obs: str = "hold", max_hold_ticks: int = 10,
                 spec: RobotSpec | None = None, plan: PlanSource | None = None) -> None:
        self.env = env.unwrapped
        if self.env.cfg.control != "torque":
            raise ValueError("MCB commands joint torques: create the env with control='torque'")
        self.spec = spec if spec is not None else self.env.robot_spec
        self.plan: PlanSource = plan if plan is not None else self.env.plan_source()
        self.gains = g = gains or gains_for_robot(self.env.robot)
        self.ee: tuple[str, ...] = tuple(end_effectors or self.spec.end_effectors)
        if not self.ee:
            raise ValueError(f"MCB: no end-effectors (robot spec {self.spec.name!r} lists none; pass end_effectors=)")
        if privileged and "base_pos" not in self.env.obs_keys:
            raise ValueError("privileged=True needs an env created with privileged=True")
        self.privileged, self.null_space = privileged, null_space
        self.support_compliance, self.follow_trajectory = support_compliance, follow_trajectory
        self.hold_support_pose = bool(hold_support_pose)
        self.model = RobotModel(frames=self.ee, spec=self.spec)
        self._weight = self.model.mass * G0  # m g0, the gravity part of the CoM wrench (6.6)
        self.observer = StateObserver(self.model, self.spec, float(self.env.dt), privileged, alpha_imu,
                                      imu_filter_tau, velocity_filter_hz)
        self.n, self.act, self.tau_max = self.model.n, self.model.actuated_idx, self.spec.tau_max
        m = self.model.mass
        self.com_cpl = CartesianCompliance(
            np.array(g.com_K), np.array(g.hip_K), damping_for(np.array(g.com_K), m, g.zeta),
            damping_for(np.array(g.hip_K), g.hip_inertia, g.zeta), frame="W")
        self.int_cpl = CartesianCompliance(g.int_K[0], g.int_K[1], g.int_D[0], g.int_D[1], frame="D")
        self.sup_cpl = CartesianCompliance(g.sup_K[0], g.sup_K[1], g.sup_D[0], g.sup_D[1], frame="D")
        self.toe_cpl = CartesianCompliance(g.toe_K[0], g.toe_K[1], g.toe_D[0], g.toe_D[1], frame="D")
        self.Q_c = np.r_[np.full(3, g.Q_c[0]), np.full(3, g.Q_c[1])]
        weights = {"support": np.r_[np.full(3, g.Q_sup[0]), np.full(3, g.Q_sup[1])],
                   "interaction": np.r_[np.full(3, g.Q_int[0]), np.full(3, g.Q_int[1])]}
        cpl = {"support": self.sup_cpl if support_compliance else None, "interaction": self.int_cpl,
               "edge": self.toe_cpl}
        self.ees = EndEffectors(self.spec, self.model, self.ee, tuple(support or self.spec.default_support), cpl,
                                weights, cop_margin, self._reanchor, self._update_estimator_weights, estimator_weights)
        self.qp = WrenchDistributionQP(len(self.ee), [cm.n_qp_rows for cm in self.contact_models], len(self.act),
                                       solver=solver)
        self.q_d = np.array([self.spec.nominal_posture.get(nm, 0.0) for nm in self.model.joint_names])
        self._q_d0 = self.q_d.copy()
        self._joint_idx = {nm: k for k, nm in enumerate(self.model.joint_names)}
        self.K_pose, self.D_pose = np.full(self.n, g.pose_K), np.full(self.n, g.pose_D)
        self._act_is_prefix = bool(np.array_equal(self.act, np.arange(len(self.act))))
        # the joints of the null space: all, or the torque-controlled ones (they lead
        # Pinocchio's order on this robot; the neck is servoed, held rigid)
        if null_space_actuated and not self._act_is_prefix:
            raise ValueError("null_space_actuated needs the torque-controlled joints first in Pinocchio's order")
        self.null_space_actuated = bool(null_space_actuated)
        self._n_null = len(self.act) if null_space_actuated else self.n
        reads = ["joint_pos", "joint_vel", "imu_quat", "imu_gyro"]
        if privileged:
            reads += ["base_pos", "base_quat", "base_linvel", "base_angvel"]
        reads += self._extra_reads()
        self.obs_guard = ObservationGuard(type(self).__name__, [(k, None) for k in reads], on_bad_obs,
                                          max_hold_ticks, self.env)
        self.reset()

    def _extra_reads(self) -> list[str]:
        """Observation keys a subclass reads besides MCB's (screened like them)."""
        return []

    # ------------------------------------------------------------- interface
    def reset(self) -> None:
        self._initialized = False
        self.ees.reset()
        self.time = 0.0
        self.sigma_g = 1.0
        self.x_cd: np.ndarray | None = None
        self.R_cd: np.ndarray | None = None
        self.v_cd = np.zeros(6)
        self.q_d[:] = self._q_d0  # the nominal posture until a trajectory gives q_d (Table 6.2)
        self.diagnostics: dict[str, Any] = {"n_fallbacks": 0, "n_ls_fallbacks": 0, "null_space_fallbacks": 0,
                                            "estimator_faults": 0}
        self.obs_guard.reset(self.diagnostics)
        self.qp.reset()
        self.observer.reset()

    def _require_init(self) -> None:
        if not self._initialized:
            raise RuntimeError("MCB: setpoints exist after the first call (the first observation)")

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
        self.ees.set_target(name, x, R)

    def set_ee_feedforward(self, name: str, wrench: Sequence[float]) -> None:
        """:meth:`EndEffectors.set_feedforward <wbc_bench.controllers.end_effectors.EndEffectors.set_feedforward>`."""
        self.ees.set_feedforward(name, wrench)

    def set_toe_off(self, name: str, angle: float) -> None:
        """:meth:`EndEffectors.set_toe_off <wbc_bench.controllers.end_effectors.EndEffectors.set_toe_off>`."""
        self.ees.set_toe_off(name, angle)

    def set_support_default(self, name: str, wrench_local: Sequence[float]) -> None:
        """:meth:`EndEffectors.set_support_default <wbc_bench.controllers.end_effectors.EndEffectors.set_support_default>`."""
        self.ees.set_support_default(name, wrench_local)

    def set_edge_support(self, names: Sequence[str]) -> None:
        """:meth:`EndEffectors.set_edge_support <wbc_bench.controllers.end_effectors.EndEffectors.set_edge_support>`."""
        self.ees.set_edge_support(names)

    def start_transition(self, name: str, to: str, durations: tuple[float, float, float] = (0.5, 0.5, 0.5),
                         delay: float = 0.0) -> ContactTransition:
        """Move end-effector ``name`` to the ``"support"`` or ``"interaction"`` task with the
        fader of 6.7.3 (starting ``delay`` s from now). Returns the transition."""
        return self.ees.start_transition(name, to, self.time, durations, delay)

    def _reanchor(self, name: str, R: np.ndarray, x: np.ndarray) -> None:
        """A contact that supports again (placed, or flat after a toe-off): anchor its pose
        in the base estimation (5.2) and give it its weight back."""
        if not self.privileged:
            self.estimator.anchor(name, R, x)
        self._update_estimator_weights()

    def _update_estimator_weights(self, exclude: str | None = None) -> None:
        """New weights of the base estimation (Table 5.1) after a contact change; with no
        sole or knee pad left to anchor on, the previous ones stay (counted:
        ``diagnostics["estimator_faults"]``, the message in ``["estimator_fault"]``)."""
        if not self.privileged and self._initialized:
            try:
                self.estimator.set_weights(self.ees.estimator_weights(exclude))
            except ValueError as exc:
                self.diagnostics["estimator_faults"] += 1
                self.diagnostics["estimator_fault"] = str(exc)

    # ------------------------------------------------------------------ tick
    def _state(self, o: Mapping[str, np.ndarray]) -> RobotState:
        first = not self._initialized
        return self.observer(o, first, self.ees.estimator_weights, self.plan.world_origin if first else None)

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
        if not normalized_action(tau, self.act, self.tau_max, action):
            bad = np.flatnonzero(~np.isfinite(tau[self.act]))
            raise FloatingPointError(f"{type(self).__name__}: non-finite joint torques at action indices "
                                     f"{bad.tolist()} from a valid observation")
        return action

    def _control(self, st: RobotState) -> tuple[np.ndarray, np.ndarray]:
        psi = len(self.ee)
        v_c = st.nu[0:6]  # (6.1): CoM compliance at C (x_c, R_c = R_b), v_c = (xdot_c, omega_b)
        moving = self.v_cd.dot(self.v_cd) != 0.0  # a moving CoM setpoint (MCB+, MCB-PC); NaN counts as moving
        carry = moving and self.carries_setpoints  # the interaction setpoints ride along (MCB-PC)
        F_c, V_c = self.com_cpl.wrench(st.x_c, st.R_b, v_c, self.x_cd, self.R_cd, self.v_cd if moving else None)
        self._AdT = st.AdT_stack
        self._JT = st.Jp_stack.T
        V_int = self.ees.update(st, self.time, carry, self.v_cd, self.x_cd)
        F_c = self._com_wrench(st, F_c, v_c)
        F_ff, tau_ff = self._feedforward(st)
        # (6.6); sigma_g of MCB-PC (6.65)
        F_des = F_c + self._weight if self.sigma_g == 1.0 else F_c + (self.sigma_g * st.mass) * G0
        if F_ff is not None:
            F_des = F_des + F_ff  # (6.45)
        JT_act = self._JT[self.act] if self._act_is_prefix is False else self._JT[: len(self.act)]
        ts = self.ees.stack
        self.qp.update(self._AdT, F_des, ts.F_ref, ts.W, self.Q_c, ts.A, ts.ub, ts.rows_on,
                       JT_act, self.tau_max, lb_contact=ts.lb, check=False)  # our own arrays
        sol = self.qp.solve()
        F = sol.F
        tau = np.empty(self.n)  # -J'^T F (6.17) + N_null tau_pose (6.31), (6.33)
        args = (self._JT, F, *tree_terms(st), st.q, st.v, self.q_d, self.K_pose, self.D_pose, self.gains.null_damping)
        if not joint_torques(*args, self.null_space, self._n_null, tau):
            # the inertia or Lambda of the projection is not positive definite: this tick
            # goes without the posture torque (counted: null_space_fallback_ticks)
            self.diagnostics["null_space_fallbacks"] += 1
            joint_torques(*args, False, self._n_null, tau)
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
            solve_time_s=sol.solve_time_s, n_fallbacks=sol.n_fallbacks, n_ls_fallbacks=sol.n_ls_fallbacks, V=float(V),
            com_residual=buf[o + 12:],
        )
        return tau, F

    def _com_wrench(self, st: RobotState, F_c: np.ndarray, v_c: np.ndarray) -> np.ndarray:
        """The CoM wrench of (6.6) from the CoM compliance (6.1); MCB-ACT mixes in the
        automatic CoM task (6.101). Called after the end-effectors' blocks of this tick."""
        return F_c

    def _feedforward(self, st: RobotState) -> tuple[np.ndarray | None, np.ndarray | None]:
        """Tracking terms (F_ff, tau_ff) of MCB+ (6.43), (6.51); none in MCB (regulation)."""
        return None, None

    def _follow_plan(self) -> None:
        """Take the setpoints and the contact plan of the plan (Table 6.2), if it has any.

        MCB is a regulation controller: it uses the desired poses only (v_d = 0, 6.1.1).
        """
        if not self.follow_trajectory:
            return
        tr = self.plan.trajectory()
        if tr is None:
            return
        ees = self.ees
        if tr.com is not None:
            self.x_cd = np.asarray(tr.com.pos, float).copy()
            if tr.com.rot is not None:
                self.R_cd = np.asarray(tr.com.rot, float).copy()
            self._track_com(tr.com)
        self._track_ee(tr.ee)
        for name, ft in tr.ee.items():
            i = ees.index.get(name, -1)
            if (self.hold_support_pose and i >= 0 and ees.use_sup[i] and name not in ees.toe_off
                    and name not in ees.edge_active):
                # a support's setpoint is its contact pose at the switch (6.107), not the
                # plan's (e.g. a landed foot's press target 1 cm inside the tread: ~10 N bias)
                continue
            self.set_ee_target(name, ft.pos, ft.rot)
        for name, w in tr.F_def.items():  # Table 6.2: default wrench of an interaction task
            self.set_ee_feedforward(name, w)
        for name, angle in tr.toe_off.items():  # toe-off of a supporting foot (9.1.2)
            self.set_toe_off(name, angle)
        if tr.edge_support is not None and tr.edge_support != ees.edge_names:
            self.set_edge_support(tr.edge_support)
        for name, w in tr.F_def_support.items():  # support default wrenches (6.108)
            self.set_support_default(name, w)
        if tr.q_d is not None:  # Table 6.2: the posture of the null-space controller (6.33)
            idx = self._joint_idx
            for name, val in tr.q_d.items():
                self.q_d[idx[name]] = val
        for name, sup in tr.support.items():  # contact plan: start the fader (6.7.3)
            i = ees.index[name]
            if bool(self.support[i]) != bool(sup) and name not in self.transitions:
                self.start_transition(name, "support" if sup else "interaction")

    def _track_com(self, ft) -> None:
        """MCB+ stores the desired CoM twist and its derivative; MCB ignores them."""

    def _track_ee(self, ee: Mapping[str, Any]) -> None:
        """MCB+ stores the desired twists of the listed end-effectors; MCB ignores them."""

    def _null_projected(self, st: RobotState, tau_pose: np.ndarray) -> np.ndarray:
        """N_null tau_pose (6.31), (6.32) without forming N_null (:func:`~wbc_bench.wbc.nullspace.null_space_torque`)."""
        out = np.empty(self.n)
        if not null_space_torque(*tree_terms(st), self._JT, tau_pose, self.gains.null_damping, self._n_null, out):
            raise np.linalg.LinAlgError("the inertia (or Lambda of the null-space projection) is not positive definite")
        return out

    def null_projector(self, st: RobotState) -> np.ndarray:
        """The full matrix N_null (6.31) on the joints of the null space (all, or with
        ``null_space_actuated`` the torque-controlled ones), zero elsewhere (for tests and
        analysis; the tick uses :meth:`_null_projected`)."""
        return null_projector(st.M, self._JT, self._n_null, self.gains.null_damping)
