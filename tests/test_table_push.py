"""TablePush-v0 (thesis E9, high-force interaction): table physics and the MCB outcome."""

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy
from wbc_bench.plans.contact_sequence import min_jerk

G = 9.81


def test_min_jerk_profile():
    assert min_jerk(-0.1) == (0.0, 0.0, 0.0) and min_jerk(1.5)[0] == 1.0
    s = np.linspace(0, 1, 201)
    x = np.array([min_jerk(v)[0] for v in s])
    dx = np.array([min_jerk(v)[1] for v in s])
    np.testing.assert_allclose(np.gradient(x, s), dx, atol=2e-3)
    assert abs(min_jerk(0.5)[0] - 0.5) < 1e-12 and np.all(np.diff(x) >= 0)


@pytest.mark.parametrize("factor, slides", [(0.8, False), (1.4, True)])
def test_table_slides_only_above_coulomb_friction(factor, slides):
    """A horizontal force F on the table (robot held by pd_hold, hands behind the table):
    below mu m g the table stays (< 2 mm in 0.5 s); above it it accelerates with
    (F - mu m g) / m (within 15 %)."""
    env = gym.make("wbc_bench/TablePush-v0", table_mass=40.0, table_friction=0.35, push_distance=0.0)
    u = env.unwrapped
    pol = make_policy("pd_hold", env)
    obs, info = env.reset(seed=0)
    pol.reset()
    for _ in range(200):  # settle
        obs, *_ = env.step(pol(obs))
    m, mu = 40.0, 0.35
    F = factor * mu * m * G
    body = u.model.body("table").id
    x0 = env.unwrapped.data.qpos[u._table_qadr]
    T = 0.5
    for _ in range(int(T / u.dt)):
        u.data.xfrc_applied[body, 0] = F
        obs, _, term, _, info = env.step(pol(obs))
        assert not term
    dx = float(u.data.qpos[u._table_qadr] - x0)
    if not slides:
        assert abs(dx) < 2e-3
    else:
        a_expected = (F - mu * m * G) / m
        assert dx == pytest.approx(0.5 * a_expected * T * T, rel=0.15)


def test_hand_targets_follow_the_push_profile():
    env = gym.make("wbc_bench/TablePush-v0", push_distance=0.25, push_seconds=2.0, start_seconds=0.5)
    env.reset(seed=1)
    u = env.unwrapped
    tr0 = u.trajectory(0.0)
    tr_end = u.trajectory(3.0)
    tr_mid = u.trajectory(1.5)
    for h in ("left_hand", "right_hand"):
        np.testing.assert_allclose(tr_end.ee[h].pos - tr0.ee[h].pos, [0.25, 0, 0], atol=1e-12)
        assert tr_mid.ee[h].vel[0] == pytest.approx(0.25 * 1.875 / 2.0)  # peak of min-jerk: 15/8 D/T
    obs, *_ = env.step(np.zeros(25))
    # the observed command: the desired hands relative to the stance origin, whatever the
    # robot does (no true hand positions in the observation)
    o = np.asarray(u.stance_origin)
    t = u.data.time
    want = np.concatenate([u.trajectory(t).ee[h].pos - o for h in ("left_hand", "right_hand")])
    np.testing.assert_allclose(obs["hand_target"], want, atol=1e-12)
    for _ in range(300):  # zero torque: the robot sags, the command does not follow it
        obs, *_ = env.step(np.zeros(25))
    want = np.concatenate([u.trajectory(u.data.time).ee[h].pos - o for h in ("left_hand", "right_hand")])
    np.testing.assert_allclose(obs["hand_target"], want, atol=1e-12)


def test_mcb_pushes_a_light_table_but_not_the_heavy_one():
    """E9 with MCB (no MCB-ACT yet): MCB's hand compliance (300 N/m) pushes a 10 kg table
    (34 N of friction) but not the thesis-like 40 kg table (137 N) with its CoM held
    (default profile, seed 0: 16.3 cm and 0.3 cm of 25 cm; tasks/table_push.yaml). The
    thesis' MCB-ACT pushes the heavy table by leaning 16.8 cm forward (not implemented)."""
    out = {}
    for mass in (10.0, 40.0):
        env = gym.make("wbc_bench/TablePush-v0", table_mass=mass, push_seconds=3.0, episode_seconds=6.0)
        pol = make_policy("mcb", env)
        obs, info = env.reset(seed=0)
        pol.reset()
        done = False
        while not done:
            obs, _, term, trunc, info = env.step(pol(obs))
            done = term or trunc
        assert not term, f"fell with a {mass} kg table"
        out[mass] = info["table_displacement"]
    assert out[10.0] > 0.06
    assert out[40.0] < 0.02
