"""The baselines of [A]: pd_hold stands, zero torque falls (the robot is not held up)."""

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy


def _run(env, policy, seconds):
    obs, info = env.reset(seed=0)
    policy.reset()
    u = env.unwrapped
    com = [info["com_pos"]]
    while True:
        obs, _, term, trunc, info = env.step(policy(obs))
        com.append(info["com_pos"])
        if term or trunc or info["time"] >= seconds - 1e-9:
            return term, info, np.array(com)


def test_zero_torque_falls_within_3s():
    env = gym.make("wbc_bench/Stand-v0")
    term, info, _ = _run(env, make_policy("zero", env), 3.0)
    assert term and info["fallen"]
    assert info["time"] < 3.0


def test_pd_hold_stands_10s_torque_mode():
    env = gym.make("wbc_bench/Stand-v0", control="torque")
    term, info, com = _run(env, make_policy("pd_hold", env), 10.0)
    assert not term
    assert info["time"] == pytest.approx(10.0, abs=1e-6)
    assert info["base_pos"][2] > 0.9
    # quiet stance: the CoM moves less than 1 cm over the last 9 s
    assert np.ptp(com[1000:, :2], axis=0).max() < 0.01


def test_pd_hold_stands_in_pd_mode():
    env = gym.make("wbc_bench/Stand-v0", control="pd")
    term, info, _ = _run(env, make_policy("pd_hold", env), 10.0)
    assert not term and info["base_pos"][2] > 0.9


def test_unknown_policy_error():
    env = gym.make("wbc_bench/Stand-v0")
    with pytest.raises(ValueError, match="registered"):
        make_policy("nope", env)
