"""Feasibility of the overall support wrench and the static support polygon (thesis Sec. 3.6).

Polyhedron of feasible overall support wrenches (Fig. 3.11)
-----------------------------------------------------------
Each support contact i has a polyhedral model ``P_i = {^iF_i : A_i ^iF_i <= b_i}``
in its contact frame T_i (:mod:`wbc_bench.wbc.contacts`, (3.42), (3.44), Caron's CWC).
The overall support wrench the contacts can produce, given at a reference
point ``x_ref`` (the world origin by default) in world-aligned coordinates, is
the Minkowski sum (3.48)

    P = T_1 P_1 (+) ... (+) T_psi P_psi,     T_i = Ad(I, x_ref - x_i)^T diag(R_i, R_i)

where ``diag(R_i, R_i)`` re-expresses the wrench of T_i in world axes and
``Ad(I, x_ref - x_i)^T`` (3.8) moves it from the contact origin ``x_i`` to
``x_ref``: ``tau_ref = tau_i + (x_i - x_ref) x f_i`` (the same map as
:func:`wbc_bench.wbc.spatial.shift_wrench`).  In the H-representation this is the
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
of :mod:`wbc_bench.wbc.contacts`)::

    tau_x = +m g (x_c,y - x_ref,y)
    tau_y = -m g (x_c,x - x_ref,x)                                   (3.52*)

The printed (3.52) has the opposite signs (``tau_x = -m g x_c,y``, ``tau_y = +m
g x_c,x``), consistent with the thesis' flipped CoP formula (3.31)/(3.36) (see
:mod:`wbc_bench.wbc.contacts`) but not with its (3.8).  The intersection (3.53)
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

from wbc_bench.wbc.feasibility.polytopes import (EmptyPolyhedron, FeasibilityError, HRepresentation,
                                                 NumericalFailure, VRepresentation, h_to_v, minkowski_sum, v_to_h)
from wbc_bench.wbc.feasibility.polyhedron import (FeasibleWrenchPolyhedron, cache_info, clear_cache,
                                                  configuration_key, contact_vrep, feasible_wrench_polyhedron,
                                                  wrench_map_to)
from wbc_bench.wbc.feasibility.support_polygon import SupportPolygon, static_support_polygon
from wbc_bench.wbc.feasibility.plot import plot_support_polygon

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
