"""The cQP of the hierarchical multi-contact balancer HMCB (thesis 7.2.1, (7.14)-(7.21)).

Variables ``x = (F_1, ..., F_psi, F_c, tau_pose)``: the end-effector wrenches (what the
environment exerts on the robot, as in :mod:`wbc_bench.wbc.qp`: supports' ground
reactions, interaction end-effectors' -F_cpl), the CoM task wrench and the posture task
torque. With the generalized forces u = g + Xi x (7.14), Xi's columns the tasks' projected
Jacobians (:func:`~wbc_bench.wbc.hierarchy.hierarchy_columns`, an end-effector's with a
minus sign for the sign convention)::

    x_opt = argmin_x  1/2 (x - x_ref)^T W (x - x_ref)                 (7.17)-(7.19)
    s.t.   Xi_u x = -m g0                                             (7.16), tau_mu omitted
           A_i F_i <= b_i   for the supports                          (7.20)
           -tau_max <= (Xi_l x)_actuated <= tau_max                   (7.21)

The references are F_sup^def (support default wrenches, with the support compliance
6.107), -F_cpl of the interaction compliances, F_c^cpl (6.1) and tau_pose^cpl (6.33);
the weights Q_sup << Q_task (7.17: the task residua hold unless the contacts or the
torque limits cannot take them). Same backends, fallback and counters as
:class:`~wbc_bench.wbc.qp.WrenchDistributionQP`.
"""

from __future__ import annotations

import time
from typing import Sequence

import numpy as np

from wbc_bench.wbc.qp.backends import make_backend
from wbc_bench.wbc.qp.types import QPSolution, QPStatus

__all__ = ["HierarchicalWrenchQP"]


class HierarchicalWrenchQP:
    """(7.17)-(7.21) for ``psi`` end-effectors with ``rows_per_ee`` contact rows each,
    ``n`` joints of which ``actuated`` (indices) have torque limits.

    Args:
        solver: backend name (``"daqp"``, ``"osqp"``, ``"quadprog"``).
        regularization: eps I added to W (strictly convex for the active-set backends).
        feasibility_tol: accepted row violation of a result (N, Nm); default: the backend's.
    """

    def __init__(self, psi: int, rows_per_ee: Sequence[int], n: int, actuated: np.ndarray, solver: str = "daqp",
                 regularization: float = 1e-8, feasibility_tol: float | None = None) -> None:
        self.psi, self.n = psi, n
        self.act = np.asarray(actuated, dtype=np.int64)
        self.nv = 6 * psi + 6 + n
        self.row_off = np.r_[0, np.cumsum(rows_per_ee)].astype(np.int64)
        nc = int(self.row_off[-1])
        self.n_rows = 6 + nc + len(self.act)
        self.A = np.zeros((self.n_rows, self.nv))
        self.lb, self.ub = np.zeros(self.n_rows), np.zeros(self.n_rows)
        self.H, self.f = np.zeros((self.nv, self.nv)), np.zeros(self.nv)
        self.regularization = float(regularization)
        self.solver_name = solver
        self.reset()
        self.feasibility_tol = float(feasibility_tol if feasibility_tol is not None else
                                     getattr(self._backend, "default_feasibility_tol", 1e-6))

    def reset(self) -> None:
        """Forget the warm start, the last solution and the fallback counters."""
        self._backend = make_backend(self.solver_name)
        self._ready = False
        self._last: np.ndarray | None = None
        self.n_fallbacks = 0
        self.n_ls_fallbacks = 0

    def update(self, Xi: np.ndarray, mg0: np.ndarray, x_ref: np.ndarray, w: np.ndarray, A_c: np.ndarray,
               lb_c: np.ndarray, ub_c: np.ndarray, rows_on: np.ndarray, tau_max: np.ndarray) -> None:
        """This tick's problem: ``Xi`` ((6+n) x nv), ``mg0`` = m g0 (6,), references and
        weight diagonals (nv,), the end-effectors' world contact rows ``lb_c <= A_c F_i <=
        ub_c`` (stacked per end-effector, (rows, 6)) of which those of ``rows_on`` hold,
        the limits of the actuated joints."""
        A, lb, ub = self.A, self.lb, self.ub
        A[0:6] = Xi[0:6]
        lb[0:6] = ub[0:6] = -mg0
        for i in range(self.psi):
            r0, r1 = 6 + int(self.row_off[i]), 6 + int(self.row_off[i + 1])
            A[r0:r1] = 0.0
            A[r0:r1, 6 * i:6 * i + 6] = A_c[r0 - 6:r1 - 6]
            if rows_on[i]:
                lb[r0:r1], ub[r0:r1] = lb_c[r0 - 6:r1 - 6], ub_c[r0 - 6:r1 - 6]
            else:
                lb[r0:r1], ub[r0:r1] = -np.inf, np.inf
        t0 = 6 + int(self.row_off[-1])
        A[t0:] = Xi[6 + self.act]
        lb[t0:], ub[t0:] = -tau_max, tau_max
        H = self.H
        H[:] = 0.0
        H[np.diag_indices(self.nv)] = w + self.regularization
        np.multiply(-w, x_ref, out=self.f)
        self._x_ref, self._w = x_ref, w

    def _fallback(self) -> np.ndarray:
        """The last optimal solution, or (none yet) the minimiser of the cost under the
        equality (7.16) alone (counted apart: it ignores contacts and torque limits)."""
        self.n_fallbacks += 1
        if self._last is not None:
            return self._last.copy()
        self.n_ls_fallbacks += 1
        E, d = self.A[0:6], self.lb[0:6]
        Hd = np.diag(self.H)
        K = np.block([[np.diag(Hd), E.T], [E, np.zeros((6, 6))]])
        try:
            return np.linalg.solve(K, np.r_[-self.f, d])[: self.nv]
        except np.linalg.LinAlgError:
            return self._x_ref.copy()

    def solve(self) -> QPSolution:
        """Solve this tick's problem; never raises because of the solver."""
        t0 = time.perf_counter()
        x, ok = None, False
        try:
            if not self._ready:
                self._backend.setup(self.H, self.f, self.A, self.lb, self.ub)
                self._ready = True
            else:
                self._backend.update(self.H, self.f, self.A, self.lb, self.ub)
            x, ok = self._backend.solve()
        except Exception as exc:  # noqa: BLE001 - the control loop must go on
            self._ready = False
            self._backend.status = f"exception: {exc!r}"
        viol = float("nan")
        if x is not None and np.shape(x) == (self.nv,) and np.isfinite(x).all():
            Ax = self.A @ x
            viol = float(max(np.max(Ax - self.ub), np.max(self.lb - Ax)))
            ok = ok and viol <= self.feasibility_tol
        else:
            ok = False
        if ok:
            self._last = np.array(x, dtype=float)
            F, status = self._last.copy(), QPStatus.OPTIMAL
        else:
            F, status = self._fallback(), QPStatus.FALLBACK
        return QPSolution(F=F, status=status, solve_time_s=time.perf_counter() - t0,
                          iterations=getattr(self._backend, "iterations", None), n_fallbacks=self.n_fallbacks,
                          backend_status=getattr(self._backend, "status", None), max_violation=viol,
                          n_ls_fallbacks=self.n_ls_fallbacks)
