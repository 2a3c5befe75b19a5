"""The locked-inertia MPC (thesis 8.20-8.27): its prediction, the equality reduction, the
default distribution, anticipation, the torque rows and failure handling, on a rigid
body with two feet and two point-contact hands (no simulation)."""

import numpy as np
import pytest

from wbc_bench.wbc.contacts import PointContact, RectangularContact
from wbc_bench.wbc.locked_inertia import LockedInertiaGains, LockedInertiaMPC, rpy_of, rpy_rate_map
from wbc_bench.wbc.qp import G0
from wbc_bench.wbc.spatial import skew

MASS = 76.0
#: contact frames: feet on the floor (z up), hands on a wall ahead (normal -x)
POS = np.array([[0.0, 0.1, 0.0], [0.0, -0.1, 0.0], [0.4, 0.25, 1.15], [0.4, -0.25, 1.15]])
R_HAND = np.array([[0.0, 0.0, -1.0], [0.0, -1.0, 0.0], [-1.0, 0.0, 0.0]])  # z axis -x
ROTS = [np.eye(3), np.eye(3), R_HAND, R_HAND]
X_C = np.array([0.03, 0.0, 0.97])


def _models():
    foot = RectangularContact(-0.08, 0.13, -0.045, 0.045, 0.5, 50.0)
    hand = PointContact(5.0)
    return [foot, foot, hand, hand]


def _rows(models):
    A, lb, ub = [], [], []
    for cm, R in zip(models, ROTS):
        n = cm.n_qp_rows
        a, l, u = np.empty((n, 6)), np.empty(n), np.empty(n)
        cm.world_qp_rows(R, a, l, u)
        A.append(a), lb.append(l), ub.append(u)
    return A, lb, ub


def _AdT():
    """Ad^T: a wrench (f, tau) at frame i to the CoM: (f, tau + (x_i - x_c) x f)."""
    cols = []
    for p in POS:
        Ad = np.eye(6)
        Ad[3:, 0:3] = skew(p - X_C)
        cols.append(Ad)
    return np.hstack(cols)


M_CC = np.diag([MASS, MASS, MASS, 12.0, 11.0, 3.0])


def _static_default():
    """Hands at 15 N along their normals, the feet carrying the rest (static equilibrium)."""
    u = np.zeros(24)
    for i in (2, 3):
        u[6 * i:6 * i + 3] = R_HAND[:, 2] * 15.0
    AdT = _AdT()
    r = MASS * G0 - AdT @ u
    A = AdT[:, 0:12]
    u[0:12] = A.T @ np.linalg.solve(A @ A.T, r)
    return u


def _zeta0():
    return np.r_[X_C, 0.0, 0.0, 0.0, np.zeros(6)]


def _plan(mpc, zeta_d, u_d=None, zeta0=None, JT=None, tau_max=None, rows=None):
    A, lb, ub = rows or _rows(_models())
    return mpc.solve(_zeta0() if zeta0 is None else zeta0, M_CC, _AdT(), zeta_d,
                     _static_default() if u_d is None else u_d, A, lb, ub, JT, tau_max)


def _mpc(n_torque=0, **g):
    return LockedInertiaMPC([cm.n_qp_rows for cm in _models()], n_torque, MASS, LockedInertiaGains(**g))


def test_rest_at_the_setpoint_keeps_the_default_distribution():
    mpc = _mpc()
    zd = np.tile(_zeta0(), (mpc.N, 1))
    plan = _plan(mpc, zd)
    assert plan.ok
    np.testing.assert_allclose(plan.u, np.tile(_static_default(), (mpc.N, 1)), atol=1e-6)
    np.testing.assert_allclose(plan.zeta, zd, atol=1e-9)  # nothing moves
    np.testing.assert_allclose(plan.accel, 0.0, atol=1e-9)


def test_prediction_is_the_euler_discretisation_8_21():
    """zeta of the plan = (8.21) stepped with the plan's own inputs."""
    mpc = _mpc()
    z0 = _zeta0() + np.r_[0.0, 0.0, 0.0, 0.02, -0.03, 0.1, 0.05, -0.02, 0.0, 0.1, 0.0, -0.2]
    zd = np.tile(_zeta0() + np.r_[0.05, 0, 0, 0, 0.08, 0, np.zeros(6)], (mpc.N, 1))
    plan = _plan(mpc, zd, zeta0=z0)
    assert plan.ok
    Phi = np.eye(6)
    Phi[3:, 3:] = rpy_rate_map(z0[3:6])
    Minv = np.linalg.inv(M_CC)
    z = z0.copy()
    for k in range(mpc.N):
        v = z[6:]
        z = np.r_[z[:6] + mpc.T * Phi @ v, v + mpc.T * Minv @ (_AdT() @ plan.u[k] - MASS * G0)]
        np.testing.assert_allclose(plan.zeta[k], z, atol=1e-10)


def test_point_contacts_carry_only_a_normal_force_and_every_row_holds():
    mpc = _mpc()
    zd = np.tile(_zeta0() + np.r_[0.08, 0.02, 0, 0, 0.1, 0, np.zeros(6)], (mpc.N, 1))
    plan = _plan(mpc, zd)
    assert plan.ok
    A, lb, ub = _rows(_models())
    for u in plan.u:
        for i in range(4):
            F = u[6 * i:6 * i + 6]
            s = A[i] @ F
            assert np.all(s >= lb[i] - 1e-6) and np.all(s <= ub[i] + 1e-6)
        for i in (2, 3):  # along the wall's normal, >= f_min = 5 N, no torque
            f = u[6 * i:6 * i + 3]
            np.testing.assert_allclose(np.cross(f, R_HAND[:, 2]), 0.0, atol=1e-9)
            assert f @ R_HAND[:, 2] >= 5.0 - 1e-6
            np.testing.assert_allclose(u[6 * i + 3:6 * i + 6], 0.0, atol=1e-9)
    assert mpc.n_vars == mpc.N * (12 + 2)  # a point contact's five equalities eliminated


def test_a_previewed_step_is_anticipated_within_the_horizon_only():
    """A 5 cm forward step of the reference at the horizon's last step already moves the
    plan (the first input accelerates the CoM forwards, the hands push less, 8.2.2); a
    step beyond the horizon changes nothing."""
    mpc = _mpc()
    zd = np.tile(_zeta0(), (mpc.N, 1))
    zd[-1, 0] += 0.05
    plan = _plan(mpc, zd)
    assert plan.ok and plan.accel[0] > 0.01
    hands_x = plan.u[0][[12, 18]]  # the wall's force on the hands (world x, backwards)
    assert np.all(hands_x > -15.0 + 0.1)  # less than the 15 N default
    far = _plan(_mpc(), np.tile(_zeta0(), (mpc.N, 1)))
    np.testing.assert_allclose(far.accel, 0.0, atol=1e-9)


def test_torque_rows_bound_every_step_8_27():
    rng = np.random.default_rng(0)
    JT = rng.normal(0.0, 0.3, (6, 24))
    free = _plan(_mpc(), np.tile(_zeta0() + np.r_[0.1, 0, 0, 0, 0, 0, np.zeros(6)], (10, 1)))
    tau_free = np.abs(free.u @ JT.T).max()
    tau_max = np.full(6, 0.6 * tau_free)
    mpc = _mpc(n_torque=6)
    plan = _plan(mpc, np.tile(_zeta0() + np.r_[0.1, 0, 0, 0, 0, 0, np.zeros(6)], (10, 1)), JT=JT, tau_max=tau_max)
    assert plan.ok
    assert np.abs(plan.u @ JT.T).max() <= tau_max[0] + 1e-6
    with pytest.raises(ValueError, match="torque rows"):
        _plan(_mpc(n_torque=6), np.tile(_zeta0(), (10, 1)))


def test_an_infeasible_problem_is_counted_and_falls_back():
    """A torque row that bounds the left foot's normal force to 1 N against its f_min of
    50 N (3.42) leaves no feasible input: counted, and the defaults are the plan."""
    JT = np.zeros((1, 24))
    JT[0, 2] = 1.0
    mpc = _mpc(n_torque=1)
    plan = _plan(mpc, np.tile(_zeta0(), (mpc.N, 1)), JT=JT, tau_max=np.array([1.0]))
    assert not plan.ok and mpc.n_failed == 1
    np.testing.assert_allclose(plan.u[0], _static_default())  # the defaults (no previous plan)
    again = _plan(mpc, np.tile(_zeta0(), (mpc.N, 1)), JT=JT, tau_max=np.array([1.0]))
    assert not again.ok and mpc.n_failed == 2
    np.testing.assert_allclose(again.u, plan.u)  # the previous plan shifted (constant here)


def test_gains_are_checked_and_rpy_round_trips():
    with pytest.raises(ValueError):
        LockedInertiaGains(horizon=0)
    with pytest.raises(ValueError):
        LockedInertiaGains(Q_force=0.0)
    with pytest.raises(ValueError):
        LockedInertiaGains(sampling=-0.05)
    from scipy.spatial.transform import Rotation

    R = Rotation.from_euler("ZYX", [0.3, -0.2, 0.1]).as_matrix()
    np.testing.assert_allclose(rpy_of(R), [0.1, -0.2, 0.3], atol=1e-12)
