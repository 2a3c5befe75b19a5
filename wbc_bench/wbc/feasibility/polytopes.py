"""Polyhedra numerics of thesis 3.6: H- and V-representations, the conversions (pycddlib and Qhull), Minkowski sums."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Iterable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wbc_bench.wbc.contacts import ContactModel


Array = NDArray[np.float64]
Contact = tuple[ContactModel, ArrayLike, ArrayLike]

#: Standard gravity used for the static wrench m g0 (same value as wrench_qp.G0).
GRAVITY = 9.81



# --------------------------------------------------------------------------- errors
class FeasibilityError(Exception):
    """Base class of the errors of this module."""


class EmptyPolyhedron(FeasibilityError, ValueError):
    """A polyhedron (a contact model, or the intersection of (3.53)) is empty."""


class NumericalFailure(FeasibilityError, RuntimeError):
    """No variant of the floating-point cdd conversion passed verification."""


def _cdd() -> Any:
    """Import pycddlib lazily (it is an optional dependency)."""
    try:
        import cdd  # noqa: PLC0415
    except ImportError as exc:  # pragma: no cover - depends on the environment
        raise ImportError(
            "wbc_bench.wbc.feasibility needs pycddlib (>= 3.0): install the extra "
            "`pip install 'wbc-bench[feasibility]'` (package pycddlib-standalone)"
        ) from exc
    if not hasattr(cdd, "polyhedron_from_matrix"):  # pragma: no cover
        raise ImportError(
            "wbc_bench.wbc.feasibility needs the pycddlib 3.x API (cdd.polyhedron_from_matrix); "
            "install `pip install 'wbc-bench[feasibility]'`"
        )
    return cdd


# --------------------------------------------------------------- representations
@dataclass(frozen=True)
class VRepresentation:
    """``conv(points) + cone(rays) + span(lines)``, Definition 3.7 / (3.47).

    Attributes:
        points: (k, d) finite generators (vertices once pruned).
        rays: (r, d) ray directions (extreme rays once pruned; unit norm).
        lines: (l, d) lineality directions (none for the contact models here).
    """

    points: Array
    rays: Array
    lines: Array

    @property
    def dim(self) -> int:
        return self.points.shape[1]

    @property
    def is_empty(self) -> bool:
        return self.points.shape[0] == 0

    def transformed(self, T: Array) -> "VRepresentation":
        """Image under the linear map ``T`` (d', d): generators map to generators."""
        return VRepresentation(self.points @ T.T, _unit_rows(self.rays @ T.T),
                               _unit_rows(self.lines @ T.T))

    def contains(self, x: ArrayLike, tol: float = 1e-7) -> bool:
        """Membership by a feasibility LP (scipy HiGHS); for checks, not for loops."""
        return _vrep_contains_lp(self, np.asarray(x, dtype=float), tol)


@dataclass(frozen=True)
class HRepresentation:
    """``{x : A x <= b, A_eq x = b_eq}``, Definition 3.6 / (3.46); rows of unit norm."""

    A: Array
    b: Array
    A_eq: Array
    b_eq: Array

    @property
    def dim(self) -> int:
        return self.A.shape[1]


def _unit_rows(M: Array) -> Array:
    if M.shape[0] == 0:
        return M
    n = np.linalg.norm(M, axis=1, keepdims=True)
    keep = n[:, 0] > 1e-12
    return M[keep] / n[keep]


def _split_generators(arr: Array, lin: Iterable[int], d: int) -> VRepresentation:
    """cdd generator rows ``[t, v]`` -> points (t = 1), rays (t = 0), lines (lin_set)."""
    arr = np.asarray(arr, dtype=float).reshape(-1, d + 1)
    lin = set(lin)
    is_line = np.zeros(arr.shape[0], dtype=bool)
    is_line[list(lin)] = True
    # Floating-point cdd returns rays with t ~ 1e-15 instead of 0.
    is_point = (arr[:, 0] > 1e-9) & ~is_line
    pts = arr[is_point, 1:] / arr[is_point, :1]
    rays = _unit_rows(arr[~is_point & ~is_line, 1:])
    lines = _unit_rows(arr[is_line, 1:])
    return VRepresentation(pts, rays, lines)


def _generator_array(v: VRepresentation, scale: Array | None = None,
                     normalize: bool = False) -> tuple[Array, set[int]]:
    P, R, L = v.points, v.rays, v.lines
    if scale is not None:
        P, R, L = P * scale, R * scale, L * scale
    arr = np.vstack([
        np.hstack([np.ones((P.shape[0], 1)), P]),
        np.hstack([np.zeros((R.shape[0], 1)), R]),
        np.hstack([np.zeros((L.shape[0], 1)), L]),
    ])
    if normalize:  # a positive scaling of a homogeneous generator changes nothing
        arr = arr / np.linalg.norm(arr, axis=1, keepdims=True)
    lin = set(range(P.shape[0] + R.shape[0], arr.shape[0]))
    return arr, lin


def _hrep_from_cdd(mat: Any, d: int, scale: Array | None = None) -> HRepresentation:
    """cdd inequality rows ``[b, -A]`` (``b - A x >= 0``) -> unit-norm ``A x <= b``."""
    arr = np.asarray(mat.array, dtype=float).reshape(-1, d + 1)
    lin = np.zeros(arr.shape[0], dtype=bool)
    lin[list(mat.lin_set)] = True
    b = arr[:, 0].copy()
    A = -arr[:, 1:]
    if scale is not None:  # rows found for scaled coordinates x_s = scale * x
        A = A * scale
    n = np.linalg.norm(A, axis=1)
    triv = n <= 1e-12  # the "1 >= 0" row cdd emits for unbounded polyhedra
    if np.any(triv & ((b < -1e-9) | (lin & (np.abs(b) > 1e-9)))):
        raise EmptyPolyhedron("cdd returned an infeasible row 0 <= b < 0")
    keep = ~triv
    A = A[keep] / n[keep, None]
    b = b[keep] / n[keep]
    lin = lin[keep]
    return HRepresentation(A[~lin], b[~lin], A[lin], b[lin])


def h_to_v(A: ArrayLike, b: ArrayLike, A_eq: ArrayLike | None = None,
           b_eq: ArrayLike | None = None) -> VRepresentation:
    """Minkowski-Weyl (Theorem 3.1), ``H -> V`` with cdd's double description.

    A homogeneous system (all ``b = 0``, no equalities with ``b_eq != 0``) is a
    cone; cdd then omits its apex, which is added back here.

    Raises:
        EmptyPolyhedron: the inequalities have no solution.
    """
    cdd = _cdd()
    A = np.atleast_2d(np.asarray(A, dtype=float))
    b = np.asarray(b, dtype=float).reshape(-1)
    d = A.shape[1]
    A_eq = np.zeros((0, d)) if A_eq is None else np.atleast_2d(np.asarray(A_eq, dtype=float))
    b_eq = np.zeros(0) if b_eq is None else np.asarray(b_eq, dtype=float).reshape(-1)
    arr = np.vstack([np.hstack([b[:, None], -A]), np.hstack([b_eq[:, None], -A_eq])])
    lin = set(range(A.shape[0], arr.shape[0]))
    mat = cdd.matrix_from_array(arr, lin_set=lin, rep_type=cdd.RepType.INEQUALITY)
    gen = cdd.copy_generators(cdd.polyhedron_from_matrix(mat))
    v = _split_generators(gen.array, gen.lin_set, d)
    if v.is_empty:
        # cdd returns no point only for an empty set or a homogeneous system
        # (a cone, whose apex it omits): the origin is feasible in the latter.
        if np.all(b >= 0.0) and np.all(b_eq == 0.0):
            v = VRepresentation(np.zeros((1, d)), v.rays, v.lines)
        else:
            raise EmptyPolyhedron("the inequalities A x <= b have no solution")
    # Verify (all generators satisfy the rows).
    tol = 1e-7 * max(1.0, float(np.abs(v.points).max(initial=0.0)))
    nA = np.linalg.norm(A, axis=1)
    if A.shape[0] and (np.any(A @ v.points.T - b[:, None] > tol * (1 + nA[:, None]))
                       or np.any(A @ v.rays.T > 1e-7 * (1 + nA[:, None]))):
        raise NumericalFailure("cdd H -> V returned generators violating the rows")
    return v


#: V -> H variants tried in turn: (cdd row order, normalise the generator rows,
#: factor on the torque coordinates).  Floating-point cdd results depend on them.
_DD_VARIANTS: tuple[tuple[str | None, bool, float], ...] = (
    (None, True, 1.0),
    ("LEX_MIN", True, 1.0),
    ("MAX_INDEX", True, 1.0),
    (None, True, 10.0),
    ("MIN_INDEX", True, 1.0),
    ("LEX_MAX", True, 10.0),
    (None, False, 1.0),
    ("MAX_CUTOFF", True, 1.0),
    ("RANDOM_ROW", True, 1.0),
)
#: Row orders of the H -> V conversion used to verify a V -> H result.
_HV_ORDERS: tuple[str | None, ...] = ("LEX_MIN", None, "MAX_INDEX", "MIN_INDEX", "LEX_MAX")


def _col_scale(d: int, torque_scale: float) -> Array | None:
    if torque_scale == 1.0 or d != 6:
        return None
    return np.array([1.0, 1.0, 1.0, torque_scale, torque_scale, torque_scale])


def _match_rows(X: Array, Y: Array, atol: float) -> bool:
    """Every row of X is within atol of some row of Y."""
    if X.shape[0] == 0:
        return True
    if Y.shape[0] == 0:
        return False
    d2 = ((X[:, None, :] - Y[None, :, :]) ** 2).sum(-1)
    return bool(np.all(np.sqrt(d2.min(axis=1)) <= atol))


def _vrep_contains_lp(v: VRepresentation, x: Array, tol: float) -> bool:
    from scipy.optimize import linprog  # noqa: PLC0415

    k, r, l_ = v.points.shape[0], v.rays.shape[0], v.lines.shape[0]
    if k == 0:
        return False
    G = np.vstack([v.points, v.rays, v.lines]).T
    A_eq = np.vstack([G, np.r_[np.ones(k), np.zeros(r + l_)][None]])
    b_eq = np.r_[x, 1.0]
    bounds = [(0, None)] * (k + r) + [(None, None)] * l_
    res = linprog(np.zeros(k + r + l_), A_eq=A_eq, b_eq=b_eq, bounds=bounds, method="highs",
                  options={"primal_feasibility_tolerance": tol})
    return res.status == 0


def _scale_of(v: VRepresentation) -> float:
    return max(1.0, float(np.abs(v.points).max(initial=0.0)))


def _satisfies(h: HRepresentation, v: VRepresentation) -> bool:
    """Every generator of ``v`` satisfies the rows of ``h`` (P_V subset of P_H)."""
    tol = 1e-7 * _scale_of(v)
    D = np.vstack([v.rays, v.lines])
    if h.A.shape[0]:
        if (h.A @ v.points.T - h.b[:, None]).max() > tol:
            return False
        if v.rays.shape[0] and (h.A @ v.rays.T).max() > 1e-7:
            return False
        if v.lines.shape[0] and np.abs(h.A @ v.lines.T).max() > 1e-7:
            return False
    if h.A_eq.shape[0]:
        if np.abs(h.A_eq @ v.points.T - h.b_eq[:, None]).max() > tol:
            return False
        if D.shape[0] and np.abs(h.A_eq @ D.T).max() > 1e-7:
            return False
    return True


def _extreme_generators(h: HRepresentation, v: VRepresentation) -> VRepresentation:
    """The points of ``v`` that are vertices of ``P_H`` and the rays that are extreme rays.

    Incidence test: a point is a vertex iff its tight rows (with the
    equalities) have rank d; a ray is extreme iff the rows with ``a r = 0``
    have rank d - 1 (pointed ``P``, no lines).  Loose tolerances only risk
    keeping a redundant generator, never dropping a vertex.
    """
    d = v.dim
    tol = 1e-6 * _scale_of(v)
    E = h.A_eq

    def rank_ok(tight: NDArray[np.bool_], need: int) -> bool:
        M = np.vstack([h.A[tight], E])
        return M.shape[0] >= need and np.linalg.matrix_rank(M, tol=1e-9) >= need

    s = np.abs(h.A @ v.points.T - h.b[:, None]) if h.A.shape[0] else np.zeros((0, v.points.shape[0]))
    pts = [j for j in range(v.points.shape[0]) if rank_ok(s[:, j] <= tol, d)]
    sr = np.abs(h.A @ v.rays.T) if h.A.shape[0] else np.zeros((0, v.rays.shape[0]))
    rays = [j for j in range(v.rays.shape[0]) if rank_ok(sr[:, j] <= 1e-6, d - 1)]
    P = _dedupe(v.points[pts], 1e-8 * _scale_of(v))
    return VRepresentation(P, _dedupe(v.rays[rays], 1e-8), v.lines)


def _cdd_v_to_h(v: VRepresentation, variant: tuple[str | None, bool, float]) -> HRepresentation:
    cdd = _cdd()
    order, normalize, tscale = variant
    scale = _col_scale(v.dim, tscale)
    arr, lin = _generator_array(v, scale, normalize)
    mat = cdd.matrix_from_array(arr, lin_set=lin, rep_type=cdd.RepType.GENERATOR)
    row_order = None if order is None else getattr(cdd.RowOrderType, order)
    hmat = cdd.copy_inequalities(cdd.polyhedron_from_matrix(mat, row_order=row_order))
    if v.lines.shape[0] == 0 and _homogeneous_rank(v) == v.dim + 1:
        # full-dimensional and pointed: the facets by incidence with the generators. cdd's
        # LP-based matrix_canonicalize corrupts the heap (abort) on some nearly degenerate
        # double-description outputs (feet + a hand pushed sideways)
        return _facets_by_incidence(_hrep_from_cdd(hmat, v.dim, scale), v)
    cdd.matrix_canonicalize(hmat)  # redundancy removal, implicit equalities
    return _hrep_from_cdd(hmat, v.dim, scale)


def _homogeneous_generators(v: VRepresentation) -> Array:
    """Generators as rows (1, p) for points, (0, r) for rays."""
    return np.vstack([np.hstack([np.ones((v.points.shape[0], 1)), v.points]),
                      np.hstack([np.zeros((v.rays.shape[0], 1)), v.rays])])


def _homogeneous_rank(v: VRepresentation) -> int:
    """dim P + 1 for P = conv(points) + cone(rays) (no lines)."""
    return int(np.linalg.matrix_rank(_homogeneous_generators(v)))


def _facets_by_incidence(h: HRepresentation, v: VRepresentation) -> HRepresentation:
    """The canonical H-representation of a full-dimensional pointed ``P = conv(points) +
    cone(rays)`` from rows ``h`` that every generator satisfies (a V -> H result): an
    inequality is a facet iff the generators tight on it span a d-dimensional subspace in
    homogeneous coordinates (a face of dimension d - 1); other rows are redundant, and a
    facet found twice is kept once (first occurrence). The incidence tolerances are those
    of :func:`_extreme_generators`."""
    d = v.dim
    tol = 1e-6 * _scale_of(v)
    G = _homogeneous_generators(v)
    A = np.vstack([h.A, h.A_eq, -h.A_eq])  # (a full-dimensional P has no implicit equality)
    b = np.concatenate([h.b, h.b_eq, -h.b_eq])
    k = v.points.shape[0]
    S = np.hstack([b[:, None] - A @ v.points.T, -(A @ v.rays.T)]) if A.shape[0] else np.zeros((0, G.shape[0]))
    lim = np.concatenate([np.full(k, tol), np.full(v.rays.shape[0], 1e-6)])
    keep = [j for j in range(A.shape[0])
            if np.linalg.matrix_rank(G[np.abs(S[j]) <= lim], tol=1e-9) == d]
    A, b = A[keep], b[keep]
    if A.shape[0] > 1:  # duplicates (cdd can emit a facet twice)
        X = np.hstack([A, b[:, None]])
        D = np.sqrt(((X[:, None] - X[None]) ** 2).sum(-1))
        first = ~np.triu(D <= 1e-9 * max(1.0, float(np.abs(b).max())), k=1).any(axis=0)
        A, b = A[first], b[first]
    return HRepresentation(A, b, np.zeros((0, d)), np.zeros(0))


def _cdd_h_to_v(h: HRepresentation, order: str | None) -> VRepresentation:
    cdd = _cdd()
    arr = np.vstack([np.hstack([h.b[:, None], -h.A]), np.hstack([h.b_eq[:, None], -h.A_eq])])
    lin = set(range(h.A.shape[0], arr.shape[0]))
    mat = cdd.matrix_from_array(arr, lin_set=lin, rep_type=cdd.RepType.INEQUALITY)
    row_order = None if order is None else getattr(cdd.RowOrderType, order)
    gen = cdd.copy_generators(cdd.polyhedron_from_matrix(mat, row_order=row_order))
    vs = _split_generators(gen.array, gen.lin_set, h.dim)
    if vs.is_empty and np.all(h.b >= 0.0) and np.all(h.b_eq == 0.0):
        vs = VRepresentation(np.zeros((1, h.dim)), vs.rays, vs.lines)  # apex of a cone
    return vs


def _convert_cdd(v: VRepresentation) -> tuple[HRepresentation, VRepresentation]:
    """Verified ``V -> H`` with cdd only: the H-representation and the minimal V-representation.

    A candidate ``h`` (cdd V -> H, :data:`_DD_VARIANTS`) is accepted when
    (a) every generator of ``v`` satisfies it (``P_V`` in ``P_H``) and (b) the
    vertices/extreme rays cdd finds for ``h`` (H -> V, :data:`_HV_ORDERS`)
    are exactly the generators of ``v`` that pass the incidence test of
    :func:`_extreme_generators` (so ``P_H`` in ``P_V``, and the minimal
    generators are the exact input coordinates).  If nothing verifies, the
    candidates are first reduced with cdd's LP redundancy removal and the
    loop is repeated.
    """
    if v.is_empty:
        raise EmptyPolyhedron("V-representation without points")
    scale = _scale_of(v)
    v = VRepresentation(_dedupe(v.points, 1e-9 * scale), _dedupe(v.rays, 1e-9), v.lines)
    last: Exception | None = None
    attempts = [v]
    for attempt_no in range(2):
        cand = attempts[-1]
        for variant in _DD_VARIANTS:
            try:
                h = _cdd_v_to_h(cand, variant)
            except (RuntimeError, EmptyPolyhedron) as exc:  # "numerical inconsistency"
                last = exc
                continue
            if not _satisfies(h, cand):
                continue
            ext = _extreme_generators(h, cand) if cand.lines.shape[0] == 0 else None
            for order in _HV_ORDERS:
                try:
                    vs = _cdd_h_to_v(h, order)
                except (RuntimeError, EmptyPolyhedron) as exc:
                    last = exc
                    continue
                if ext is not None:
                    if vs.lines.shape[0] == 0 and vs.points.shape[0] == ext.points.shape[0] \
                            and vs.rays.shape[0] == ext.rays.shape[0] \
                            and _match_rows(vs.points, ext.points, 1e-6 * scale) \
                            and _match_rows(ext.points, vs.points, 1e-6 * scale) \
                            and _match_rows(vs.rays, ext.rays, 1e-6) \
                            and _match_rows(ext.rays, vs.rays, 1e-6):
                        return h, ext
                else:  # lineality: generators are not unique, check membership by LP
                    ref = vs.points[0] if vs.points.shape[0] else None
                    if ref is not None and all(_vrep_contains_lp(cand, p, 1e-7) for p in vs.points) \
                            and all(_vrep_contains_lp(cand, ref + scale * r, 1e-7)
                                    for r in np.vstack([vs.rays, vs.lines, -vs.lines])):
                        return h, cand
        if attempt_no == 0:
            try:
                attempts.append(_prune_lp(cand))
            except RuntimeError as exc:
                last = exc
                break
    raise NumericalFailure(
        f"cdd V -> H did not verify for any variant ({v.points.shape[0]} points, "
        f"{v.rays.shape[0]} rays); last error: {last!r}"
    )


#: Above this many generators the cdd cross-check of a qhull result is skipped
#: (cdd's floating-point double description takes seconds there and fails).
_CDD_MAX_GENERATORS = 160


def _interior_direction(Gn: Array) -> Array | None:
    """Unit ``c`` with ``Gn @ c > 0`` for all rows (a pointed cone's interior of the dual)."""
    c = Gn.mean(axis=0)
    nc = np.linalg.norm(c)
    if nc > 1e-12 and (Gn @ (c / nc)).min() > 1e-3:
        return c / nc
    from scipy.optimize import linprog  # noqa: PLC0415

    n, d = Gn.shape
    # max s  s.t.  Gn c >= s,  -1 <= c <= 1
    res = linprog(np.r_[np.zeros(d), -1.0], A_ub=np.hstack([-Gn, np.ones((n, 1))]),
                  b_ub=np.zeros(n), bounds=[(-1, 1)] * d + [(None, 1)], method="highs")
    if res.status != 0 or -res.fun <= 1e-9:
        return None
    c = res.x[:d]
    return c / np.linalg.norm(c)


def _dedupe_rows(A: Array, b: Array, atol: float) -> tuple[Array, Array]:
    X = np.hstack([A, b[:, None]])
    X = X[np.unique(np.round(X / atol), axis=0, return_index=True)[1]]
    if X.shape[0] > 1:
        D = np.sqrt(((X[:, None] - X[None]) ** 2).sum(-1))
        dup = np.triu(D <= atol, k=1).any(axis=0)
        X = X[~dup]
    return X[:, :-1], X[:, -1]


def _qhull_convert(v: VRepresentation) -> tuple[HRepresentation, VRepresentation] | None:
    """``V -> H`` and vertex pruning of a full-dimensional pointed polyhedron with Qhull.

    The generators are homogenised (``(1, p)``, ``(0, r)``), cut by a plane
    ``c^T g = 1`` through the interior of their cone, and the convex hull of the
    cut (a d-polytope) is computed by Qhull (scipy), which merges the
    coplanar facets of degenerate inputs robustly.  A hull facet ``e^T y + e_0
    <= 0`` is the cone facet ``(B e + e_0 c)^T g <= 0``; the facet ``t >= 0`` of
    an unbounded polyhedron (zero ``A`` row) is dropped.  ``None`` if Qhull fails.
    """
    from scipy.spatial import ConvexHull  # noqa: PLC0415

    d = v.dim
    k = v.points.shape[0]
    G = _homogeneous_generators(v)
    Gn = G / np.linalg.norm(G, axis=1, keepdims=True)
    c = _interior_direction(Gn)
    if c is None:
        return None
    Q = Gn / (Gn @ c)[:, None]
    B = np.linalg.svd(np.eye(d + 1) - np.outer(c, c))[0][:, :d]  # basis of c-perp
    X = (Q - c) @ B
    # Qhull's default merging ("Qx Qt") stops with a topology error on some nearly
    # degenerate sums ("wide merge due to dupridge", or a precision error: feet + a
    # point-contact hand, E10); then allow those merges (Q12) or joggle the input (QJ).
    # Each result must contain the generators (before or after its facets are refit
    # through them, _polish_rows), else the next option is tried.
    for options in (None, "Qx Qt Q12", "QJ"):
        try:
            hull = ConvexHull(X) if options is None else ConvexHull(X, qhull_options=options)
        except Exception:  # noqa: BLE001 - scipy.spatial.QhullError and friends
            continue
        E = hull.equations
        N = E[:, :d] @ B.T + E[:, d:] * c[None, :]
        A, b = N[:, 1:], -N[:, 0]
        nA = np.linalg.norm(A, axis=1)
        keep = nA > 1e-9 * np.linalg.norm(N, axis=1)
        A, b = A[keep] / nA[keep, None], b[keep] / nA[keep]
        A, b = _dedupe_rows(A, b, 1e-7 * max(1.0, float(np.abs(b).max(initial=0.0))))
        idx = np.sort(hull.vertices)
        vmin = VRepresentation(v.points[idx[idx < k]], v.rays[idx[idx >= k] - k], v.lines)
        h = HRepresentation(A, b, np.zeros((0, d)), np.zeros(0))
        ok = _satisfies(h, v)
        h = _polish_rows(h, v)
        if not (ok or _satisfies(h, v)):
            continue
        A, b = _dedupe_rows(h.A, h.b, 1e-9 * max(1.0, float(np.abs(h.b).max(initial=0.0))))
        h = HRepresentation(A, b, h.A_eq, h.b_eq)
        if not _satisfies(h, v):
            continue
        # Qhull keeps some merged, nearly coplanar points as vertices: keep the
        # generators that pass the incidence test against the facets.
        return h, _extreme_generators(h, vmin)
    return None


def _polish_rows(h: HRepresentation, v: VRepresentation) -> HRepresentation:
    """Refit every facet through its incident generators (SVD null space).

    Qhull's merged facets can be off by ~1e-6 relative; a facet of a
    d-polyhedron is the hyperplane through its incident (homogenised)
    generators, whose null space is one-dimensional.  Rows whose incidence
    does not determine a unique hyperplane are left as they are.
    """
    if h.A.shape[0] == 0 or h.A_eq.shape[0]:
        return h
    tol = 1e-6 * _scale_of(v)
    d = v.dim
    Gp = np.hstack([-np.ones((v.points.shape[0], 1)), v.points])  # (-1, p): a.p - b t
    Gr = np.hstack([np.zeros((v.rays.shape[0], 1)), v.rays])
    sp = np.abs(v.points @ h.A.T - h.b[None, :])
    sr = np.abs(v.rays @ h.A.T) if v.rays.shape[0] else np.zeros((0, h.A.shape[0]))
    A = h.A.copy()
    b = h.b.copy()
    for k in range(A.shape[0]):
        M = np.vstack([Gp[sp[:, k] <= tol], Gr[sr[:, k] <= 1e-6]])
        if M.shape[0] < d:
            continue
        M = M / np.linalg.norm(M, axis=1, keepdims=True)
        if M.shape[0] < d + 1:  # reduced SVD must still return all d + 1 right vectors
            M = np.vstack([M, np.zeros((d + 1 - M.shape[0], d + 1))])
        _, sv, Vt = np.linalg.svd(M, full_matrices=False)
        if sv.shape[0] < d or sv[d - 1] < 1e-6:  # null space not one-dimensional
            continue
        z = Vt[-1]  # (b, a) with a.p - b = 0 on the facet
        nz = np.linalg.norm(z[1:])
        if nz < 1e-12:
            continue
        z = z / nz
        if z[1:] @ A[k] < 0:
            z = -z
        if np.linalg.norm(z[1:] - A[k]) > 1e-3:
            continue
        A[k], b[k] = z[1:], z[0]
    out = HRepresentation(A, b, h.A_eq, h.b_eq)
    return out if _satisfies(out, v) else h


def _same_hrep(h1: HRepresentation, h2: HRepresentation) -> bool:
    if h1.A.shape != h2.A.shape or h1.A_eq.shape != h2.A_eq.shape or h1.A_eq.shape[0]:
        return False
    atol = 1e-6 * max(1.0, float(np.abs(h1.b).max(initial=0.0)))
    X = np.hstack([h1.A, h1.b[:, None]])
    Y = np.hstack([h2.A, h2.b[:, None]])
    return _match_rows(X, Y, atol) and _match_rows(Y, X, atol)


def _convert(v: VRepresentation, final: bool = True
             ) -> tuple[HRepresentation, VRepresentation, str]:
    """Verified ``V -> H``: (canonical H-rep, minimal V-rep, which method gave the H-rep).

    Full-dimensional pointed polyhedra (every configuration with a
    rectangular contact): Qhull prunes the generators and gives the facets;
    for ``final`` conversions of up to :data:`_CDD_MAX_GENERATORS` generators
    cdd's double description + canonicalisation (the thesis' method) is run
    on the minimal generators and its rows are returned when they agree with
    Qhull's ("cdd"); otherwise Qhull's rows are returned ("qhull").
    Lower-dimensional polyhedra (only point contacts), polyhedra with lines
    and Qhull failures use the verified cdd path :func:`_convert_cdd` ("cdd").
    """
    if v.is_empty:
        raise EmptyPolyhedron("V-representation without points")
    scale = _scale_of(v)
    v = VRepresentation(_dedupe(v.points, 1e-9 * scale), _dedupe(v.rays, 1e-9), v.lines)
    d = v.dim
    G = _homogeneous_generators(v)
    if v.lines.shape[0] == 0 and G.shape[0] > d and np.linalg.matrix_rank(G) == d + 1:
        res = _qhull_convert(v)
        if res is not None:
            hq, vmin = res
            n_gen = vmin.points.shape[0] + vmin.rays.shape[0]
            if final and n_gen <= _CDD_MAX_GENERATORS:
                for variant in _DD_VARIANTS[:3]:
                    try:
                        hc = _cdd_v_to_h(vmin, variant)
                    except (RuntimeError, EmptyPolyhedron):
                        continue
                    if _same_hrep(hc, hq):
                        return hc, vmin, "cdd"
            return hq, vmin, "qhull"
    h, vmin = _convert_cdd(v)
    return h, vmin, "cdd"


def v_to_h(v: VRepresentation) -> HRepresentation:
    """Minkowski-Weyl (Theorem 3.1), ``V -> H``, canonical (no redundant rows), verified.

    Raises:
        EmptyPolyhedron: no points.
        NumericalFailure: see the module docstring.
    """
    return _convert(v)[0]


def _dedupe(P: Array, atol: float) -> Array:
    if P.shape[0] <= 1:
        return P
    q = np.round(P / atol)
    _, idx = np.unique(q, axis=0, return_index=True)
    return P[np.sort(idx)]


def _prune_lp(v: VRepresentation) -> VRepresentation:
    """cdd's LP redundancy removal on the generators (only removes rows)."""
    cdd = _cdd()
    arr, lin = _generator_array(v)
    mat = cdd.matrix_from_array(arr, lin_set=lin, rep_type=cdd.RepType.GENERATOR)
    cdd.matrix_redundancy_remove(mat)
    return _split_generators(mat.array, mat.lin_set, v.dim)


def _prune(v: VRepresentation, final: bool = True
           ) -> tuple[VRepresentation, HRepresentation, str]:
    """Vertices and extreme rays of ``v``, its verified H-representation and its method."""
    h, vmin, method = _convert(v, final)
    return vmin, h, method


def _minkowski(vreps: Sequence[VRepresentation], prune: bool
               ) -> tuple[VRepresentation, HRepresentation, str]:
    acc = vreps[0]
    for j in range(1, len(vreps)):
        v = vreps[j]
        if acc.dim != v.dim:
            raise ValueError(f"dimension mismatch {acc.dim} != {v.dim}")
        P = (acc.points[:, None, :] + v.points[None, :, :]).reshape(-1, acc.dim)
        acc = VRepresentation(P, np.vstack([acc.rays, v.rays]), np.vstack([acc.lines, v.lines]))
        if prune and j < len(vreps) - 1:
            acc = _prune(acc, final=False)[0]
    return _prune(acc, final=True)


def minkowski_sum(vreps: Sequence[VRepresentation], prune: bool = True
                  ) -> VRepresentation:
    """Minkowski sum (3.48) of V-polyhedra: points summed pairwise, rays and lines united.

    With ``prune`` the candidate points and rays are reduced to the vertices
    and extreme rays after every summand (verified cdd conversions), which
    keeps the pairwise products small (16 x 16 = 256 candidates of two
    rectangular contacts have 32 vertices).  The result is always pruned.
    """
    if not vreps:
        raise ValueError("minkowski_sum needs at least one V-representation")
    return _minkowski(list(vreps), prune)[0]


