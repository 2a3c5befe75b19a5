"""Push-v0: the push delivers its impulse, changes the momentum by it, and discriminates."""

import math

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy
from wbc_bench.envs.push import push_force_step
from wbc_bench.ladders import load_ladder
from helpers import run_policy

ENV = "wbc_bench/Push-v0"


def _run(policy, seed=0, log=None, **kw):
    return run_policy(ENV, policy, seed=seed, log=log, **kw)


@pytest.mark.parametrize("profile", ["rect", "half_sine"])
def test_push_delivers_the_commanded_impulse(profile):
    """int F dt of xfrc_applied = J (1e-6), also for start/duration off the 1 ms grid."""
    J, d = 17.3, 30.0
    env = gym.make(ENV, impulse=J, direction=d, push_time=0.0105, duration=0.1234, profile=profile,
                   episode_seconds=0.2)
    u = env.unwrapped
    pol = make_policy("pd_hold", env)
    obs, info = env.reset(seed=0)
    bid = u.model.body("pelvis").id
    acc, acc_info = np.zeros(3), np.zeros(3)
    while True:
        obs, _, term, trunc, info = env.step(pol(obs))
        f = u.data.xfrc_applied[bid, :3]
        acc += f * u.dt_physics
        acc_info += info["push_force"] * u.dt
        t0 = info["time"] - u.dt_physics  # the physics step [t0, t0 + dt) just applied
        if t0 + u.dt_physics <= 0.0105 or t0 >= 0.0105 + 0.1234:
            assert not info["push_active"] and np.all(f == 0.0)
        if term or trunc:
            break
    want = J * np.array([math.cos(math.radians(d)), math.sin(math.radians(d)), 0.0])
    np.testing.assert_allclose(acc, want, atol=1e-6)
    np.testing.assert_allclose(acc_info, want, atol=1e-6)
    np.testing.assert_allclose(info["push_impulse"], want, atol=1e-6)


def test_half_sine_step_force_is_the_mean_of_the_profile():
    J, T, t0, dt = 10.0, 0.1, 0.0, 1e-3
    # the step containing the peak: mean of (pi J / 2T) sin(pi t / T) over [0.0495, 0.0505)
    t = 0.0495
    exact = (J / (2 * dt)) * (math.cos(math.pi * (t - t0) / T) - math.cos(math.pi * (t + dt - t0) / T))
    assert push_force_step("half_sine", J, T, t0, t, dt) == pytest.approx(exact, rel=1e-12)
    assert exact == pytest.approx(math.pi * J / (2 * T), rel=1e-4)


def test_push_torque_is_that_of_the_force_at_the_application_point():
    env = gym.make(ENV, body="torso", push_height=0.3, push_time=0.0, impulse=10.0, direction=90.0,
                   episode_seconds=0.05)
    u = env.unwrapped
    env.reset(seed=0)
    d, bid = u.data, u.model.body("torso").id
    # kinematics of the instant the first physics step applies the force: 0.3 m along
    # the torso's z axis from its origin, torque about the torso's CoM
    p = d.xpos[bid] + 0.3 * d.xmat[bid].reshape(3, 3)[:, 2]
    c = d.xipos[bid].copy()
    env.step(np.zeros(25))
    x = d.xfrc_applied[bid]
    np.testing.assert_allclose(x[:3], [0.0, 100.0, 0.0], atol=1e-9)  # 10 N s / 0.1 s along +y
    np.testing.assert_allclose(x[3:], np.cross(p - c, x[:3]), atol=1e-9)


def test_push_point_is_the_current_application_point():
    """info["push_point"]: 0.3 m along the torso's z axis from its origin at the step's
    (and the reset's) kinematics — before, during and after the push."""
    env = gym.make(ENV, body="torso", push_height=0.3, push_time=0.05, impulse=10.0, episode_seconds=0.3)
    u = env.unwrapped
    _, info = env.reset(seed=0)
    d, bid = u.data, u.model.body("torso").id

    def point():
        return d.xpos[bid] + 0.3 * d.xmat[bid].reshape(3, 3)[:, 2]

    np.testing.assert_allclose(info["push_point"], point(), atol=1e-12)
    assert info["push_point"][2] > 1.0
    pts = []
    for _ in range(300):
        *_, info = env.step(np.zeros(25))  # zero torque: the robot sags and the point moves
        np.testing.assert_allclose(info["push_point"], point(), atol=1e-12)
        pts.append(info["push_point"])
    assert np.ptp(np.array(pts)[:, 2]) > 0.01


def test_short_push_changes_linear_momentum_by_its_impulse():
    """m dv_com over a 10 ms push = J to a few %; with the measured ground forces, exact."""
    J = 10.0
    env = gym.make(ENV, impulse=J, push_time=0.5, duration=0.01, episode_seconds=0.6)
    u = env.unwrapped
    pol = make_policy("pd_hold", env)
    obs, info = env.reset(seed=0)
    m = float(u.model.body_subtreemass[u.model.body("pelvis").id])
    feet = [u.contact_frame_names.index(n) for n in ("left_foot", "right_foot")]
    p, f_ground, f_push = [], [], []
    while True:
        obs, _, term, trunc, info = env.step(pol(obs))
        p.append(m * info["com_vel"])  # at the new instant t + dt
        f_ground.append(info["contact_wrench"][feet, :3].sum(axis=0))  # at the instant t
        f_push.append(info["push_force"])
        if term or trunc:
            break
    p, f_ground, f_push = map(np.array, (p, f_ground, f_push))
    k0, k1 = 500, 510  # the push acts in the steps [0.5, 0.51)
    assert np.all(np.linalg.norm(f_push[k0:k1], axis=1) > 0) and not f_push[k0 - 1].any() and not f_push[k1].any()
    dp = p[k1 - 1] - p[k0 - 1]
    assert dp[0] == pytest.approx(J, rel=0.05)
    assert abs(dp[1]) < 0.05 * J
    # Newton: dp = J + int F_ground dt + m g T (implicitfast keeps the momentum balance exact)
    dt = u.dt
    weight = m * np.array([0.0, 0.0, -9.81])
    balance = (f_push[k0:k1].sum(axis=0) + f_ground[k0:k1].sum(axis=0) + weight * (k1 - k0)) * dt
    np.testing.assert_allclose(dp, balance, atol=1e-3 * J)


def test_schedule_and_random_direction():
    sched = [(0.05, 5.0, 180.0, 0.02), (0.1, 5.0, None, 0.02)]
    env = gym.make(ENV, schedule=sched, episode_seconds=0.2)
    obs, info = env.reset(seed=3)
    d1 = info["push_directions"].copy()
    obs, info = env.reset(seed=3)
    np.testing.assert_array_equal(info["push_directions"], d1)
    assert d1[0] == 180.0 and 0.0 <= d1[1] < 360.0
    obs, info = env.reset(seed=4)
    assert info["push_directions"][1] != d1[1]
    idx = []
    for _ in range(200):
        obs, _, term, trunc, info = env.step(np.zeros(25))
        idx.append(info["push_index"])
        if term or trunc:
            break
    assert idx.count(0) == 20 and idx.count(1) == 20
    d2 = info["push_directions"]
    u = np.array([[math.cos(math.radians(a)), math.sin(math.radians(a)), 0.0] for a in d2])
    np.testing.assert_allclose(info["push_impulse"], 5.0 * u.sum(axis=0), atol=1e-9)


@pytest.mark.parametrize("kw, match", [
    ({"impulse": -1.0}, "impulse"),
    ({"duration": 0.0}, "duration"),
    ({"push_time": 20.0}, "push_time"),
    ({"body": "head"}, "body"),
    ({"profile": "gauss"}, "profile"),
    ({"push_height": 2.0}, "push_height"),
    ({"schedule": [(0.1, 5.0, 0.0)]}, r"schedule\[0\]"),
    ({"schedule": [(0.1, 5.0, 0.0, 0.1), (0.2, 900.0, 0.0, 0.1)]}, r"schedule\[1\].impulse"),
])
def test_invalid_kwargs_name_the_value(kw, match):
    with pytest.raises(ValueError, match=match):
        gym.make(ENV, **kw)


def test_mcb_survives_the_default_level():
    lad = load_ladder("push")
    term, info = _run("mcb", **lad.env_kwargs(lad.default_level))
    assert not term and info["time"] == pytest.approx(4.0)


def test_pd_hold_falls_at_the_default_level():
    """The env discriminates: the same 25 N s push that MCB absorbs topples pd_hold."""
    lad = load_ladder("push")
    term, info = _run("pd_hold", **lad.env_kwargs(lad.default_level))
    assert term and info["fallen"]


def test_mcb_falls_at_the_hardest_level():
    lad = load_ladder("push")
    term, _ = _run("mcb", **lad.env_kwargs(len(lad.levels) - 1))
    assert term
