"""MCB-PC (thesis 6.4): passivity control on movable/deformable ground."""

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy


def test_on_rigid_ground_behaves_like_mcb():
    """Rigid ground: v_sup ~ 0, so P_GM ~ 0: MCB-PC stands like MCB, setpoints barely move
    (< 2 mm, from the soft contacts' micro-motion) and the controller injects no energy."""
    env = gym.make("wbc_bench/Stand-v0", episode_seconds=3.0)
    pol = make_policy("mcb_pc", env)
    obs, _ = env.reset(seed=0)
    pol.reset()
    E = 0.0
    term = trunc = False
    while not (term or trunc):
        obs, _, term, trunc, info = env.step(pol(obs))
        E += info["energy_in"]
    assert not term
    assert np.linalg.norm(pol.diagnostics["setpoint_offset"][:3]) < 0.002
    assert E < 0.05  # J


def test_tank_arguments_are_validated():
    env = gym.make("wbc_bench/Stand-v0")
    with pytest.raises(ValueError, match="6 entries"):
        make_policy("mcb_pc", env, tank_init=(1.0, 2.0))
    with pytest.raises(ValueError, match=">= 0"):
        make_policy("mcb_pc", env, tank_init=(-1.0,) * 6)
