"""End-effector tasks (wbc_bench.wbc.tasks): each task's cQP block from the one kernel
equals the block written out with NumPy from the thesis' definitions (6.12, 6.107, 6.108,
6.111, 9.1.2)."""

import copy

import numpy as np
import pytest

from wbc_bench.wbc.compliance import CartesianCompliance
from wbc_bench.wbc.contacts import PointContact, RectangularContact, ToeOffContact
from wbc_bench.wbc.spatial import exp_so3, rotate_wrench, shift_twist, shift_wrench, shift_wrenches
from wbc_bench.wbc.tasks import EdgeContact, InteractionTask, SupportContact, TaskStack

W_SUP = np.r_[np.full(3, 1e-3), np.full(3, 1e-2)]
W_INT = np.r_[np.full(3, 1.0), np.full(3, 10.0)]
FOOT = RectangularContact(-0.08, 0.13, -0.045, 0.045, 0.5, 20.0)
HAND = PointContact(5.0)


def _cpl(K, Kr, D, Dr):
    return CartesianCompliance(K, Kr, D, Dr, frame="D")


def _numpy_wrench(cpl, x, R, v, x_d, R_d, v_d):
    """The compliance wrench (4.10) by the general NumPy path (no compiled short path)."""
    slow = copy.copy(cpl)
    slow._p_fast = None
    return slow.wrench(x, R, v, x_d, R_d, v_d)


def _frames(rng, psi):
    R = np.array([exp_so3(rng.normal(size=3) * 0.3) for _ in range(psi)])
    return R, rng.normal(size=(psi, 3)), rng.normal(size=6 * psi)


def _stack_with(tasks, rng):
    st = TaskStack([FOOT.n_qp_rows] * len(tasks))  # blocks of the largest model; fewer rows are padded
    for i, t in enumerate(tasks):
        st.assign(i, t)
        st.rows_on[i] = t.rows is not None
        st.Xd[i] = rng.normal(size=3)
        st.Rd[i] = exp_so3(rng.normal(size=3) * 0.3)
    st.F_def_sup[:] = rng.normal(size=st.F_def_sup.shape) * 50
    st.F_def_int[:] = rng.normal(size=st.F_def_int.shape) * 5
    return st


def test_each_task_fills_its_block_as_the_thesis_defines_it():
    rng = np.random.default_rng(1)
    sup_cpl, int_cpl, edge_cpl = _cpl(1000.0, 20.0, 20.0, 0.5), _cpl(300.0, 20.0, 30.0, 1.0), _cpl(300.0, 150.0, 30.0, 4.0)
    w_edge = W_INT.copy()
    w_edge[2] = W_SUP[2]
    tasks = [SupportContact(FOOT, W_SUP, sup_cpl), InteractionTask(W_INT, int_cpl),
             EdgeContact(ToeOffContact(0.5, 20.0), w_edge, edge_cpl), SupportContact(FOOT, W_SUP, None)]
    st = _stack_with(tasks, rng)
    st.has_ff[1], st.F_ff[1] = True, rng.normal(size=6) * 10
    R, P, V = _frames(rng, 4)
    Vint = st.evaluate(R, P, V, False, np.zeros(6), np.zeros(3))
    V_expected = 0.0
    for i, t in enumerate(tasks):
        o, r0, r1 = 6 * i, int(st.row_off[i]), int(st.row_off[i + 1])
        np.testing.assert_array_equal(st.W[o:o + 6], t.weight)
        local = st.F_def_sup[i] if t.support_default else st.F_def_int[i]
        F_def = rotate_wrench(R[i], local) - (st.F_ff[i] if st.has_ff[i] else 0.0)
        np.testing.assert_allclose(st.F_def[o:o + 6], F_def, rtol=1e-14, atol=1e-12)
        A, lb, ub = t.rows._qp_local() if t.rows is not None else (np.zeros((0, 6)),) * 3
        k = A.shape[0]
        if k:  # 6.111: the local rows act on diag(R^T, R^T) F; the rest of the block is unbounded
            Rt = np.kron(np.eye(2), R[i].T)
            np.testing.assert_allclose(st.A[r0:r0 + k], A @ Rt, atol=1e-14)
            np.testing.assert_array_equal(st.ub[r0:r0 + k], ub)
            np.testing.assert_array_equal(st.lb[r0:r0 + k], lb)
            assert not st.A[r0 + k:r1].any() and np.all(np.isinf(st.ub[r0 + k:r1]))
        if t.compliance is None:  # a support without its compliance: reference F_def
            np.testing.assert_array_equal(st.F_ref[o:o + 6], st.F_def[o:o + 6])
            continue
        F_cpl, Vi = _numpy_wrench(t.compliance, P[i], R[i], V[o:o + 6], st.Xd[i], st.Rd[i], None)
        ref = st.F_def[o:o + 6] - F_cpl  # 6.12 / 6.107: F_def - F_cpl
        if isinstance(t, EdgeContact):
            ref[2] = st.F_def[o + 2]  # 9.1.2: f_z belongs to the balancing task
        np.testing.assert_allclose(st.F_ref[o:o + 6], ref, rtol=1e-12, atol=1e-9)
        if not isinstance(t, SupportContact):
            V_expected += Vi  # the storage function holds the interaction and edge potentials
    assert Vint == pytest.approx(V_expected, rel=1e-12)


def test_moving_setpoints_and_the_fader_override():
    """An interaction setpoint's twist: a tracked one (MCB+ 6.37) or the one the moving CoM
    setpoint carries to it (6.4.2, twist of a rigid body at x_d); the fader's weight and
    default wrench replace the task's while it runs (6.7.3)."""
    rng = np.random.default_rng(2)
    int_cpl = _cpl(300.0, 20.0, 30.0, 1.0)
    tasks = [InteractionTask(W_INT, int_cpl), InteractionTask(W_INT, int_cpl), SupportContact(HAND, W_SUP, None)]
    st = _stack_with(tasks, rng)
    st.has_vd[0], st.Vd[0] = True, rng.normal(size=6)
    v_cd, x_cd = rng.normal(size=6), rng.normal(size=3)
    w_fade, F_fade = np.geomspace(1e-3, 1.0, 6), np.array([0.0, 0.0, 7.0, 0.0, 0.0, 0.0])
    st.fade(2, w_fade, F_fade)
    R, P, V = _frames(rng, 3)
    st.evaluate(R, P, V, True, v_cd, x_cd)
    for i, v_d in ((0, st.Vd[0]), (1, shift_twist(v_cd, x_cd, st.Xd[1]))):
        F_cpl, _ = _numpy_wrench(int_cpl, P[i], R[i], V[6 * i:6 * i + 6], st.Xd[i], st.Rd[i], v_d)
        np.testing.assert_allclose(st.F_ref[6 * i:6 * i + 6], st.F_def[6 * i:6 * i + 6] - F_cpl, rtol=1e-12,
                                   atol=1e-9)
    np.testing.assert_array_equal(st.W[12:18], w_fade)
    np.testing.assert_allclose(st.F_def[12:18], rotate_wrench(R[2], F_fade), atol=1e-14)
    st.fade(2, None)
    st.evaluate(R, P, V, True, v_cd, x_cd)
    np.testing.assert_array_equal(st.W[12:18], W_SUP)


def test_tasks_refuse_what_the_kernel_cannot_evaluate():
    aniso = CartesianCompliance(np.diag([100.0, 200.0, 300.0]), 20.0, frame="D")  # rotates with R_D
    with pytest.raises(ValueError, match="isotropic"):
        InteractionTask(W_INT, aniso)
    with pytest.raises(ValueError, match="6 positive"):
        SupportContact(FOOT, np.r_[W_SUP[:5], 0.0], None)
    st = TaskStack([HAND.n_qp_rows])
    with pytest.raises(ValueError, match="cQP rows"):
        st.assign(0, SupportContact(FOOT, W_SUP, None))


def test_batched_shift_equals_the_single_shift_and_keeps_the_power():
    rng = np.random.default_rng(3)
    F, x_from, x_to, v = rng.normal(size=(5, 6)), rng.normal(size=3), rng.normal(size=3), rng.normal(size=6)
    batch = shift_wrenches(F, x_from, x_to)
    for k in range(5):
        np.testing.assert_allclose(batch[k], shift_wrench(F[k], x_from, x_to), atol=1e-14)
        # power invariance (3.7), (3.8): the same body's twist at either point
        assert shift_twist(v, x_from, x_to) @ batch[k] == pytest.approx(v @ F[k], rel=1e-12)
