"""Rocker-v0: the board is free when passive and follows the flip profile when driven;
the ladder discriminates pd_hold from MCB and ends where MCB falls."""

import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy
from wbc_bench.envs.rocker import FlipProfile, RockerEnv
from wbc_bench.ladders import load_ladder
from helpers import run_policy


def _episode(policy, seed=0, **kwargs):
    log = []
    term, info = run_policy("wbc_bench/Rocker-v0", policy, seed=seed, log=log, **kwargs)
    return term, info, log


def test_flip_profile_shape():
    p = FlipProfile(math.radians(10.0), duration=2.0, pause=1.0, start=1.0, n=2)
    assert p(0.5) == 0.0 and p(1.0) == 0.0
    assert p(2.0) == pytest.approx(math.radians(10.0))  # peak in the middle of the first flip
    assert p(3.5) == 0.0  # pause
    assert p(5.0) == pytest.approx(math.radians(10.0))
    assert p(6.5) == 0.0 and p.end == pytest.approx(6.0)


def test_driven_board_follows_the_profile_and_lifts_the_foot():
    """E5 drive (hinge 30 cm behind the left sole, 10.8 deg): the board angle tracks the
    profile to < 0.05 deg under the robot's load; the left sole rises 5.6 cm."""
    term, info, log = _episode("mcb", episode_seconds=2.2, drive="flip", pivot_offset=-0.30, flip_angle=10.8,
                               flips=1, flip_start=0.2, flip_duration=1.5)
    assert not term
    ang = np.array([i["board_angle"] for i in log])
    ref = np.array([i["board_angle_ref"] for i in log])
    assert np.abs(ang - ref).max() < math.radians(0.05)
    assert ref.max() == pytest.approx(math.radians(10.8), abs=1e-4)
    lift = np.array([i["foot_lift"] for i in log])
    assert lift.max() == pytest.approx(0.30 * math.sin(math.radians(10.8)), abs=0.005)
    # the board's pose in info: the left sole (the only frame on the board) stays put in the
    # board's frame while it rises 5.6 cm in the world (what the slip PI measures)
    from wbc_bench.scoring.pis import to_surface_frame

    names = gym.make("wbc_bench/Rocker-v0").unwrapped.contact_frame_names
    on = log[0]["platform_contacts"]
    assert [n for n, o in zip(names, on) if o] == ["left_foot"]
    X = np.array([i["contact_pos"] for i in log])
    Xs, _ = to_surface_frame(X, np.array([i["platform_pos"] for i in log]),
                             np.array([i["platform_quat"] for i in log]), on_surface=on)
    left = names.index("left_foot")
    assert np.ptp(X[:, left, 2]) > 0.05
    assert np.abs(Xs[:, left] - Xs[0, left]).max() < 1e-3
    np.testing.assert_array_equal(Xs[:, ~on], X[:, ~on])  # the pedestal foot: world frame


def test_passive_board_is_free():
    """Passive: nothing holds the board but the feet — under the robot (MCB, which assumes
    rigid ground) it rocks onto its stop within 0.5 s; its hinge carries no drive (the
    profile is 0) and an external torque accelerates it as the free hinge predicts."""
    env = RockerEnv(episode_seconds=1.0)
    assert env.model.dof_armature[env.hinge.dadr] == 0.0
    pol = make_policy("mcb", env)
    obs, _ = env.reset(seed=0)
    pol.reset()
    for _ in range(500):
        obs, _, term, _, info = env.step(pol(obs))
    assert not term
    assert abs(info["board_angle"]) > math.radians(10.0) and info["board_angle_ref"] == 0.0
    # free hinge: alone (robot lifted away), a 2 Nm torque adds alpha = tau / I_hinge
    m, d = env.model, env.data
    env.reset(seed=0)
    d.qpos[m.jnt_qposadr[m.joint("root").id] + 2] += 1.0  # the robot 1 m up: no contact
    d.qvel[:] = 0.0
    b, dadr = m.body("board").id, env.hinge.dadr
    alpha = []
    for tau in (0.0, 2.0):
        d.xfrc_applied[b, 3:6] = tau * info["board_axis"]
        mujoco.mj_forward(m, d)
        alpha.append(d.qacc[dadr])
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    assert alpha[1] - alpha[0] == pytest.approx(2.0 / M[dadr, dadr], rel=1e-6)


def test_driven_board_ignores_loads():
    env = RockerEnv(drive="flip", flip_angle=5.0, flip_start=5.0, episode_seconds=6.0)
    pol = make_policy("pd_hold", env)
    obs, _ = env.reset(seed=0)
    for _ in range(300):
        obs, _, _, _, info = env.step(pol(obs))
    assert abs(info["board_angle"]) < 1e-6  # before the first flip the board is held level


def test_kwargs_are_validated():
    with pytest.raises(ValueError, match="axis='yaw'"):
        RockerEnv(axis="yaw")
    with pytest.raises(ValueError, match="flip_angle=20.*max_angle|flip_angle=20"):
        RockerEnv(flip_angle=20.0, max_angle=15.0)
    with pytest.raises(ValueError, match="drive="):
        RockerEnv(drive="human")
    with pytest.raises(ValueError, match="floor"):
        RockerEnv(variant="both_feet", axis="roll", board_height=0.05, max_angle=30.0)
    with pytest.raises(ValueError, match="flips"):
        RockerEnv(flips=0)


def test_both_feet_variant_builds_one_board_without_pedestal():
    env = RockerEnv(variant="both_feet", axis="roll")
    _, info = env.reset(seed=0)
    names = [env.model.geom(i).name for i in range(env.model.ngeom)]
    assert "pedestal" not in names and "board_geom" in names
    np.testing.assert_allclose(info["board_axis"], [1.0, 0.0, 0.0])


def test_passive_default_mcb_survives_pd_hold_falls():
    """The env default (passive rocker under the left foot): MCB ends on the board's stop
    and keeps standing; pd_hold topples forward."""
    term, info, _ = _episode("mcb", episode_seconds=3.0)
    assert not term
    term_pd, info_pd, _ = _episode("pd_hold", episode_seconds=4.0)
    assert term_pd


@pytest.mark.slow
def test_ladder_default_level_discriminates():
    lad = load_ladder("rocker")
    kw = lad.env_kwargs(lad.default_level)
    term, info, _ = _episode("mcb", **kw)
    assert not term
    term_pd, _, _ = _episode("pd_hold", **kw)
    assert term_pd


@pytest.mark.slow
def test_mcb_falls_at_the_hardest_level():
    lad = load_ladder("rocker")
    term, info, _ = _episode("mcb", **lad.env_kwargs(-1))
    assert term
