"""Feasibility of the overall support wrench and the static support polygon (thesis Sec. 3.6).

Polyhedron of feasible overall support wrenches (Fig. 3.11)
-----------------------------------------------------------
Each support contact i has a polyhedral model ``P_i = {^iF_i : A_i ^iF_i <= b_i}``
in its contact frame T_i (:mod:`wbc_bench.contacts`, (3.42), (3.44), Caron's CWC).
The overall support wrench the contacts can produce, given at a reference
point ``x_ref`` (the world origin by default) in world-aligned coordinates, is
the Minkowski sum (3.48)

    P = T_1 P_1 (+) ... (+) T_psi P_psi,     T_i = Ad(I, x_ref - x_i)^T diag(R_i, R_i)

where ``diag(R_i, R_i)`` re-expresses the wrench of T_i in world axes and
``Ad(I, x_ref - x_i)^T`` (3.8) moves it from the contact origin ``x_i`` to
``x_ref``: ``tau_ref = tau_i + (x_i - x_ref) x f_i`` (the same map as
:func:`wbc_bench.spatial.shift_wrench`).  In the H-representation this is the
thesis' "multiplying ^iA_i with Ad(I, x_i)^T from the right": for
``x_ref = 0`` the rows of ``T_i P_i`` are ``A_i diag(R_i, R_i)^T Ad(I, x_i)^T``
because ``Ad(I, -x)^-T = Ad(I, x)^T``.

Computation (Fig. 3.11), with pycddlib (cdd, floating point) and Qhull:

1. ``H -> V`` of every contact model in its own frame (cdd's double
   description), then the generators are mapped with ``T_i`` (a linear map
   maps generators to generators).  A contact polyhedron is a pointed cone
   cut by ``f_z >= f_min``: for ``f_min = 0`` it is the cone itself (cdd omits
   the apex of a homogeneous system; the origin is added back); for
   ``f_min > 0`` its finite part is *not* a single vertex but the slice
   ``f_z = f_min`` of the cone, with one vertex ``f_min r / r_z`` per extreme
   ray ``r``: 16 vertices + 16 rays for (3.42) and for Caron's CWC, 1 + 1 for
   a point contact (3.44).
2. Minkowski sum of V-representations (3.47)/(3.48): the rays (and lines)
   are united; the points are summed pairwise (``prod_i k_i`` candidates, 16^4
   = 65536 for four rectangles), so the sum is formed contact by contact and
   the candidates are pruned to the vertices and extreme rays after every
   step (two rectangles: 256 candidates, 32 vertices).
3. ``V -> H`` and redundancy removal, rows scaled to unit Euclidean norm: for a
   full-dimensional pointed polyhedron the rows of cdd's double description whose
   tight generators span a facet (incidence, :func:`_facets_by_incidence`), else
   cdd's ``matrix_canonicalize``.

Numerics.  Floating-point cdd (pycddlib-standalone has no GMP) is not
reliable on these inputs: for coplanar contacts (highly degenerate sums) it
silently returns different facet lists for different row orders or stops with
"numerical inconsistency", its ``H -> V`` drops extreme rays, and for
contacts in general position (a tilted knee: 512 candidates, ~700 facets) the
double description takes seconds and the canonicalisation stops with "LP
cycling" — or, on a wrong double-description output (feet + a hand pushed
sideways), corrupts the heap and aborts the process, which is why full-dimensional
results skip it.  Therefore (:func:`_convert`):

* full-dimensional polyhedra (any configuration with a rectangular contact)
  are pruned and converted with Qhull (``scipy.spatial.ConvexHull`` on a cut
  of the homogenised generator cone), the facets refitted through their
  incident generators, and generators kept only if they pass an incidence
  test (a vertex has tight rows of rank d);
* the final conversion is repeated with cdd (double description, the thesis'
  method, its rows reduced to the facets by incidence) when it has at most
  :data:`_CDD_MAX_GENERATORS` minimal generators, and cdd's rows are used
  when they agree with Qhull's (``FeasibleWrenchPolyhedron.method == "cdd"``),
  otherwise Qhull's (``"qhull"``);
* lower-dimensional polyhedra (only point contacts) use cdd alone, verified:
  every generator must satisfy the rows and cdd's own ``H -> V`` of the
  result must give back exactly the input generators that pass the incidence
  test, retried with other row orders / torque scalings
  (:data:`_DD_VARIANTS`) and after cdd's LP redundancy removal;
  :class:`NumericalFailure` if nothing verifies.

The tests compare the result with linear programs over the individual
contact wrenches (exact boundaries along random rays to 1e-6).

The check (3.51) of a wrench ``F_c`` required at the CoM ``x_c``: shift it to
the reference point, ``F_ref = Ad(I, x_ref - x_c)^T F_c`` (for ``x_ref = 0``
this is the thesis' ``Ad(I, x_c)^-T F_c``), and test ``A F_ref <= b``.

Static support polygon (3.52)-(3.56), arbitrary contact locations
-----------------------------------------------------------------
At rest the supports must produce the CoM wrench ``m g0 = (0, 0, m g, 0, 0,
0)`` (``g = ||g0||``); at the reference point this is ``F = (0, 0, m g,
tau_x, tau_y, 0)`` with, *in this code's sign convention* (the torque of a
force ``f`` at ``x`` about ``x_ref`` is ``(x - x_ref) x f``, the one of (3.8) and
of :mod:`wbc_bench.contacts`)::

    tau_x = +m g (x_c,y - x_ref,y)
    tau_y = -m g (x_c,x - x_ref,x)                                   (3.52*)

The printed (3.52) has the opposite signs (``tau_x = -m g x_c,y``, ``tau_y = +m
g x_c,x``), consistent with the thesis' flipped CoP formula (3.31)/(3.36) (see
:mod:`wbc_bench.contacts`) but not with its (3.8).  The intersection (3.53)
(printed with a union sign; it is the intersection ``P cap {f_x = f_y =
tau_z = 0, f_z = m g}``) gives the 2-D polyhedron (3.54)
``A_tau (tau_x, tau_y) <= b_tau`` with ``A_tau = A[:, 3:5]``, ``b_tau = b -
m g A[:, 2]``, and with (3.52*)

    S_SP = {(x, y) : m g A_tau (y - x_ref,y, -(x - x_ref,x)) <= b_tau}   (3.55*, 3.56*)

(the printed (3.55) has ``(-x_c,y, +x_c,x)``).  The CoM height does not enter,
so contacts at other heights or with other orientations (hands on a wall,
knees) need no special treatment: they enter through ``P``.  For coplanar
contacts on flat horizontal ground with ``f_min = 0`` the polygon is the
convex hull of the contact areas (thesis Fig. 3.10) whatever the friction;
``f_min > 0`` shrinks it (each contact must carry its minimum force).  For
horizontal contacts at different heights friction matters: opposing
tangential forces form a couple, and the polygon exceeds the hull of the
projected areas.

Units: N, N m, m, kg, m/s^2.
"""

from __future__ import annotations

import math
import threading
import time
import weakref
from collections import OrderedDict
from dataclasses import dataclass, field
from typing import Any, Iterable, Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wbc_bench.contacts import ContactModel
from wbc_bench.spatial import adjoint_world, blockdiag_rotation, exp_so3

__all__ = [
    "FeasibilityError",
    "EmptyPolyhedron",
    "NumericalFailure",
    "VRepresentation",
    "HRepresentation",
    "h_to_v",
    "v_to_h",
    "minkowski_sum",
    "contact_vrep",
    "wrench_map_to",
    "FeasibleWrenchPolyhedron",
    "feasible_wrench_polyhedron",
    "configuration_key",
    "clear_cache",
    "cache_info",
    "SupportPolygon",
    "static_support_polygon",
    "plot_support_polygon",
]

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
            "wbc_bench.feasibility needs pycddlib (>= 3.0): install the extra "
            "`pip install 'wbc-bench[feasibility]'` (package pycddlib-standalone)"
        ) from exc
    if not hasattr(cdd, "polyhedron_from_matrix"):  # pragma: no cover
        raise ImportError(
            "wbc_bench.feasibility needs the pycddlib 3.x API (cdd.polyhedron_from_matrix); "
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


# --------------------------------------------------------------- contact models
_LOCAL_VREP_CACHE: dict[tuple, VRepresentation] = {}


_MODEL_KEYS: "weakref.WeakKeyDictionary[ContactModel, tuple]" = weakref.WeakKeyDictionary()


def _model_key(model: ContactModel) -> tuple:
    """Kind and parameters of a contact model: class name and its rows (rounded).

    Contact models keep read-only rows, so the key is memoised per instance.
    """
    try:
        return _MODEL_KEYS[model]
    except (KeyError, TypeError):
        pass
    A, b = model.local_rows()
    key = (type(model).__name__, A.shape, np.round(A, 12).tobytes(), np.round(b, 9).tobytes())
    try:
        _MODEL_KEYS[model] = key
    except TypeError:  # pragma: no cover - not weak-referenceable
        pass
    return key


def _check_generates(A: Array, b: Array, v: VRepresentation, name: str) -> None:
    """``conv + cone`` of ``v`` is all of ``{A x <= b}``: every row of the (exact)
    H-representation of ``v`` must be implied by ``A x <= b`` (one LP per row)."""
    from scipy.optimize import linprog  # noqa: PLC0415

    h = _convert(v)[0]
    rows = [(a, beta) for a, beta in zip(h.A, h.b)]
    rows += [(a, beta) for a, beta in zip(h.A_eq, h.b_eq)]
    rows += [(-a, -beta) for a, beta in zip(h.A_eq, h.b_eq)]
    for a, beta in rows:
        res = linprog(-a, A_ub=A, b_ub=b, bounds=[(None, None)] * A.shape[1], method="highs")
        if res.status == 3 or (res.status == 0 and -res.fun > beta + 1e-7 * max(1.0, abs(beta))):
            raise NumericalFailure(f"cdd H -> V of {name} missed generators")


def contact_vrep(model: ContactModel) -> VRepresentation:
    """V-representation of a contact model in its contact frame (cached per model rows)."""
    key = _model_key(model)
    v = _LOCAL_VREP_CACHE.get(key)
    if v is None:
        A, b = model.local_rows()
        try:
            v = h_to_v(A, b)
        except EmptyPolyhedron:
            raise EmptyPolyhedron(f"contact model {model!r} is empty") from None
        _check_generates(A, b, v, repr(model))
        _LOCAL_VREP_CACHE[key] = v
    return v


def wrench_map_to(R: ArrayLike, x: ArrayLike, x_ref: ArrayLike) -> Array:
    """``T = Ad(I, x_ref - x)^T diag(R, R)`` (6, 6): contact-frame wrench -> wrench at x_ref.

    ``R`` (3, 3) is the orientation of the contact frame in the world, ``x``
    its origin [m]; ``T @ ^iF`` is the same force system as ``^iF`` acting at
    ``x``, written in world axes at ``x_ref`` (3.8): ``tau_ref = R tau + (x -
    x_ref) x R f``.
    """
    d = np.asarray(x_ref, dtype=float) - np.asarray(x, dtype=float)
    return adjoint_world(d).T @ blockdiag_rotation(np.asarray(R, dtype=float))


def _check_rotation(R: Array, i: int) -> None:
    if R.shape != (3, 3) or not np.all(np.isfinite(R)):
        raise ValueError(f"contact {i}: R must be a finite (3, 3) rotation, got shape {R.shape}")
    if np.abs(R.T @ R - np.eye(3)).max() > 1e-5 or np.linalg.det(R) < 0.0:
        raise ValueError(f"contact {i}: R is not a rotation matrix (R^T R != I or det < 0)")


def _normalize_contacts(contacts: Sequence[Contact], validate: bool = True
                        ) -> list[tuple[ContactModel, Array, Array]]:
    out = []
    if len(contacts) == 0:
        raise ValueError("need at least one contact (model, R, x)")
    for i, c in enumerate(contacts):
        try:
            model, R, x = c
        except (TypeError, ValueError):
            raise ValueError(f"contact {i}: expected a (ContactModel, R, x) triple, got {c!r}") from None
        if not isinstance(model, ContactModel):
            raise TypeError(f"contact {i}: {model!r} is not a ContactModel")
        R = np.asarray(R, dtype=float)
        x = np.asarray(x, dtype=float).reshape(-1)
        if not validate:  # cache lookups: the build validates
            out.append((model, R, x))
            continue
        _check_rotation(R, i)
        if x.shape != (3,) or not np.all(np.isfinite(x)):
            raise ValueError(f"contact {i}: x must be a finite (3,) position, got {x!r}")
        out.append((model, R, x))
    return out


# ------------------------------------------------------------------- polyhedron
class FeasibleWrenchPolyhedron:
    """Set of feasible overall support wrenches ``P(A, b)`` of a contact configuration (Fig. 3.11).

    ``A F <= b`` (and ``A_eq F = b_eq`` when the set is lower-dimensional,
    e.g. only point contacts) for the world-aligned wrench ``F = (f, tau)``
    [N, N m] the environment exerts on the robot, taken about the reference
    point ``x_ref`` (the world origin by default).  Rows have unit Euclidean
    norm.  Build it once per contact configuration
    (:func:`feasible_wrench_polyhedron` caches); :meth:`contains` and
    :meth:`margin` are cheap.

    Args:
        contacts: sequence of ``(model, R, x)``: a
            :class:`~wbc_bench.contacts.ContactModel` (rows in its contact
            frame), the rotation ``R`` (3, 3) of the contact frame in the
            world and its origin ``x`` (3,) [m].
        x_ref: reference point [m] of ``A, b`` (default: world origin).
        prune: prune Minkowski-sum candidates after each contact (keep True
            beyond 2 rectangular contacts).

    Attributes:
        A, b, A_eq, b_eq: the H-representation at ``x_ref`` (read-only).
        vrep: the V-representation (vertices, extreme rays) at ``x_ref``.
        contact_vreps: each contact's V-representation mapped to ``x_ref``.
        x_ref: (3,) reference point.
        build_time_s: wall time of the construction [s].
        method: ``"cdd"`` or ``"qhull"``: which conversion gave ``A, b``
            (module docstring, Numerics).
        key: the cache key (set by :func:`feasible_wrench_polyhedron`).
    """

    def __init__(self, contacts: Sequence[Contact], x_ref: ArrayLike | None = None,
                 *, prune: bool = True) -> None:
        t0 = time.perf_counter()
        norm = _normalize_contacts(contacts)
        self.contacts: tuple[tuple[ContactModel, Array, Array], ...] = tuple(norm)
        self.x_ref = np.zeros(3) if x_ref is None else np.asarray(x_ref, dtype=float).reshape(3)
        self.key: tuple | None = None
        self.contact_vreps = tuple(
            contact_vrep(m).transformed(wrench_map_to(R, x, self.x_ref)) for m, R, x in norm
        )
        # Many-vertex contacts first keeps the point products pruned early.
        order = sorted(range(len(norm)), key=lambda i: -self.contact_vreps[i].points.shape[0])
        vreps = [self.contact_vreps[i] for i in order]
        self.vrep, h, self.method = _minkowski(vreps, prune)
        for arr in (h.A, h.b, h.A_eq, h.b_eq):
            arr.flags.writeable = False
        self.hrep = h
        self.A, self.b, self.A_eq, self.b_eq = h.A, h.b, h.A_eq, h.b_eq
        self._w = np.empty(6)
        self._s = np.empty(h.A.shape[0])
        self._nrm_ineq = self._norm_terms(h.A)
        self._nrm_eq = self._norm_terms(h.A_eq)
        self.build_time_s = time.perf_counter() - t0

    @staticmethod
    def _norm_terms(M: Array) -> tuple[Array, Array, Array]:
        """``|a_f|^2``, ``|a_t|^2`` and ``a_f x a_t`` per row, for :meth:`margin`."""
        return ((M[:, :3] ** 2).sum(axis=1), (M[:, 3:] ** 2).sum(axis=1),
                np.cross(M[:, :3], M[:, 3:]).reshape(-1, 3))

    # ------------------------------------------------------------ sizes
    @property
    def n_facets(self) -> int:
        """Number of inequality rows (facets) of the canonical H-representation."""
        return int(self.A.shape[0])

    @property
    def n_equalities(self) -> int:
        return int(self.A_eq.shape[0])

    @property
    def n_vertices(self) -> int:
        return int(self.vrep.points.shape[0])

    @property
    def n_rays(self) -> int:
        return int(self.vrep.rays.shape[0])

    def __repr__(self) -> str:
        return (f"FeasibleWrenchPolyhedron({len(self.contacts)} contacts, {self.n_vertices} vertices, "
                f"{self.n_rays} rays, {self.n_facets} facets, {self.n_equalities} equalities)")

    # ------------------------------------------------------------ queries
    def _shift(self, F: Array, x_c: Array | None) -> Array:
        """``F_ref = Ad(I, x_ref - x_c)^T F`` (batched: F (N, 6), x_c (3,) or (N, 3))."""
        if x_c is None:
            return F
        d = np.asarray(x_c, dtype=float) - self.x_ref  # tau_ref = tau + (x_c - x_ref) x f
        out = np.array(F, dtype=float, copy=True)
        out[..., 3:] += np.cross(np.broadcast_to(d, F[..., :3].shape), F[..., :3])
        return out

    def rows_at(self, x_c: ArrayLike) -> tuple[Array, Array]:
        """Rows ``(A Ad(I, x_ref - x_c)^T, b)`` acting on a wrench given at ``x_c``, (3.51).

        For ``x_ref = 0`` this is the thesis' ``A Ad(I, x_c)^-T``.
        """
        d = np.asarray(x_c, dtype=float).reshape(3) - self.x_ref
        return self.A @ adjoint_world(-d).T, self.b.copy()

    def contains(self, F: ArrayLike, x_c: ArrayLike | None = None, tol: float = 1e-6
                 ) -> bool | NDArray[np.bool_]:
        """(3.51): can the contacts produce the support wrench ``F`` given at ``x_c``?

        Args:
            F: (6,) or (N, 6) world-aligned wrench [N, N m] the supports must
                exert on the robot, about the point ``x_c`` (typically the CoM;
                ``None``: about ``x_ref``).
            x_c: (3,) or (N, 3) point [m] at which ``F`` is given.
            tol: accepted violation of a unit-norm row [N] (and of equalities).
        Returns:
            bool, or a (N,) bool array for batched input.
        """
        F = np.asarray(F, dtype=float)
        if F.ndim == 1:
            if x_c is None:
                w = F
            else:
                x_c = np.asarray(x_c, dtype=float)
                w = self._w
                f = F
                d0 = x_c[0] - self.x_ref[0]
                d1 = x_c[1] - self.x_ref[1]
                d2 = x_c[2] - self.x_ref[2]
                w[0] = f[0]
                w[1] = f[1]
                w[2] = f[2]
                w[3] = F[3] + d1 * f[2] - d2 * f[1]
                w[4] = F[4] + d2 * f[0] - d0 * f[2]
                w[5] = F[5] + d0 * f[1] - d1 * f[0]
            s = np.matmul(self.A, w, out=self._s)
            s -= self.b
            if s.size and s.max() > tol:
                return False
            if self.A_eq.shape[0] and np.abs(self.A_eq @ w - self.b_eq).max() > tol:
                return False
            return True
        w = self._shift(F, x_c)
        ok = np.all(w @ self.A.T - self.b <= tol, axis=-1)
        if self.A_eq.shape[0]:
            ok &= np.all(np.abs(w @ self.A_eq.T - self.b_eq) <= tol, axis=-1)
        return ok

    def margin(self, F: ArrayLike, x_c: ArrayLike | None = None) -> float | Array:
        """Signed distance-like margin of ``F`` (given at ``x_c``) to the boundary of ``P``.

        ``min_k (b_k - a_k^T F) / ||a_k||`` over the rows ``a_k`` of
        :meth:`rows_at` ``(x_c)``, i.e. measured in the wrench coordinates at
        ``x_c`` [N, with N m counted like N]: positive inside (then the
        Euclidean distance to the nearest facet hyperplane), negative outside.
        With equalities (a lower-dimensional ``P``) the margin is at most
        ``-max |A_eq F - b_eq| / ||a_eq||`` <= 0.

        Args:
            F: (6,) or (N, 6) wrench at ``x_c``.
            x_c: (3,) or (N, 3) point; ``None``: ``x_ref``.
        """
        F = np.asarray(F, dtype=float)
        single = F.ndim == 1
        if single and (x_c is None or np.ndim(x_c) == 1):
            return self._margin_one(F, x_c)
        F2 = np.atleast_2d(F)
        d = (np.zeros((1, 3)) if x_c is None
             else np.atleast_2d(np.asarray(x_c, dtype=float)) - self.x_ref)
        Fr = self._shift(F2, None if x_c is None else d + self.x_ref)
        # Rows at x_c (rows_at): a_f(x_c) = a_f + a_t x d, a_t(x_c) = a_t (d = x_c - x_ref);
        # |a_f + a_t x d|^2 = |a_f|^2 + 2 d.(a_f x a_t) + |a_t|^2 |d|^2 - (a_t.d)^2.
        dd = (d * d).sum(axis=1, keepdims=True)
        out = []
        for M, rhs, (nf2, nt2, C), eq in ((self.A, self.b, self._nrm_ineq, False),
                                          (self.A_eq, self.b_eq, self._nrm_eq, True)):
            if M.shape[0] == 0:
                continue
            at_d = d @ M[:, 3:].T
            n2 = nf2 + nt2 + 2.0 * (d @ C.T) + nt2 * dd - at_d * at_d
            r = (rhs - Fr @ M.T) / np.sqrt(np.maximum(n2, 1e-300))
            out.append(-np.abs(r).max(axis=1) if eq else r.min(axis=1))
        m = np.minimum.reduce(out) if out else np.full(F2.shape[0], np.inf)
        return float(m[0]) if single else m

    def _margin_one(self, F: Array, x_c: ArrayLike | None) -> float:
        d = np.zeros(3) if x_c is None else np.asarray(x_c, dtype=float) - self.x_ref
        w = self._w
        w[:3] = F[:3]
        w[3:] = F[3:]
        w[3] += d[1] * F[2] - d[2] * F[1]
        w[4] += d[2] * F[0] - d[0] * F[2]
        w[5] += d[0] * F[1] - d[1] * F[0]
        dd = float(d @ d)
        m = math.inf
        for M, rhs, (nf2, nt2, C), eq in ((self.A, self.b, self._nrm_ineq, False),
                                          (self.A_eq, self.b_eq, self._nrm_eq, True)):
            if M.shape[0] == 0:
                continue
            at_d = M[:, 3:] @ d
            n2 = nf2 + nt2 + 2.0 * (C @ d) + nt2 * dd - at_d * at_d
            r = (rhs - M @ w) / np.sqrt(np.maximum(n2, 1e-300))
            m = min(m, float(-np.abs(r).max()) if eq else float(r.min()))
        return m

    def support_polygon(self, mass: float, g: float = GRAVITY) -> "SupportPolygon":
        """Static support polygon (3.52)-(3.56) for a robot of ``mass`` [kg]."""
        return static_support_polygon(self, mass, g)


# ------------------------------------------------------------------------ cache
_CACHE: "OrderedDict[tuple, FeasibleWrenchPolyhedron]" = OrderedDict()
_CACHE_LOCK = threading.Lock()
_CACHE_MAXSIZE = 64
_CACHE_STATS = {"hits": 0, "misses": 0}


def configuration_key(contacts: Sequence[Contact], x_ref: ArrayLike | None = None,
                      decimals: int = 6) -> tuple:
    """Cache key of a contact configuration.

    Contact kind (class name) and parameters (its rows ``A, b`` rounded to
    1e-12 / 1e-9), orientation and position rounded to ``decimals`` (default
    1e-6 [m]), and the reference point.
    """
    items = []
    for model, R, x in _normalize_contacts(contacts, validate=False):
        items.append((_model_key(model), tuple(np.round(R, decimals).ravel().tolist()),
                      tuple(np.round(x, decimals).tolist())))
    xr = (0.0, 0.0, 0.0) if x_ref is None else tuple(np.round(np.asarray(x_ref, float), decimals).tolist())
    # -0.0 and 0.0 must give the same key
    items = [(k, tuple(v + 0.0 for v in R), tuple(v + 0.0 for v in x)) for k, R, x in items]
    return (tuple(items), tuple(v + 0.0 for v in xr), decimals)


#: pose perturbation (m, rad) of the retries of :func:`_build_robustly`
_JITTER = 1e-9


def _build_robustly(contacts: Sequence[Contact], x_ref: ArrayLike | None) -> FeasibleWrenchPolyhedron:
    """:class:`FeasibleWrenchPolyhedron`, retried up to three times with the contact poses
    perturbed by ~1e-9 m / rad (seeded: deterministic) if the exact poses sit on a
    numerical knife edge of the V -> H conversion (measured: feet + a point-contact hand
    in HandSupport-v0, where Qhull's merged facets miss generators by 5e-4 and cdd cycles;
    any perturbation of 1e-9 to 1e-5 converts). 1e-9 is far below the cache key's 1e-6
    and any physical tolerance."""
    try:
        return FeasibleWrenchPolyhedron(contacts, x_ref)
    except NumericalFailure as exc:
        last = exc
    for attempt in range(1, 4):
        rng = np.random.default_rng(attempt)
        jittered = [(cm, exp_so3(rng.normal(0.0, _JITTER, 3)) @ np.asarray(R, float),
                     np.asarray(x, float) + rng.normal(0.0, _JITTER, 3)) for cm, R, x in contacts]
        try:
            return FeasibleWrenchPolyhedron(jittered, x_ref)
        except NumericalFailure as exc:
            last = exc
    raise last


def feasible_wrench_polyhedron(contacts: Sequence[Contact], x_ref: ArrayLike | None = None,
                               *, decimals: int = 6) -> FeasibleWrenchPolyhedron:
    """Cached :class:`FeasibleWrenchPolyhedron` (same configuration -> same object).

    The key (:func:`configuration_key`) rounds the poses to ``decimals``; the
    polyhedron is built from the exact poses of the first call, and later
    calls whose poses round to the same key (i.e. differ by less than about
    ``10**-decimals`` [m], [-]) get the same object.  The order of the
    contacts is part of the key.  LRU cache of 64 configurations,
    thread-safe; :func:`clear_cache`, :func:`cache_info`.
    """
    key = configuration_key(contacts, x_ref, decimals)
    with _CACHE_LOCK:
        poly = _CACHE.get(key)
        if poly is not None:
            _CACHE.move_to_end(key)
            _CACHE_STATS["hits"] += 1
            return poly
    poly = _build_robustly(contacts, x_ref)
    poly.key = key
    with _CACHE_LOCK:
        _CACHE_STATS["misses"] += 1
        existing = _CACHE.get(key)
        if existing is not None:  # built concurrently by another thread
            return existing
        _CACHE[key] = poly
        while len(_CACHE) > _CACHE_MAXSIZE:
            _CACHE.popitem(last=False)
    return poly


def clear_cache() -> None:
    """Empty the polyhedron cache (and the per-model V-representation cache)."""
    with _CACHE_LOCK:
        _CACHE.clear()
        _LOCAL_VREP_CACHE.clear()
        _CACHE_STATS["hits"] = _CACHE_STATS["misses"] = 0


def cache_info() -> dict[str, int]:
    """``{"hits", "misses", "size", "maxsize"}`` of the polyhedron cache."""
    with _CACHE_LOCK:
        return {**_CACHE_STATS, "size": len(_CACHE), "maxsize": _CACHE_MAXSIZE}


# --------------------------------------------------------------- support polygon
@dataclass(frozen=True)
class SupportPolygon:
    """Static support polygon ``S_SP`` (Definition 3.5, (3.56)) in the world x-y plane.

    Attributes:
        vertices: (k, 2) vertices [m], counter-clockwise, convex.
        A, b: H-representation ``A (x, y) <= b``, unit outward normals, sorted
            by the angle of the normal (for a bounded polygon row j is the edge
            from ``vertices[j]`` to ``vertices[j+1]``).
        rays: (r, 2) unit directions in which the polygon is unbounded (empty
            when bounded).
        A_eq, b_eq: equalities (a degenerate polygon: segment or point).
        A_tau, b_tau: (3.54) ``A_tau (tau_x, tau_y) <= b_tau`` about ``x_ref``.
        mass, g: robot mass [kg] and gravity [m/s^2] of the static wrench.
        x_ref: reference point of ``A_tau`` [m].
    """

    vertices: Array
    A: Array
    b: Array
    rays: Array
    A_eq: Array
    b_eq: Array
    A_tau: Array
    b_tau: Array
    mass: float
    g: float
    x_ref: Array = field(default_factory=lambda: np.zeros(3))

    @property
    def is_empty(self) -> bool:
        return self.vertices.shape[0] == 0

    @property
    def bounded(self) -> bool:
        return self.rays.shape[0] == 0

    @property
    def area(self) -> float:
        """Area [m^2] (inf if unbounded, 0 if degenerate)."""
        if not self.bounded:
            return math.inf
        v = self.vertices
        if v.shape[0] < 3:
            return 0.0
        x, y = v[:, 0], v[:, 1]
        return 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(np.roll(x, -1), y))

    def contains(self, xy: ArrayLike, tol: float = 1e-9) -> bool | NDArray[np.bool_]:
        """CoM ground projection(s) ``xy`` (2,) or (N, 2) inside (within ``tol`` [m])?"""
        p = np.asarray(xy, dtype=float)
        ok = np.all(p @ self.A.T - self.b <= tol, axis=-1)
        if self.A_eq.shape[0]:
            ok = ok & np.all(np.abs(p @ self.A_eq.T - self.b_eq) <= tol, axis=-1)
        if self.is_empty:
            ok = np.zeros_like(ok, dtype=bool)
        return bool(ok) if p.ndim == 1 else ok

    def margin(self, xy: ArrayLike) -> float | Array:
        """``min_k (b_k - a_k^T xy)`` [m]: distance to the nearest edge line inside, < 0 outside."""
        p = np.asarray(xy, dtype=float)
        if self.is_empty:
            return -math.inf if p.ndim == 1 else np.full(p.shape[0], -np.inf)
        s = (self.b - p @ self.A.T) if self.A.shape[0] else np.full(p.shape[:-1] + (1,), np.inf)
        m = s.min(axis=-1)
        if self.A_eq.shape[0]:
            m = np.minimum(m, -np.abs(p @ self.A_eq.T - self.b_eq).max(axis=-1))
        return float(m) if p.ndim == 1 else m

    def clipped_vertices(self, lo: ArrayLike, hi: ArrayLike) -> Array:
        """Vertices (CCW) of the polygon intersected with the box ``[lo, hi]`` (for plotting)."""
        lo = np.asarray(lo, float)
        hi = np.asarray(hi, float)
        if self.is_empty:
            return np.zeros((0, 2))
        Ab = np.array([[1.0, 0], [0, 1.0], [-1.0, 0], [0, -1.0]])
        bb = np.r_[hi, -lo]
        try:
            v = h_to_v(np.vstack([self.A, Ab]), np.r_[self.b, bb], self.A_eq, self.b_eq)
        except EmptyPolyhedron:
            return np.zeros((0, 2))
        return _ccw(v.points)


def _ccw(P: Array, rays: Array | None = None) -> Array:
    if P.shape[0] <= 1:
        return P
    c = P.mean(axis=0)
    if rays is not None and rays.shape[0]:
        c = c + 1e-3 * rays.mean(axis=0)
    ang = np.arctan2(P[:, 1] - c[1], P[:, 0] - c[0])
    return P[np.argsort(ang)]


def static_support_polygon(source: FeasibleWrenchPolyhedron | Sequence[Contact], mass: float,
                           g: float = GRAVITY) -> SupportPolygon:
    """Static support polygon of a contact configuration, thesis (3.52)-(3.56).

    Intersects ``P(A, b)`` with the static wrench of gravity ``(0, 0, m g,
    tau_x, tau_y, 0)`` (3.53) and maps the feasible torques (3.54) to CoM
    positions with (3.52*) ``tau_x = m g (y - y_ref)``, ``tau_y = -m g (x -
    x_ref)`` (this code's sign convention, see the module docstring)::

        m g [-A[:, 4], A[:, 3]] (x, y) <= b - m g A[:, 2] + m g (A[:, 3] y_ref - A[:, 4] x_ref)

    Args:
        source: a :class:`FeasibleWrenchPolyhedron`, or contacts
            ``[(model, R, x), ...]`` (then the cached polyhedron is used).
        mass: robot mass m [kg] (> 0).
        g: gravity ``||g0||`` [m/s^2] (> 0).
    Returns:
        :class:`SupportPolygon` (possibly empty: the contacts cannot hold the
        robot still anywhere, e.g. when the minimum forces exceed m g).
    """
    if not (math.isfinite(mass) and mass > 0.0):
        raise ValueError(f"mass must be finite and > 0 [kg], got {mass}")
    if not (math.isfinite(g) and g > 0.0):
        raise ValueError(f"g must be finite and > 0 [m/s^2], got {g}")
    poly = source if isinstance(source, FeasibleWrenchPolyhedron) else feasible_wrench_polyhedron(source)
    W = mass * g
    xr = poly.x_ref

    def reduce(A: Array, b: Array) -> tuple[Array, Array, Array, Array]:
        A_tau = A[:, 3:5].copy()
        b_tau = b - W * A[:, 2]
        A_xy = W * np.column_stack([-A[:, 4], A[:, 3]])
        b_xy = b_tau + W * (A[:, 3] * xr[1] - A[:, 4] * xr[0])
        return A_tau, b_tau, A_xy, b_xy

    A_tau, b_tau, A_xy, b_xy = reduce(poly.A, poly.b)
    _, _, Ae_xy, be_xy = reduce(poly.A_eq, poly.b_eq)

    empty = False
    # rows without (x, y) dependence are constant conditions on f_z = m g (and f_xy = tau_z = 0)
    for M, rhs, eq in ((A_xy, b_xy, False), (Ae_xy, be_xy, True)):
        n = np.linalg.norm(M, axis=1)
        const = n <= 1e-9 * W
        if np.any(const & ((rhs < -1e-6) if not eq else (np.abs(rhs) > 1e-6))):
            empty = True
    nA = np.linalg.norm(A_xy, axis=1)
    keep = nA > 1e-9 * W
    A2, b2 = A_xy[keep] / nA[keep, None], b_xy[keep] / nA[keep]
    nE = np.linalg.norm(Ae_xy, axis=1)
    keepE = nE > 1e-9 * W
    E2, e2 = Ae_xy[keepE] / nE[keepE, None], be_xy[keepE] / nE[keepE]

    def empty_polygon() -> SupportPolygon:
        z = np.zeros((0, 2))
        return SupportPolygon(z, z.copy(), np.zeros(0), z.copy(), z.copy(), np.zeros(0),
                              A_tau, b_tau, float(mass), float(g), xr.copy())

    if empty:
        return empty_polygon()
    try:
        v = h_to_v(A2, b2, E2, e2)
    except EmptyPolyhedron:
        return empty_polygon()
    # canonical H-representation of the 2-D polygon
    h, vs, _ = _convert(v)
    # completeness: each edge must lie on an input row (a vertex missed by cdd's
    # H -> V would leave a shortcut edge on no row)
    X = np.hstack([np.vstack([A2, E2, -E2]), np.r_[b2, e2, -e2][:, None]])
    if not _match_rows(np.hstack([h.A, h.b[:, None]]), X, 1e-6 * max(1.0, float(np.abs(b2).max(initial=0)))):
        raise NumericalFailure("support polygon: an edge lies on none of the rows of (3.55)")
    order = np.argsort(np.arctan2(h.A[:, 1], h.A[:, 0]))
    A_s, b_s = h.A[order], h.b[order]
    rays = vs.rays if vs.lines.shape[0] == 0 else np.vstack([vs.rays, vs.lines, -vs.lines])
    verts = _ccw(vs.points, rays)
    if rays.shape[0] == 0 and verts.shape[0] >= 3 and A_s.shape[0] == verts.shape[0]:
        # rotate rows so that row j is the edge vertices[j] -> vertices[j+1]
        e = np.roll(verts, -1, axis=0) - verts
        nrm = np.column_stack([e[:, 1], -e[:, 0]])
        nrm /= np.linalg.norm(nrm, axis=1, keepdims=True)
        idx = [int(np.argmax(A_s @ nk)) for nk in nrm]
        if sorted(idx) == list(range(len(idx))):
            A_s, b_s = A_s[idx], b_s[idx]
    return SupportPolygon(verts, A_s, b_s, rays, h.A_eq, h.b_eq, A_tau, b_tau,
                          float(mass), float(g), xr.copy())


# ------------------------------------------------------------------------- plot
def _contact_outline(model: ContactModel, R: Array, x: Array) -> Array | None:
    """World x-y outline (4, 2) of a rectangular contact, ``None`` for a point contact."""
    if not all(hasattr(model, k) for k in ("px_min", "px_max", "py_min", "py_max")):
        return None
    c = np.array([[model.px_min, model.py_min, 0.0], [model.px_max, model.py_min, 0.0],
                  [model.px_max, model.py_max, 0.0], [model.px_min, model.py_max, 0.0]])
    w = c @ np.asarray(R, float).T + np.asarray(x, float)
    return w[:, :2]


def plot_support_polygon(ax: Any, polygon: SupportPolygon, com_xy: ArrayLike | None = None,
                         cop_xy: ArrayLike | None = None,
                         contacts: Sequence[Contact] | None = None, *,
                         color: str = "tab:blue", label: str = "support polygon",
                         clip: float = 0.5) -> Any:
    """Draw a support polygon with CoM/CoP trajectories and contacts (cf. thesis Figs. 6.4b, 6.15c).

    Args:
        ax: a matplotlib ``Axes``.
        polygon: :class:`SupportPolygon`; an unbounded one is clipped to a box
            ``clip`` [m] beyond the data.
        com_xy: (N, 2) CoM ground-projection trajectory (or one (2,) point) [m].
        cop_xy: (N, 2) (combined) CoP trajectory (or one point) [m].
        contacts: ``[(model, R, x), ...]``: rectangular contacts are drawn as
            their projected rectangles, point contacts as crosses.
        color, label: of the polygon.
        clip: margin of the clipping box of an unbounded polygon [m].
    Returns:
        ``ax``.
    """
    from matplotlib.patches import Polygon as _MplPolygon  # noqa: PLC0415

    pts = [polygon.vertices] if not polygon.is_empty else []
    for tr in (com_xy, cop_xy):
        if tr is not None:
            pts.append(np.atleast_2d(np.asarray(tr, float)))
    if contacts:
        for m, R, x in contacts:
            o = _contact_outline(m, np.asarray(R, float), np.asarray(x, float))
            pts.append(o if o is not None else np.asarray(x, float)[None, :2])
    allp = np.vstack(pts) if pts else np.zeros((1, 2))
    lo, hi = allp.min(axis=0) - clip, allp.max(axis=0) + clip

    verts = polygon.vertices if polygon.bounded else polygon.clipped_vertices(lo, hi)
    if verts.shape[0] >= 3:
        ax.add_patch(_MplPolygon(verts, closed=True, facecolor=color, alpha=0.15,
                                 edgecolor=color, linewidth=1.5, label=label))
    elif verts.shape[0] == 2:
        ax.plot(verts[:, 0], verts[:, 1], "-", color=color, linewidth=2, label=label)
    elif verts.shape[0] == 1:
        ax.plot(verts[:, 0], verts[:, 1], "o", color=color, label=label)
    if contacts:
        first_r = first_p = True
        for m, R, x in contacts:
            o = _contact_outline(m, np.asarray(R, float), np.asarray(x, float))
            if o is not None:
                ax.add_patch(_MplPolygon(o, closed=True, fill=False, edgecolor="0.3",
                                         linewidth=1.0, linestyle="--",
                                         label="contact area" if first_r else None))
                first_r = False
            else:
                xx = np.asarray(x, float)
                ax.plot([xx[0]], [xx[1]], "x", color="0.3", markersize=8,
                        label="point contact" if first_p else None)
                first_p = False
    for tr, c, name in ((com_xy, "tab:red", "CoM"), (cop_xy, "tab:green", "CoP")):
        if tr is None:
            continue
        p = np.atleast_2d(np.asarray(tr, float))
        if p.shape[0] > 1:
            ax.plot(p[:, 0], p[:, 1], "-", color=c, linewidth=1.2, label=name)
            ax.plot(p[-1:, 0], p[-1:, 1], "o", color=c, markersize=4)
        else:
            ax.plot(p[:, 0], p[:, 1], "o", color=c, label=name)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    return ax
