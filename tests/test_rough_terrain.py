"""RoughTerrain-v0: seeded terrain (deterministic per seed, different across seeds), feet
resting on it at t = 0, and the discrimination between MCB and pd_hold."""

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy
from wbc_bench.ladders import load_ladder
from helpers import run_policy

ENV = "wbc_bench/RoughTerrain-v0"


def _run(policy, seed=0, log=None, **kw):
    return run_policy(ENV, policy, seed=seed, log=log, **kw)


def _block_tops(u):
    m, d = u.model, u.data
    ids = u._block_ids
    return d.geom_xpos[ids, 2] + m.geom_size[ids, 2]


def test_terrain_is_deterministic_per_seed_and_differs_across_seeds():
    env = gym.make(ENV, max_height=0.05)
    u = env.unwrapped
    _, a = env.reset(seed=11)
    tops_a = _block_tops(u).copy()
    _, b = env.reset(seed=12)
    _, c = env.reset(seed=11)
    np.testing.assert_array_equal(a["terrain_heights"], c["terrain_heights"])
    np.testing.assert_array_equal(tops_a, _block_tops(u))
    assert np.abs(a["terrain_heights"] - b["terrain_heights"]).max() > 0.01
    # a fresh env (e.g. another process) builds the same terrain from the same seed
    env2 = gym.make(ENV, max_height=0.05)
    _, a2 = env2.reset(seed=11)
    np.testing.assert_array_equal(a["terrain_heights"], a2["terrain_heights"])
    # the geometry is the sampled terrain; heights within [0, max_height]
    np.testing.assert_allclose(tops_a, a["terrain_heights"], atol=1e-12)
    assert a["terrain_heights"].min() >= 0.0 and a["terrain_heights"].max() <= 0.05
    assert a["terrain_heights"].shape == (6, 6)  # 0.6 m patch of 0.1 m blocks


def test_feet_rest_on_the_highest_block_under_them():
    env = gym.make(ENV, max_height=0.05, init_noise=0.0)
    u = env.unwrapped
    obs, info = env.reset(seed=2)
    m, d = u.model, u.data
    feet = [u.contact_frame_names.index(k) for k in ("left_foot", "right_foot")]
    np.testing.assert_allclose(info["contact_pos"][feet, 2], info["terrain_foot_heights"], atol=1e-9)
    assert u.stance_origin[2] == pytest.approx(info["terrain_foot_heights"].mean())
    for _ in range(30):
        mujoco.mj_step(m, d)
    # the feet touch blocks (not the floor), at the tops of the blocks they touch
    blocks = set(u._block_ids.ravel().tolist())
    touched = 0
    for i in range(d.ncon):
        g1, g2 = d.contact.geom[i]
        if g1 in blocks or g2 in blocks:
            blk = g1 if g1 in blocks else g2
            top = d.geom_xpos[blk, 2] + m.geom_size[blk, 2]
            assert abs(d.contact.pos[i][2] - top) < 2e-3
            touched += 1
        assert m.geom(g1).name != "floor" and m.geom(g2).name != "floor"
    assert touched >= 2


@pytest.mark.parametrize("kw, match", [
    ({"max_height": 0.5}, "max_height"),
    ({"block_size": 0.0}, "block_size"),
    ({"patch_size": 10.0}, "patch_size"),
])
def test_invalid_kwargs_name_the_value(kw, match):
    with pytest.raises(ValueError, match=match):
        gym.make(ENV, **kw)


def test_mcb_survives_the_default_level():
    lad = load_ladder("rough_terrain")
    term, info = _run("mcb", **lad.env_kwargs(lad.default_level))
    assert not term and info["time"] == pytest.approx(4.0)


def test_pd_hold_falls_at_the_default_level():
    lad = load_ladder("rough_terrain")
    term, _ = _run("pd_hold", **lad.env_kwargs(lad.default_level))
    assert term


def test_mcb_falls_at_the_hardest_level():
    lad = load_ladder("rough_terrain")
    term, _ = _run("mcb", **lad.env_kwargs(len(lad.levels) - 1))
    assert term
