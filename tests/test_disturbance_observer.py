"""The momentum-based disturbance observer (thesis 8.1.2): on the simulated robot balanced
by MCB, a force applied to the right hand is estimated from the joint torques, the ankle
F/T sensors and the state alone, with the observer's first-order response."""

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy
from wbc_bench.wbc.disturbance_observer import MomentumObserver, lipm_disturbance

HANDS = ["left_palm_site", "right_palm_site"]
F_HAND = np.array([-30.0, 0.0, 10.0])


@pytest.fixture(scope="module")
def run():
    """MCB stands; from 0.5 s a force F_HAND pushes the right hand (MuJoCo xfrc_applied at
    the hand's CoM); the observer (K = 50 1/s) runs on the true state (Pinocchio
    coordinates), the measured joint torques and the ankle F/T readings."""
    env = gym.make("wbc_bench/Stand-v0", episode_seconds=1.5)
    u = env.unwrapped
    pol = make_policy("mcb", env)
    obs, _ = env.reset(seed=0)
    pol.reset()
    rm = pol.model
    rm.bind_mujoco(u.model)
    obsv = MomentumObserver(rm.pin_model, rm.actuated_idx, gain=50.0, dt=u.dt)
    hand = u.model.body("right_hand").id
    q, v = np.zeros(rm.nq), np.zeros(rm.nv)
    est = []
    for k in range(1500):
        a = pol(obs)
        if k >= 500:
            u.data.xfrc_applied[hand, :3] = F_HAND
        obs, *_ = env.step(a)
        rm.q_from_mujoco(u.data.qpos, out=q)
        rm.v_from_mujoco(u.data.qpos, u.data.qvel, out=v)
        obsv.update(q, v, obs["joint_torque"], ft={"left_ft_site": obs["left_foot_ft"],
                                                  "right_ft_site": obs["right_foot_ft"]})
        est.append(obsv.interaction_wrenches(HANDS))
    env.close()
    return np.array(est), obsv


def test_the_hand_force_is_estimated(run):
    est, _ = run
    before, after = est[400:500], est[1000:]
    assert np.abs(before[:, :, 0:3]).max() < 1.5  # no force: ~0 (the feet's model mass: 1 N in z)
    assert np.allclose(after[:, 1, 0:3].mean(axis=0), F_HAND, atol=1.0)
    assert np.abs(after[:, 0, 0:3]).max() < 1.0  # nothing on the left hand


def test_the_estimate_follows_with_the_observers_time_constant(run):
    """(8.7): d/dt tau_obsv = K (tau_dist - tau_obsv): 1/K = 20 ms: 63 % at 20 ms after
    the onset, > 90 % at 50 ms."""
    est, _ = run
    f = est[:, 1, 0] / F_HAND[0]
    assert 0.55 < f[520] < 0.75 and f[550] > 0.9


def test_the_lipm_disturbance_is_the_torque_about_the_origin():
    """(8.16): a 40 N push backwards on a point 1 m above the origin is tau_y = -40 Nm."""
    W = np.array([[-40.0, 0.0, 0.0, 0.0, 0.0, 0.0]])
    tau = lipm_disturbance(W, np.array([[0.3, 0.1, 1.0]]), np.zeros(3))
    assert np.allclose(tau, [0.0, -40.0])
    W2 = np.array([[0.0, 0.0, -10.0, 1.0, 2.0, 3.0]])
    assert np.allclose(lipm_disturbance(W2, np.array([[0.2, 0.0, 1.0]]), np.zeros(3)), [1.0, 2.0 + 2.0])


def test_bad_gains_raise():
    env = gym.make("wbc_bench/Stand-v0")
    pol = make_policy("mcb", env)
    with pytest.raises(ValueError, match="gain"):
        MomentumObserver(pol.model.pin_model, pol.model.actuated_idx, gain=0.0)
