"""The OSQP backend of the wrench-distribution cQP (see :mod:`wbc_bench.wbc.qp`)."""

from __future__ import annotations

from typing import Any

import numpy as np


try:
    import osqp as _osqp
    import scipy.sparse as _sparse
except ImportError:  # pragma: no cover
    _osqp = None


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


