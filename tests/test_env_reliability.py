"""Faults a user meets with bad input: diverged physics, bad kwargs, bad actions, copies.

Each test reproduces one fault of the env's interface and asserts the clear outcome.
"""

from __future__ import annotations

import copy
import math
import pickle

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy
from wbc_bench.envs.base import default_pd_gains
from wbc_bench.scoring.aggregate import aggregate
from wbc_bench.scoring.wrapper import ScoreWrapper


# --------------------------------------------------------------------------- divergence
def _blow_up_at(env: gym.Env, step: int, policy=None) -> tuple[int, dict]:
    """Run until the end, putting a huge joint velocity into MjData before step ``step``
    (what an unstable integration produces); returns (steps, final info)."""
    u = env.unwrapped
    obs, _ = env.reset(seed=0)
    if policy is not None:
        policy.reset()
    n = 0
    while True:
        n += 1
        if n == step:
            u.data.qvel[u.model.jnt_dofadr[u.model.joint("left_knee").id]] = 1e12
        obs, _, term, trunc, info = env.step(policy(obs) if policy else np.zeros(u.action_space.shape))
        assert np.all(np.isfinite(obs if not isinstance(obs, dict) else np.concatenate(list(obs.values()))))
        if term or trunc:
            return n, info


def test_diverged_physics_ends_the_episode_and_is_scored_as_a_failure():
    env = ScoreWrapper(gym.make("wbc_bench/Stand-v0", episode_seconds=1.0))
    n, info = _blow_up_at(env, 300, make_policy("mcb", env))
    assert n == 300  # it ends at the diverged step, not 700 steps later at the time limit
    assert info["diverged"] and info["termination_reason"] == "diverged" and not info["fallen"]
    assert "left_knee" in info["divergence"] and "t = 0.299 s" in info["divergence"]
    assert env.unwrapped.divergence_count == 1
    pis = info["pis"]
    # the PIs describe the 299 valid steps: no jump to MuJoCo's reset pose in the CoM error
    assert pis["diverged"] == 1.0 and pis["success"] == 0.0 and pis["fall_check"] == 0.0
    assert pis["n_steps"] == 299 and pis["survival_time_s"] == pytest.approx(0.299)
    assert pis["com_error_max_m"] < 0.01
    # a healthy episode of the same env: diverged 0, success 1
    n2, info2 = _blow_up_at(env, 10**9, make_policy("mcb", env))
    assert info2["termination_reason"] == "time_limit" and info2["pis"]["diverged"] == 0.0
    assert info2["pis"]["success"] == 1.0


def test_a_diverged_episode_fails_its_level_and_is_counted():
    proto = {"categories": {"stand": {"parameter": "x", "unit": "-", "levels": [{"name": "A", "value": 1.0}]}},
             "bootstrap": {"reps": 50, "seed": 0}}
    ok = {"fall_check": 0.0, "diverged": 0.0}
    bad = {"fall_check": 0.0, "diverged": 1.0}
    eps = [{"category": "stand", "level": "A", "seed": s, "pis": p} for s, p in enumerate([ok, bad, bad])]
    agg = aggregate(proto, eps)
    c = agg["categories"]["stand"]
    assert c["n_diverged"] == 2 and c["fall_rate"] == pytest.approx(2 / 3) and c["score"] == 0.0
    assert agg["overall"]["n_diverged"] == 2
    # records without the key (results written before it existed) count as not diverged
    old = [{"category": "stand", "level": "A", "seed": 0, "pis": {"fall_check": 0.0}}]
    assert aggregate(proto, old)["categories"]["stand"]["score"] == 1.0


def test_step_at_time_zero_divergence_is_detected():
    env = gym.make("wbc_bench/Stand-v0")
    n, info = _blow_up_at(env, 1)
    assert n == 1 and info["diverged"]


def test_stiff_undamped_mats_do_not_diverge():
    """E = 2000 kPa, eta = 0 (the ends of the documented ranges) diverged in the 5th step
    with 10 g tiles; the tile mass (k + 8 G_p) dt^2 keeps the explicit springs stable."""
    from wbc_bench.envs.compliant_mat import shear_parameter, tile_mass

    env = gym.make("wbc_bench/CompliantMat-v0", stiffness=2000.0, damping=0.0, episode_seconds=0.5)
    pol = make_policy("pd_hold", env)
    obs, _ = env.reset(seed=0)
    pol.reset()
    for _ in range(500):
        obs, _, term, trunc, info = env.step(pol(obs))
        assert not info["diverged"], info.get("divergence")
        if term or trunc:
            break
    assert trunc and not term
    # the default bed's tiles keep their mass (0.7 c dt = 27.3 g): results unchanged
    a, h = 0.025, 0.24
    k, c = 70e3 * a * a / h, 15e3 * a * a / h
    assert tile_mass(k, c, shear_parameter(70e3, h, 0.2)) == pytest.approx(0.7 * c * 1e-3)
    k2 = 2e6 * a * a / h
    g2 = shear_parameter(2e6, h, 0.2)
    m2 = tile_mass(k2, 0.0, g2)
    assert math.sqrt((k2 + 8 * g2) / m2) * 1e-3 == pytest.approx(1.0)  # omega dt of the stiffest mode


# --------------------------------------------------------------------------- kwargs
@pytest.mark.parametrize("kwargs, exc, words", [
    ({"pd_kp": {"leg": -1.0}}, ValueError, "pd_kp['leg']"),
    ({"pd_kp": {"leg": float("nan")}}, ValueError, "pd_kp['leg']"),
    ({"pd_kd": {"legs": 1.0}}, ValueError, "unknown joint group"),
    ({"pd_kp": 400.0}, TypeError, "pd_kp"),
    ({"mass_scale": "1"}, TypeError, "mass_scale"),
    ({"flat_obs": "no"}, TypeError, "flat_obs"),
    ({"privileged": "false"}, TypeError, "privileged"),
    ({"allowed_contacts": "left_foot"}, TypeError, "allowed_contacts"),
    ({"allowed_contacts": ["left_foot", "nose"]}, ValueError, "'nose'"),
    ({"frame_skip": 2.5}, TypeError, "frame_skip"),
    ({"frame_skip": 10**9}, ValueError, "frame_skip"),
    ({"episode_seconds": float("inf")}, ValueError, "episode_seconds"),
    ({"control": "PD"}, ValueError, "control"),
])
def test_bad_kwargs_are_rejected_naming_the_parameter(kwargs, exc, words):
    with pytest.raises(exc, match=None) as e:
        gym.make("wbc_bench/Stand-v0", **kwargs)
    assert words in str(e.value)


def test_bad_category_kwargs_name_the_parameter():
    with pytest.raises(TypeError, match="n_steps"):
        gym.make("wbc_bench/Stairs-v0", n_steps=2.5)
    with pytest.raises(TypeError, match="n_steps"):
        gym.make("wbc_bench/Stairs-v0", n_steps=float("inf"))
    with pytest.raises(ValueError, match="n_steps"):
        gym.make("wbc_bench/Stairs-v0", n_steps=11)
    with pytest.raises(TypeError, match="hold_seconds"):
        gym.make("wbc_bench/CoMTracking-v0", hold_seconds="10")
    with pytest.raises(TypeError, match="impulse"):
        gym.make("wbc_bench/Push-v0", impulse="25")


def test_partial_pd_gains_override_their_groups_only():
    env = gym.make("wbc_bench/Stand-v0", control="pd", pd_kp={"leg": 1000.0}, pd_kd={"leg": 20}, flat_obs=np.True_)
    cfg = env.unwrapped.cfg
    kp0, kd0 = default_pd_gains()  # derived from the robot's gravity loads (tests/test_pd_mode.py)
    assert cfg.pd_kp == {"leg": 1000.0, "torso": kp0["torso"], "arm": kp0["arm"], "wrist": kp0["wrist"]}
    assert cfg.pd_kp["torso"] == pytest.approx(42.73, rel=1e-3) and cfg.pd_kp["arm"] == pytest.approx(195.85, rel=1e-3)
    assert cfg.pd_kd["leg"] == 20.0 and isinstance(cfg.pd_kd["leg"], float) and cfg.flat_obs is True
    assert cfg.pd_kd == {"leg": 20.0, "torso": kd0["torso"], "arm": kd0["arm"], "wrist": kd0["wrist"]}
    m = env.unwrapped.model
    assert m.actuator_gainprm[m.actuator("left_knee").id, 0] == 1000.0
    assert m.actuator_gainprm[m.actuator("torso_yaw").id, 0] == kp0["torso"]


# --------------------------------------------------------------------------- actions
def test_huge_finite_actions_are_clipped_not_reported_as_nan():
    env = gym.make("wbc_bench/Stand-v0").unwrapped
    env.reset(seed=0)
    a = np.zeros(25)
    a[[0, 3]] = [1e160, -1e200]
    _, _, _, _, info = env.step(a)
    assert info["n_clipped"] == 2
    np.testing.assert_allclose(env.data.ctrl[[0, 3]], [env.tau_max[0], -env.tau_max[3]])
    with pytest.raises(ValueError, match=r"NaN/inf at indices \[1\]"):
        env.step(np.r_[0.0, np.nan, np.zeros(23)])


@pytest.mark.parametrize("action", [np.zeros(25, bool), np.zeros(25, complex), ["a"] * 25])
def test_non_real_actions_are_rejected(action):
    env = gym.make("wbc_bench/Stand-v0").unwrapped
    env.reset(seed=0)
    with pytest.raises(TypeError, match="dtype"):
        env.step(action)
    env.step(np.zeros(25))  # the env is still usable


# --------------------------------------------------------------------------- copies
@pytest.mark.parametrize("clone", [copy.deepcopy, lambda e: pickle.loads(pickle.dumps(e))])
def test_copied_env_must_be_reset_and_then_runs(clone):
    env = gym.make("wbc_bench/Push-v0", impulse=10.0).unwrapped
    env.reset(seed=3)
    twin = clone(env)
    with pytest.raises(gym.error.ResetNeeded, match="reset"):
        twin.step(np.zeros(25))
    with pytest.raises(gym.error.ResetNeeded):
        gym.make("wbc_bench/Stand-v0").unwrapped.step(np.zeros(25))
    o1, _ = twin.reset(seed=3)
    o2, _ = env.reset(seed=3)
    for k in o1:
        np.testing.assert_array_equal(o1[k], o2[k])
    assert twin.cfg.impulse == 10.0
