"""The static support polygon (3.52)-(3.56) of a feasible-wrench polyhedron."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Sequence

import numpy as np
from numpy.typing import ArrayLike, NDArray

from wbc_bench.wbc.feasibility.polyhedron import FeasibleWrenchPolyhedron, feasible_wrench_polyhedron
from wbc_bench.wbc.feasibility.polytopes import (GRAVITY, Array, Contact, EmptyPolyhedron, NumericalFailure, _convert,
                                                 _match_rows, h_to_v)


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


