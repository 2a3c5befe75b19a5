"""Tests of wbc_bench.wbc.spatial (thesis Section 3.1)."""

import numpy as np
import pytest

from wbc_bench.wbc.spatial import (
    adjoint,
    adjoint_inv,
    adjoint_world,
    blockdiag_rotation,
    exp_so3,
    quat_to_rotation,
    quat_wxyz_to_xyzw,
    quat_xyzw_to_wxyz,
    rotate_wrench,
    rotation_error,
    rotation_to_quat,
    shift_twist,
    shift_wrench,
    skew,
    vee,
)


def random_rotation(rng: np.random.Generator) -> np.ndarray:
    q = rng.normal(size=4)
    return quat_to_rotation(q)


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(1234)


def test_skew_is_cross_product_and_definition_3_1(rng):
    a, b = rng.normal(size=3), rng.normal(size=3)
    S = skew(a)
    np.testing.assert_allclose(S @ b, np.cross(a, b), atol=1e-15)
    np.testing.assert_array_equal(skew([1.0, 2.0, 3.0]), [[0, -3, 2], [3, 0, -1], [-2, 1, 0]])
    np.testing.assert_allclose(S, -S.T)
    np.testing.assert_allclose(vee(S), a)


def test_adjoint_block_structure_and_inverse(rng):
    R, x = random_rotation(rng), rng.normal(size=3)
    Ad = adjoint(R, x)
    np.testing.assert_allclose(Ad[:3, :3], R)
    np.testing.assert_allclose(Ad[:3, 3:], skew(x) @ R)
    np.testing.assert_allclose(Ad[3:, :3], 0.0)
    np.testing.assert_allclose(Ad[3:, 3:], R)
    np.testing.assert_allclose(adjoint_inv(R, x) @ Ad, np.eye(6), atol=1e-14)
    np.testing.assert_allclose(Ad @ adjoint_inv(R, x), np.eye(6), atol=1e-14)
    out = np.empty((6, 6))
    assert adjoint(R, x, out) is out
    np.testing.assert_array_equal(out, Ad)


def test_adjoint_world_is_adjoint_with_identity(rng):
    x = rng.normal(size=3)
    np.testing.assert_allclose(adjoint_world(x), adjoint(np.eye(3), x))


def test_shift_wrench_torque_about_new_point(rng):
    F = rng.normal(size=6)
    x_from, x_to = rng.normal(size=3), rng.normal(size=3)
    G = shift_wrench(F, x_from, x_to)
    np.testing.assert_allclose(G[:3], F[:3])
    np.testing.assert_allclose(G[3:], F[3:] + np.cross(x_from - x_to, F[:3]), atol=1e-14)
    # (3.8): F_B = Ad(I, x_AB)^T F_A with x_AB = x_B - x_A, A = from, B = to
    np.testing.assert_allclose(G, adjoint_world(x_to - x_from).T @ F, atol=1e-14)
    # a pure force through the new point has no torque there
    f = np.array([1.0, -2.0, 3.0])
    F_p = np.r_[f, np.cross(x_to - x_from, f)]  # force applied at x_to, seen at x_from
    np.testing.assert_allclose(shift_wrench(F_p, x_from, x_to)[3:], 0.0, atol=1e-14)


def test_adjoint_maps_twists_like_rigid_body_velocity(rng):
    # body: R(t) = exp(S(w t)) R0, points p(t) = c(t) + R(t) r
    w, vc = rng.normal(size=3), rng.normal(size=3)
    R0 = random_rotation(rng)
    c0 = rng.normal(size=3)
    rA, rB = rng.normal(size=3), rng.normal(size=3)

    def points(t):
        R = exp_so3(w * t) @ R0
        c = c0 + vc * t
        return c + R @ rA, c + R @ rB

    h = 1e-6
    (xa_p, xb_p), (xa_m, xb_m) = points(h), points(-h)
    xa, xb = points(0.0)
    vA = np.r_[(xa_p - xa_m) / (2 * h), w]
    vB = np.r_[(xb_p - xb_m) / (2 * h), w]
    # (3.7): v_A = Ad(I, x_AB) v_B
    np.testing.assert_allclose(adjoint_world(xb - xa) @ vB, vA, atol=1e-8)
    np.testing.assert_allclose(shift_twist(vB, xb, xa), vA, atol=1e-8)


def test_power_invariance_world_and_body(rng):
    xa, xb = rng.normal(size=3), rng.normal(size=3)
    vB, FA = rng.normal(size=6), rng.normal(size=6)
    vA = shift_twist(vB, xb, xa)
    FB = shift_wrench(FA, xa, xb)
    assert vA @ FA == pytest.approx(vB @ FB, rel=1e-12)
    # body coordinates (3.4)/(3.5)
    R_ab, x_ab = random_rotation(rng), rng.normal(size=3)
    Ad = adjoint(R_ab, x_ab)
    vB_body, FA_body = rng.normal(size=6), rng.normal(size=6)
    assert (Ad @ vB_body) @ FA_body == pytest.approx(vB_body @ (Ad.T @ FA_body), rel=1e-12)


def test_blockdiag_rotation_and_rotate_wrench(rng):
    R, F = random_rotation(rng), rng.normal(size=6)
    B = blockdiag_rotation(R)
    np.testing.assert_allclose(B @ F, np.r_[R @ F[:3], R @ F[3:]])
    np.testing.assert_allclose(rotate_wrench(R, F), B @ F)
    np.testing.assert_allclose(rotate_wrench(R.T, rotate_wrench(R, F)), F, atol=1e-14)
    # rotation commutes with the shift: shift then rotate the lever arm consistently
    xa, xb = rng.normal(size=3), rng.normal(size=3)
    np.testing.assert_allclose(
        rotate_wrench(R, shift_wrench(F, xa, xb)),
        shift_wrench(rotate_wrench(R, F), R @ xa, R @ xb), atol=1e-13,
    )


def test_exp_and_rotation_error_roundtrip(rng):
    for scale in (1e-9, 1e-3, 1.0, 3.0):
        th = rng.normal(size=3)
        th *= scale / np.linalg.norm(th)
        R_d = random_rotation(rng)
        R = exp_so3(th) @ R_d
        np.testing.assert_allclose(R @ R.T, np.eye(3), atol=1e-14)
        np.testing.assert_allclose(rotation_error(R, R_d), th, atol=1e-12, rtol=1e-9)
    # rotation by pi about z
    Rz = np.diag([-1.0, -1.0, 1.0])
    np.testing.assert_allclose(np.abs(rotation_error(Rz, np.eye(3))), [0, 0, np.pi], atol=1e-12)
    np.testing.assert_allclose(rotation_error(np.eye(3), np.eye(3)), 0.0)


def test_quaternion_conventions(rng):
    # 90 deg about z, MuJoCo order (w, x, y, z)
    q = np.array([np.cos(np.pi / 4), 0.0, 0.0, np.sin(np.pi / 4)])
    np.testing.assert_allclose(quat_to_rotation(q), [[0, -1, 0], [1, 0, 0], [0, 0, 1]], atol=1e-15)
    np.testing.assert_allclose(quat_wxyz_to_xyzw(q), [0, 0, np.sin(np.pi / 4), np.cos(np.pi / 4)])
    np.testing.assert_allclose(quat_xyzw_to_wxyz(quat_wxyz_to_xyzw(q)), q)
    for _ in range(20):
        qr = rng.normal(size=4)
        qr /= np.linalg.norm(qr)
        qr *= np.sign(qr[0])
        np.testing.assert_allclose(rotation_to_quat(quat_to_rotation(qr)), qr, atol=1e-12)
    # agrees with SciPy (scalar-last)
    from scipy.spatial.transform import Rotation

    qr = rng.normal(size=4)
    np.testing.assert_allclose(
        quat_to_rotation(qr), Rotation.from_quat(quat_wxyz_to_xyzw(qr)).as_matrix(), atol=1e-14
    )
    with pytest.raises(ValueError):
        quat_to_rotation(np.zeros(4))


def test_quaternion_round_trip_fast_path():
    from wbc_bench.wbc.spatial import exp_so3, quat_to_rotation, rotation_to_quat

    rng = np.random.default_rng(5)
    for _ in range(50):
        R = exp_so3(rng.normal(0, 2.0, 3))
        q = rotation_to_quat(R)
        assert q[0] >= 0 and abs(np.linalg.norm(q) - 1) < 1e-12
        np.testing.assert_allclose(quat_to_rotation(q), R, atol=1e-12)


def test_compiled_quaternion_conversions_match_mujoco():
    """The tick's compiled quaternion <-> matrix conversions equal MuJoCo's, in all four
    branches of the matrix -> quaternion conversion (up to the quaternion's sign)."""
    import mujoco
    from scipy.spatial.transform import Rotation

    from wbc_bench.wbc.spatial import mat2quat_kernel, quat2mat_kernel

    rots = list(Rotation.random(200, random_state=0).as_matrix())
    rots += [np.diag([1.0, -1.0, -1.0]), np.diag([-1.0, 1.0, -1.0]), np.diag([-1.0, -1.0, 1.0])]
    q, q_mj, R = np.empty(4), np.empty(4), np.empty((3, 3))
    for Rm in rots:
        mat2quat_kernel(np.ascontiguousarray(Rm), q)
        mujoco.mju_mat2Quat(q_mj, np.ascontiguousarray(Rm).ravel())
        assert min(np.abs(q - q_mj).max(), np.abs(q + q_mj).max()) < 1e-12
        quat2mat_kernel(3.0 * q, R)  # normalises first
        np.testing.assert_allclose(R, Rm, atol=1e-12)
