"""Plans reach the controllers through one documented interface (PlanSource): an env's
plan_source(), or any planner handed to the controller."""

from __future__ import annotations

import gymnasium as gym
import numpy as np

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy
from wbc_bench.plans.trajectory import FrameTrajectory, PlanSource, StaticPlan, TaskTrajectory


def test_every_env_publishes_a_plan_source():
    stand = gym.make("wbc_bench/Stand-v0").unwrapped
    src = stand.plan_source()
    assert isinstance(src, PlanSource) and src.trajectory() is None
    assert src.world_origin == stand.stance_origin
    track = gym.make("wbc_bench/CoMTracking-v0").unwrapped
    track.reset(seed=0)
    tr = track.plan_source().trajectory()
    assert isinstance(tr, TaskTrajectory) and tr.com is not None


def test_an_outside_plan_drives_mcb():
    """A StaticPlan with the CoM setpoint 3 cm to the left of the stance, handed to MCB on
    Stand-v0 (whose env prescribes nothing): the CoM goes there (within 5 mm after 3 s)."""
    env = gym.make("wbc_bench/Stand-v0", episode_seconds=3.0)
    obs, info = env.reset(seed=0)
    com0 = info["com_pos"].copy()
    target = com0 + [0.0, 0.03, 0.0]
    pol = make_policy("mcb", env, plan=StaticPlan(TaskTrajectory(com=FrameTrajectory(pos=target)),
                                                 env.unwrapped.stance_origin))
    pol.reset()
    while True:
        obs, _, term, trunc, info = env.step(pol(obs))
        if term or trunc:
            break
    assert not term
    assert np.linalg.norm(info["com_pos"][:2] - target[:2]) < 0.005
    # the same controller with the env's own plan (none) stays where it started
    env2 = gym.make("wbc_bench/Stand-v0", episode_seconds=3.0)
    obs, _ = env2.reset(seed=0)
    ref = make_policy("mcb", env2)
    ref.reset()
    for _ in range(3000):
        obs, _, term, trunc, info2 = env2.step(ref(obs))
    assert np.linalg.norm(info2["com_pos"][:2] - com0[:2]) < 0.005
