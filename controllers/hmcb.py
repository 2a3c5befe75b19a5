"""HMCB: the hierarchical multi-contact balancer of thesis 7.2 (Henze et al. 2016a).

MCB's parts (state observer, end-effector tasks, compliances) with a strict hierarchy of
the tasks by null-space projection (7.10), (7.11) instead of MCB's weighted one: the
support task (the supporting end-effectors' wrenches) at the highest level, then the
levels of :data:`HIERARCHIES` (Table 7.2) of the CoM task (J_c = [I, 0], the CoM
compliance wrench 6.1), the interaction task (the interaction end-effectors, their
compliances) and the posture task (J_pose = [0, I], the joint compliance 6.33). The
control law (7.14) u = g + Xi F_task with the task wrenches from the cQP (7.17)-(7.21)
(:class:`~wbc_bench.wbc.qp.hierarchical.HierarchicalWrenchQP`) and the torques (7.22)
tau = Xi_l F_opt. Task Jacobians in the CoM coordinates of (3.20): J_i = [Ad_i, J'_i]
(3.21), M the inertia (3.20).

Contact transitions use MCB's fader (6.7.3) on the wrenches' references, weights and
rows; the hierarchy follows it: while the fader moves an end-effector's weight from Q_int
to Q_sup (or back), Xi is the blend of the columns with it at the interaction level and
at the support level, in the proportion the weight has moved (the hierarchy of 7.2 holds
outside transitions; during one, the task map changes as continuously as the fader;
HandSupport-v0: the largest torque step per tick 0.015 tau_max, MCB's 0.010). The rows of
a placed contact switching on (the fader's phase 2) still step the torque: 0.45 tau_max on
the Stairs-v0 H05 climb (seed 0; MCB 0.07).

Not implemented: tau_mu (7.10: the Coriolis coupling terms; the thesis omits it for slow
motions), toe-off and edge supports (9.1.2; they raise).
"""

from __future__ import annotations

from typing import Any, Sequence

import numpy as np

from wbc_bench.controllers.mcb import MCB
from wbc_bench.wbc.hierarchy import hierarchy_columns
from wbc_bench.wbc.contacts import PointContact
from wbc_bench.wbc.model import RobotState
from wbc_bench.wbc.qp import G0, QPStatus
from wbc_bench.wbc.qp.hierarchical import HierarchicalWrenchQP
from wbc_bench.wbc.spatial import _rotation_error

__all__ = ["HMCB", "HIERARCHIES"]

#: Table 7.2: the priority levels below the support task (level 1). "flat" puts the CoM
#: and interaction tasks at the support's level, the posture below them (7.25: MCB's
#: hierarchy, with the posture projected as in 7.28).
HIERARCHIES: dict[str, tuple[tuple[str, ...], ...]] = {
    "com_over_int": (("com",), ("interaction",), ("posture",)),
    "int_over_com": (("interaction",), ("com",), ("posture",)),
    "confined": (("com", "interaction"), ("posture",)),
    "flat": ((), ("posture",)),
}


class HMCB(MCB):
    """Hierarchical multi-contact balancer (thesis 7.2). Args as :class:`MCB`, plus

    Args:
        hierarchy: a key of :data:`HIERARCHIES` ("com_over_int", "int_over_com",
            "confined", "flat").
        Q_pose: weight of the posture task's residuum (7.19) per joint (Nm^-2): the task
            weights must be far above the supports' (Q_sup, Table 6.1).
        projection_damping: eps of (J M^-1 J^T + eps I)^-1 in the projectors (7.11).
    """

    def __init__(self, env: Any, *args: Any, hierarchy: str = "com_over_int", Q_pose: float = 1e1,
                 projection_damping: float = 1e-9, **kwargs: Any) -> None:
        if hierarchy not in HIERARCHIES:
            raise ValueError(f"hierarchy={hierarchy!r}; known: {sorted(HIERARCHIES)}")
        self.hierarchy = hierarchy
        self.Q_pose = float(Q_pose)
        self.projection_damping = float(projection_damping)
        super().__init__(env, *args, **kwargs)
        psi = len(self.ee)
        self.hqp = HierarchicalWrenchQP(psi, [cm.n_qp_rows for cm in self.contact_models], self.n, self.act,
                                        solver=self.qp.solver_name)
        self._nv = 6 * psi + 6 + self.n
        # the task Jacobians of task_jacobians: the end-effectors' filled each tick, the CoM's
        # and the posture's constant
        self._J_ee = np.zeros((psi, 6, 6 + self.n))
        self._J_com = np.hstack([np.eye(6), np.zeros((6, self.n))])
        self._J_pose = np.hstack([np.zeros((self.n, 6)), np.eye(self.n)])
        self._J_com.flags.writeable = self._J_pose.flags.writeable = False

    def reset(self) -> None:
        super().reset()
        if hasattr(self, "hqp"):
            self.hqp.reset()

    def set_toe_off(self, name: str, angle: float) -> None:
        if angle > 0.0:
            raise NotImplementedError("HMCB: toe-off (9.1.2) is not implemented; use MCB or MCB+")

    def set_edge_support(self, names: Sequence[str]) -> None:
        if names:
            raise NotImplementedError("HMCB: edge supports (9.1.2) are not implemented; use MCB or MCB+")

    def task_jacobians(self, st: RobotState) -> dict[str, np.ndarray]:
        """Table 7.3 in the CoM coordinates of (3.20): per end-effector J_i = [Ad_i, J'_i]
        (3.21), the CoM task's [I, 0] and the posture task's [0, I] (this controller's
        arrays: the end-effectors' are overwritten by the next call, the others read-only)."""
        J_ee, AdT, Jp = self._J_ee, st.AdT_stack, st.Jp_stack
        J = {}
        for i, name in enumerate(self.ee):
            J_ee[i, :, :6] = AdT[:, 6 * i:6 * i + 6].T
            J_ee[i, :, 6:] = Jp[6 * i:6 * i + 6]
            J[name] = J_ee[i]
        J["com"] = self._J_com
        J["posture"] = self._J_pose
        return J

    def projected_columns(self, st: RobotState, support: np.ndarray | None = None,
                          J: dict[str, np.ndarray] | None = None) -> tuple[np.ndarray, dict[str, int]]:
        """Xi of (7.14) ((6+n) x nv, the columns of x = (F_1..F_psi, F_c, tau_pose)) and
        each task's priority level (0: the support's), with the end-effectors of
        ``support`` (default: those whose contact rows are on) at the support level; ``J``:
        this state's :meth:`task_jacobians`, if already at hand."""
        if J is None:
            J = self.task_jacobians(st)
        if support is None:
            support = self.ees.stack.rows_on
        sup = [n for n, s in zip(self.ee, support) if s]
        inter = [n for n, s in zip(self.ee, support) if not s]
        groups = {"com": ["com"], "interaction": inter, "posture": ["posture"]}
        levels: list[list[str]] = [list(sup)]
        below = HIERARCHIES[self.hierarchy]
        if self.hierarchy == "flat":
            levels[0] += ["com"] + inter
        for lev in below:
            levels.append([t for g in lev for t in groups[g]])
        # a supporting point contact (3.44) constrains its frame's translation only: its
        # rows in the support task are the translational ones, the frame may turn about the
        # point (e.g. a knee against a rest, 7.3.2); its wrench has no torque
        point = {t for t in sup if isinstance(self.contact_models[self.ee.index(t)], PointContact)}
        cols = hierarchy_columns(st.M, [[J[t][:3] if t in point else J[t] for t in lev] for lev in levels],
                                 self.projection_damping)
        psi = len(self.ee)
        Xi = np.empty((6 + self.n, self._nv))
        level_of = {}
        for k, (lev, cs) in enumerate(zip(levels, cols)):
            for t, c in zip(lev, cs):
                level_of[t] = k
                if t == "com":
                    Xi[:, 6 * psi:6 * psi + 6] = c
                elif t == "posture":
                    Xi[:, 6 * psi + 6:] = c
                else:  # an end-effector: F_i is the environment's wrench on the robot (-J^T F_i)
                    i = self.ee.index(t)
                    Xi[:, 6 * i:6 * i + c.shape[1]] = -c
                    Xi[:, 6 * i + c.shape[1]:6 * i + 6] = 0.0
        return Xi, level_of

    def _fade_progress(self) -> dict[int, float]:
        """Per end-effector in a contact transition, how far its weight has moved from
        Q_int towards Q_sup (0 to 1; the fader's weight phase, 6.7.3)."""
        ees, out = self.ees, {}
        lw = np.log(ees.w_sup[0] / ees.w_int[0])
        for name in ees.transitions:
            i = ees.index[name]
            if not ees.stack.rows_on[i]:
                out[i] = 0.0
            elif lw == 0.0:  # Q_sup = Q_int: the weight does not move; the rows decide
                out[i] = 1.0
            else:
                out[i] = float(np.clip(np.log(ees.stack.W[6 * i] / ees.w_int[0]) / lw, 0.0, 1.0))
        return out

    def blended_columns(self, st: RobotState) -> np.ndarray:
        """Xi for this tick: with a contact in transition, the columns with it at the
        interaction level and at the support level blended by the fader's weight
        progress (so that the hierarchy's change is as continuous as the fader; with
        several at once, by the least progress), else :meth:`projected_columns`."""
        prog = self._fade_progress()
        if not prog:
            return self.projected_columns(st)[0]
        J = self.task_jacobians(st)
        at_sup = np.array(self.support, dtype=bool) & ~np.isin(np.arange(len(self.ee)), list(prog))
        low = self.projected_columns(st, at_sup, J)[0]
        at_sup[list(prog)] = True
        high = self.projected_columns(st, at_sup, J)[0]
        b = min(prog.values())
        return (1.0 - b) * low + b * high

    def _control(self, st: RobotState) -> tuple[np.ndarray, np.ndarray]:
        psi, n = len(self.ee), self.n
        v_c = st.nu[0:6]
        moving = self.v_cd.dot(self.v_cd) != 0.0
        F_c, V_c = self.com_cpl.wrench(st.x_c, st.R_b, v_c, self.x_cd, self.R_cd, self.v_cd if moving else None)
        self._AdT, self._JT = st.AdT_stack, st.Jp_stack.T
        V_int = self.ees.update(st, self.time, moving and self.carries_setpoints, self.v_cd, self.x_cd)
        ts = self.ees.stack
        tau_pose = -self.K_pose * (st.q[7:] - self.q_d) - self.D_pose * st.v[6:]  # (6.33)
        x_ref = np.concatenate([ts.F_ref, F_c, tau_pose])
        w = np.concatenate([ts.W, self.Q_c, np.full(n, self.Q_pose)])
        Xi = self.blended_columns(st)
        mg0 = (self.sigma_g * st.mass) * G0
        self.hqp.update(Xi, mg0, x_ref, w, ts.A, ts.lb, ts.ub, ts.rows_on, self.tau_max)
        sol = self.hqp.solve()
        x = sol.F
        tau = Xi[6:] @ x  # (7.22), tau_mu omitted
        F = x[:6 * psi]
        hip_error = np.empty(3)  # the hip orientation error, rotation vector of R_b R_cd^T (as MCB's)
        _rotation_error(st.R_b, self.R_cd, hip_error)
        self.diagnostics.update(
            F_opt=F.reshape(psi, 6).copy(), F_com=x[6 * psi:6 * psi + 6].copy(), com_error=st.x_c - self.x_cd, hip_error=hip_error,
            tau_pose=x[6 * psi + 6:].copy(), qp_status=sol.status, qp_ok=sol.status is QPStatus.OPTIMAL,
            solve_time_s=sol.solve_time_s, n_fallbacks=sol.n_fallbacks, n_ls_fallbacks=sol.n_ls_fallbacks,
            V=float(st.kinetic_energy + V_c + V_int), underactuation_residual=Xi[0:6] @ x + mg0)
        return tau, F
