"""Pinocchio model vs MuJoCo: the same state gives the same dynamics (DESIGN.md)."""

import mujoco
import numpy as np
import pinocchio as pin
import pytest

from wbc_bench.wbc.model import RobotModel
from wbc_bench.robots.toro_like import build_robot_spec, stand_configuration, stand_qpos, toro_like_spec
from wbc_bench.wbc.spatial import adjoint_world
from helpers import assert_model_matches_mujoco, random_state


@pytest.fixture(scope="module")
def pair():
    mj = build_robot_spec().compile()
    model = RobotModel(toro_like_spec())
    model.bind_mujoco(mj)
    return mj, mujoco.MjData(mj), model


def _random_state(mj, rng):
    return random_state(mj, stand_qpos(mj), rng)



def test_state_conversion_round_trip(pair):
    mj, d, model = pair
    rng = np.random.default_rng(0)
    qpos, qvel = _random_state(mj, rng)
    q = model.q_from_mujoco(qpos)
    v = model.v_from_mujoco(qpos, qvel)
    qpos2, qvel2 = np.zeros_like(qpos), np.zeros_like(qvel)
    model.mujoco_from_pin(q, v, qpos2, qvel2)
    np.testing.assert_allclose(qpos2, qpos, atol=1e-15)
    np.testing.assert_allclose(qvel2, qvel, atol=1e-14)


@pytest.mark.parametrize("seed", range(20))
def test_dynamics_match_mujoco(pair, seed):
    """M, bias forces, CoM, CoM Jacobian and contact-frame Jacobians agree to 1e-8."""
    mj, d, model = pair
    qpos, qvel = _random_state(mj, np.random.default_rng(seed))
    assert_model_matches_mujoco(mj, d, model, qpos, qvel)


def test_com_frame_transformation(pair):
    """(3.18)-(3.23): T_bc maps nu to v_bar; M keeps the kinetic energy; Ad_i = Ad(I, x_c - x_i)."""
    mj, d, model = pair
    rng = np.random.default_rng(7)
    qpos, qvel = _random_state(mj, rng)
    q, v = model.q_from_mujoco(qpos), model.v_from_mujoco(qpos, qvel)
    st = model.update(q, v)
    np.testing.assert_allclose(st.T_bc @ st.nu, st.v_bar, atol=1e-12)
    E_bar = 0.5 * st.v_bar @ st.M_bar @ st.v_bar
    E_c = 0.5 * st.nu @ st.M @ st.nu
    assert abs(E_bar - E_c) < 1e-9 * max(1.0, E_bar)
    # M_cc translational block is m I (CoM coordinates decouple the linear momentum)
    np.testing.assert_allclose(st.M[0:3, 0:3], st.mass * np.eye(3), atol=1e-9)
    np.testing.assert_allclose(st.M[0:3, 3:], 0.0, atol=1e-9)
    for name in model.frames:
        np.testing.assert_allclose(st.Ad[name], adjoint_world(st.x_c - st.frame_pos[name]), atol=1e-10)
        v_i = np.hstack([st.Ad[name], st.Jp[name]]) @ st.nu
        np.testing.assert_allclose(v_i, st.frame_vel[name], atol=1e-10)


def test_gravity_in_com_coordinates(pair):
    """(3.20): g = T_bc^T gbar = (m g0, 0): gravity does not act on the joints in CoM coordinates."""
    mj, d, model = pair
    rng = np.random.default_rng(3)
    qpos, _ = _random_state(mj, rng)
    q = model.q_from_mujoco(qpos)
    st = model.update(q, np.zeros(model.nv))
    g = st.T_bc.T @ st.h_bar
    np.testing.assert_allclose(g[0:3], [0, 0, st.mass * 9.81], atol=1e-8)
    np.testing.assert_allclose(g[3:], 0.0, atol=1e-8)


def test_frame_offset_moves_the_task_frame_consistently():
    """Toe-off frame (9.1.2, Fig. 9.6b): a task frame moved by d and rotated by R_off has
    the moved position/orientation, and its Jacobian gives the finite-difference twist."""
    model = RobotModel(toro_like_spec(), frames=("left_foot", "right_foot"))
    rng = np.random.default_rng(3)
    q = pin.neutral(model.pin_model)
    q[7:] += rng.normal(scale=0.3, size=model.nv - 6)
    q[3:7] = pin.Quaternion(pin.exp3(rng.normal(size=3) * 0.3)).coeffs()
    v = rng.normal(size=model.nv)
    st = model.update(q, v)
    p_sole, R_sole = st.frame_pos["left_foot"].copy(), st.frame_rot["left_foot"].copy()
    c, s = np.cos(0.3), np.sin(0.3)
    R_off = np.array([[c, 0, -s], [0, 1, 0], [s, 0, c]])
    model.set_frame_offset("left_foot", (0.13, 0.0, 0.0), R_off)
    st = model.update(q, v)
    p0, R0, tw = st.frame_pos["left_foot"].copy(), st.frame_rot["left_foot"].copy(), st.frame_vel["left_foot"].copy()
    assert np.allclose(p0, p_sole + R_sole @ [0.13, 0, 0]) and np.allclose(R0, R_sole @ R_off)
    dt = 1e-6
    st = model.update(pin.integrate(model.pin_model, q, v * dt), v)
    assert np.allclose((st.frame_pos["left_foot"] - p0) / dt, tw[:3], atol=1e-4)
    assert np.allclose(pin.log3(st.frame_rot["left_foot"] @ R0.T) / dt, tw[3:], atol=1e-4)
    model.set_frame_offset("left_foot")
    assert model.frame_offset("left_foot") is None
    assert np.allclose(model.update(q, v).frame_pos["left_foot"], p_sole)


def test_tree_factorisation_of_the_joint_space_inertia(pair):
    """The tree-sparse L^T L factor (Featherstone 2008, Table 6.3) of MCB's null-space
    kernel: L^T L equals H = [[m I, m J_c], [m J_c^T, M_pin,qq]] (the inertia for base
    translation + joints) to rounding, L has no fill-in beyond the tree, L^-T solves, and
    the Schur complement of H's translational block is the state's M_qq (3.20)."""
    import numba

    from wbc_bench.wbc.linalg import tree_ancestors, tree_dense_factor, tree_ltl, tree_solve_lt

    _, _, rm = pair
    q = stand_configuration(rm).copy()
    q[7:] += np.random.default_rng(4).uniform(-0.3, 0.3, rm.n)
    st = rm.update(q, np.zeros(rm.nv))
    A = np.triu(st.M_pin_upper[6:, 6:]) + np.triu(st.M_pin_upper[6:, 6:], 1).T
    Jc, mass = st.J_com_q, st.mass
    H = np.block([[mass * np.eye(3), mass * Jc], [mass * Jc.T, A]])
    anc, depth = tree_ancestors(rm.tree_parent)
    assert depth[:3].tolist() == [0, 1, 2] and depth[3:].min() == 3  # the base chain ahead of every joint

    @numba.njit
    def factor_and_solve(H, anc, depth, D, Lc, X):
        ok = tree_ltl(H, 0, anc, depth, D, Lc)
        tree_solve_lt(D, Lc, anc, depth, X)
        return ok

    D, Lc = np.empty(H.shape[0]), np.empty(anc.shape)
    B = np.random.default_rng(5).normal(size=(H.shape[0], 4))
    X = B.copy()
    assert factor_and_solve(np.triu(H), anc, depth, D, Lc, X)  # only the upper triangle is read
    L = tree_dense_factor(D, Lc, anc, depth)  # lower triangular, nonzero only on the tree: no fill-in
    np.testing.assert_allclose(L.T @ L, H, atol=1e-12 * np.abs(H).max())
    np.testing.assert_allclose(L.T @ X, B, atol=1e-10)
    M_qq = H[3:, 3:] - H[3:, :3] @ H[:3, 3:] / mass
    np.testing.assert_allclose(M_qq, np.triu(st.M_qq) + np.triu(st.M_qq, 1).T, atol=1e-12)
    with pytest.raises(ValueError):
        tree_ancestors(np.array([-1, 2, 0]))  # a parent after its child


def test_frame_placements_are_pinocchios_bit_for_bit(pair):
    """The tick's frame placements come from one compiled call on views of Pinocchio's
    data.oMi / data.oMf (model._frame_placements): equal bit for bit to
    pin.updateFramePlacement, for the task frames and an extra frame (the IMU's), and
    data.oMf holds them as after Pinocchio's own call."""
    _, _, model = pair
    assert model._placement_views() is not None
    imu = model.pin_model.getFrameId(model.spec.imu_site)
    rng = np.random.default_rng(3)
    H, H_imu = np.empty((len(model.frames), 4, 4)), np.empty((1, 4, 4))
    for _ in range(20):
        q = pin.randomConfiguration(model.pin_model, -np.ones(model.nq), np.ones(model.nq))
        q[7:] += rng.normal(0, 0.1, model.n)
        model._kinematics(q, H, (imu,), H_imu)
        from_views = [model.data.oMf[f].homogeneous.copy() for f in model._fids + [imu]]
        ref = [pin.updateFramePlacement(model.pin_model, model.data, f).homogeneous for f in model._fids + [imu]]
        for k, r in enumerate(ref):
            got = H[k] if k < len(model.frames) else H_imu[0]
            assert np.array_equal(got, r) and np.array_equal(from_views[k], r), k
