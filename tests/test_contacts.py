"""Tests of wbc_bench.wbc.contacts (thesis Section 3.4, Caron et al. 2015)."""

import numpy as np
import pytest
from scipy.optimize import nnls

from wbc_bench.wbc.contacts import (
    CaronCWC,
    ContactModel,
    PointContact,
    RectangularContact,
    caron_cwc_rows,
    make_contact_model,
)
from wbc_bench.wbc.spatial import blockdiag_rotation, quat_to_rotation

# off-centre foot of the benchmark robot: frame at the ankle projection
FOOT = dict(px_min=-0.08, px_max=0.13, py_min=-0.05, py_max=0.05)
MU = 0.7


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(7)


def corner_generators(model: CaronCWC) -> np.ndarray:
    """(6, 16) wrenches (u, c x u) of the 4 edges of the exact pyramid at each corner."""
    G = []
    for c in model.corners():
        for sx in (1.0, -1.0):
            for sy in (1.0, -1.0):
                u = np.array([sx * model.mu, sy * model.mu, 1.0])
                G.append(np.r_[u, np.cross(c, u)])
    return np.array(G).T


def sample_thesis_set(model: RectangularContact, rng, n: int) -> np.ndarray:
    """Rejection samples (n, 6) of the (3.42) polyhedron, f_z in [f_min, 500] N."""
    mt = model.mu_tilde
    lx = max(-model.px_min, model.px_max)
    out = []
    while len(out) < n:
        fz = rng.uniform(model.f_min, 500.0)
        px = rng.uniform(model.px_min, model.px_max)
        py = rng.uniform(model.py_min, model.py_max)
        F = np.array([
            rng.uniform(-mt, mt) * fz, rng.uniform(-mt, mt) * fz, fz,
            py * fz, -px * fz, rng.uniform(-mt, mt) * lx * fz,
        ])
        if model.contains(F):
            out.append(F)
    return np.array(out)


# --- (3.42) -----------------------------------------------------------------------------


def test_rectangular_matrix_matches_thesis_3_42():
    m = RectangularContact(-0.08, 0.13, -0.05, 0.06, mu=0.8, f_min=15.0)
    pxn, pxx, pyn, pyx = -0.08, 0.13, -0.05, 0.06
    mt = 0.8 / np.sqrt(2.0)
    # Thesis (3.42).  Rows 1-4: torque signs of the CoP definition (3.29)
    # (p_x = -tau_y/f_z, p_y = +tau_x/f_z); the print has the opposite signs
    # (3.31) and, in rows 3-4, the tau_x entry in the tau_y column.
    expected = np.array([
        [0, 0, -1, 0, 0, 0],
        [0, 0, pxn, 0, 1, 0],
        [0, 0, -pxx, 0, -1, 0],
        [0, 0, pyn, -1, 0, 0],
        [0, 0, -pyx, 1, 0, 0],
        [1, 0, -mt, 0, 0, 0],
        [-1, 0, -mt, 0, 0, 0],
        [0, -pxn, mt * pxn, 0, mt, 1],
        [0, pxn, mt * pxn, 0, mt, -1],
        [0, pxx, -mt * pxx, 0, -mt, -1],
        [0, -pxx, -mt * pxx, 0, -mt, 1],
    ], dtype=float)
    A, b = m.local_rows()
    assert m.n_rows == 11 and A.shape == (11, 6) and b.shape == (11,)
    np.testing.assert_allclose(A, expected, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(b, [-15.0] + [0.0] * 10)
    assert not A.flags.writeable


def test_rectangular_equals_printed_3_42_for_symmetric_rectangle():
    X, Y, mu = 0.1, 0.05, 0.6
    mt = mu / np.sqrt(2)
    # (3.42) as printed, with only the tau_x column typo of rows 4-5 fixed
    printed = np.array([
        [0, 0, -1, 0, 0, 0],
        [0, 0, -X, 0, -1, 0],
        [0, 0, -X, 0, 1, 0],
        [0, 0, -Y, 1, 0, 0],
        [0, 0, -Y, -1, 0, 0],
        [1, 0, -mt, 0, 0, 0],
        [-1, 0, -mt, 0, 0, 0],
        [0, X, -mt * X, 0, mt, 1],
        [0, -X, -mt * X, 0, mt, -1],
        [0, X, -mt * X, 0, -mt, -1],
        [0, -X, -mt * X, 0, -mt, 1],
    ])
    A, _ = RectangularContact(-X, X, -Y, Y, mu).local_rows()
    # same rows; the CoP pairs appear swapped
    np.testing.assert_allclose(A[[0, 2, 1, 4, 3, 5, 6, 7, 8, 9, 10]], printed, atol=1e-15)


def test_rectangular_rows_imply_cop_x_bounds():
    # rows 7+8 and 9+10 (rotational friction) give -px_max f_z <= tau_y <= -px_min f_z,
    # i.e. the CoP rows 1-2 with the (3.29) sign
    m = RectangularContact(**FOOT, mu=MU)
    A, _ = m.local_rows()
    mt = m.mu_tilde
    np.testing.assert_allclose((A[7] + A[8]) / (2 * mt), A[1], atol=1e-15)
    np.testing.assert_allclose((A[9] + A[10]) / (2 * mt), A[2], atol=1e-15)


def test_rectangular_classification():
    m = RectangularContact(**FOOT, mu=MU, f_min=10.0)
    mt = m.mu_tilde
    fz = 200.0

    def W(px=0.0, py=0.0, fx=0.0, fy=0.0, tz=0.0, f=fz):
        return np.array([fx, fy, f, py * f, -px * f, tz])

    assert m.contains(W())
    assert m.margin(W()) > 0.0
    # CoP near the (off-centre) front edge is fine, beyond any edge is not
    assert m.contains(W(px=0.125)) and m.contains(W(px=-0.075))
    assert m.contains(W(py=0.045)) and m.contains(W(py=-0.045))
    for bad in (W(px=0.135), W(px=-0.085), W(py=0.055), W(py=-0.055)):
        assert not m.contains(bad)
        assert m.margin(bad) < 0.0
    # unilaterality
    assert not m.contains(W(f=5.0))
    assert m.contains(W(f=10.0))
    # translational friction with mu_tilde = mu / sqrt 2
    assert m.contains(W(fx=0.99 * mt * fz)) and m.contains(W(fx=-0.99 * mt * fz))
    assert not m.contains(W(fx=1.01 * mt * fz)) and not m.contains(W(fx=-1.01 * mt * fz))
    assert m.contains(W(fy=0.99 * mt * fz)) and not m.contains(W(fy=1.01 * mt * fz))
    # rotational friction, CoP at the origin: front pyramid carries -px_min/L of f_z
    L = FOOT["px_max"] - FOOT["px_min"]
    fz_front = fz * (-FOOT["px_min"]) / L
    fz_back = fz * FOOT["px_max"] / L
    tz_max = mt * min(fz_front * L, fz_back * L)  # |tau_z| from (3.41) with f_y = 0
    assert m.contains(W(tz=0.99 * tz_max)) and m.contains(W(tz=-0.99 * tz_max))
    assert not m.contains(W(tz=1.01 * tz_max)) and not m.contains(W(tz=-1.01 * tz_max))


def test_margin_is_row_normalised_slack():
    m = RectangularContact(-0.1, 0.1, -0.05, 0.05, mu=MU, f_min=0.0)
    F = np.array([0.0, 0.0, 100.0, 0.0, 0.0, 0.0])
    A, b = m.local_rows()
    expected = np.min((b - A @ F) / np.linalg.norm(A, axis=1))
    assert m.margin(F) == pytest.approx(expected, rel=1e-14)
    # binding: rotational friction (3.41), slack mt*0.1*f_z over the row norm
    # (the CoP-y rows give 5/1.00125 = 4.99, the x-friction rows 49.5/1.116 = 44.4)
    mt = m.mu_tilde
    norm = np.sqrt(0.1**2 + (mt * 0.1) ** 2 + mt**2 + 1.0)
    assert m.margin(F) == pytest.approx(mt * 0.1 * 100.0 / norm, rel=1e-12)
    assert m.margin(np.array([0.0, 0.0, 100.0, 5.0, 0.0, 0.0])) == pytest.approx(0.0, abs=1e-12)


# --- (3.44) -----------------------------------------------------------------------------


def test_point_contact_matrix_matches_thesis_3_44():
    m = PointContact(f_min=5.0)
    expected = np.array([
        [0, 0, -1, 0, 0, 0],
        [1, 0, 0, 0, 0, 0], [-1, 0, 0, 0, 0, 0],
        [0, 1, 0, 0, 0, 0], [0, -1, 0, 0, 0, 0],
        [0, 0, 0, 1, 0, 0], [0, 0, 0, -1, 0, 0],
        [0, 0, 0, 0, 1, 0], [0, 0, 0, 0, -1, 0],
        [0, 0, 0, 0, 0, 1], [0, 0, 0, 0, 0, -1],
    ], dtype=float)
    A, b = m.local_rows()
    assert m.n_rows == 11
    np.testing.assert_array_equal(A, expected)
    np.testing.assert_array_equal(b, [-5.0] + [0.0] * 10)
    assert m.contains([0, 0, 20.0, 0, 0, 0])
    assert not m.contains([0, 0, 4.0, 0, 0, 0])
    assert not m.contains([0.1, 0, 20.0, 0, 0, 0])
    assert not m.contains([0, 0, 20.0, 0, 0, -0.01])
    assert m.margin([0, 0, 20.0, 0, 0, 0]) == 0.0  # equality pairs: margin <= 0


# --- Caron's CWC --------------------------------------------------------------------------


def test_caron_rows_centred_closed_form():
    X, Y, mu = 0.1, 0.05, 0.7
    A = caron_cwc_rows(X, Y, mu)
    assert A.shape == (16, 6)
    # the printed formulas of Caron et al. (2015), evaluated on random wrenches
    rng = np.random.default_rng(0)
    for w in rng.normal(size=(200, 6)) * [1, 1, 1, 0.1, 0.1, 0.1] + [0, 0, 3, 0, 0, 0]:
        fx, fy, fz, tx, ty, tz = w
        tmin = -mu * (X + Y) * fz + abs(Y * fx - mu * tx) + abs(X * fy - mu * ty)
        tmax = mu * (X + Y) * fz - abs(Y * fx + mu * tx) - abs(X * fy + mu * ty)
        closed = (abs(fx) <= mu * fz and abs(fy) <= mu * fz and abs(tx) <= Y * fz
                  and abs(ty) <= X * fz and tmin <= tz <= tmax)
        assert closed == bool(np.all(A @ w <= 0.0))


@pytest.mark.parametrize("geom", [FOOT, dict(px_min=-0.1, px_max=0.1, py_min=-0.03, py_max=0.03),
                                  dict(px_min=0.02, px_max=0.3, py_min=0.1, py_max=0.2)])
def test_caron_cwc_equals_cone_of_corner_pyramids(geom, rng):
    m = CaronCWC(**geom, mu=MU)
    A, b = m.local_rows()
    assert m.n_rows == 17 and A.shape == (17, 6)
    np.testing.assert_array_equal(b, np.zeros(17))
    G = corner_generators(m)
    S = A[1:] @ G
    # V in H: every generator (hence every corner force in the pyramids) satisfies all rows
    assert S.max() <= 1e-12
    for lam in rng.exponential(size=(300, 16)):
        assert m.contains(G @ lam, tol=1e-12)
    # tight: each of the 16 rows is a facet (5 linearly independent generators on it)
    for k in range(16):
        active = np.abs(S[k]) < 1e-12
        assert np.linalg.matrix_rank(G[:, active]) == 5, k
    # H in V: points of the H-cone are non-negative combinations of the generators
    for _ in range(100):
        # boundary point of the H-cone: from an interior point along a random ray
        w0 = G @ rng.exponential(size=16)
        d = rng.normal(size=6) * [1, 1, 1, 0.1, 0.1, 0.1]
        Ad, slack = A[1:] @ d, -(A[1:] @ w0)
        pos = Ad > 1e-12
        if not pos.any():
            continue
        w = w0 + np.min(slack[pos] / Ad[pos]) * d
        assert np.max(A[1:] @ w) == pytest.approx(0.0, abs=1e-9)
        _, res = nnls(G, w)
        assert res <= 1e-9 * max(1.0, np.linalg.norm(w))


def test_caron_cwc_shift_matches_centred_rows(rng):
    m = CaronCWC(**FOOT, mu=MU)
    c = m.center
    np.testing.assert_allclose(c, [0.025, 0.0, 0.0])
    A_c = caron_cwc_rows(0.105, 0.05, MU)
    for F in rng.normal(size=(50, 6)):
        # wrench moved from the frame origin to the centre, tau_c = tau + (0 - c) x f
        F_c = np.r_[F[:3], F[3:] + np.cross(-c, F[:3])]
        np.testing.assert_allclose(m.local_rows()[0][1:] @ F, A_c @ F_c, atol=1e-13)


def test_caron_cwc_unilaterality_row():
    m = CaronCWC(**FOOT, mu=MU, f_min=20.0)
    A, b = m.local_rows()
    np.testing.assert_array_equal(A[0], [0, 0, -1, 0, 0, 0])
    assert b[0] == -20.0
    assert not m.contains([0, 0, 19.0, 0, 0, 0])
    assert m.contains([0, 0, 21.0, 0, 0, 0])


def test_thesis_set_inside_cwc_up_to_lateral_cop_torque(rng):
    """(3.42) lies in the CWC except for the tau_z = -p_y f_x it neglects.

    The thesis' two pyramids sit on the x-axis (width neglected, Section 3.4.2).
    Spreading each line force laterally to reach the CoP p_y = tau_x/f_z and
    sharing f_x in proportion to the normal forces gives corner forces inside
    the exact pyramids whose wrench differs only by tau_z -= p_y f_x.
    """
    th = RectangularContact(**FOOT, mu=MU, f_min=10.0)
    cwc = CaronCWC(**FOOT, mu=MU, f_min=10.0)
    samples = sample_thesis_set(th, rng, 400)
    for F in samples:
        G = F.copy()
        G[5] -= F[3] * F[0] / F[2]
        assert cwc.contains(G, tol=1e-9)
        # with the CoP on the x-axis or without f_x the thesis wrench itself is inside
        F0 = F.copy()
        F0[3] = 0.0
        assert cwc.contains(F0, tol=1e-9)
        F1 = F.copy()
        F1[0] = 0.0
        assert cwc.contains(F1, tol=1e-9)
    # most thesis samples are inside as they are
    inside = np.mean([cwc.contains(F) for F in samples])
    assert inside > 0.9


def test_thesis_set_not_inside_cwc_at_corner_cop():
    # all load at the front-right corner (0.13, -0.05): corner force (fx, fy, fz) is
    # unique, tau_z = 0.13 fy + 0.05 fx, but (3.41) uses the x-axis lever only.
    th = RectangularContact(**FOOT, mu=MU)
    cwc = CaronCWC(**FOOT, mu=MU)
    mt, fz = th.mu_tilde, 100.0
    fx = fy = mt * fz
    F = np.array([fx, fy, fz, -0.05 * fz, -0.13 * fz, 0.13 * fy])
    assert th.contains(F)
    assert not cwc.contains(F)
    F_true = F.copy()
    F_true[5] = 0.13 * fy + 0.05 * fx
    assert cwc.contains(F_true, tol=1e-9)


def test_cwc_larger_than_thesis_set():
    th = RectangularContact(**FOOT, mu=MU)
    cwc = CaronCWC(**FOOT, mu=MU)
    fz = 100.0
    for F in (
        [0.9 * MU * fz, 0, fz, 0, 0, 0],  # f_x between mu/sqrt2 and mu
        [0.6 * MU * fz, 0.6 * MU * fz, fz, 0, 0, 0],  # diagonal, inside exact pyramid
        [0, 0, fz, 0, 0, 0.9 * MU * (0.105 + 0.05) * fz],  # pure yaw torque, CoP at centre
    ):
        F = np.asarray(F, float)
        F[4] = -0.025 * fz  # CoP at the rectangle centre
        assert cwc.contains(F) and not th.contains(F)


# --- common behaviour ---------------------------------------------------------------------


@pytest.mark.parametrize("kind,params", [
    ("rectangular", dict(FOOT, mu=MU, f_min=10.0)),
    ("point", dict(f_min=10.0)),
    ("caron_cwc", dict(FOOT, mu=MU, f_min=10.0)),
])
def test_world_rows_classify_rotated_wrenches_identically(kind, params, rng):
    m = make_contact_model(kind, **params)
    assert isinstance(m, ContactModel)
    A_loc, b_loc = m.local_rows()
    A_out, b_out = np.empty((m.n_rows, 6)), np.empty(m.n_rows)
    for _ in range(50):
        R = quat_to_rotation(rng.normal(size=4))
        A_w, b_w = m.world_rows(R, A_out, b_out)
        assert A_w is A_out and b_w is b_out
        np.testing.assert_allclose(A_w, A_loc @ blockdiag_rotation(R).T, atol=1e-14)
        F_loc = np.r_[rng.normal(size=2) * 20, rng.uniform(-20, 200),
                      rng.normal(size=3) * 4]
        if kind == "point" and rng.uniform() < 0.5:
            F_loc[[0, 1, 3, 4, 5]] = 0.0
        F_w = blockdiag_rotation(R) @ F_loc
        np.testing.assert_allclose(A_w @ F_w - b_w, A_loc @ F_loc - b_loc, atol=1e-10)
        assert bool(np.all(A_w @ F_w <= b_w + 1e-9)) == m.contains(F_loc)


def test_invalid_parameters_raise():
    with pytest.raises(ValueError, match="px"):
        RectangularContact(0.1, -0.1, -0.05, 0.05, mu=MU)
    with pytest.raises(ValueError, match="py"):
        RectangularContact(-0.1, 0.1, 0.01, 0.05, mu=MU)  # pyramids on x-axis outside
    with pytest.raises(ValueError, match="mu"):
        RectangularContact(-0.1, 0.1, -0.05, 0.05, mu=0.0)
    with pytest.raises(ValueError, match="f_min"):
        RectangularContact(-0.1, 0.1, -0.05, 0.05, mu=MU, f_min=-1.0)
    with pytest.raises(ValueError, match="f_min"):
        PointContact(f_min=float("nan"))
    with pytest.raises(ValueError, match="py"):
        CaronCWC(-0.1, 0.1, 0.05, 0.05, mu=MU)
    with pytest.raises(ValueError, match="unknown contact model"):
        make_contact_model("sphere")
    assert "RectangularContact(px_min=-0.08" in repr(RectangularContact(**FOOT, mu=MU))


def test_toe_off_contact_bounds_only_the_edge_forces():
    """Toe-off edge (9.1.2, 3.44): f_z >= f_min and the friction pyramid; torques are free
    (they belong to the interaction compliance)."""
    from wbc_bench.wbc.contacts import ToeOffContact, make_contact_model

    c = make_contact_model("toe_off", mu=0.5, f_min=10.0)
    assert isinstance(c, ToeOffContact) and c.n_rows == 5
    mt = 0.5 / np.sqrt(2.0)
    assert c.contains([0.99 * mt * 100, -0.99 * mt * 100, 100.0, 30.0, -40.0, 5.0])
    assert not c.contains([1.01 * mt * 100, 0.0, 100.0, 0.0, 0.0, 0.0])
    assert not c.contains([0.0, 0.0, 9.0, 0.0, 0.0, 0.0])
    with pytest.raises(ValueError):
        ToeOffContact(mu=0.0)


def test_contact_models_pickle_as_their_parameters():
    """A contact model unpickles into the same rows (rebuilt by its constructor) from a
    few hundred bytes: what MCB-ACT sends to the helper process inside a tick."""
    import pickle

    from wbc_bench.wbc.contacts import CaronCWC, PointContact, RectangularContact, ToeOffContact

    for m in (RectangularContact(-0.05, 0.12, -0.04, 0.05, 0.5, 5.0), PointContact(2.0), ToeOffContact(0.6, 1.0),
              CaronCWC(-0.05, 0.12, -0.04, 0.05, 0.5, 5.0)):
        data = pickle.dumps(m, protocol=pickle.HIGHEST_PROTOCOL)
        m2 = pickle.loads(data)
        assert type(m2) is type(m) and len(data) < 300
        for a, b in zip(m.local_rows(), m2.local_rows()):
            np.testing.assert_array_equal(a, b)
            assert not b.flags.writeable
        assert repr(m2) == repr(m)
