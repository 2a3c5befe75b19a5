"""Wrench distribution as a fixed-size constrained QP (Henze 2019, Sec. 6.1.1, 6.7).

The problem solved every control tick is the general form (6.108)-(6.112) of
the cQP (6.9)-(6.14)::

    F_opt = argmin_F  1/2 dc^T Q_c dc  +  1/2 d^T Q d  (+ 1/2 eps |F|^2)

    dc = Ad^T F - F_c_des            (6.109), F_c_des = m g0 + F_c_cpl (+ F_ff)
    d  = F - F_ref                   (6.110), F_ref = F_def - F_cpl

    s.t.  A_i F_i <= b_i             for every end-effector i = 1..psi  (6.111)
          -tau_max <= J'^T F <= tau_max                                 (6.112)

Conventions (``DESIGN.md``):

* ``F = (F_1, ..., F_psi)`` in R^{6 psi}; every ``F_i = (f_i, tau_i)`` is a
  wrench in world-aligned coordinates at the origin of task frame T_i.
  Support wrenches are what the environment exerts on the robot (ground
  reaction), interaction wrenches what the robot exerts (Fig. 6.2).
* ``AdT`` (6 x 6 psi) is the contact map ``Ad^T = [Ad_1^T ... Ad_psi^T]``.
  With the centroidal frame C of (3.18)-(3.21), ``Ad_i = Ad(I, x_c - x_i)``
  (3.10 with x_ib = x_b - x_i, composed with T_bc), i.e.
  ``Ad_i^T = [[I, 0], [S(x_i - x_c), I]]``: it moves F_i to the CoM,
  ``tau_c = tau_i + (x_i - x_c) x f_i``.  :func:`stacked_contact_map` builds it
  from positions; the QP just takes the matrix.
* ``JT`` (n x 6 psi) is ``J'^T``; the joint torques are ``tau = -J'^T F``
  (6.17), so (6.112) is ``|J'^T F| <= tau_max`` (2n one-sided rows, stored as
  n two-sided rows for the backends that support them).
* ``F_c_des`` (6,) is the wrench required at C: ``m g0 + F_c_cpl`` with
  ``g0 = (0, 0, 9.81, 0, 0, 0)`` (gravity compensation points up) plus the CoM
  compliance wrench (6.1).

Support vs. interaction (Sec. 6.7.2): the problem never changes size.  The
caller picks, per end-effector,

* support: ``F_ref_i = F_def_i (- F_cpl_i of 6.107)``, weight ``Q_sup,i``
  (small), ``support[i] = True`` -> its contact rows ``A_i F_i <= b_i`` are on;
* interaction: ``F_ref_i = F_def_i - F_cpl_i`` (6.12; F_def_i = 0 unless a
  default/feed-forward wrench is given), weight ``Q_int,i`` (large), ``support[i] = False`` -> its rows are switched
  weight ``Q_int,i`` (large), ``support[i] = False`` -> its rows are switched
  off by ``b_i -> +inf`` (the thesis' "b_i -> infinity"), so A_i stays in place.

Sign of F_cpl: it is the compliance wrench the robot applies at the frame (as in (6.12),
``delta_int = F_int + F_cpl``), so the reference is ``F_def - F_cpl`` for supports and
interactions alike. The thesis prints (6.107) and (6.110) with ``+ F_cpl``, i.e. with
F_cpl taken as the ground's reaction to the compliance; with (6.12)'s sign the printed
``+`` would push a slipping foot further out.

Priorities (Table 6.1) come from the weights: ``Q_c >> Q_int >> Q_sup``; the
hard rows (contact model, torque limits) always hold.  Smooth contact
transitions (6.7.3) are a schedule of F_ref, support mask and weights that the
caller runs; nothing here changes structure.

A small ``regularization * I`` is added to the Hessian so that the active-set
backends always see a strictly positive definite matrix (DESIGN.md); it is
part of the cost, so it is also part of what the tests compare against.

Failure policy: :meth:`WrenchDistributionQP.solve` never raises because of the
solver.  If a backend reports failure (infeasible rows, iteration limit, NaN,
an exception) or returns a point violating the rows by more than
``feasibility_tol``, the last OPTIMAL solution is returned with status
``FALLBACK`` (at the very first tick: the unconstrained weighted least-squares
solution), and ``n_fallbacks`` is incremented.  Wrong shapes / NaN inputs are
programming errors and raise :class:`InvalidQPInput` in :meth:`update`.

Backends (import-guarded registry, :func:`available_backends`):

* ``"daqp"`` (default): ``daqp.solve`` every tick, cold (exact dual active set).
  ``reuse_model=True`` keeps one ``daqp.Model`` and calls ``Model.update(H, f, A,
  bupper, blower)`` + ``Model.solve()``, warm-started from the previous active set;
  since H and A change every tick, ``Model.update`` refactorises anyway and costs more
  than a cold solve (measured in the MCB loop, 6 s on each of Stand, Push, Stairs,
  HandSupport, BoxLift, TablePush: solve 31-47 us cold vs 44-50 us warm, 1.0-2.4 vs
  1.0 iterations on average).
* ``"osqp"``: ADMM (OSQP 1.x) with a dense sparsity pattern set up once,
  ``update(Px, Ax, q, l, u)`` every tick, warm start, polishing on,
  ``eps_abs = eps_rel = 1e-7`` by default.  Accurate only when polishing
  succeeds; at OSQP's default eps 1e-3 the CoM wrench is off by several N.
* ``"quadprog"``: Goldfarb-Idnani dense dual active set, cold every tick;
  exact reference.
"""

from __future__ import annotations

from wbc_bench.wbc.qp.types import (G0, QP_WEIGHTS, InvalidQPInput, QPBackend, QPNotReady, QPSolution, QPStatus,
                                    UnknownBackend, WrenchQPError)
from wbc_bench.wbc.qp.backend_daqp import DaqpBackend
from wbc_bench.wbc.qp.backend_osqp import OsqpBackend
from wbc_bench.wbc.qp.backend_quadprog import QuadprogBackend
from wbc_bench.wbc.qp.backends import available_backends, make_backend, register_backend
from wbc_bench.wbc.qp.analytic import analytic_distribution, stacked_contact_map
from wbc_bench.wbc.qp.formulation import WrenchDistributionQP

__all__ = [
    "WrenchQPError",
    "InvalidQPInput",
    "UnknownBackend",
    "QPNotReady",
    "QPStatus",
    "QPSolution",
    "QPBackend",
    "DaqpBackend",
    "OsqpBackend",
    "QuadprogBackend",
    "register_backend",
    "available_backends",
    "make_backend",
    "WrenchDistributionQP",
    "analytic_distribution",
    "stacked_contact_map",
    "G0",
    "QP_WEIGHTS",
]
