"""The quadprog backend of the wrench-distribution cQP (see :mod:`wbc_bench.wbc.qp`)."""

from __future__ import annotations

from typing import Any, Callable

import numpy as np


try:
    import quadprog as _quadprog
except ImportError:  # pragma: no cover
    _quadprog = None
from wbc_bench.wbc.qp.types import QPBackend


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


