"""PlatformTilt-v0: the plate follows its profile exactly, the feet ride on it, it discriminates."""

import math

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy
from wbc_bench.envs.platform import MotionProfile
from wbc_bench.ladders import load_ladder
from helpers import run_policy

ENV = "wbc_bench/PlatformTilt-v0"


def _run(policy, seed=0, log=None, **kw):
    return run_policy(ENV, policy, seed=seed, log=log, **kw)


@pytest.mark.parametrize("kind", ["sine", "step", "ramp"])
def test_profile_derivative_matches_finite_differences(kind):
    p = MotionProfile(kind, 0.1, frequency=0.7, start_time=0.3, duration=0.4, fade_in=0.5)
    t = np.linspace(0.0, 2.0, 4001)
    if kind == "ramp":  # the ramp's velocity jumps at its start and end
        t = t[(np.abs(t - 0.3) > 1e-3) & (np.abs(t - 0.7) > 1e-3)]
    h = 1e-6
    x, v = p.values(t)
    xp, _ = p.values(t + h)
    xm, _ = p.values(t - h)
    np.testing.assert_allclose(v, (xp - xm) / (2 * h), atol=1e-6)
    assert p(0.2) == (0.0, 0.0)
    if kind != "sine":
        assert p(0.7 + 1e-9) == (0.1, 0.0)  # holds the final value after the duration


@pytest.mark.parametrize("axis, profile", [("pitch", "sine"), ("roll", "step")])
def test_platform_angle_follows_the_commanded_profile(axis, profile):
    """The plate's orientation from MuJoCo's kinematics (xquat) equals the profile to 1e-7 rad."""
    env = gym.make(ENV, axis=axis, profile=profile, amplitude=6.0, frequency=1.0, start_time=0.2,
                   duration=0.3, episode_seconds=1.5)
    u = env.unwrapped
    pol = make_policy("pd_hold", env)
    obs, info = env.reset(seed=0)
    prof = MotionProfile(profile, math.radians(6.0), 1.0, 0.2, 0.3, 1.0)
    k = 1 if axis == "roll" else 2
    errs, angles = [], []
    while True:
        obs, _, term, trunc, info = env.step(pol(obs))
        q = info["platform_quat"]
        angle = 2.0 * math.atan2(q[k], q[0])  # rotation about the hinge axis
        assert abs(q[3]) < 1e-12 and abs(q[3 - k]) < 1e-12
        cmd, vel = prof(info["time"])
        errs.append(abs(angle - cmd))
        angles.append(angle)
        assert info["platform_angle_cmd"] == pytest.approx(cmd, abs=1e-12)
        assert info["platform_angvel"] == pytest.approx(vel, abs=1e-12)
        if term or trunc:
            break
    assert not term
    assert max(errs) < 1e-7
    assert max(np.abs(angles)) == pytest.approx(math.radians(6.0), rel=1e-3)


def test_pitch_sign_convention_toes_down():
    env = gym.make(ENV, profile="ramp", amplitude=5.0, start_time=0.0, duration=0.1, episode_seconds=0.3)
    u = env.unwrapped
    pol = make_policy("pd_hold", env)
    obs, _ = env.reset(seed=0)
    for _ in range(200):
        obs, _, _, _, info = env.step(pol(obs))
    g = u.model.geom("platform_plate").id
    R = u.data.geom_xmat[g].reshape(3, 3)
    assert R[2, 0] == pytest.approx(-math.sin(math.radians(5.0)), abs=1e-7)  # +x edge goes down
    np.testing.assert_allclose(R[:, 2], [math.sin(math.radians(5.0)), 0.0, math.cos(math.radians(5.0))], atol=1e-7)


def test_a_fall_onto_the_platform_counts():
    """With the height criterion off (fall_height 0), touching the plate ends the episode."""
    term, info = _run("zero", amplitude=0.0, episode_seconds=3.0, fall_height=-1.0)
    assert term and info["fallen"] and info["time"] < 3.0


@pytest.mark.parametrize("kw, match", [
    ({"amplitude": 45.0}, "amplitude"),
    ({"axis": "yaw"}, "axis"),
    ({"profile": "chirp"}, "profile"),
    ({"frequency": 0.0}, "frequency"),
    ({"platform_height": 2.0}, "platform_height"),
])
def test_invalid_kwargs_name_the_value(kw, match):
    with pytest.raises(ValueError, match=match):
        gym.make(ENV, **kw)


def test_mcb_survives_the_default_level():
    lad = load_ladder("platform_tilt")
    term, info = _run("mcb", **lad.env_kwargs(lad.default_level))
    assert not term and info["time"] == pytest.approx(4.0)


def test_pd_hold_falls_at_the_default_level():
    lad = load_ladder("platform_tilt")
    term, _ = _run("pd_hold", **lad.env_kwargs(lad.default_level))
    assert term


def test_mcb_falls_at_the_hardest_level():
    lad = load_ladder("platform_tilt")
    term, _ = _run("mcb", **lad.env_kwargs(len(lad.levels) - 1))
    assert term
