"""The category-mixture training env (wbc_bench.baselines.mixture): one category env per
episode, drawn from the mixture's RNG; the spaces of all must agree; agents trained on it
record the code of every env drawn from and evaluate on a category env."""

from __future__ import annotations

import json
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.baselines.mixture import BALANCE_ENV_IDS, CategoryMixtureEnv
from wbc_bench.baselines.train import env_source_digest

PD = {"control": "pd", "flat_obs": True, "obs_dtype": "float32", "info_level": "minimal"}


@pytest.fixture(scope="module")
def mixture():
    env = gym.make("wbc_bench/BalanceMixture-v0", **PD, per_env={"wbc_bench/Push-v0": {"direction": None}})
    yield env
    env.close()


def test_each_reset_draws_a_category_reproducibly_and_steps_go_to_it(mixture):
    u = mixture.unwrapped
    draws = [mixture.reset(seed=s)[1]["env_id"] for s in range(40)]
    assert set(draws) <= set(BALANCE_ENV_IDS) and len(set(draws)) >= 7  # uniform over 10: 40 draws see most
    assert draws == [mixture.reset(seed=s)[1]["env_id"] for s in range(40)]  # seeded: the same sequence
    o1, i1 = mixture.reset(seed=7)
    o2, i2 = mixture.reset(seed=7)
    assert i1["env_id"] == i2["env_id"] == u.env_id and np.array_equal(o1, o2)  # the drawn env is seeded too
    assert mixture.observation_space.shape == (101,) and mixture.action_space.shape == (25,)
    assert u.dt == pytest.approx(0.02) and u.cfg.control == "pd" and len(u.obs_keys) > 5  # the drawn env's
    mixture.reset(seed=3)
    sim = u.envs[u.current].unwrapped
    t0 = sim.data.time
    for _ in range(5):
        obs, r, term, trunc, info = mixture.step(np.zeros(25, dtype=np.float32))
        assert info["env_id"] == u.env_id and np.isfinite(r) and mixture.observation_space.contains(obs)
    assert sim.data.time == pytest.approx(t0 + 5 * 0.02)  # the drawn env's simulation advanced: 5 pd steps


def test_weights_choose_the_categories():
    env = CategoryMixtureEnv(("wbc_bench/Stand-v0", "wbc_bench/Push-v0"), weights=(0.0, 1.0), **PD)
    try:
        assert {env.reset(seed=s)[1]["env_id"] for s in range(10)} == {"wbc_bench/Push-v0"}
        assert env.draws.tolist() == [0, 10]
    finally:
        env.close()


@pytest.mark.parametrize("kwargs, match", [
    ({"env_ids": ()}, "empty"),
    ({"env_ids": ("wbc_bench/Stand-v0", "wbc_bench/Stand-v0")}, "repeats"),
    ({"env_ids": ("wbc_bench/Stand-v0",), "weights": (1.0, 2.0)}, "weights"),
    ({"env_ids": ("wbc_bench/Stand-v0",), "weights": (-1.0,)}, "weights"),
    ({"env_ids": ("wbc_bench/Stand-v0",), "per_env": {"wbc_bench/Push-v0": {}}}, "not in env_ids"),
    # TablePush observes its hand setpoints (107 entries): not the same space
    ({"env_ids": ("wbc_bench/Stand-v0", "wbc_bench/TablePush-v0")}, "TablePush-v0 has other spaces"),
])
def test_bad_mixtures_are_refused_with_the_reason(kwargs, match):
    with pytest.raises(ValueError, match=match):
        CategoryMixtureEnv(**kwargs, **PD)


def test_the_source_digest_covers_every_env_drawn_from():
    d = env_source_digest("wbc_bench/BalanceMixture-v0")
    for f in ("baselines/mixture.py", "envs/push.py", "envs/rocker.py", "envs/compliant_mat.py", "envs/body_sway.py"):
        assert f in d["files"], f
    two = env_source_digest("wbc_bench/BalanceMixture-v0", env_kwargs={"env_ids": ["wbc_bench/Stand-v0",
                                                                                  "wbc_bench/Push-v0"]})
    assert "envs/rocker.py" not in two["files"] and two["sha256"] != d["sha256"]


TINY_MIXTURE = """
algo: ppo
env: wbc_bench/BalanceMixture-v0
env_kwargs: {control: pd, flat_obs: true, info_level: minimal, episode_seconds: 1.5,
             env_ids: [wbc_bench/Stand-v0, wbc_bench/Push-v0]}
n_envs: 1
n_timesteps: 256
policy_kwargs: {net_arch: [32, 32], log_std_init: -1.0}
hyperparams: {n_steps: 128, batch_size: 64, n_epochs: 1}
eval: {freq: 0, n_episodes: 1, seed: 1000, env: wbc_bench/Stand-v0,
       env_kwargs: {control: pd, flat_obs: true, episode_seconds: 0.5}}
"""


def test_an_agent_trains_on_the_mixture_and_evaluates_on_a_category_env(tmp_path: Path):
    pytest.importorskip("stable_baselines3")
    from wbc_bench.baselines.train import train
    from wbc_bench.controllers import make_policy

    cfg = tmp_path / "mix.yaml"
    cfg.write_text(TINY_MIXTURE)
    run = train("ppo", "wbc_bench/BalanceMixture-v0", config=cfg, out=tmp_path / "run", progress=False,
                tensorboard=False)
    meta = json.loads((run / "metadata.json").read_text())
    assert meta["timesteps"] == 256 and meta["obs_dim"] == 101 and meta["control"] == "pd"
    assert "envs/push.py" in meta["env_source"]["files"] and "envs/rocker.py" not in meta["env_source"]["files"]
    assert meta["final_eval"]["eval_env_id"] == "wbc_bench/Stand-v0" and meta["final_eval"]["seeds"] == [1000]
    env = gym.make("wbc_bench/Slope-v0", control="pd", flat_obs=True, episode_seconds=0.2)  # a category it never saw
    pol = make_policy(f"sb3:{run}", env, trust=True)
    obs, _ = env.reset(seed=0)
    pol.reset()
    a = pol(obs)
    assert a.shape == (25,) and np.all(np.abs(a) <= 1.0)
