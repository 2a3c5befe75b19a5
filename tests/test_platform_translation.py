"""PlatformTranslation-v0: the plate follows its profile, carries the feet, and discriminates."""

import math

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy
from wbc_bench.envs.platform import MotionProfile
from wbc_bench.ladders import load_ladder
from helpers import run_policy

ENV = "wbc_bench/PlatformTranslation-v0"


def _run(policy, seed=0, log=None, **kw):
    return run_policy(ENV, policy, seed=seed, log=log, **kw)


@pytest.mark.parametrize("profile, direction", [("sine", 0.0), ("step", 90.0), ("ramp", 45.0)])
def test_platform_follows_the_profile_and_carries_the_feet(profile, direction):
    """Plate position (MuJoCo kinematics) = profile to 1e-9 m; the feet ride along (< 5 mm)."""
    A = 0.05
    env = gym.make(ENV, profile=profile, amplitude=A, frequency=1.0, start_time=0.2, duration=0.5,
                   direction=direction, episode_seconds=1.5)
    u = env.unwrapped
    pol = make_policy("pd_hold", env)
    obs, info = env.reset(seed=0)
    prof = MotionProfile(profile, A, 1.0, 0.2, 0.5, 1.0)
    e = np.array([math.cos(math.radians(direction)), math.sin(math.radians(direction)), 0.0])
    feet = [u.contact_frame_names.index(n) for n in ("left_foot", "right_foot")]
    p0 = info["platform_pos"].copy()
    f0 = info["contact_pos"][feet].copy()
    err, slip, peak = 0.0, 0.0, 0.0
    while True:
        obs, _, term, trunc, info = env.step(pol(obs))
        cmd, vel = prof(info["time"])
        err = max(err, float(np.linalg.norm(info["platform_pos"] - p0 - cmd * e)))
        assert info["platform_disp_cmd"] == pytest.approx(cmd, abs=1e-12)
        assert info["platform_vel"] == pytest.approx(vel, abs=1e-12)
        moved = info["contact_pos"][feet] - f0
        slip = max(slip, float(np.abs(moved @ e - cmd).max()))
        peak = max(peak, abs(cmd))
        if term or trunc:
            break
    assert not term
    assert err < 1e-9
    assert peak == pytest.approx(A, rel=1e-3)
    assert slip < 0.005  # friction drags the feet with the plate (a mocap plate would not)


@pytest.mark.parametrize("kw, match", [
    ({"amplitude": 0.8}, "amplitude"),
    ({"direction": float("nan")}, "direction"),
    ({"duration": 0.0}, "duration"),
    ({"start_time": 5.0, "episode_seconds": 2.0}, "start_time"),
    ({"fade_in": -1.0}, "fade_in"),
])
def test_invalid_kwargs_name_the_value(kw, match):
    with pytest.raises(ValueError, match=match):
        gym.make(ENV, **kw)


def test_mcb_survives_the_default_level():
    lad = load_ladder("platform_translation")
    term, info = _run("mcb", **lad.env_kwargs(lad.default_level))
    assert not term and info["time"] == pytest.approx(4.0)
    assert info["platform_disp"] == pytest.approx(0.3, abs=1e-9)


def test_pd_hold_falls_at_the_default_level():
    lad = load_ladder("platform_translation")
    term, _ = _run("pd_hold", **lad.env_kwargs(lad.default_level))
    assert term


def test_mcb_falls_at_the_hardest_level():
    lad = load_ladder("platform_translation")
    term, _ = _run("mcb", **lad.env_kwargs(len(lad.levels) - 1))
    assert term
