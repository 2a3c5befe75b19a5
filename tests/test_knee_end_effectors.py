"""Knee pads are end-effectors like feet and hands: the robot spec gives their contact model
(a 3 cm x 18 cm rectangle, 3.42) and role, and MCB and HMCB take them into their task set."""

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy
from wbc_bench.wbc.contacts import RectangularContact

EE = ("left_foot", "right_foot", "left_hand", "right_hand", "left_knee", "right_knee")


def test_the_knee_pads_contact_model():
    spec = gym.make("wbc_bench/Stand-v0").unwrapped.robot_spec
    for side in ("left", "right"):
        f = spec.contact(f"{side}_knee")
        assert f.kind == "rectangular" and f.role == "knee_pad"
        assert f.px[1] - f.px[0] == pytest.approx(0.18) and f.py[1] - f.py[0] == pytest.approx(0.03)


@pytest.mark.parametrize("policy", ["mcb", "hmcb"])
def test_the_balancers_take_the_knees_as_end_effectors(policy):
    """Six end-effectors, the knees as interaction tasks (their compliances hold them):
    2 s of quiet stance with the CoM within 1 mm and every cQP optimal."""
    env = gym.make("wbc_bench/Stand-v0", episode_seconds=2.0)
    pol = make_policy(policy, env, end_effectors=EE)
    assert [type(c) for c in pol.contact_models[4:]] == [RectangularContact, RectangularContact]
    obs, _ = env.reset(seed=0)
    pol.reset()
    term = trunc = False
    err = []
    while not (term or trunc):
        obs, _, term, trunc, _ = env.step(pol(obs))
        err.append(np.linalg.norm(pol.diagnostics["com_error"]))
    assert not term and max(err) < 1e-3 and pol.diagnostics["n_fallbacks"] == 0
