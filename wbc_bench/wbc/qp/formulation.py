"""The fixed-size wrench-distribution cQP (6.108)-(6.112): :class:`WrenchDistributionQP`."""

from __future__ import annotations

import math
import time
from typing import Any, Sequence

import numpy as np

from wbc_bench.jit import kernel
from wbc_bench.wbc.qp.analytic import _as_float_array, _check_shape, _weight_matrix
from wbc_bench.wbc.qp.backends import make_backend
from wbc_bench.wbc.qp.types import InvalidQPInput, QPBackend, QPNotReady, QPSolution, QPStatus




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
        self.n_ls_fallbacks = 0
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
            F = self._fallback()
            return QPSolution(F=F, status=QPStatus.FALLBACK,
                              solve_time_s=time.perf_counter() - t0, iterations=None,
                              n_fallbacks=self.n_fallbacks, backend_status="invalid update",
                              n_ls_fallbacks=self.n_ls_fallbacks)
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
            status = QPStatus.FALLBACK
            F = self._fallback()
        dt = time.perf_counter() - t0
        return QPSolution(F=F, status=status, solve_time_s=dt,
                          iterations=getattr(backend, "iterations", None),
                          n_fallbacks=self.n_fallbacks,
                          backend_status=getattr(backend, "status", None),
                          max_violation=max_viol, n_ls_fallbacks=self.n_ls_fallbacks)

    def _fallback(self) -> np.ndarray:
        """The wrenches of a failed solve, counted: the last optimal solution, or (none
        yet) the unconstrained weighted least-squares one (counted apart as well)."""
        self.n_fallbacks += 1
        if self._has_last:
            return self._last_F.copy()
        self.n_ls_fallbacks += 1
        return self.unconstrained_solution()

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
        """Forget the warm start, the last solution and the fallback counters."""
        self._backend = make_backend(self.solver_name, **self._solver_options)
        self._backend_ready = False
        self._has_last = False
        self.n_fallbacks = 0
        self.n_ls_fallbacks = 0
