"""The daqp backend of the wrench-distribution cQP (see :mod:`wbc_bench.wbc.qp`)."""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from wbc_bench.jit import kernel

try:  # import guards: a backend whose package is missing is simply not offered
    import daqp as _daqp
except ImportError:  # pragma: no cover - depends on the environment
    _daqp = None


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


