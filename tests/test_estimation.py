"""Base-frame estimation (thesis 5.2): exact with ideal sensors, immune to IMU yaw drift."""

import numpy as np
import pinocchio as pin
import pytest

from wbc_bench.wbc.estimation import BaseEstimator, average_rotations, split_vertical_horizontal
from wbc_bench.robots.toro_like import stand_configuration, toro_like_spec
from wbc_bench.wbc.model import RobotModel
from wbc_bench.wbc.spatial import exp_so3, rotation_to_quat


@pytest.fixture(scope="module")
def model():
    return RobotModel(toro_like_spec())


def _true_state(model, rng):
    """A random configuration and a velocity that keeps both feet still (J_c v = 0)."""
    q = stand_configuration(model)
    q[7:] += rng.normal(0, 0.15, model.n)
    R = exp_so3(rng.normal(0, 0.3, 3))
    q[0:3] = rng.normal(0, 0.5, 3)
    q[3:7] = pin.Quaternion(R).coeffs()
    pm, pd = model.pin_model, model.pin_model.createData()
    pin.computeJointJacobians(pm, pd, q)
    pin.updateFramePlacements(pm, pd)
    Jc = np.vstack([pin.getFrameJacobian(pm, pd, model._frame_ids[n], pin.LOCAL_WORLD_ALIGNED)
                    for n in ("left_foot", "right_foot")])
    _, _, Vt = np.linalg.svd(Jc)
    null = Vt[12:].T
    v = null @ rng.normal(0, 0.5, null.shape[1])
    pin.forwardKinematics(pm, pd, q, v)
    pin.updateFramePlacements(pm, pd)
    imu = pm.getFrameId("imu_site")
    R_imu = pd.oMf[imu].rotation
    gyro = pin.getFrameVelocity(pm, pd, imu, pin.LOCAL).vector[3:6]
    poses = {n: (pd.oMf[model._frame_ids[n]].rotation.copy(), pd.oMf[model._frame_ids[n]].translation.copy())
             for n in ("left_foot", "right_foot")}
    return q, v, R_imu, gyro, poses


def _truth(q, v):
    R_b = pin.Quaternion(q[6], q[3], q[4], q[5]).matrix()
    return R_b, R_b @ v[3:6], q[0:3], R_b @ v[0:3]


@pytest.mark.parametrize("alpha_imu", [0.0, 0.5, 1.0])
@pytest.mark.parametrize("seed", range(5))
def test_ideal_sensors_give_the_true_base_state(model, alpha_imu, seed):
    rng = np.random.default_rng(seed)
    q, v, R_imu, gyro, poses = _true_state(model, rng)
    est = BaseEstimator(model, alpha_imu=alpha_imu)
    est.set_weights({"left_foot": 0.5, "right_foot": 0.5})
    for n, (R, x) in poses.items():
        est.anchor(n, R, x)
    e = est.update(q[7:], v[6:], rotation_to_quat(R_imu), gyro)
    R_b, w_b, x_b, xd_b = _truth(q, v)
    np.testing.assert_allclose(e.R_b, R_b, atol=1e-6)
    np.testing.assert_allclose(e.omega_b, w_b, atol=1e-6)
    np.testing.assert_allclose(e.x_b, x_b, atol=1e-6)
    np.testing.assert_allclose(e.xdot_b, xd_b, atol=1e-6)


def test_imu_yaw_drift_does_not_enter_the_estimate(model):
    rng = np.random.default_rng(11)
    q, v, R_imu, gyro, poses = _true_state(model, rng)
    est = BaseEstimator(model, alpha_imu=1.0)
    est.set_weights({"left_foot": 0.5, "right_foot": 0.5})
    for n, (R, x) in poses.items():
        est.anchor(n, R, x)
    R_b = _truth(q, v)[0]
    yaw_true = np.arctan2(R_b[1, 0], R_b[0, 0])
    for drift in np.linspace(0.0, 0.5, 6):  # IMU yaw drifting by up to 0.5 rad
        R_drift = exp_so3([0, 0, drift]) @ R_imu
        e = est.update(q[7:], v[6:], rotation_to_quat(R_drift), gyro)
        np.testing.assert_allclose(e.R_b, R_b, atol=1e-6)
        assert abs(np.arctan2(e.R_b[1, 0], e.R_b[0, 0]) - yaw_true) < 1e-6


def test_vertical_horizontal_split():
    rng = np.random.default_rng(2)
    for _ in range(20):
        R = exp_so3(rng.normal(0, 1, 3))
        Rv, Rh = split_vertical_horizontal(R)
        np.testing.assert_allclose(Rv @ Rh, R, atol=1e-12)
        # R_ver is about z; R_hor's rotation axis is horizontal
        np.testing.assert_allclose(Rv[2], [0, 0, 1], atol=1e-12)
        axis = np.array([Rh[2, 1] - Rh[1, 2], Rh[0, 2] - Rh[2, 0], Rh[1, 0] - Rh[0, 1]])
        assert abs(axis[2]) < 1e-12


def test_average_rotations_of_close_rotations():
    R = exp_so3([0.1, -0.2, 0.3])
    A = exp_so3([0.02, 0, 0]) @ R
    B = exp_so3([-0.02, 0, 0]) @ R
    np.testing.assert_allclose(average_rotations([A, B], [0.5, 0.5]), R, atol=1e-12)


@pytest.mark.parametrize("seed", range(4))
def test_full_imu_fast_path_equals_the_general_steps(model, seed):
    """alpha_IMU = 1 takes a shorter path (yaw of the unnormalised quaternion sum); with
    inconsistent sensors (noisy encoders, tilted IMU, unequal weights) it must give the
    same estimate as the general steps of Fig. 5.2."""
    rng = np.random.default_rng(100 + seed)
    q, v, R_imu, gyro, poses = _true_state(model, rng)
    R_noisy = exp_so3(rng.normal(0, 0.05, 3)) @ R_imu
    qj = q[7:] + rng.normal(0, 0.02, model.n)
    out = []
    for fast in (True, False):
        est = BaseEstimator(model, alpha_imu=1.0)
        est.fast_path = fast
        est.set_weights({"left_foot": 0.3, "right_foot": 0.7})
        for n, (R, x) in poses.items():
            est.anchor(n, R, x)
        out.append(est.update(qj, v[6:], rotation_to_quat(R_noisy), gyro))
    a, b = out
    for f in ("R_b", "omega_b", "x_b", "xdot_b"):
        np.testing.assert_allclose(getattr(a, f), getattr(b, f), atol=1e-12)


def test_low_pass_discretisations():
    from wbc_bench.wbc.estimation import LowPass

    lp = LowPass.from_cutoff(100.0, 1e-3)
    assert lp.beta == pytest.approx(1.0 - np.exp(-2 * np.pi * 0.1))
    lp(np.zeros(2))
    for _ in range(10):
        y = lp(np.ones(2))
    assert y == pytest.approx(1.0 - (1.0 - lp.beta) ** 10)  # step response of y += b (x - y)
    assert LowPass.from_tau(0.05, 1e-3).beta == pytest.approx(0.02)
    with pytest.raises(ValueError):
        LowPass.from_cutoff(0.0, 1e-3)


def test_imu_filter_tracks_rotation_and_rejects_orientation_noise():
    """Complementary filter: with an exact gyro it follows a rotating IMU (the gyro carries
    the motion, no lag), and white noise of 1e-3 rad on the quaternion samples shrinks by
    more than 5x (gain dt / (tau + dt) = 0.01: noise x sqrt(0.01 / 2) ~ 0.07)."""
    import mujoco

    from wbc_bench.wbc.estimation import ImuFilter

    dt, w = 1e-3, np.array([0.3, -0.2, 0.5])
    f = ImuFilter(dt, tau=0.1, gyro_cutoff_hz=None)
    q = np.array([1.0, 0.0, 0.0, 0.0])
    rng = np.random.default_rng(0)
    err_f, err_m = [], []
    for k in range(2000):
        mujoco.mju_quatIntegrate(q, w, dt)
        noise = rng.normal(0, 1e-3, 3)
        qm = q.copy()
        mujoco.mju_quatIntegrate(qm, noise, 1.0)  # perturb by a small rotation
        qf, wf = f(qm, w)
        if k > 500:
            for est, out in ((qf, err_f), (qm, err_m)):
                d = np.empty(3)
                mujoco.mju_subQuat(d, est, q)
                out.append(np.linalg.norm(d))
    assert np.mean(err_m) == pytest.approx(1e-3 * np.sqrt(8 / np.pi), rel=0.1)  # Maxwell mean
    assert np.mean(err_f) < np.mean(err_m) / 5
    assert np.allclose(wf, w)


def test_imu_filter_with_gyro_low_pass_is_the_two_filters_in_sequence():
    """ImuFilter's one-call path (orientation and gyro low-pass in one kernel) gives
    bitwise what the complementary filter and a separate LowPass on the gyro give."""
    from wbc_bench.wbc.estimation import ImuFilter, LowPass

    dt = 1e-3
    f = ImuFilter(dt, tau=0.1, gyro_cutoff_hz=100.0)
    ref_q = ImuFilter(dt, tau=0.1, gyro_cutoff_hz=None)
    ref_w = LowPass.from_cutoff(100.0, dt)
    rng = np.random.default_rng(3)
    for _ in range(50):
        qm = rng.normal(size=4)
        qm /= np.linalg.norm(qm)
        w = rng.normal(0, 0.5, 3)
        q1, w1 = f(qm, w)
        q2, _ = ref_q(qm, w)
        np.testing.assert_array_equal(q1, q2)
        np.testing.assert_array_equal(w1, ref_w(w))


@pytest.mark.parametrize("seed", range(3))
def test_one_pinocchio_pass_for_estimator_and_model(seed):
    """The tick's fused path (estimator on the model's base-at-origin kinematics, then the
    model moved to the estimate) gives the same estimate as the estimator's own pass and
    the same RobotState as RobotModel.update at the estimated state."""
    model = RobotModel(toro_like_spec(), frames=("left_foot", "right_foot", "left_hand", "right_hand"))
    rng = np.random.default_rng(200 + seed)
    q, v, R_imu, gyro, poses = _true_state(model, rng)
    R_noisy = exp_so3(rng.normal(0, 0.05, 3)) @ R_imu
    qj, dq = q[7:] + rng.normal(0, 0.02, model.n), v[6:] + rng.normal(0, 0.05, model.n)
    est = BaseEstimator(model, alpha_imu=1.0)
    est.set_weights({"left_foot": 0.4, "right_foot": 0.6})
    for n, (R, x) in poses.items():
        est.anchor(n, R, x)
    quat = rotation_to_quat(R_noisy)
    a = est.update(qj, dq, quat, gyro)
    b = est.update_from_model(qj, dq, quat, gyro)
    for f in ("R_b", "omega_b", "x_b", "xdot_b"):
        np.testing.assert_allclose(getattr(b, f), getattr(a, f), atol=1e-12)
    qp, vp = est.to_pinocchio(b, qj, dq)
    c, qc, vc = est.update_from_model_pinocchio(qj, dq, quat, gyro)  # the tick's one-call form
    for f in ("R_b", "omega_b", "x_b", "xdot_b"):
        np.testing.assert_array_equal(getattr(c, f), getattr(b, f))
    np.testing.assert_array_equal(qc, qp)
    np.testing.assert_array_equal(vc, vp)
    st = model.update_from_relative(qp, vp, b.R_b, b.x_b)
    fused = {k: np.array(getattr(st, k), copy=True) for k in
             ("x_c", "xdot_c", "nu", "M_qq", "Jp_stack", "AdT_stack", "frame_vel_stack", "frame_pos_stack",
              "frame_rot_stack", "J_com_q")}
    E_fused = st.kinetic_energy
    ref = model.update(qp.copy(), vp.copy())
    for k, val in fused.items():
        np.testing.assert_allclose(val, getattr(ref, k), atol=1e-10, err_msg=k)
    assert E_fused == pytest.approx(ref.kinetic_energy, rel=1e-12)
