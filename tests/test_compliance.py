"""Tests of wbc_bench.wbc.compliance (thesis Chapter 4)."""

import numpy as np
import pytest

from wbc_bench.wbc.compliance import CartesianCompliance
from wbc_bench.wbc.spatial import (
    adjoint_world,
    blockdiag_rotation,
    exp_so3,
    quat_to_rotation,
    rotation_to_quat,
    skew,
)

FRAMES = ("W", "A", "D")


def spd(rng: np.random.Generator, n: int, lo: float, hi: float) -> np.ndarray:
    Q = np.linalg.qr(rng.normal(size=(n, n)))[0]
    return Q @ np.diag(rng.uniform(lo, hi, size=n)) @ Q.T


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(42)


def make(rng, frame, damping=True) -> CartesianCompliance:
    K_t = spd(rng, 3, 200.0, 2000.0)  # N/m, non-diagonal
    K_r = spd(rng, 3, 20.0, 200.0)  # N m/rad, non-diagonal
    D = spd(rng, 6, 5.0, 50.0) if damping else None
    return CartesianCompliance(K_t, K_r, frame=frame, D=D)


def random_pose(rng, scale=0.3):
    return rng.normal(size=3) * scale, quat_to_rotation(rng.normal(size=4))


@pytest.mark.parametrize("frame", FRAMES)
def test_wrench_is_minus_gradient_of_potential(frame, rng):
    c = make(rng, frame, damping=False)
    h = 1e-6
    for _ in range(5):
        x, R = random_pose(rng)
        x_d, R_d = random_pose(rng)
        F, V = c.wrench(x, R, np.zeros(6), x_d, R_d)
        assert V == pytest.approx(c.potential(x, R, x_d, R_d), rel=1e-14)
        grad = np.empty(6)
        for k in range(3):
            e = np.zeros(3)
            e[k] = h
            grad[k] = (c.potential(x + e, R, x_d, R_d) - c.potential(x - e, R, x_d, R_d)) / (2 * h)
            # rotation on SO(3) with world-aligned omega: R <- exp(S(eps e_k)) R
            grad[3 + k] = (c.potential(x, exp_so3(e) @ R, x_d, R_d)
                           - c.potential(x, exp_so3(-e) @ R, x_d, R_d)) / (2 * h)
        np.testing.assert_allclose(F, -grad, rtol=1e-6, atol=1e-5)


@pytest.mark.parametrize("frame", FRAMES)
def test_translational_wrench_table_4_3(frame, rng):
    c = make(rng, frame, damping=False)
    x, R = random_pose(rng)
    x_d = rng.normal(size=3)
    F, V = c.wrench(x, R, np.zeros(6), x_d, R)  # no rotation error
    R_ref = {"W": np.eye(3), "A": R, "D": R}[frame]
    K = R_ref @ c.K_trans @ R_ref.T
    e = x - x_d
    np.testing.assert_allclose(F[:3], -K @ e, rtol=1e-12)
    tau = skew(e) @ K @ e if frame == "A" else np.zeros(3)  # (4.15)-(4.17)
    np.testing.assert_allclose(F[3:], tau, atol=1e-9)
    assert V == pytest.approx(0.5 * e @ K @ e, rel=1e-10)


@pytest.mark.parametrize("frame", FRAMES)
def test_small_rotation_torque_is_minus_K_theta(frame, rng):
    c = make(rng, frame, damping=False)
    x, R_d = random_pose(rng)
    th = rng.normal(size=3) * 1e-5
    F, V = c.wrench(x, exp_so3(th) @ R_d, np.zeros(6), x, R_d)
    R_ref = np.eye(3) if frame == "W" else R_d
    K_w = R_ref @ c.K_rot @ R_ref.T
    np.testing.assert_allclose(F[3:], -K_w @ th, rtol=1e-4, atol=1e-12)
    assert V == pytest.approx(0.5 * th @ K_w @ th, rel=1e-3)


@pytest.mark.parametrize("frame", FRAMES)
def test_rotational_potential_equals_quaternion_form_4_18(frame, rng):
    c = make(rng, frame, damping=False)
    for _ in range(10):
        x = rng.normal(size=3)
        R, R_d = quat_to_rotation(rng.normal(size=4)), quat_to_rotation(rng.normal(size=4))
        R_ref = {"W": np.eye(3), "A": R, "D": R_d}[frame]
        eta = rotation_to_quat(R_d.T @ R)[1:]  # vector part of the quaternion of R_DA
        V_quat = 2.0 * eta @ R_d.T @ R_ref @ c.K_rot @ R_ref.T @ R_d @ eta
        assert c.potential(x, R, x, R_d) == pytest.approx(V_quat, rel=1e-10, abs=1e-12)


@pytest.mark.parametrize("frame", FRAMES)
def test_potential_nonnegative_and_zero_only_at_setpoint(frame, rng):
    c = make(rng, frame, damping=False)
    x_d, R_d = random_pose(rng)
    assert abs(c.potential(x_d, R_d, x_d, R_d)) < 1e-12
    F, V = c.wrench(x_d, R_d, np.zeros(6), x_d, R_d)
    np.testing.assert_allclose(F, 0.0, atol=1e-12)
    for _ in range(50):
        x, R = random_pose(rng)
        assert c.potential(x, R, x_d, R_d) > 0.0
        assert c.potential(x_d, R, x_d, R_d) > 0.0
        assert c.potential(x, R_d, x_d, R_d) > 0.0
    # 180 deg rotation error: still positive (no spurious minimum)
    R_pi = exp_so3(np.array([0.0, 0.0, np.pi])) @ R_d
    assert c.potential(x_d, R_pi, x_d, R_d) > 1.0


@pytest.mark.parametrize("frame", FRAMES)
def test_damping_term_is_minus_D_dv(frame, rng):
    c = make(rng, frame, damping=True)
    x, R = random_pose(rng)
    x_d, R_d = random_pose(rng)
    v, v_d = rng.normal(size=6), rng.normal(size=6)
    F0, V0 = c.wrench(x, R, np.zeros(6), x_d, R_d)
    F, V = c.wrench(x, R, v, x_d, R_d, v_d)
    assert V == V0
    R_ref = {"W": np.eye(3), "A": R, "D": R_d}[frame]
    D = blockdiag_rotation(R_ref) @ c.D_prime @ blockdiag_rotation(R_ref).T  # Table 4.2
    if frame == "W":  # Table 4.4
        Om = np.eye(6)
        Om[3:, 3:] = R @ R_d.T
    else:
        Om = adjoint_world(x_d - x)
    np.testing.assert_allclose(c.omega_ad(x, R, x_d, R_d), Om)
    np.testing.assert_allclose(F - F0, -D @ (v - Om @ v_d), rtol=1e-12, atol=1e-10)
    # fixed setpoint
    F1, _ = c.wrench(x, R, v, x_d, R_d)
    np.testing.assert_allclose(F1 - F0, -D @ v, rtol=1e-12, atol=1e-10)
    # dissipation: the damping wrench never does positive work on the relative twist
    dv = v - Om @ v_d
    assert dv @ (F - F0) < 0.0


@pytest.mark.parametrize("frame", FRAMES)
def test_power_balance_with_moving_setpoint(frame, rng):
    """(4.7)/(4.11): dV/dt = -v_A^T F_A - v_D^T F_D with F_D = -Omega_AD^T F_A (stiffness only)."""
    c = make(rng, frame, damping=False)
    x, R = random_pose(rng)
    x_d, R_d = random_pose(rng)
    v, v_d = rng.normal(size=6), rng.normal(size=6)
    h = 1e-6

    def V_at(t):
        return c.potential(x + v[:3] * t, exp_so3(v[3:] * t) @ R,
                           x_d + v_d[:3] * t, exp_so3(v_d[3:] * t) @ R_d)

    Vdot = (V_at(h) - V_at(-h)) / (2 * h)
    F_A, _ = c.wrench(x, R, np.zeros(6), x_d, R_d)
    F_D = -c.omega_ad(x, R, x_d, R_d).T @ F_A  # (4.9)
    assert Vdot == pytest.approx(-(v @ F_A) - (v_d @ F_D), rel=1e-6, abs=1e-6)


def test_out_argument_and_diagonal_shortcuts(rng):
    c = CartesianCompliance([100.0, 200.0, 300.0], 50.0, D_trans=10.0, D_rot=[1.0, 2.0, 3.0])
    np.testing.assert_array_equal(c.K_trans, np.diag([100.0, 200.0, 300.0]))
    np.testing.assert_array_equal(c.K_rot, 50.0 * np.eye(3))
    np.testing.assert_array_equal(c.K_co, 25.0 * np.eye(3))  # 1/2 tr(K) I - K, (4.22)
    np.testing.assert_array_equal(np.diag(c.D_prime), [10, 10, 10, 1, 2, 3])
    out = np.empty(6)
    F, V = c.wrench(np.ones(3), np.eye(3), np.zeros(6), np.zeros(3), np.eye(3), out=out)
    assert F is out
    np.testing.assert_allclose(F, [-100, -200, -300, 0, 0, 0])
    assert V == pytest.approx(300.0)


def test_invalid_parameters_raise():
    with pytest.raises(ValueError, match="frame"):
        CartesianCompliance(1.0, 1.0, frame="B")
    with pytest.raises(ValueError, match="K_trans"):
        CartesianCompliance(np.diag([1.0, 0.0, 1.0]), 1.0)
    with pytest.raises(ValueError, match="K_rot"):
        CartesianCompliance(1.0, [[1.0, 0.5, 0], [0, 1, 0], [0, 0, 1]])
    with pytest.raises(ValueError, match="D"):
        CartesianCompliance(1.0, 1.0, D_rot=-1.0)
    with pytest.raises(ValueError, match="K_trans"):
        CartesianCompliance(np.ones((2, 2)), 1.0)


def _assert_same_wrench(a: CartesianCompliance, b: CartesianCompliance, rng, n: int = 20) -> None:
    for _ in range(n):
        x, x_d = rng.normal(0, 0.1, 3), rng.normal(0, 0.1, 3)
        R, R_d = exp_so3(rng.normal(0, 0.8, 3)), exp_so3(rng.normal(0, 0.8, 3))
        v, v_d = rng.normal(0, 1.0, 6), rng.normal(0, 1.0, 6)
        for vd in (None, v_d):  # fixed and moving setpoint
            Fa, Va = a.wrench(x, R, v, x_d, R_d, vd)
            Fb, Vb = b.wrench(x, R, v, x_d, R_d, vd)
            np.testing.assert_allclose(Fa, Fb, atol=1e-10)
            base, ra, rb = rng.normal(0, 10.0, 6), np.empty(6), np.empty(6)  # the cQP reference, too
            assert abs(a.reference_wrench(base, x, R, v, x_d, R_d, vd, ra) - Va) < 1e-10
            b.reference_wrench(base, x, R, v, x_d, R_d, vd, rb)
            np.testing.assert_allclose(ra, rb, atol=1e-10)
            assert abs(Va - Vb) < 1e-10


def _force_general_path(c: CartesianCompliance) -> None:
    """Make ``c`` take the general (4.10) path (wrench() and reference_wrench() choose
    the compiled short path by its packed gains ``_p_fast``)."""
    c.diagonal_fast = None
    c._p_fast = None


@pytest.mark.parametrize("frame", ["W", "A", "D"])
def test_diagonal_short_path_equals_general_path(frame, rng):
    """Scalar (any frame) or diagonal (frame W) stiffness/damping take a short path in
    wrench(); it must agree with the general (4.10) to rounding."""
    fast = CartesianCompliance(800.0, 30.0, 25.0, 0.7, frame=frame)
    slow = CartesianCompliance(800.0, 30.0, 25.0, 0.7, frame=frame)
    assert fast.diagonal_fast is not None
    _force_general_path(slow)
    _assert_same_wrench(fast, slow, rng)
    gains = (np.array([900.0, 700.0, 1500.0]), np.array([40.0, 25.0, 10.0]),
             np.array([20.0, 30.0, 10.0]), np.array([1.0, 0.5, 0.2]))
    aniso = CartesianCompliance(*gains, frame=frame)
    assert (aniso.diagonal_fast is not None) == (frame == "W")
    ref = CartesianCompliance(*gains, frame=frame)
    _force_general_path(ref)
    _assert_same_wrench(aniso, ref, rng)
