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
    lad = load_ladder("slope")
    term, info = _run("mcb", **lad.env_kwargs(lad.default_level))
    assert not term and info["time"] == pytest.approx(4.0)


def test_mcb_falls_at_the_hardest_level():
    """Beyond atan(0.5 / sqrt 2) = 19.5 deg MCB's friction pyramid cannot hold the slope."""
    lad = load_ladder("slope")
    term, _ = _run("mcb", **lad.env_kwargs(len(lad.levels) - 1))
    assert term


def test_pd_hold_does_not_fall_where_mcb_does():
    """Documents that this env does NOT discriminate pd_hold from MCB (see tasks/slope.yaml):
    the stiff joint PD holds the slope posture on the level where MCB falls."""
    lad = load_ladder("slope")
    term, _ = _run("pd_hold", **lad.env_kwargs(len(lad.levels) - 1))
    assert not term
