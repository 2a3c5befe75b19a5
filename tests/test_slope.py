"""Slope-v0: the plane is inclined as commanded, the soles sit flat on it, MCB's limit."""

import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy
from wbc_bench.envs.slope import slope_normal
from wbc_bench.ladders import load_ladder
from helpers import run_policy

ENV = "wbc_bench/Slope-v0"


def _run(policy, seed=0, log=None, **kw):
    return run_policy(ENV, policy, seed=seed, log=log, **kw)


@pytest.mark.parametrize("angle, direction", [(10.0, 0.0), (15.0, 90.0), (20.0, 225.0), (0.0, 0.0)])
def test_surface_normal_and_soles_are_as_commanded(angle, direction):
    env = gym.make(ENV, angle=angle, direction=direction, init_noise=0.0)
    u = env.unwrapped
    obs, info = env.reset(seed=0)
    m, d = u.model, u.data
    n = d.geom_xmat[m.geom("floor").id].reshape(3, 3)[:, 2]  # the plane's normal (MuJoCo)
    assert math.degrees(math.acos(n[2])) == pytest.approx(angle, abs=1e-9)
    if angle > 0:
        # steepest ascent along `direction`: the plane rises along it
        up = np.array([math.cos(math.radians(direction)), math.sin(math.radians(direction)), 0.0])
        assert -n @ up == pytest.approx(math.sin(math.radians(angle)), abs=1e-12)
    np.testing.assert_allclose(info["slope_normal"], n, atol=1e-12)
    np.testing.assert_allclose(slope_normal(angle, direction), n, atol=1e-12)
    # the soles lie flat on the plane at t = 0 ...
    feet = [u.contact_frame_names.index(k) for k in ("left_foot", "right_foot")]
    sites = u.quantities.frame_site[feet]
    np.testing.assert_allclose(d.site_xpos[sites] @ n, 0.0, atol=1e-9)
    for s in sites:
        assert d.site_xmat[s].reshape(3, 3)[:, 2] @ n == pytest.approx(1.0, abs=1e-12)
    assert np.allclose(u.stance_origin, 0.0)
    # ... and MuJoCo's collision detection finds contact normals tilted by `angle`
    # MuJoCo's collision detection, with the robot lowered by 1 mm into its support
    d = mujoco.MjData(m)
    d.qpos[:] = u.data.qpos
    d.qpos[2] -= 0.001
    mujoco.mj_forward(m, d)
    foot_geoms = {m.geom(f"{s}_foot_geom").id for s in ("left", "right")}
    normals = [d.contact.frame[i][:3] for i in range(d.ncon) if set(d.contact.geom[i]) & foot_geoms]
    assert len(normals) >= 4
    for c in normals:
        assert math.degrees(math.acos(abs(c @ [0, 0, 1]))) == pytest.approx(angle, abs=1e-6)


def test_pose_is_the_controllers_nominal_posture():
    env = gym.make(ENV, angle=15.0)
    u = env.unwrapped
    nom = u.robot_spec.nominal_posture
    assert nom["left_ankle_pitch"] == pytest.approx(-0.3 - math.radians(15.0), abs=1e-12)
    assert nom["left_hip_pitch"] == pytest.approx(-0.3, abs=1e-12)
    key = u.model.key_qpos[u.model.key("stand").id]
    assert key[u.model.jnt_qposadr[u.model.joint("left_ankle_pitch").id]] == pytest.approx(nom["left_ankle_pitch"])


@pytest.mark.parametrize("kw, match", [
    ({"angle": 50.0}, "angle"),
    ({"angle": 25.0, "direction": 90.0}, "ankle_roll"),  # cross slope beyond the ankle roll range
    ({"direction": float("inf")}, "direction"),
])
def test_invalid_kwargs_name_the_value(kw, match):
    with pytest.raises(ValueError, match=match):
        gym.make(ENV, **kw)


def test_mcb_survives_the_default_level():
    """S10: 10 deg facing uphill, pushed downhill with 20 N s at 1 s."""
    lad = load_ladder("slope")
    term, info = _run("mcb", **lad.env_kwargs(lad.default_level))
    assert not term and info["time"] == pytest.approx(4.0)
    np.testing.assert_allclose(info["push_impulse"], [-20.0, 0.0, 0.0], atol=1e-6)  # downhill = -x


def test_mcb_falls_at_the_hardest_level():
    lad = load_ladder("slope")
    term, _ = _run("mcb", **lad.env_kwargs(len(lad.levels) - 1))
    assert term


def test_pd_hold_falls_where_mcb_survives():
    """The ladder discriminates: on 5 deg the push throws the stiff joint PD over (seed 0:
    falls at 3.2 s), MCB recovers."""
    lad = load_ladder("slope")
    term, info = _run("pd_hold", **lad.env_kwargs("S05"))
    assert term
    term, _ = _run("mcb", **lad.env_kwargs("S05"))
    assert not term


def test_quiet_stance_on_the_slope_needs_no_controller():
    """Without the push the stiff joint PD holds 25 deg (friction 1.0: the CoM stays above
    the feet and the plane holds them), where MCB's friction pyramid (mu / sqrt 2 =
    0.354 with mu = 0.5: atan 0.354 = 19.5 deg) makes it fall: why the ladder pushes."""
    term, _ = _run("pd_hold", angle=25.0, episode_seconds=3.0)
    assert not term
    term, _ = _run("mcb", angle=25.0, episode_seconds=3.0)
    assert term


def test_push_kwargs_are_validated_and_push_downhill():
    with pytest.raises(ValueError, match="push_impulse"):
        gym.make(ENV, push_impulse=-1.0)
    with pytest.raises(ValueError, match="push_time"):
        gym.make(ENV, push_impulse=10.0, push_time=99.0)
    assert gym.make(ENV, episode_seconds=0.5).unwrapped.push is None  # no push: its start is not checked
    env = gym.make(ENV, angle=10.0, direction=90.0, push_impulse=5.0, push_time=0.0, episode_seconds=0.2)
    env.reset(seed=0)
    _, _, _, _, info = env.step(np.zeros(25))
    np.testing.assert_allclose(info["push_force"] / np.linalg.norm(info["push_force"]), [0.0, -1.0, 0.0], atol=1e-12)
