"""Tests of wbc_bench.wbc.feasibility (thesis Sec. 3.6: Fig. 3.11, (3.46)-(3.56)).

Independent references: closed-form statics of flat feet, the convex hull of
the contact areas (Fig. 3.10), and a linear program over the individual
contact wrenches (scipy HiGHS) / the wrench-distribution cQP (6.108)-(6.111),
neither of which goes through the Minkowski sum or cdd.
"""

import math

import numpy as np
import pytest
from scipy.optimize import linprog
from scipy.spatial import ConvexHull

cdd = pytest.importorskip("cdd")

from wbc_bench.wbc.contacts import CaronCWC, PointContact, RectangularContact  # noqa: E402
from wbc_bench.wbc.feasibility import (  # noqa: E402
    EmptyPolyhedron,
    FeasibleWrenchPolyhedron,
    cache_info,
    clear_cache,
    configuration_key,
    contact_vrep,
    feasible_wrench_polyhedron,
    h_to_v,
    minkowski_sum,
    plot_support_polygon,
    static_support_polygon,
    v_to_h,
    wrench_map_to,
)
from wbc_bench.robots.toro_like import SOLE_PX, SOLE_PY, TORO_MASS  # noqa: E402
from wbc_bench.wbc.spatial import exp_so3, shift_wrench  # noqa: E402
from wbc_bench.wbc.qp import QPStatus, WrenchDistributionQP, stacked_contact_map  # noqa: E402

G = 9.81
MASS = TORO_MASS
W = MASS * G
I3 = np.eye(3)
#: Frame on a wall at +y: x_c = world x, y_c = world z, z_c = world -y (into the robot).
R_WALL_LEFT = np.array([[1.0, 0.0, 0.0], [0.0, 0.0, -1.0], [0.0, 1.0, 0.0]])
HAND_Z = 1.35  # shoulder height of the TORO-like robot [m]


def foot(mu=0.5, f_min=50.0, cls=RectangularContact):
    return cls(SOLE_PX[0], SOLE_PX[1], SOLE_PY[0], SOLE_PY[1], mu, f_min)


def knee(f_min=20.0):  # knee pad 0.18 m (along x) x 0.03 m
    return RectangularContact(-0.09, 0.09, -0.015, 0.015, 0.5, f_min)


def feet(mu=0.5, f_min=50.0, cls=RectangularContact):
    return [(foot(mu, f_min, cls), I3, np.array([0.0, 0.1, 0.0])),
            (foot(mu, f_min, cls), I3, np.array([0.0, -0.1, 0.0]))]


def wall_hand(f_min=20.0, x=0.0):
    return (PointContact(f_min), R_WALL_LEFT, np.array([x, 0.6, HAND_Z]))


def rect_corners_xy(model, R, x):
    c = np.array([[px, py, 0.0] for px in (model.px_min, model.px_max)
                  for py in (model.py_min, model.py_max)])
    return (c @ np.asarray(R).T + x)[:, :2]


# ------------------------------------------------------------ LP references
def _lp_data(contacts):
    """Contact rows in the local frames and the map to the world origin."""
    n = len(contacts)
    A_ub, b_ub, T = [], [], np.zeros((6, 6 * n))
    for i, (m, R, x) in enumerate(contacts):
        A, b = m.local_rows()
        row = np.zeros((A.shape[0], 6 * n))
        row[:, 6 * i:6 * i + 6] = A
        A_ub.append(row)
        b_ub.append(b)
        T[:, 6 * i:6 * i + 6] = wrench_map_to(R, x, np.zeros(3))
    return np.vstack(A_ub), np.concatenate(b_ub), T


def lp_feasible(contacts, F0):
    """Is the world-origin wrench F0 = sum_i T_i F_i with A_i F_i <= b_i? (exact LP)."""
    A_ub, b_ub, T = _lp_data(contacts)
    nv = T.shape[1]
    res = linprog(np.zeros(nv), A_ub=A_ub, b_ub=b_ub, A_eq=T, b_eq=F0,
                  bounds=[(None, None)] * nv, method="highs")
    assert res.status in (0, 2), res.message
    return res.status == 0


def lp_ray_max(contacts, F0, d):
    """max t with F0 + t d producible (LP over the contact wrenches)."""
    A_ub, b_ub, T = _lp_data(contacts)
    nv = T.shape[1]
    c = np.zeros(nv + 1)
    c[-1] = -1.0
    Aeq = np.hstack([T, -d[:, None]])
    res = linprog(c, A_ub=np.hstack([A_ub, np.zeros((A_ub.shape[0], 1))]), b_ub=b_ub,
                  A_eq=Aeq, b_eq=F0, bounds=[(None, None)] * (nv + 1), method="highs")
    if res.status == 3:
        return math.inf
    assert res.status == 0, res.message
    return -res.fun


def lp_polygon_support(contacts, u):
    """max u . (x, y) of CoM positions allowing static balance (LP; inf if unbounded)."""
    A_ub, b_ub, T = _lp_data(contacts)
    nv = T.shape[1]
    # sum_i T_i F_i = (0, 0, W, W y, -W x, 0)  (3.52*)
    Aeq = np.hstack([T, np.zeros((6, 2))])
    Aeq[3, -1] = -W
    Aeq[4, -2] = W
    beq = np.array([0.0, 0.0, W, 0.0, 0.0, 0.0])
    c = np.zeros(nv + 2)
    c[-2:] = -np.asarray(u, float)
    res = linprog(c, A_ub=np.hstack([A_ub, np.zeros((A_ub.shape[0], 2))]), b_ub=b_ub,
                  A_eq=Aeq, b_eq=beq, bounds=[(None, None)] * (nv + 2), method="highs")
    if res.status == 3:
        return math.inf
    assert res.status == 0, res.message
    return -res.fun


def cqp_residual(contacts, F_c, x_c):
    """Residual |Ad^T F - F_c| of the cQP (6.108)-(6.111) with a dominant Q_c.

    ``None`` when the QP falls back: with point contacts (3.44), whose rows
    hold equalities as pairs of inequalities, daqp occasionally reports a
    (wrong) infeasibility.
    """
    psi = len(contacts)
    qp = WrenchDistributionQP(psi, [m.n_rows for m, _, _ in contacts], 0, regularization=1e-9)
    AdT = stacked_contact_map(np.array([x for _, _, x in contacts]), x_c)
    A_list, b_list = [], []
    for m, R, _ in contacts:
        A, b = m.world_rows(R)
        A_list.append(A.copy())
        b_list.append(b.copy())
    qp.update(AdT, F_c, np.zeros(6 * psi), np.full(6 * psi, 1e-6), np.full(6, 1e6),
              A_list, b_list, np.ones(psi, dtype=bool))
    sol = qp.solve()
    if sol.status != QPStatus.OPTIMAL:
        return None
    return float(np.linalg.norm(AdT @ sol.F - F_c))


def assert_polygon_matches_lp(contacts, poly, n_dirs=24, atol=1e-6):
    """The polygon's support function equals the LP's in ``n_dirs`` directions (the
    polygon must be bounded: unbounded cases are tested on their own)."""
    assert poly.bounded and np.isfinite(poly.area)
    for a in np.linspace(0, 2 * np.pi, n_dirs, endpoint=False):
        u = np.array([np.cos(a), np.sin(a)])
        ref = lp_polygon_support(contacts, u)
        got = float((poly.vertices @ u).max())
        assert got == pytest.approx(ref, abs=atol), (a, got, ref)


# ------------------------------------------------------------ fixtures
@pytest.fixture(scope="module")
def poly_feet():
    return feasible_wrench_polyhedron(feet())


@pytest.fixture(scope="module")
def config_hand():
    return feet() + [wall_hand()]


@pytest.fixture(scope="module")
def config_tilted():
    """Feet, a hand on a wall and a knee pad on a tilted, raised block (non-coplanar)."""
    R_knee = exp_so3(np.array([0.0, -0.3, 0.2]))
    return feet() + [wall_hand(x=0.15), (knee(), R_knee, np.array([0.42, 0.12, 0.18]))]


# ------------------------------------------------------------ contact V-representations
def test_contact_vrep_finite_part_is_the_f_min_slice_of_the_cone():
    v = contact_vrep(foot())
    assert v.points.shape == (16, 6) and v.rays.shape == (16, 6) and v.lines.shape[0] == 0
    np.testing.assert_allclose(v.points[:, 2], 50.0, atol=1e-9)
    # every vertex is f_min * r / r_z for an extreme ray r of the cone
    scaled = 50.0 * v.rays / v.rays[:, 2:3]
    d = np.linalg.norm(v.points[:, None] - scaled[None], axis=-1)
    assert d.min(axis=1).max() < 1e-8 and d.min(axis=0).max() < 1e-8
    cone = contact_vrep(foot(f_min=0.0))  # cdd omits the apex of a cone: added back
    np.testing.assert_allclose(cone.points, np.zeros((1, 6)))
    assert cone.rays.shape == (16, 6)
    pt = contact_vrep(PointContact(20.0))
    np.testing.assert_allclose(pt.points, [[0, 0, 20.0, 0, 0, 0]], atol=1e-12)
    np.testing.assert_allclose(pt.rays, [[0, 0, 1.0, 0, 0, 0]], atol=1e-12)


def test_h_to_v_raises_on_empty_set():
    with pytest.raises(EmptyPolyhedron):
        h_to_v(np.array([[1.0], [-1.0]]), np.array([-1.0, -1.0]))


def test_v_to_h_roundtrip_of_a_cube_with_redundant_points():
    pts = np.array([[x, y, z] for x in (0, 1) for y in (0, 1) for z in (0, 1)], float)
    pts = np.vstack([pts, [[0.5, 0.5, 0.5], [0.2, 0.3, 0.9]]])  # interior points
    from wbc_bench.wbc.feasibility import VRepresentation
    h = v_to_h(VRepresentation(pts, np.zeros((0, 3)), np.zeros((0, 3))))
    assert h.A.shape == (6, 3) and h.A_eq.shape[0] == 0
    s = minkowski_sum([VRepresentation(pts, np.zeros((0, 3)), np.zeros((0, 3)))] * 2)
    assert s.points.shape == (8, 3)  # [0, 2]^3
    np.testing.assert_allclose(np.sort(s.points.max(axis=0)), [2, 2, 2])


# ------------------------------------------------------------ adjoint direction (3.8)
def test_wrench_map_moves_the_wrench_with_the_transposed_adjoint():
    rng = np.random.default_rng(0)
    R = exp_so3(rng.normal(size=3))
    x = rng.normal(size=3)
    x_ref = rng.normal(size=3)
    F = rng.normal(size=6)
    F_world = np.r_[R @ F[:3], R @ F[3:]]
    np.testing.assert_allclose(wrench_map_to(R, x, x_ref) @ F,
                               shift_wrench(F_world, x, x_ref), atol=1e-12)
    # a pure force f at x has the torque (x - x_ref) x f about x_ref
    f = np.array([0.0, 0.0, 100.0])
    Fo = wrench_map_to(I3, x, x_ref) @ np.r_[f, 0, 0, 0]
    np.testing.assert_allclose(Fo[3:], np.cross(x - x_ref, f), atol=1e-12)


def test_point_contact_in_front_produces_negative_tau_y_at_the_origin():
    """f_z = 100 N at x = (1, 0, 0): tau about the origin = x x f = (0, -100, 0)."""
    P = FeasibleWrenchPolyhedron([(PointContact(10.0), I3, np.array([1.0, 0.0, 0.0]))])
    assert P.contains(np.array([0, 0, 100.0, 0, -100.0, 0]))
    assert not P.contains(np.array([0, 0, 100.0, 0, 100.0, 0]))
    # (3.51): the wrench required at a CoM straight above the contact is producible,
    # the same wrench required at a CoM above the origin is not
    F_c = np.array([0, 0, 100.0, 0, 0, 0])
    assert P.contains(F_c, x_c=np.array([1.0, 0.0, 0.8]))
    assert not P.contains(F_c, x_c=np.array([0.0, 0.0, 0.8]))
    assert P.n_equalities == 5 and P.n_facets == 1


# ------------------------------------------------------------ single contact = model
def _canonical_rows(A, b, A_eq=None, b_eq=None):
    d = A.shape[1]
    arr = np.hstack([b[:, None], -A])
    lin = set()
    if A_eq is not None and A_eq.shape[0]:
        lin = set(range(arr.shape[0], arr.shape[0] + A_eq.shape[0]))
        arr = np.vstack([arr, np.hstack([b_eq[:, None], -A_eq])])
    M = cdd.matrix_from_array(arr, lin_set=lin, rep_type=cdd.RepType.INEQUALITY)
    cdd.matrix_canonicalize(M)
    a = np.asarray(M.array, float).reshape(-1, d + 1)
    ineq = np.array([i not in M.lin_set for i in range(a.shape[0])])
    Ar, br = -a[ineq, 1:], a[ineq, 0]
    n = np.linalg.norm(Ar, axis=1)
    return Ar / n[:, None], br / n


def _same_rows(A1, b1, A2, b2, atol=1e-7):
    X = np.hstack([A1, b1[:, None]])
    Y = np.hstack([A2, b2[:, None]])
    assert X.shape == Y.shape, (X.shape, Y.shape)
    d = np.linalg.norm(X[:, None] - Y[None], axis=-1)
    assert d.min(axis=1).max() < atol and d.min(axis=0).max() < atol


@pytest.mark.parametrize("model", [foot(), foot(mu=0.9, f_min=0.0), foot(cls=CaronCWC), knee()],
                         ids=["rect", "rect_fmin0", "caron", "knee"])
def test_single_contact_polyhedron_equals_the_contact_model(model):
    A, b = model.local_rows()
    P = FeasibleWrenchPolyhedron([(model, I3, np.zeros(3))])
    _same_rows(P.A, P.b, *_canonical_rows(A, b))
    # rotated and shifted: rows A diag(R, R)^T Ad(I, x)^T (thesis 3.6, x_ref = 0)
    R = exp_so3(np.array([0.2, -0.4, 0.7]))
    x = np.array([0.3, -0.2, 0.5])
    P2 = FeasibleWrenchPolyhedron([(model, R, x)])
    A_w = np.linalg.solve(wrench_map_to(R, x, np.zeros(3)).T, A.T).T  # A T^-1
    _same_rows(P2.A, P2.b, *_canonical_rows(A_w, b))


def test_rectangular_model_rows_1_2_are_redundant_after_canonicalization():
    P = FeasibleWrenchPolyhedron([(foot(), I3, np.zeros(3))])
    assert P.n_facets == 9  # 11 rows of (3.42) minus the CoP-x rows implied by 7-10


# ------------------------------------------------------------ support polygon: feet
@pytest.mark.parametrize("mu,cls", [(0.2, RectangularContact), (0.5, RectangularContact),
                                    (1.0, RectangularContact), (0.5, CaronCWC)])
def test_two_feet_polygon_is_the_convex_hull_of_the_soles_for_any_friction(mu, cls):
    contacts = feet(mu=mu, f_min=0.0, cls=cls)
    poly = feasible_wrench_polyhedron(contacts).support_polygon(MASS, G)
    hull = np.array([[SOLE_PX[0], -0.1 + SOLE_PY[0]], [SOLE_PX[1], -0.1 + SOLE_PY[0]],
                     [SOLE_PX[1], 0.1 + SOLE_PY[1]], [SOLE_PX[0], 0.1 + SOLE_PY[1]]])
    assert poly.bounded and poly.vertices.shape == (4, 2)
    d = np.linalg.norm(poly.vertices[:, None] - hull[None], axis=-1)
    assert d.min(axis=1).max() < 1e-3 and d.min(axis=0).max() < 1e-3
    assert poly.area == pytest.approx(0.21 * 0.29, abs=1e-6)
    assert poly.contains([0.0, 0.0]) and not poly.contains([0.0, 0.15])


def test_minimum_normal_force_shrinks_the_feet_polygon_laterally():
    """Each foot carries >= f_min: y_max = 0.145 - 0.2 f_min / (m g); x unchanged."""
    poly = feasible_wrench_polyhedron(feet(f_min=50.0)).support_polygon(MASS, G)
    y = 0.1 + SOLE_PY[1] - 0.2 * 50.0 / W
    ref = np.array([[SOLE_PX[0], -y], [SOLE_PX[1], -y], [SOLE_PX[1], y], [SOLE_PX[0], y]])
    d = np.linalg.norm(poly.vertices[:, None] - ref[None], axis=-1)
    assert d.min(axis=1).max() < 1e-6 and poly.vertices.shape == (4, 2)
    # (3.54): torques about the origin, (3.52*): tau_x = W y, tau_y = -W x
    tau = np.array([W * 0.05, -W * 0.1])
    assert np.all(poly.A_tau @ tau <= poly.b_tau + 1e-6)
    assert poly.contains([0.1, 0.05])


def test_polygon_is_empty_when_the_minimum_forces_exceed_the_weight():
    poly = static_support_polygon(feet(f_min=400.0), MASS, G)  # 800 N > 749.5 N
    assert poly.is_empty and not poly.contains([0.0, 0.0])


def test_polygon_edges_follow_the_ccw_vertices(poly_feet):
    poly = poly_feet.support_polygon(MASS, G)
    v = poly.vertices
    e = np.roll(v, -1, axis=0) - v
    assert np.all(e[:, 0] * np.roll(e, -1, axis=0)[:, 1] - e[:, 1] * np.roll(e, -1, axis=0)[:, 0] > 0)
    np.testing.assert_allclose(np.einsum("ij,ij->i", poly.A, v), poly.b, atol=1e-9)
    np.testing.assert_allclose(np.einsum("ij,ij->i", poly.A, np.roll(v, -1, axis=0)), poly.b, atol=1e-9)
    assert poly.margin([0.0, 0.0]) == pytest.approx(-SOLE_PX[0], abs=1e-9)  # back edge
    assert poly.margin([0.0, 1.0]) == pytest.approx(v[:, 1].max() - 1.0, abs=1e-9)


# ------------------------------------------------------------ hands, knees, non-coplanar
def test_hand_on_a_side_wall_shifts_the_polygon_towards_the_wall(config_hand):
    """A hand on a wall at +y pushes the robot towards -y with 20 N <= f <= feet friction.

    Statics about the origin: W y_c = sum_i f_z,i p_y,i + z_h f (the hand's
    torque (0, y_h, z_h) x (0, -f, 0) = (z_h f, 0, 0)).  The far edge recedes
    by z_h f_min / W; the near edge grows by z_h mu~ (the feet can give at
    most mu~ W = mu / sqrt(2) W lateral force, rows 7-10 of (3.42)).
    """
    base = feasible_wrench_polyhedron(feet()).support_polygon(MASS, G)
    poly = feasible_wrench_polyhedron(config_hand).support_polygon(MASS, G)
    y0 = base.vertices[:, 1].max()
    mt = 0.5 / math.sqrt(2.0)
    assert poly.vertices[:, 1].max() == pytest.approx(y0 + HAND_Z * mt, abs=1e-6)
    assert poly.vertices[:, 1].min() == pytest.approx(-y0 + HAND_Z * 20.0 / W, abs=1e-6)
    assert poly.vertices[:, 1].max() - y0 > 0.45  # grows towards the wall ...
    assert poly.vertices[:, 1].min() > base.vertices[:, 1].min()  # ... recedes on the far side
    assert poly.area > base.area
    assert_polygon_matches_lp(config_hand, poly)


def test_polyhedron_sizes_and_conversion_method(config_hand, config_tilted):
    P = feasible_wrench_polyhedron(feet())
    assert (P.n_vertices, P.n_rays, P.n_facets, P.method) == (32, 32, 29, "cdd")
    P = feasible_wrench_polyhedron(config_hand)
    assert (P.n_vertices, P.n_rays, P.n_facets, P.method) == (30, 29, 41, "cdd")
    # general position (tilted knee): too many generators for floating-point cdd
    P = feasible_wrench_polyhedron(config_tilted)
    assert P.method == "qhull" and P.n_facets > 500
    # only point contacts: lower-dimensional, verified cdd path
    P = FeasibleWrenchPolyhedron([wall_hand(), (PointContact(0.0), I3, np.zeros(3))])
    assert P.method == "cdd" and P.n_equalities == 4 and P.n_vertices == 1


def test_kneeling_polygon_is_the_hull_of_soles_and_knee_pads():
    """Coplanar horizontal contacts, f_min = 0: the hull of the contact areas (Fig. 3.10)."""
    contacts = feet(f_min=0.0) + [(knee(0.0), I3, np.array([0.45, 0.1, 0.0])),
                                  (knee(0.0), I3, np.array([0.45, -0.1, 0.0]))]
    poly = feasible_wrench_polyhedron(contacts).support_polygon(MASS, G)
    corners = np.vstack([rect_corners_xy(m, R, x) for m, R, x in contacts])
    hull = corners[ConvexHull(corners).vertices]
    d = np.linalg.norm(poly.vertices[:, None] - hull[None], axis=-1)
    assert poly.vertices.shape == hull.shape
    assert d.min(axis=1).max() < 1e-3 and d.min(axis=0).max() < 1e-3
    assert poly.vertices[:, 0].max() == pytest.approx(0.45 + 0.09, abs=1e-6)


def test_raised_knees_with_friction_exceed_the_hull_of_the_projections():
    """Horizontal contacts at different heights: opposing friction forces at the feet
    (z = 0) and knees (z = 0.25 m) form a couple about y, so the static polygon is
    larger than the hull of the projected areas (it is not for coplanar contacts)."""
    contacts = feet(f_min=0.0) + [(knee(0.0), I3, np.array([0.45, 0.1, 0.25])),
                                  (knee(0.0), I3, np.array([0.45, -0.1, 0.25]))]
    poly = feasible_wrench_polyhedron(contacts).support_polygon(MASS, G)
    corners = np.vstack([rect_corners_xy(m, R, x) for m, R, x in contacts])
    assert np.all(poly.contains(corners, tol=1e-9))
    hull = ConvexHull(corners)
    assert poly.area > hull.volume + 1e-3
    assert_polygon_matches_lp(contacts, poly)


def test_one_knee_with_minimum_forces_enlarges_the_polygon_forwards(poly_feet):
    """Knee pad at x = 0.45 m (f_min 20 N), feet f_min 50 N: the extreme CoM positions
    put all force above f_min on the knee's front edge / the heels."""
    contacts = feet() + [(knee(), I3, np.array([0.45, 0.1, 0.0]))]
    poly = feasible_wrench_polyhedron(contacts).support_polygon(MASS, G)
    x_max = ((W - 100.0) * (0.45 + 0.09) + 100.0 * SOLE_PX[1]) / W
    assert poly.vertices[:, 0].max() == pytest.approx(x_max, abs=1e-6)
    x_min = ((W - 120.0) * SOLE_PX[0] + 100.0 * SOLE_PX[0] + 20.0 * (0.45 - 0.09)) / W
    assert poly.vertices[:, 0].min() == pytest.approx(x_min, abs=1e-6)
    assert_polygon_matches_lp(contacts, poly)


def test_non_coplanar_tilted_contacts_polygon_matches_lp(config_tilted):
    poly = feasible_wrench_polyhedron(config_tilted).support_polygon(MASS, G)
    assert poly.bounded and poly.vertices.shape[0] >= 5
    assert_polygon_matches_lp(config_tilted, poly, n_dirs=32)


def test_floor_and_ceiling_grip_gives_an_unbounded_polygon():
    """Floor at the origin, ceiling (normal -z) 1 m ahead: a vertical couple of any size."""
    R_ceiling = np.diag([1.0, -1.0, -1.0])
    contacts = [(foot(f_min=0.0), I3, np.zeros(3)),
                (foot(f_min=0.0), R_ceiling, np.array([1.0, 0.0, 2.0]))]
    poly = static_support_polygon(FeasibleWrenchPolyhedron(contacts), MASS, G)
    assert not poly.bounded and poly.area == math.inf
    assert lp_polygon_support(contacts, [-1.0, 0.0]) == math.inf
    assert np.any(poly.rays[:, 0] < -0.5)
    assert poly.contains([-50.0, 0.0])


# ------------------------------------------------------------ polyhedron vs LP / cQP
def _boundary_samples(P, rng, n, x_c):
    F0 = np.array([0.0, 0.0, W, 0.0, 0.0, 0.0])  # static wrench at x_c (inside)
    A_c, b = P.rows_at(x_c)
    out = []
    while len(out) < n:
        d = rng.normal(size=6) * np.array([150, 150, 300, 30, 30, 15])
        Ad = A_c @ d
        with np.errstate(divide="ignore"):
            t = np.where(Ad > 1e-12, (b - A_c @ F0) / Ad, np.inf).min()
        if not np.isfinite(t):
            continue
        s = rng.uniform(0.9, 0.995) if len(out) % 2 else rng.uniform(1.005, 1.1)
        out.append((F0 + s * t * d, s < 1.0, d, t))
    return F0, out


@pytest.mark.parametrize("name", ["feet", "hand", "tilted"])
def test_classification_agrees_with_lp_and_cqp_near_the_boundary(name, config_hand, config_tilted):
    contacts = {"feet": feet(), "hand": config_hand, "tilted": config_tilted}[name]
    P = feasible_wrench_polyhedron(contacts)
    rng = np.random.default_rng({"feet": 1, "hand": 2, "tilted": 3}[name])
    x_c = np.array([0.02, 0.01, 0.9])
    _, samples = _boundary_samples(P, rng, 100, x_c)
    n_cqp = n_fallback = 0
    for k, (F_c, inside, _, _) in enumerate(samples):
        assert P.contains(F_c, x_c) == inside
        F0 = shift_wrench(F_c, x_c, np.zeros(3))
        assert lp_feasible(contacts, F0) == inside, (k, P.margin(F_c, x_c))
        r = cqp_residual(contacts, F_c, x_c)
        if r is None:
            n_fallback += 1
            continue
        assert (r < 1e-3) == inside, (k, r)
        n_cqp += 1
    assert n_fallback <= 10 and n_cqp >= 90
    # the batch query agrees with the scalar one
    Fs = np.array([s[0] for s in samples])
    np.testing.assert_array_equal(P.contains(Fs, x_c), [s[1] for s in samples])


@pytest.mark.parametrize("name", ["feet", "hand", "tilted"])
def test_boundary_along_random_rays_matches_lp(name, config_hand, config_tilted):
    contacts = {"feet": feet(), "hand": config_hand, "tilted": config_tilted}[name]
    P = feasible_wrench_polyhedron(contacts)
    rng = np.random.default_rng(11)
    x_c = np.zeros(3)
    F0, samples = _boundary_samples(P, rng, 25, x_c)
    for _, _, d, t in samples:
        assert lp_ray_max(contacts, F0, d) == pytest.approx(t, rel=1e-6, abs=1e-9)


def test_four_rectangular_contacts_kneeling(poly_feet):
    contacts = feet() + [(knee(), I3, np.array([0.45, 0.1, 0.0])),
                         (knee(), I3, np.array([0.45, -0.1, 0.0]))]
    P = feasible_wrench_polyhedron(contacts)
    rng = np.random.default_rng(5)
    F0, samples = _boundary_samples(P, rng, 10, np.zeros(3))
    for _, _, d, t in samples:
        assert lp_ray_max(contacts, F0, d) == pytest.approx(t, rel=1e-6)
    poly = P.support_polygon(MASS, G)
    assert_polygon_matches_lp(contacts, poly, n_dirs=12)


# ------------------------------------------------------------ (3.51), margin, x_ref
def test_contains_at_com_equals_rows_at_and_reference_point(poly_feet):
    rng = np.random.default_rng(3)
    x_ref = np.array([0.3, -0.2, 0.1])
    P_ref = FeasibleWrenchPolyhedron(feet(), x_ref=x_ref)
    for _ in range(50):
        x_c = rng.normal(size=3) * [0.1, 0.1, 0.3] + [0, 0, 0.9]
        F = np.array([0, 0, W, 0, 0, 0]) + rng.normal(size=6) * [40, 40, 100, 8, 8, 4]
        A_c, b = poly_feet.rows_at(x_c)
        inside = bool(np.all(A_c @ F <= b + 1e-6))
        assert poly_feet.contains(F, x_c) == inside
        assert P_ref.contains(F, x_c) == inside
        assert (poly_feet.margin(F, x_c) > 0) == inside
        assert P_ref.margin(F, x_c) == pytest.approx(poly_feet.margin(F, x_c), abs=1e-7)


def test_margin_is_the_distance_to_the_nearest_facet_at_the_com():
    """Single point contact below the CoM: f_z >= 20 N is the only inequality."""
    x = np.array([0.2, 0.1, 0.0])
    P = FeasibleWrenchPolyhedron([(PointContact(20.0), I3, x)])
    x_c = x + [0, 0, 0.8]
    assert P.margin(np.array([0, 0, 50.0, 0, 0, 0]), x_c) == pytest.approx(-0.0, abs=1e-9)
    # equalities (no torque, no tangential force) make the margin <= 0: a lateral
    # force of 3 N at the CoM is 3 N off the affine hull in the CoM coordinates
    m = P.margin(np.array([3.0, 0, 50.0, 0, 0, 0]), x_c)
    assert m < -1.0
    rng = np.random.default_rng(0)
    P2 = feasible_wrench_polyhedron(feet())
    Fs = rng.normal(size=(20, 6)) * 50 + [0, 0, W, 0, 0, 0]
    xs = rng.normal(size=(20, 3)) * 0.05 + [0, 0, 0.9]
    np.testing.assert_allclose(P2.margin(Fs, xs), [P2.margin(F, xc) for F, xc in zip(Fs, xs)])


# ------------------------------------------------------------ cache
def test_cache_returns_the_same_object_for_the_same_configuration():
    clear_cache()
    c1 = feet()
    P1 = feasible_wrench_polyhedron(c1)
    # same kinds, parameters and poses (up to rounding, -0.0) -> same object
    c2 = [(foot(), I3 + 1e-9, np.array([1e-9, 0.1, -0.0])), (foot(), I3, np.array([0.0, -0.1, 0.0]))]
    assert feasible_wrench_polyhedron(c2) is P1
    assert configuration_key(c1) == configuration_key(c2) == P1.key
    assert feasible_wrench_polyhedron(feet(mu=0.6)) is not P1  # other parameters
    moved = [c1[0], (c1[1][0], I3, np.array([0.0, -0.12, 0.0]))]
    assert feasible_wrench_polyhedron(moved) is not P1  # other pose
    assert feasible_wrench_polyhedron(feet(cls=CaronCWC)) is not P1  # other kind
    info = cache_info()
    assert info["hits"] == 1 and info["misses"] == 4 and info["size"] == 4
    clear_cache()
    assert feasible_wrench_polyhedron(c1) is not P1


def test_invalid_contacts_raise():
    with pytest.raises(ValueError):
        FeasibleWrenchPolyhedron([])
    with pytest.raises(ValueError):
        FeasibleWrenchPolyhedron([(foot(), 2 * I3, np.zeros(3))])
    with pytest.raises(TypeError):
        FeasibleWrenchPolyhedron([("foot", I3, np.zeros(3))])
    with pytest.raises(ValueError):
        static_support_polygon(feet(), -1.0)


# ------------------------------------------------------------ plot
def test_plot_support_polygon_draws_polygon_trajectories_and_contacts(config_hand):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    poly = static_support_polygon(config_hand, MASS, G)
    fig, ax = plt.subplots()
    t = np.linspace(0, 1, 50)
    com = np.column_stack([0.02 * np.sin(6 * t), 0.3 * t])
    cop = com + 0.01
    out = plot_support_polygon(ax, poly, com_xy=com, cop_xy=cop, contacts=config_hand)
    assert out is ax
    assert len(ax.patches) == 3  # polygon + two soles
    labels = [ln.get_label() for ln in ax.lines]
    assert "CoM" in labels and "CoP" in labels and "point contact" in labels
    # unbounded polygons are clipped
    R_ceiling = np.diag([1.0, -1.0, -1.0])
    contacts = [(foot(f_min=0.0), I3, np.zeros(3)),
                (foot(f_min=0.0), R_ceiling, np.array([1.0, 0.0, 2.0]))]
    plot_support_polygon(ax, static_support_polygon(FeasibleWrenchPolyhedron(contacts), MASS))
    plt.close(fig)


def test_nearly_degenerate_sum_with_a_point_contact_hand_builds():
    """Regression (E10, HandSupport-v0 seed 0 at the hand switch): feet + a point-contact
    hand whose Minkowski sum makes Qhull stop with a "wide merge" topology error and
    cdd fail (or crash); Qhull's fallback options give the polyhedron, verified against
    its generators, with the same feasible set as a 0.1 um shifted input."""
    from wbc_bench.wbc.contacts import PointContact, RectangularContact
    from wbc_bench.wbc.feasibility import feasible_wrench_polyhedron

    foot = RectangularContact(-0.08, 0.13, -0.045, 0.045, 0.5, 50.0)
    c = [
        (foot, np.array([[0.9999970089168089, -0.0024309961220280113, -0.00026910089313048714],
                         [0.0024314319778285017, 0.9999957133709518, 0.001631373120526458],
                         [0.00026513387786525344, -0.001632022541470557, 0.9999986331022912]]),
         np.array([0.008053254958480022, 0.09689931366178259, -3.2539154293936834e-06])),
        (foot, np.array([[0.9999965165520825, -0.0026319725542078725, -0.00019900797570690748],
                         [0.002632310276976971, 0.999995062696368, 0.0017162533299756259],
                         [0.00019448986148357106, -0.0017167712022361937, 0.9999985074340528]]),
         np.array([-0.008053254958480057, -0.09689931366178257, 3.2539154302263507e-06])),
        (PointContact(20.0), np.array([[0.6997157612317286, 0.7144194658650205, 0.0016371551671758406],
                                       [-0.7144213327113118, 0.699714278814814, 0.0014447801416072523],
                                       [-0.00011336179004894917, -0.0021805540129861134, 0.9999976161638089]]),
         np.array([0.051529789340420275, -0.3837557103239019, 0.9006405397155275])),
    ]
    P = feasible_wrench_polyhedron(c)
    P2 = feasible_wrench_polyhedron([(cm, R, x + 1e-7) for cm, R, x in c])
    assert P.n_facets > 300
    mg = 76.4 * 9.81
    assert P.contains(np.array([0.0, 0.0, mg, 0.0, 0.0, 0.0]))  # standing over the feet' middle
    assert not P.contains(np.array([0.0, 0.0, mg, mg * 0.3, 0.0, 0.0]))  # CoM 30 cm to the left
    rng = np.random.default_rng(0)
    W = rng.normal(size=(5000, 6)) * np.r_[200, 200, 800, 100, 100, 50] + np.r_[0, 0, mg, 0, 0, 0]
    inside = (W @ P.A.T - P.b <= 1e-6).all(axis=1)
    np.testing.assert_array_equal(inside, (W @ P2.A.T - P2.b <= 1e-6).all(axis=1))
    assert 0.05 < inside.mean() < 0.95


def test_knife_edge_configuration_is_built_by_a_perturbed_retry():
    """Regression (HandSupport-v0 stance before the switch, feet + point-contact hand, the
    poses expressed 0.5 m below the origin): on the exact poses Qhull's merged facets miss
    generators and cdd cycles (NumericalFailure here); feasible_wrench_polyhedron retries
    with 1e-9 perturbed poses and builds the polyhedron."""
    from wbc_bench.wbc.contacts import PointContact, RectangularContact
    from wbc_bench.wbc.feasibility import feasible_wrench_polyhedron

    foot = RectangularContact(-0.08, 0.13, -0.045, 0.045, 0.5, 50.0)
    c = [
        (foot, np.array([[0.999997086286237, -0.002410351084824775, -0.0001327655239625877],
                         [0.002410365301673883, 0.9999970893379667, 0.00010702667017070894],
                         [0.00013250716567651376, -0.00010734637173784572, 0.9999999854593038]]),
         np.array([0.008012968989169955, 0.09689882292116977, -0.500002645113337])),
        (foot, np.array([[0.9999964687896097, -0.002656495542667161, -7.375461723233435e-05],
                         [0.002656508843748376, 0.9999964551236424, 0.00018083393726148455],
                         [7.327397123315553e-05, -0.00018102922849175165, 0.9999999809296718]]),
         np.array([-0.008012968989169953, -0.09689882292116977, -0.49999735488666275])),
        (PointContact(20.0), np.array([[0.7067978662937408, 0.7073670791390522, 0.008282001744819646],
                                       [-0.7073723519758176, 0.7065768623442336, 0.01932597371359288],
                                       [0.007818686770518161, -0.019518016038117245, 0.9997789331582857]]),
         np.array([0.05273336063499303, -0.3848714845608487, 0.4027874007694574])),
    ]
    P = feasible_wrench_polyhedron(c)
    mg = 76.4 * 9.81
    assert P.n_facets > 300
    assert P.contains(np.array([0.0, 0.0, mg, 0.0, 0.0, 0.0]))  # standing over the feet' middle
    assert not P.contains(np.array([0.0, 0.0, mg, mg * 0.3, 0.0, 0.0]))  # CoM 30 cm to the left


_SIDEWAYS_HAND = """
import numpy as np
from wbc_bench.wbc.contacts import PointContact, RectangularContact
from wbc_bench.wbc.feasibility import feasible_wrench_polyhedron

foot = RectangularContact(-0.08, 0.13, -0.045, 0.045, 0.5, 50.0)
c = [
    (foot, np.array([[0.9999970862862385, -0.0024103510840443126, -0.00013276552395665667],
                     [0.0024103653008934463, 0.9999970893379682, 0.00010702667038763877],
                     [0.00013250716567002937, -0.0001073463719546565, 0.9999999854593037]]),
     np.array([0.008012968989339283, 0.09689882292136114, -2.6451133346983013e-06])),
    (foot, np.array([[0.9999964687896074, -0.002656495543447646, -7.375461723342462e-05],
                     [0.0026565088445288723, 0.9999964551236398, 0.0001808339374510226],
                     [7.327397123351159e-05, -0.00018102922868134814, 0.9999999809296715]]),
     np.array([-0.008012968989339281, -0.09689882292136112, 2.645113334920346e-06])),
    (PointContact(20.0), np.array([[1.0, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]]),
     np.array([0.05273336063501859, -0.25, 1.2])),
]
P = feasible_wrench_polyhedron(c)
mg = 76.4 * 9.81
print(P.n_facets, int(P.contains(np.array([0.0, 0.0, mg, 0.0, 0.0, 0.0]))),
      int(P.contains(np.array([0.0, 0.0, mg, mg * 0.2, 0.0, 0.0]))),
      int(P.contains(np.array([0.0, 0.0, mg, -mg * 0.25, 0.0, 0.0]))))
"""


def test_sideways_pushing_hand_does_not_abort_the_conversion():
    """Regression: feet + a point-contact hand whose normal is horizontal (the handle
    pushes it sideways, 1.2 m up): cdd's double description gives a wrong 13-row
    H-representation on which its LP-based canonicalisation corrupts the heap and aborts
    the process (free(): invalid next size). Full-dimensional results are therefore
    reduced to their facets by incidence with the generators; the polyhedron builds (in a
    subprocess, so that a regression fails this test instead of killing the run), holds
    the standing wrench, and the hand's push lets the CoM lean towards the handle (25 cm
    to that side, beyond the right sole's edge at 14 cm, is supported) but not beyond
    the left sole (20 cm to the other side)."""
    import subprocess
    import sys

    out = subprocess.run([sys.executable, "-c", _SIDEWAYS_HAND], capture_output=True, text=True, timeout=300)
    assert out.returncode == 0, out.stderr[-2000:]
    n_facets, standing, away, towards = map(int, out.stdout.split())
    assert n_facets > 20
    assert standing == 1 and towards == 1 and away == 0
