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
    """3 x 18 cm rectangles (the long side along the shin), f_min 50 N (thesis 7.3.2), the
    frame on the pad's face with z into the shin (a support wrench then has f_z > 0) and x
    up the shin."""
    env = gym.make("wbc_bench/Stand-v0")
    u = env.unwrapped
    env.reset(seed=0)
    spec, m, d = u.robot_spec, u.model, u.data
    for side in ("left", "right"):
        f = spec.contact(f"{side}_knee")
        assert f.kind == "rectangular" and f.role == "knee_pad" and f.f_min == 50.0
        assert f.px[1] - f.px[0] == pytest.approx(0.18) and f.py[1] - f.py[0] == pytest.approx(0.03)
        s, b = m.site(f.site).id, m.body(f"{side}_shank").id
        R, Rb = d.site_xmat[s].reshape(3, 3), d.xmat[b].reshape(3, 3)
        assert R[:, 2] @ Rb[:, 0] == pytest.approx(-1.0)  # into the shin (its front is the shank's +x)
        assert R[:, 0] @ Rb[:, 2] == pytest.approx(1.0)  # up the shin
        to_axis = d.xpos[b] - d.site_xpos[s]  # from the pad's face towards the shin's axis
        assert (to_axis - (to_axis @ Rb[:, 2]) * Rb[:, 2]) @ R[:, 2] == pytest.approx(0.055, abs=1e-9)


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
