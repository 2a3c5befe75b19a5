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

import enum
import math
import time
from typing import Any, Callable, NamedTuple, Protocol, Sequence, runtime_checkable

import numpy as np

from wbc_bench.jit import kernel

try:  # import guards: a backend whose package is missing is simply not offered
    import daqp as _daqp
except ImportError:  # pragma: no cover - depends on the environment
    _daqp = None
try:
    import osqp as _osqp
    import scipy.sparse as _sparse
except ImportError:  # pragma: no cover
    _osqp = None
try:
    import quadprog as _quadprog
except ImportError:  # pragma: no cover
    _quadprog = None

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
]

#: Gravity compensation direction of (3.20): m * G0 is the wrench the supports
#: must produce at the CoM for a robot at rest (world z up, 9.81 m/s^2).
G0 = np.array([0.0, 0.0, 9.81, 0.0, 0.0, 0.0])



@kernel
def _assemble_diagonal(AdT, F_c_des, F_ref, q, qc, reg, Ac, bc, lbc, has_lbc, support, ee_of_row, JT,
                       tau_max, AdT_o, F_c_des_o, F_ref_o, q_o, qc_o, support_o, H, f, A, lb, ub):  # pragma: no cover
    """:meth:`WrenchDistributionQP._assemble` for diagonal Q and Q_c and stacked contact
    rows (the control tick): H = Ad Q_c Ad^T + Q + eps I, f = -(Ad Q_c F_c_des + Q F_ref),
    the block-diagonal contact rows (6.111; b_i -> inf for interaction end-effectors) and
    the torque rows (6.112). Copies the caller's data into the ``*_o`` arrays. Returns
    False if H, f, A are not finite or ub holds NaN / -inf."""
    nv = H.shape[0]
    mc = Ac.shape[0]
    n = JT.shape[0]
    for k in range(6):
        F_c_des_o[k] = F_c_des[k]
        qc_o[k] = qc[k]
        for a in range(nv):
            AdT_o[k, a] = AdT[k, a]
    for i in range(support.shape[0]):
        support_o[i] = support[i]
    ok = True
    for a in range(nv):
        F_ref_o[a] = F_ref[a]
        q_o[a] = q[a]
        for b in range(a, nv):
            h = 0.0
            for k in range(6):
                h += qc[k] * AdT[k, a] * AdT[k, b]
            H[a, b] = h
            H[b, a] = h
        H[a, a] += q[a] + reg
        g = 0.0
        for k in range(6):
            g += AdT[k, a] * (qc[k] * F_c_des[k])
        f[a] = -(g + q[a] * F_ref[a])
        if not math.isfinite(f[a]):
            ok = False
        for b in range(nv):
            if not math.isfinite(H[a, b]):
                ok = False
    for r in range(mc):
        i = ee_of_row[r]
        for j in range(6):
            A[r, 6 * i + j] = Ac[r, j]
            if not math.isfinite(Ac[r, j]):
                ok = False
        if support[i]:
            ub[r] = bc[r]
            lb[r] = lbc[r] if has_lbc else -np.inf
        else:  # b_i -> inf (6.7.2)
            ub[r] = np.inf
            lb[r] = -np.inf
        if math.isnan(ub[r]) or ub[r] == -np.inf:
            ok = False
    for j in range(n):
        for c in range(nv):
            A[mc + j, c] = JT[j, c]
            if not math.isfinite(JT[j, c]):
                ok = False
        ub[mc + j] = tau_max[j]
        lb[mc + j] = -tau_max[j]
        if math.isnan(tau_max[j]):
            ok = False
    return ok


@kernel
def _max_violation(A, x, lb, ub):  # pragma: no cover - compiled
    """max over rows of max(A x - ub, lb - A x); -inf without rows, NaN for a
    non-finite x."""
    for c in range(x.shape[0]):
        if not math.isfinite(x[c]):
            return np.nan
    v = -np.inf
    for r in range(A.shape[0]):
        s = 0.0
        for c in range(A.shape[1]):
            s += A[r, c] * x[c]
        if s - ub[r] > v:
            v = s - ub[r]
        if lb[r] - s > v:
            v = lb[r] - s
    return v


@kernel
def _accept_solution(A, x, lb, ub, tol, solver_ok, last):  # pragma: no cover - compiled
    """:func:`_max_violation` of x; x is copied into ``last`` if ``solver_ok`` and the
    violation is at most ``tol``. Returns the violation."""
    v = _max_violation(A, x, lb, ub)
    if solver_ok and v <= tol:
        for c in range(x.shape[0]):
            last[c] = x[c]
    return v


@kernel
def _daqp_bounds(lb, ub, inf, lo, hi, eq):  # pragma: no cover - compiled
    """Bounds clipped to DAQP's infinity (lo, hi); marks equality rows (lb == ub) in
    ``eq`` and returns whether that pattern changed."""
    changed = False
    for r in range(lb.shape[0]):
        lo[r] = lb[r] if lb[r] > -inf else -inf
        hi[r] = ub[r] if ub[r] < inf else inf
        e = lb[r] == ub[r]
        if e != eq[r]:
            eq[r] = e
            changed = True
    return changed


# --------------------------------------------------------------------------
# Errors
# --------------------------------------------------------------------------
class WrenchQPError(Exception):
    """Base class of the errors raised by this module."""


class InvalidQPInput(WrenchQPError, ValueError):
    """An input to the wrench QP has a wrong shape or non-finite entries."""


class UnknownBackend(WrenchQPError, ValueError):
    """The requested QP backend is not registered / its package is missing."""


class QPNotReady(WrenchQPError, RuntimeError):
    """``solve()`` was called before the first ``update()``."""


# --------------------------------------------------------------------------
# Solution
# --------------------------------------------------------------------------
class QPStatus(enum.Enum):
    OPTIMAL = "optimal"
    FALLBACK = "fallback"


class QPSolution(NamedTuple):
    """Result of one :meth:`WrenchDistributionQP.solve` call.

    Attributes:
        F: end-effector wrenches (6 psi,), world-aligned at each frame origin.
        status: OPTIMAL, or FALLBACK (the backend failed; F is the last optimal
            solution, or the unconstrained weighted LS solution at first tick).
        solve_time_s: wall-clock time of ``solve()`` [s]: data hand-over to the
            backend, the solve and the feasibility check.
        iterations: backend iterations, where the backend reports them.
        n_fallbacks: cumulative number of FALLBACK results of this QP object.
        backend_status: the backend's own status (exit flag / text), for logs.
        max_violation: max over all rows of (row value - bound) of the solver's
            returned point [N or Nm]; <= 0 when strictly inside.
    """

    F: np.ndarray
    status: QPStatus
    solve_time_s: float
    iterations: int | None
    n_fallbacks: int
    backend_status: Any = None
    max_violation: float = float("nan")

    @property
    def ok(self) -> bool:
        return self.status is QPStatus.OPTIMAL


# --------------------------------------------------------------------------
# Backends
# --------------------------------------------------------------------------
@runtime_checkable
class QPBackend(Protocol):
    """Dense QP  min 1/2 x'Hx + f'x  s.t.  lb <= A x <= ub  (+-inf allowed).

    ``setup`` is called once with arrays of the final shape (the backend may
    allocate there); ``update`` afterwards with new values of the same shape;
    ``solve`` returns ``(x, ok)`` and must not raise for solver failures;
    ``x`` must be an array the backend does not reuse (it is handed to the
    caller as ``QPSolution.F``).  Backends must not modify the arrays passed
    in; they may hold references to them until the next ``solve``.
    """

    name: str
    iterations: int | None
    status: Any
    #: row violation [N, Nm] up to which a result counts as feasible
    default_feasibility_tol: float

    def setup(self, H: np.ndarray, f: np.ndarray, A: np.ndarray,
              lb: np.ndarray, ub: np.ndarray) -> None: ...

    def update(self, H: np.ndarray, f: np.ndarray, A: np.ndarray,
               lb: np.ndarray, ub: np.ndarray) -> None: ...

    def solve(self) -> tuple[np.ndarray, bool]: ...


class DaqpBackend:
    """daqp 0.11: ``daqp.solve`` per tick, or a ``daqp.Model`` reused across ticks
    (``reuse_model=True``; see module docstring).

    daqp facts (0.11, checked by introspection and experiment):
    ``Model.setup(H, f, A, bupper, blower)`` -> (exitflag, setup_time);
    ``Model.update(H=, f=, A=, bupper=, blower=)`` -> 0 or negative (e.g. -5
    for a non-PD H) and keeps the last working set as warm start;
    ``Model.solve()`` -> (x, fval, exitflag, info) with exitflag 1 optimal,
    -1 infeasible, info keys solve_time/iterations/lam.  The model copies the
    data (in-place changes need ``update``).  It reports exitflag 1 with a NaN
    x for NaN data and after a failed update, hence the checks below.
    +-inf bounds are accepted by setup, but a warm-started active row whose
    bound becomes +inf yields exitflag 1 with x = NaN; bounds are therefore
    clipped to +-1e30 (DAQP's infinity), which daqp handles correctly.
    Measured on the MCB problems (4 end-effectors, 24 variables, 44-59 rows): a cold
    ``daqp.solve`` needs 1-3 iterations; model reuse ~1, but its update refactorises
    the changed H and A and is slower in total (``benchmarks/bench_qp.py``).
    """

    name = "daqp"
    DEFAULT_SETTINGS: dict[str, Any] = {}  # primal_tol 1e-9 makes 22 % of point-contact problems "infeasible"
    default_feasibility_tol = 1e-6
    INF = 1e30  # DAQP_INF

    def __init__(self, reuse_model: bool = False, **settings: Any) -> None:
        self._reuse = bool(reuse_model)
        self._settings = {**self.DEFAULT_SETTINGS, **settings}
        self._model = None
        self._data: tuple | None = None
        self._lb: np.ndarray | None = None
        self._ub: np.ndarray | None = None
        self._n_rows = 0
        self._update_failed = False
        self._eq: np.ndarray | None = None
        self._sense_arr = np.zeros(0, dtype=np.int32)
        #: solves retried without warm start (see ``solve``)
        self.cold_restarts = 0
        self.iterations: int | None = None
        self.status: Any = None

    def _bounds(self, lb, ub):
        # daqp 0.11 returns exitflag 1 with x = NaN when a constraint of the
        # warm-start working set gets an infinite bound (support -> interaction
        # switch, b -> inf).  Bounds at +-1e30 (DAQP's infinity) are handled.
        if self._lb is None or self._lb.shape != lb.shape:
            self._lb = np.empty_like(lb)
            self._ub = np.empty_like(ub)
            self._eq = None
        return self._lb, self._ub

    #: DAQP's constraint type of an equality (ACTIVE | IMMUTABLE); rows with lb == ub
    #: get it, so that the active set never has to choose between its two bounds
    EQUALITY = 5

    def _clip_and_sense(self, lb, ub) -> tuple[np.ndarray, np.ndarray, np.ndarray, bool]:
        """Bounds clipped to DAQP's infinity, the constraint types (equality where
        lb == ub) and whether the types changed."""
        lo, hi = self._bounds(lb, ub)
        first = self._eq is None
        if first:
            self._eq = np.zeros(lb.shape, dtype=np.bool_)
        changed = _daqp_bounds(lb, ub, self.INF, lo, hi, self._eq) or first
        if changed:
            self._sense_arr = self._eq.astype(np.int32) * self.EQUALITY
        return lo, hi, self._sense_arr, changed

    def setup(self, H, f, A, lb, ub) -> None:
        self._update_failed = False
        self._n_rows = A.shape[0]
        self._eq = None
        lb, ub, sense, _ = self._clip_and_sense(lb, ub)
        if not self._reuse:
            self._data = (H, f, A, lb, ub, sense)
            return
        self._model = _daqp.Model()
        self._model.settings = dict(self._settings)
        code, _ = self._model.setup(H, f, A, ub, lb, sense)
        self._update_failed = code < 0

    def update(self, H, f, A, lb, ub) -> None:
        lb, ub, sense, changed = self._clip_and_sense(lb, ub)
        if not self._reuse:
            self._data = (H, f, A, lb, ub, sense)
            return
        if changed:
            code = self._model.update(H=H, f=f, A=A, bupper=ub, blower=lb, sense=sense)
        else:
            code = self._model.update(H=H, f=f, A=A, bupper=ub, blower=lb)
        self._update_failed = code < 0

    def solve(self) -> tuple[np.ndarray, bool]:
        if self._reuse:
            x, _, flag, info = self._model.solve()
            if not self._update_failed and (flag != 1 or not math.isfinite(float(x.sum()))):
                # The warm start (last working set) can mislead daqp 0.11 on a problem
                # that changed much: it reports infeasible (-1) where a cold solve finds
                # the optimum (measured: 28-50 % of random multi-contact problems with
                # point contacts). Drop the warm start once and resolve cold.
                self._model.update(sense=self._sense_arr.copy())
                x, _, flag, info = self._model.solve()
                self.cold_restarts += 1
        else:
            H, f, A, lb, ub, sense = self._data
            x, _, flag, info = _daqp.solve(H, f, A, ub, lb, sense, **self._settings)
        self.iterations = int(info["iterations"])
        self.status = int(flag) if not self._update_failed else "update failed"
        ok = flag == 1 and not self._update_failed
        return x, ok


class OsqpBackend:
    """OSQP 1.x with a dense pattern set up once and data updates per tick.

    Default settings: ``eps_abs = eps_rel = 1e-7``, ``polishing=True`` with
    ``polish_refine_iter=10``, ``warm_starting=True``, ``verbose=False``,
    ``max_iter=20000``.  ``ok`` is True only for status OSQP_SOLVED; the caller
    additionally checks the row violation (default tolerance 1e-4).

    Accuracy measured on the wbc-bench problems (see tests and
    ``benchmarks/bench_qp.py``): with successful polishing the result is
    exact (~1e-9); without it rows are violated by up to ~4e-5 N and, since
    the weights span many decades (Q_c >> Q_int >> Q_sup, Table 6.1), the
    low-priority null-space part of F can be far off (0.1 % at Q_c/Q_sup = 1e4,
    ~40 % at 1e8 when no row is active) while Ad^T F is right to ~1e-5 N.
    With Q_c/Q_sup >= 1e6 and interaction weights it often hits max_iter
    (-> FALLBACK).  It costs ~1-4 ms per tick (KKT refactorisation because H
    changes every tick).  When no row is active, OSQP's C code prints
    "Polishing not needed ..." to stdout regardless of ``verbose``.
    """

    name = "osqp"
    #: eps_abs + eps_rel * |A x| at |A x| ~ 1 kN, what an unpolished result can miss
    default_feasibility_tol = 1e-4
    DEFAULT_SETTINGS = {
        "eps_abs": 1e-7,
        "eps_rel": 1e-7,
        "polishing": True,
        "polish_refine_iter": 10,
        "warm_starting": True,
        "verbose": False,
        "max_iter": 20000,
    }

    def __init__(self, **settings: Any) -> None:
        self._settings = {**self.DEFAULT_SETTINGS, **settings}
        self._solver = None
        self.iterations: int | None = None
        self.status: Any = None
        self.polished: bool | None = None

    def setup(self, H, f, A, lb, ub) -> None:
        n = H.shape[0]
        m = A.shape[0]
        # Upper triangle of H, column-major, every entry kept (fixed pattern).
        rows = np.concatenate([np.arange(j + 1) for j in range(n)])
        cols = np.concatenate([np.full(j + 1, j) for j in range(n)])
        self._P_idx = rows * n + cols  # flat C-order index into H
        P_indptr = np.concatenate([[0], np.cumsum(np.arange(1, n + 1))])
        self._Px = np.take(H.reshape(-1), self._P_idx)
        P = _sparse.csc_matrix((self._Px.copy(), rows, P_indptr), shape=(n, n))
        # Dense A in CSC (column-major) order.
        self._Ax = np.empty(m * n)
        self._Ax_cols = self._Ax.reshape(n, m)  # row j = column j of A
        np.copyto(self._Ax_cols, A.T)
        A_indices = np.tile(np.arange(m), n)
        A_indptr = np.arange(0, m * n + 1, m)
        Asp = _sparse.csc_matrix((self._Ax.copy(), A_indices, A_indptr), shape=(m, n))
        self._solver = _osqp.OSQP()
        self._solver.setup(P, np.array(f, dtype=float), Asp,
                           np.array(lb, dtype=float), np.array(ub, dtype=float),
                           **self._settings)

    def update(self, H, f, A, lb, ub) -> None:
        np.take(H.reshape(-1), self._P_idx, out=self._Px)
        np.copyto(self._Ax_cols, A.T)
        self._solver.update(q=f, l=lb, u=ub, Px=self._Px, Ax=self._Ax)

    def solve(self) -> tuple[np.ndarray, bool]:
        res = self._solver.solve(raise_error=False)
        info = res.info
        self.iterations = int(info.iter)
        self.status = str(info.status)
        self.polished = getattr(info, "status_polish", 0) == 1
        ok = info.status_val == _osqp.SolverStatus.OSQP_SOLVED
        return np.array(res.x, dtype=float), bool(ok)


class QuadprogBackend:
    """quadprog (Goldfarb-Idnani), cold start every tick; exact reference.

    ``solve_qp(G, a, C, b)`` solves min 1/2 x'Gx - a'x s.t. C'x >= b, so each
    finite bound becomes one one-sided row (the 2n torque rows of 6.14 appear
    here literally); rows with infinite bounds are dropped.  It raises
    ValueError for inconsistent constraints / non-PD G, mapped to ok=False.
    The cost is scaled to unit max diagonal before the call (see ``update``).
    """

    name = "quadprog"
    default_feasibility_tol = 1e-6

    def __init__(self) -> None:
        self.iterations: int | None = None
        self.status: Any = None

    def setup(self, H, f, A, lb, ub) -> None:
        m = A.shape[0]
        self._C = np.empty((H.shape[0], 2 * m))
        self._b = np.empty(2 * m)
        self._a = np.empty(H.shape[0])
        self._G = np.empty_like(H)
        self.update(H, f, A, lb, ub)

    def update(self, H, f, A, lb, ub) -> None:
        m = A.shape[0]
        # Scale the cost to unit diagonal magnitude: quadprog 0.1.14 stops at a
        # suboptimal point (same active set, cost 0.5 too high) for |H| ~ 5e4
        # (measured); the scaling leaves the argmin unchanged.
        scale = 1.0 / max(float(np.abs(np.diagonal(H)).max()), 1e-300)
        np.multiply(H, scale, out=self._G)
        np.multiply(f, -scale, out=self._a)
        np.negative(A.T, out=self._C[:, :m])  # -A x >= -ub
        np.copyto(self._C[:, m:], A.T)  # A x >= lb
        np.negative(ub, out=self._b[:m])
        np.copyto(self._b[m:], lb)

    def solve(self) -> tuple[np.ndarray, bool]:
        m = self._b.shape[0] // 2
        ub_neg, lb = self._b[:m], self._b[m:]
        eq = -ub_neg == lb  # lb == ub: one equality (meq), not two opposite inequalities
        keep = np.isfinite(self._b)
        keep[:m] &= ~eq
        keep[m:] &= ~eq
        C = np.hstack([self._C[:, m:][:, eq], self._C[:, keep]])
        b = np.concatenate([lb[eq], self._b[keep]])
        try:
            x, _, _, iters, _, _ = _quadprog.solve_qp(self._G, self._a, C, b, int(eq.sum()))
        except ValueError as exc:  # "constraints are inconsistent", non-PD G
            self.status = str(exc)
            self.iterations = None
            return np.full(self._a.shape, np.nan), False
        self.status = "solved"
        self.iterations = int(iters[0])
        return x, True


_REGISTRY: dict[str, Callable[..., QPBackend]] = {}


def register_backend(name: str, factory: Callable[..., QPBackend]) -> None:
    """Register a backend factory under ``name`` (``factory(**options)``)."""
    _REGISTRY[name] = factory


def available_backends() -> tuple[str, ...]:
    """Names of the backends whose packages imported, default ("daqp") first."""
    return tuple(sorted(_REGISTRY, key=lambda k: (k != "daqp", k)))


def make_backend(name: str, **options: Any) -> QPBackend:
    try:
        factory = _REGISTRY[name]
    except KeyError:
        raise UnknownBackend(
            f"QP backend {name!r} is not available; available: {available_backends()}"
        ) from None
    return factory(**options)


if _daqp is not None:
    register_backend("daqp", DaqpBackend)
if _osqp is not None:
    register_backend("osqp", OsqpBackend)
if _quadprog is not None:
    register_backend("quadprog", QuadprogBackend)


# --------------------------------------------------------------------------
# Helpers
# --------------------------------------------------------------------------
def _as_float_array(name: str, value: Any) -> np.ndarray:
    try:
        return np.asarray(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidQPInput(f"{name}: not convertible to a float array ({exc})") from None


def _check_shape(name: str, arr: np.ndarray, *shapes: tuple[int, ...]) -> None:
    if arr.shape not in shapes:
        want = " or ".join(str(s) for s in shapes)
        raise InvalidQPInput(f"{name}: shape {arr.shape}, expected {want}")


def stacked_contact_map(x_ee: np.ndarray, x_c: np.ndarray,
                        out: np.ndarray | None = None) -> np.ndarray:
    """Contact map ``Ad^T = [Ad_1^T ... Ad_psi^T]`` (6 x 6 psi), thesis (3.21).

    ``Ad_i = Ad(I, x_c - x_i)`` with ``Ad(I, x) = [[I, S(x)], [0, I]]`` (3.7),
    hence ``Ad_i^T = [[I, 0], [S(x_i - x_c), I]]``: a world-aligned wrench at
    the origin of T_i is moved to the CoM frame C.

    Args:
        x_ee: (psi, 3) task-frame positions in world coordinates [m].
        x_c: (3,) CoM position [m].
        out: optional (6, 6 psi) array to fill in place.
    """
    x_ee = np.asarray(x_ee, dtype=float)
    psi = x_ee.shape[0]
    if out is None:
        out = np.zeros((6, 6 * psi))
    else:
        out[...] = 0.0
    for i in range(psi):
        r = x_ee[i] - np.asarray(x_c, dtype=float)
        c = 6 * i
        out[0, c] = out[1, c + 1] = out[2, c + 2] = 1.0
        out[3, c + 3] = out[4, c + 4] = out[5, c + 5] = 1.0
        # S(r) f = r x f
        out[3, c + 1], out[3, c + 2] = -r[2], r[1]
        out[4, c + 0], out[4, c + 2] = r[2], -r[0]
        out[5, c + 0], out[5, c + 1] = -r[1], r[0]
    return out


def _weight_matrix(Q: np.ndarray, n: int) -> np.ndarray:
    """(n,) diagonal, (n, n) full or (k, 6, 6) block weights -> (n, n)."""
    Q = np.asarray(Q, dtype=float)
    if Q.shape == (n,):
        return np.diag(Q)
    if Q.shape == (n, n):
        return Q
    if Q.ndim == 3 and Q.shape[1:] == (6, 6) and 6 * Q.shape[0] == n:
        W = np.zeros((n, n))
        for i, blk in enumerate(Q):
            W[6 * i:6 * i + 6, 6 * i:6 * i + 6] = blk
        return W
    raise InvalidQPInput(f"weights: shape {Q.shape} does not fit {n} variables")


def analytic_distribution(AdT_sup: np.ndarray, Q_sup: np.ndarray,
                          F_res: np.ndarray, F_def: np.ndarray) -> np.ndarray:
    """Closed-form wrench distribution of Remark 6.1, eq. (6.16).

    Minimises ``1/2 (F - F_def)^T Q_sup (F - F_def)`` subject to the
    underactuation constraint ``Ad_sup^T F = F_res`` (6.6), without contact
    model or torque limits::

        F_opt = (Ad_sup)^{Q+,T} F_res + N_sup F_def
        (Ad_sup)^{Q+} = (Ad_sup^T Q^-1 Ad_sup)^-1 Ad_sup^T Q^-1
        N_sup = I - (Ad_sup)^{Q+,T} Ad_sup^T

    Args:
        AdT_sup: (6, 6 psi_sup) contact map of the support end-effectors.
        Q_sup: positive definite weights, (6 psi,), (6 psi, 6 psi) or (psi, 6, 6).
        F_res: (6,) required overall support wrench at the CoM,
            ``m g0 + F_c_cpl + Ad_int^T F_int_cpl``.
        F_def: (6 psi,) default distribution.

    Returns:
        F_sup_opt (6 psi,).
    """
    AdT = np.asarray(AdT_sup, dtype=float)
    if AdT.ndim != 2 or AdT.shape[0] != 6 or AdT.shape[1] % 6:
        raise InvalidQPInput(f"AdT_sup: shape {AdT.shape}, expected (6, 6k)")
    n = AdT.shape[1]
    W = _weight_matrix(Q_sup, n)
    F_res = np.asarray(F_res, dtype=float).reshape(6)
    F_def = np.asarray(F_def, dtype=float).reshape(n)
    Winv_Ad = np.linalg.solve(W, AdT.T)  # Q^-1 Ad   (6psi x 6)
    S = AdT @ Winv_Ad  # Ad^T Q^-1 Ad (6 x 6)
    pinvT = np.linalg.solve(S, Winv_Ad.T).T  # Q^-1 Ad S^-1 = (Ad)^{Q+,T}
    N = np.eye(n) - pinvT @ AdT
    return pinvT @ F_res + N @ F_def


# --------------------------------------------------------------------------
# The QP
# --------------------------------------------------------------------------
class WrenchDistributionQP:
    """Fixed-size wrench distribution cQP (6.108)-(6.112) over psi end-effectors.

    Args:
        n_ee: number of end-effectors psi (support and interaction together).
        rows_per_ee: contact-model rows m_i of each end-effector (fixed).
        n_joints: n, number of actuated joints (rows of J'^T); 0 disables 6.112.
        solver: backend name, see :func:`available_backends`.
        regularization: eps added to the Hessian diagonal (strict convexity).
        feasibility_tol: accepted row violation of a backend's result [N, Nm];
            a larger violation counts as a failed solve (FALLBACK).  Default:
            the backend's ``default_feasibility_tol`` (1e-6 for the exact
            active-set backends, 1e-4 for OSQP).
        solver_options: keyword options for the backend factory.

    Per tick: :meth:`update` (fills preallocated arrays in place), then
    :meth:`solve`.  Sizes: ``n_var = 6 n_ee``; rows: ``sum(rows_per_ee)``
    contact rows (lb = -inf unless ``lb_contact`` is given) followed by ``n_joints``
    two-sided torque rows.
    """

    def __init__(self, n_ee: int, rows_per_ee: Sequence[int], n_joints: int,
                 solver: str = "daqp", regularization: float = 1e-8, *,
                 feasibility_tol: float | None = None,
                 solver_options: dict[str, Any] | None = None) -> None:
        if int(n_ee) < 1:
            raise InvalidQPInput(f"n_ee must be >= 1, got {n_ee}")
        rows = [int(r) for r in rows_per_ee]
        if len(rows) != int(n_ee) or any(r < 0 for r in rows):
            raise InvalidQPInput(f"rows_per_ee {list(rows_per_ee)} must give n_ee={n_ee} counts >= 0")
        if int(n_joints) < 0:
            raise InvalidQPInput(f"n_joints must be >= 0, got {n_joints}")
        if not (regularization >= 0.0 and math.isfinite(regularization)):
            raise InvalidQPInput(f"regularization must be finite and >= 0, got {regularization}")
        self.n_ee = int(n_ee)
        self.rows_per_ee = tuple(rows)
        self.n_joints = int(n_joints)
        self.n_var = 6 * self.n_ee
        self.n_contact_rows = sum(rows)
        self.n_rows = self.n_contact_rows + self.n_joints
        self.regularization = float(regularization)
        self.solver_name = solver
        self._solver_options = dict(solver_options or {})
        self._backend = make_backend(solver, **self._solver_options)
        if feasibility_tol is None:
            feasibility_tol = getattr(self._backend, "default_feasibility_tol", 1e-6)
        self.feasibility_tol = float(feasibility_tol)
        self._backend_ready = False

        nv, nr, mc, psi = self.n_var, self.n_rows, self.n_contact_rows, self.n_ee
        # QP data handed to the backend: min 1/2 x'Hx + f'x, lb <= A x <= ub.
        self.H = np.zeros((nv, nv))
        self.f = np.zeros(nv)
        self.A = np.zeros((nr, nv))
        self.lb = np.full(nr, -np.inf)
        self.ub = np.full(nr, np.inf)
        # Caller data (copies), kept for inspection / cost evaluation.
        self.AdT = np.zeros((6, nv))
        self.F_c_des = np.zeros(6)
        self.F_ref = np.zeros(nv)
        self.support = np.zeros(psi, dtype=bool)
        self._q_diag = np.zeros(nv)
        self._q_blocks = np.zeros((psi, 6, 6))
        self._q_is_diag = True
        self._qc_diag = np.zeros(6)
        self._qc_full = np.zeros((6, 6))
        self._qc_is_diag = True
        # Work buffers and views, so that update() does not allocate arrays.
        self._sqrt_qc = np.zeros(6)
        self._B = np.zeros((6, nv))
        self._Htmp = np.zeros((nv, nv))
        self._w6 = np.zeros(6)
        self._tv = np.zeros(nv)
        starts = np.concatenate([[0], np.cumsum(rows)]).astype(int)
        self._row_slices = [slice(int(starts[i]), int(starts[i + 1])) for i in range(psi)]
        # flat indices of the block-diagonal contact rows inside A: stacked
        # (sum m_i, 6) rows are scattered with one np.put per tick
        self._A_contact_idx = np.concatenate(
            [(np.arange(int(starts[i]), int(starts[i + 1]))[:, None] * nv
              + 6 * i + np.arange(6)[None, :]).ravel() for i in range(psi)]
        ).astype(np.intp) if mc else np.zeros(0, dtype=np.intp)
        self._lb_contact_set = False
        self._Ax = np.zeros(nr)
        self._viol = np.zeros(nr)
        self._ee_of_row = np.repeat(np.arange(psi), rows).astype(np.int64)
        self._last_F = np.zeros(nv)
        self._has_last = False
        self._updated = False
        self._valid = False
        self.n_fallbacks = 0
        self._bind_views()

    def _bind_views(self) -> None:
        """Views on H, A, lb, ub, F_ref and the work buffers (blocks per end-effector, the
        contact and torque-limit rows). Pickling copies views apart from their base, so
        :meth:`__setstate__` binds them again."""
        psi, nv, mc = self.n_ee, self.n_var, self.n_contact_rows
        self._sqrt_qc_col = self._sqrt_qc.reshape(6, 1)
        self._tv3 = self._tv.reshape(psi, 6, 1)
        self._Fref3 = self.F_ref.reshape(psi, 6, 1)
        self._H_diag = self.H.reshape(-1)[:: nv + 1]
        self._H_blocks = [self.H[6 * i:6 * i + 6, 6 * i:6 * i + 6] for i in range(psi)]
        self._A_blocks = [self.A[self._row_slices[i], 6 * i:6 * i + 6] for i in range(psi)]
        self._ub_blocks = [self.ub[s] for s in self._row_slices]
        self._lb_blocks = [self.lb[s] for s in self._row_slices]
        self._ub_contact = self.ub[:mc]
        self._lb_contact = self.lb[:mc]
        self._A_tau = self.A[mc:, :]
        self._lb_tau = self.lb[mc:]
        self._ub_tau = self.ub[mc:]

    def __setstate__(self, state: dict) -> None:
        self.__dict__.update(state)
        self._bind_views()  # the unpickled views are copies: bind them to the buffers again

    # ------------------------------------------------------------------ update
    def update(self, AdT: np.ndarray, F_c_des: np.ndarray, F_ref: np.ndarray,
               weights: np.ndarray, Q_c: np.ndarray, A_contact: Any,
               b_contact: Any, support: Any, JT: np.ndarray | None = None,
               tau_max: np.ndarray | None = None, lb_contact: np.ndarray | None = None,
               check: bool = True) -> None:
        """Load one tick's data (in place into the preallocated arrays).

        Args:
            AdT: (6, 6 psi) contact map Ad^T (see module docstring).
            F_c_des: (6,) required CoM wrench ``m g0 + F_c_cpl (+ F_ff)`` [N, Nm].
            F_ref: (6 psi,) reference wrench per end-effector: support
                ``F_def (- F_sup_cpl, 6.107)``, interaction ``F_def - F_int_cpl`` (6.12);
                F_cpl as applied by the robot (module docstring).
            weights: Q of (6.108): (6 psi,) diagonal or (psi, 6, 6) blocks.
            Q_c: (6,) diagonal or (6, 6) weight of the CoM residuum.
            A_contact: world-frame contact rows, stacked (sum m_i, 6), or a
                sequence of psi arrays (m_i, 6).
            b_contact: matching (sum m_i,) or sequence of (m_i,); +inf allowed.
            support: (psi,) bool; False switches the rows of that ee off (b -> inf).
            JT: (n, 6 psi) J'^T; required when n_joints > 0.
            tau_max: (n,) torque limits >= 0 [Nm]; +inf allowed.
            lb_contact: optional stacked (sum m_i,) lower bounds of the contact rows
                (two-sided rows ``lb <= A F <= b``, e.g. equalities with lb = b; see
                ``ContactModel.world_qp_rows``); default -inf (one-sided ``A F <= b``).
            check: validate shapes and signs of the inputs (default). A controller
                that hands over its own preallocated arrays of the right shapes may
                pass False; the finiteness of the assembled data is checked always.

        Raises:
            InvalidQPInput: a shape does not fit or an entry is NaN / invalid.
                Shapes and signs are checked before anything is written;
                finiteness on the assembled H, f, A, ub.  After a raise the QP
                is marked invalid and ``solve()`` returns FALLBACK (last
                solution) until the next successful ``update()``.
        """
        psi, nv, n = self.n_ee, self.n_var, self.n_joints
        # Failing validation leaves the QP marked invalid: solve() then
        # returns FALLBACK until the next successful update().
        self._valid = False
        if not check:
            A_list = b_list = None
            Ac, bc, lbc = A_contact, b_contact, lb_contact
            self._assemble(AdT, F_c_des, F_ref, weights, Q_c, Ac, bc, lbc, lb_contact, support, JT, tau_max,
                           A_list, b_list)
            return
        # ---- shapes (before anything is written)
        AdT = _as_float_array("AdT", AdT)
        _check_shape("AdT", AdT, (6, nv))
        F_c_des = _as_float_array("F_c_des", F_c_des)
        _check_shape("F_c_des", F_c_des, (6,))
        F_ref = _as_float_array("F_ref", F_ref)
        _check_shape("F_ref", F_ref, (nv,))
        weights = _as_float_array("weights", weights)
        _check_shape("weights", weights, (nv,), (psi, 6, 6))
        Q_c = _as_float_array("Q_c", Q_c)
        _check_shape("Q_c", Q_c, (6,), (6, 6))
        support = np.asarray(support)
        _check_shape("support", support, (psi,))
        if n > 0:
            if JT is None or tau_max is None:
                raise InvalidQPInput("JT and tau_max are required when n_joints > 0")
            JT = _as_float_array("JT", JT)
            _check_shape("JT", JT, (n, nv))
            tau_max = _as_float_array("tau_max", tau_max)
            _check_shape("tau_max", tau_max, (n,))
        if isinstance(A_contact, (list, tuple)):
            if len(A_contact) != psi or not isinstance(b_contact, (list, tuple)) \
                    or len(b_contact) != psi:
                raise InvalidQPInput("A_contact/b_contact sequences must have psi entries")
            A_list = []
            b_list = []
            for i in range(psi):
                Ai = _as_float_array(f"A_contact[{i}]", A_contact[i])
                bi = _as_float_array(f"b_contact[{i}]", b_contact[i])
                _check_shape(f"A_contact[{i}]", Ai, (self.rows_per_ee[i], 6))
                _check_shape(f"b_contact[{i}]", bi, (self.rows_per_ee[i],))
                A_list.append(Ai)
                b_list.append(bi)
        else:
            Ac = _as_float_array("A_contact", A_contact)
            bc = _as_float_array("b_contact", b_contact)
            _check_shape("A_contact", Ac, (self.n_contact_rows, 6))
            _check_shape("b_contact", bc, (self.n_contact_rows,))
            A_list = b_list = None
        if lb_contact is not None:
            if A_list is not None:
                raise InvalidQPInput("lb_contact needs the stacked A_contact/b_contact form")
            lbc = _as_float_array("lb_contact", lb_contact)
            _check_shape("lb_contact", lbc, (self.n_contact_rows,))
            if np.isnan(lbc).any() or (lbc > bc).any():
                raise InvalidQPInput("lb_contact: NaN or above b_contact")
        # ---- sign conditions (cheap reductions)
        if weights.ndim == 1 and not weights.min() >= 0.0:
            raise InvalidQPInput("weights: diagonal weights must be >= 0 (no NaN)")
        if Q_c.ndim == 1 and not Q_c.min() >= 0.0:
            raise InvalidQPInput("Q_c: diagonal weights must be >= 0 (no NaN)")
        if n > 0 and not tau_max.min() >= 0.0:
            raise InvalidQPInput("tau_max: must be >= 0 (inf allowed), no NaN")
        if lb_contact is None:
            lbc = None
        self._assemble(AdT, F_c_des, F_ref, weights, Q_c, Ac if A_list is None else None,
                       bc if A_list is None else None, lbc, lb_contact, support, JT, tau_max, A_list, b_list)

    def _assemble(self, AdT, F_c_des, F_ref, weights, Q_c, Ac, bc, lbc, lb_contact, support, JT, tau_max,
                  A_list, b_list) -> None:
        """Write H, f, A, lb, ub from validated inputs (see :meth:`update`)."""
        psi, n = self.n_ee, self.n_joints
        if A_list is None and n > 0 and weights.ndim == 1 and Q_c.ndim == 1:  # the tick: one kernel
            has_lbc = lbc is not None
            ok = _assemble_diagonal(AdT, F_c_des, F_ref, weights, Q_c, self.regularization, Ac, bc,
                                    lbc if has_lbc else bc, has_lbc, support.astype(bool, copy=False),
                                    self._ee_of_row, JT, tau_max, self.AdT, self.F_c_des, self.F_ref,
                                    self._q_diag, self._qc_diag, self.support, self.H, self.f, self.A,
                                    self.lb, self.ub)
            self._q_is_diag = self._qc_is_diag = True
            self._lb_contact_set = has_lbc
            if not ok:
                self._raise_non_finite(AdT=AdT, F_c_des=F_c_des, F_ref=F_ref, weights=weights, Q_c=Q_c,
                                       A_contact=[Ac[sl] for sl in self._row_slices],
                                       b_contact=[bc[sl] for sl in self._row_slices], JT=JT, tau_max=tau_max)
            self._updated = True
            self._valid = True
            return
        # ---- store caller data
        np.copyto(self.AdT, AdT)
        np.copyto(self.F_c_des, F_c_des)
        np.copyto(self.F_ref, F_ref)
        np.copyto(self.support, support.astype(bool, copy=False))
        self._q_is_diag = weights.ndim == 1
        if self._q_is_diag:
            np.copyto(self._q_diag, weights)
        else:  # only the symmetric part of a block enters the cost
            np.add(weights, weights.transpose(0, 2, 1), out=self._q_blocks)
            self._q_blocks *= 0.5
        self._qc_is_diag = Q_c.ndim == 1
        if self._qc_is_diag:
            np.copyto(self._qc_diag, Q_c)
        else:
            np.add(Q_c, Q_c.T, out=self._qc_full)
            self._qc_full *= 0.5

        # ---- Hessian H = Ad Q_c Ad^T + Q + eps I
        if self._qc_is_diag:
            np.sqrt(self._qc_diag, out=self._sqrt_qc)
            np.multiply(self.AdT, self._sqrt_qc_col, out=self._B)
            np.matmul(self._B.T, self._B, out=self.H)
        else:
            np.matmul(self._qc_full, self.AdT, out=self._B)
            np.matmul(self.AdT.T, self._B, out=self._Htmp)
            np.add(self._Htmp, self._Htmp.T, out=self.H)
            self.H *= 0.5
        if self._q_is_diag:
            np.add(self._H_diag, self._q_diag, out=self._H_diag)
        else:
            for i in range(psi):
                np.add(self._H_blocks[i], self._q_blocks[i], out=self._H_blocks[i])
        if self.regularization:
            self._H_diag += self.regularization

        # ---- gradient f = -(Ad Q_c F_c_des + Q F_ref)
        if self._qc_is_diag:
            np.multiply(self._qc_diag, self.F_c_des, out=self._w6)
        else:
            np.matmul(self._qc_full, self.F_c_des, out=self._w6)
        np.matmul(self.AdT.T, self._w6, out=self.f)
        if self._q_is_diag:
            np.multiply(self._q_diag, self.F_ref, out=self._tv)
        else:
            np.matmul(self._q_blocks, self._Fref3, out=self._tv3)
        np.add(self.f, self._tv, out=self.f)
        np.negative(self.f, out=self.f)

        # ---- rows: contact model (6.111) and torque limits (6.112)
        if lb_contact is None and self._lb_contact_set:  # one-sided rows (stacked or list form):
            self._lb_contact.fill(-np.inf)  # drop the lower bounds of an earlier update
            self._lb_contact_set = False
        if A_list is None:  # stacked input
            np.put(self.A, self._A_contact_idx, Ac)
            np.copyto(self._ub_contact, bc)
            if lb_contact is not None:
                np.copyto(self._lb_contact, lbc)
                self._lb_contact_set = True
            if not self.support.all():
                for i in range(psi):
                    if not self.support[i]:
                        self._ub_blocks[i].fill(np.inf)  # b_i -> inf (6.7.2)
                        self._lb_blocks[i].fill(-np.inf)
        else:
            for i in range(psi):
                if not self.rows_per_ee[i]:
                    continue
                np.copyto(self._A_blocks[i], A_list[i])
                if self.support[i]:
                    np.copyto(self._ub_blocks[i], b_list[i])
                else:
                    self._ub_blocks[i].fill(np.inf)
        if n > 0:
            np.copyto(self._A_tau, JT)
            np.copyto(self._ub_tau, tau_max)
            np.negative(self._ub_tau, out=self._lb_tau)

        # ---- finiteness, checked on the assembled data (4 reductions per
        # tick); the slow per-input check only runs to name the culprit.
        bad_ub = self.ub.sum()  # +inf allowed; NaN or -inf is not
        if not (math.isfinite(self.H.sum()) and math.isfinite(self.f.sum())
                and math.isfinite(self.A.sum())) or math.isnan(bad_ub) or bad_ub == -math.inf:
            if A_list is None:
                A_list = [Ac[sl] for sl in self._row_slices]
                b_list = [bc[sl] for sl in self._row_slices]
            self._raise_non_finite(AdT=AdT, F_c_des=F_c_des, F_ref=F_ref, weights=weights,
                                   Q_c=Q_c, A_contact=A_list, b_contact=b_list, JT=JT,
                                   tau_max=tau_max)
        self._updated = True
        self._valid = True

    @staticmethod
    def _raise_non_finite(**inputs: Any) -> None:
        for name, value in inputs.items():
            if value is None:
                continue
            parts = value if isinstance(value, list) else [value]
            for k, arr in enumerate(parts):
                label = f"{name} (ee {k})" if isinstance(value, list) else name
                if name in ("b_contact", "tau_max"):
                    if np.isnan(arr).any() or np.isneginf(arr).any():
                        raise InvalidQPInput(f"{label}: contains NaN or -inf")
                elif not np.isfinite(arr).all():
                    raise InvalidQPInput(f"{label}: contains NaN or inf")
        raise InvalidQPInput("QP data not finite (overflow of large inputs?)")

    # ------------------------------------------------------------------- solve
    def solve(self) -> QPSolution:
        """Solve the current problem; never raises because of the solver."""
        if not self._updated:
            raise QPNotReady("call update() before solve()")
        t0 = time.perf_counter()
        if not self._valid:  # the last update() raised: do not solve stale data
            self.n_fallbacks += 1
            F = self._last_F.copy() if self._has_last else self.unconstrained_solution()
            return QPSolution(F=F, status=QPStatus.FALLBACK,
                              solve_time_s=time.perf_counter() - t0, iterations=None,
                              n_fallbacks=self.n_fallbacks, backend_status="invalid update")
        x = None
        ok = False
        backend = self._backend
        try:
            if not self._backend_ready:
                backend.setup(self.H, self.f, self.A, self.lb, self.ub)
                self._backend_ready = True
            else:
                backend.update(self.H, self.f, self.A, self.lb, self.ub)
            x, ok = backend.solve()
        except Exception as exc:  # noqa: BLE001 - the control loop must go on
            ok = False
            self._backend_ready = False  # set the backend up afresh next tick
            backend.status = f"exception: {exc!r}"
        max_viol = float("nan")
        if x is not None and x.shape == (self.n_var,):
            # the violation (NaN for a non-finite x); x kept as the last solution if ok
            max_viol = float(_accept_solution(self.A, np.asarray(x, dtype=float), self.lb, self.ub,
                                              self.feasibility_tol, ok, self._last_F))
            ok = ok and max_viol <= self.feasibility_tol
        else:
            ok = False
        if ok:
            self._has_last = True
            status = QPStatus.OPTIMAL
            F = x
        else:
            self.n_fallbacks += 1
            status = QPStatus.FALLBACK
            F = self._last_F.copy() if self._has_last else self.unconstrained_solution()
        dt = time.perf_counter() - t0
        return QPSolution(F=F, status=status, solve_time_s=dt,
                          iterations=getattr(backend, "iterations", None),
                          n_fallbacks=self.n_fallbacks,
                          backend_status=getattr(backend, "status", None),
                          max_violation=max_viol)

    # --------------------------------------------------------------- utilities
    def max_violation(self, F: np.ndarray) -> float:
        """max over rows of ``max(A F - ub, lb - A F)`` for the current data (NaN if F
        is not finite)."""
        return float(_max_violation(self.A, np.asarray(F, dtype=float), self.lb, self.ub))

    def unconstrained_solution(self) -> np.ndarray:
        """Weighted least-squares minimiser of the cost without any rows."""
        try:
            x = np.linalg.solve(self.H, -self.f)
            if math.isfinite(float(np.sum(x))):
                return x
        except np.linalg.LinAlgError:
            pass
        x = np.linalg.lstsq(self.H, -self.f, rcond=None)[0]
        if math.isfinite(float(np.sum(x))):
            return x
        return self.F_ref.copy()

    def cost(self, F: np.ndarray) -> float:
        """Value of (6.108) incl. the regularisation for the current data."""
        F = np.asarray(F, dtype=float)
        dc = self.AdT @ F - self.F_c_des
        d = F - self.F_ref
        Qc = np.diag(self._qc_diag) if self._qc_is_diag else self._qc_full
        Q = np.diag(self._q_diag) if self._q_is_diag else _weight_matrix(self._q_blocks, self.n_var)
        return float(0.5 * dc @ Qc @ dc + 0.5 * d @ Q @ d
                     + 0.5 * self.regularization * F @ F)

    @property
    def backend(self) -> QPBackend:
        return self._backend

    def reset(self) -> None:
        """Forget the warm start, the last solution and the fallback counter."""
        self._backend = make_backend(self.solver_name, **self._solver_options)
        self._backend_ready = False
        self._has_last = False
        self.n_fallbacks = 0
