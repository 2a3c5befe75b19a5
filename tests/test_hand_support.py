"""HandSupport-v0 (thesis E10): the contact plan, and MCB switching the right hand to
support and lifting the right foot."""

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy

SHORT = dict(switch_time=0.5, release_time=1.5, lift_time=3.5, lift_seconds=0.5, balance_seconds=1.5)


def test_contact_plan_and_lift_profile():
    env = gym.make("wbc_bench/HandSupport-v0").unwrapped
    env.reset(seed=0)
    plans = {t: env.trajectory(t) for t in (0.5, 2.0, 5.0, 7.5, 9.0)}
    assert plans[0.5].support == {"right_hand": False, "right_foot": True}
    assert plans[2.0].support == {"right_hand": True, "right_foot": True}
    assert plans[5.0].support == {"right_hand": True, "right_foot": False} and not plans[5.0].ee
    z0 = env._rf0[2]
    assert plans[7.5].ee["right_foot"].pos[2] - z0 == pytest.approx(0.025)  # half way (min jerk)
    assert plans[9.0].ee["right_foot"].pos[2] - z0 == pytest.approx(0.05)
    with pytest.raises(ValueError, match="switch_time"):
        gym.make("wbc_bench/HandSupport-v0", switch_time=4.0, release_time=3.0)


def _run(policy, **kw):
    env = gym.make("wbc_bench/HandSupport-v0", **kw)
    u = env.unwrapped
    pol = make_policy(policy, env)
    obs, info = env.reset(seed=0)
    pol.reset()
    names = u.contact_frame_names
    lf = names.index("left_foot")
    term = trunc = False
    while not (term or trunc):
        obs, _, term, trunc, info = env.step(pol(obs))
    return term, info, info["contact_wrench"][lf, 2], pol


def test_mcb_lifts_the_right_foot_and_balances_on_left_foot_and_hand():
    """Shortened E10 with MCB: the right foot rises >= 3.5 cm of 5, the left foot carries
    the robot's weight (within 3 %), the hand presses on its support above f_min = 20 N,
    and the robot stands 1.5 s on left foot + hand. (Default timeline, seed 0: the foot
    rises 4.2 cm and MCB balances the full 10 s; the CoM drifts 4.4 cm sideways.)"""
    term, info, fz_left, pol = _run("mcb", **SHORT)
    assert not term
    assert info["right_foot_height"] >= 0.035
    m = pol.model.mass
    assert fz_left == pytest.approx(m * 9.81, rel=0.03)
    assert np.linalg.norm(info["hand_force"]) > 20.0
    assert not pol.support[pol.ee.index("right_foot")] and pol.support[pol.ee.index("right_hand")]


@pytest.mark.xfail(reason="MCB-ACT's potential optimum without the right foot lies 29 cm to the right "
                          "(leaning on the wall: the point contact's normal force is bounded only by the "
                          "feet's friction); the 6.5.2 shift drives the CoM there and the robot falls at ~3.8 s. "
                          "The thesis (E10) moved the CoM back to y = 1.5 cm before the lift.", strict=True)
def test_mcb_act_completes_e10():
    term, info, _, _ = _run("mcb_act", **SHORT)
    assert not term and info["right_foot_height"] >= 0.035
