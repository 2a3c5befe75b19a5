"""BodySwayPlatform-v0: the platform follows gain x the robot's sway; the ladder
discriminates pd_hold from MCB and ends where MCB falls (the suite's open challenge)."""

import math

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy
from wbc_bench.envs.body_sway import BodySwayPlatformEnv
from wbc_bench.ladders import load_ladder
from helpers import run_policy


def _episode(policy, seed=0, **kwargs):
    log = []
    term, info = run_policy("wbc_bench/BodySwayPlatform-v0", policy, seed=seed, log=log, **kwargs)
    return term, info, log


def test_platform_is_servoed_to_the_sway_angle():
    """The platform angle is the first-order-lagged gain x sway angle (servo time constant
    0.05 s); the sway angle is the CoM's angle about the ankle axis since the reset."""
    gain, tc = 3.0, 0.05
    term, info, log = _episode("mcb", episode_seconds=2.0, gain=gain, servo_time_constant=tc, kick_time=0.5,
                               kick_impulse=15.0)
    assert not term
    sway = np.array([i["sway_angle"] for i in log])
    plat = np.array([i["platform_angle"] for i in log])
    cmd = np.array([i["platform_angle_cmd"] for i in log])
    np.testing.assert_allclose(cmd, gain * sway, atol=1e-12)
    # discrete first-order lag of the commanded angle
    a = 1e-3 / (tc + 1e-3)
    ref = np.zeros_like(cmd)
    for k in range(1, len(cmd)):
        ref[k] = ref[k - 1] + a * (cmd[k] - ref[k - 1])
    assert np.abs(plat - ref).max() < math.radians(0.05)
    assert np.abs(plat).max() > math.radians(1.0)  # the kick did sway the robot (and the plate)
    # the sway angle from its definition
    env = BodySwayPlatformEnv()
    env.reset(seed=0)
    assert env._sway_angle() == pytest.approx(0.0, abs=1e-12)


def test_kwargs_are_validated():
    with pytest.raises(ValueError, match="gain=-1"):
        BodySwayPlatformEnv(gain=-1.0)
    with pytest.raises(ValueError, match="servo_time_constant"):
        BodySwayPlatformEnv(servo_time_constant=0.0)
    with pytest.raises(ValueError, match="max_angle=45"):
        BodySwayPlatformEnv(max_angle=45.0)


def test_default_level_mcb_survives_pd_hold_falls():
    lad = load_ladder("body_sway")
    kw = lad.env_kwargs(lad.default_level)
    term_pd, info_pd, _ = _episode("pd_hold", **kw)
    assert term_pd
    term, info, _ = _episode("mcb", **kw)
    assert not term and info["time"] == pytest.approx(kw["episode_seconds"])


@pytest.mark.slow
def test_mcb_falls_at_the_hardest_level():
    lad = load_ladder("body_sway")
    term, info, _ = _episode("mcb", **lad.env_kwargs(-1))
    assert term
