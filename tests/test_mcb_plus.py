"""MCB+ (thesis 6.3): tracking terms, and the E4 comparison with MCB."""

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy
from wbc_bench.experiments.thesis import run_e4


def test_task_transformation_maps_to_task_velocities():
    """(6.34)/(6.35): with the damped pseudo-inverse, J T maps (v_c, v) back to the task
    velocities: the CoM velocity exactly, the end-effector velocities up to the damping."""
    env = gym.make("wbc_bench/CoMTracking-v0")
    pol = make_policy("mcb_plus", env)
    obs, _ = env.reset(seed=0)
    pol(obs)
    st = pol.model.update(*pol.estimator.to_pinocchio(pol.base_estimate, np.r_[obs["joint_pos"]], np.zeros(pol.n)))
    T = pol.task_transformation(st)
    rng = np.random.default_rng(0)
    w = rng.normal(size=T.shape[1])
    v_pin = T @ w
    # CoM velocity of the resulting motion equals w[0:3]
    Jcom = pol.model.data.Jcom
    np.testing.assert_allclose(Jcom @ v_pin, w[0:3], atol=1e-6)
    # frame twists: J_pin T w ~ w[6:] (J' has full row rank, damping rho = 1e-3)
    v_frames = np.vstack([st.J_bar[n] for n in pol.ee]) @ (np.linalg.inv(st.Tw_inv) @ v_pin)
    np.testing.assert_allclose(v_frames, w[6:], atol=1e-3)


def test_e4_mcb_plus_tracks_better_than_mcb():
    """E4 at A = 6 cm (shortened ramp/hold): MCB+ has a much smaller CoM tracking error
    (thesis < 0.7 cm vs MCB overshoot) and a smaller CoP excitation than MCB (measured,
    seed 0: error 0.56 vs 3.8 cm, CoP excitation 0.90 vs 1.23 mm)."""
    r = run_e4(amplitude=0.06, ramp=2.0, hold=4.0)
    res = r.trace["results"]
    assert not res["mcb"]["fell"] and not res["mcb_plus"]["fell"]
    assert res["mcb_plus"]["err_max"] < 0.007  # the thesis' 0.7 cm
    assert res["mcb_plus"]["err_max"] < 0.3 * res["mcb"]["err_max"]
    assert res["mcb_plus"]["cop_excitation"] < 0.85 * res["mcb"]["cop_excitation"]


def test_com_tracking_env_reports_error_and_trajectory():
    env = gym.make("wbc_bench/CoMTracking-v0", amplitude=0.05, ramp_seconds=1.0, hold_seconds=1.0)
    u = env.unwrapped
    obs, info = env.reset(seed=0)
    tr = u.trajectory(2.0 + 0.75)  # full amplitude, t - start = 1.75 s
    w = 2 * np.pi / 3
    assert tr.com.pos[1] - u._com0[1] == pytest.approx(0.05 * np.sin(w * 1.75), abs=1e-12)
    assert tr.com.vel[1] == pytest.approx(0.05 * w * np.cos(w * 1.75), abs=1e-12)
    assert tr.com.acc[1] == pytest.approx(-0.05 * w * w * np.sin(w * 1.75), abs=1e-12)
    obs, _, _, _, info = env.step(np.zeros(25))
    np.testing.assert_allclose(info["com_error"], info["com_desired"] - info["com_pos"], atol=1e-12)
    # the observed command: desired CoM relative to the stance origin and its velocity, not
    # its error (which would hand learned agents the true CoM); noise-free like any command
    tr = u.trajectory(u.data.time)
    np.testing.assert_allclose(obs["com_target"], np.r_[tr.com.pos - np.asarray(u.stance_origin), tr.com.vel[:3]],
                               atol=1e-12)
    with pytest.raises(ValueError, match="amplitude"):
        gym.make("wbc_bench/CoMTracking-v0", amplitude=1.0)
