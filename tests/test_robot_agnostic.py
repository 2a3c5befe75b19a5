"""The controller core reads a robot only through its RobotSpec: the same robot built with
other body, joint, site and frame names gives the same dynamics model and the same MCB
torques, bit for bit."""

from __future__ import annotations

import dataclasses

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy
from wbc_bench.robots.toro_like import stand_configuration, toro_like_spec
from wbc_bench.wbc.model import RobotModel
from wbc_bench.wbc.robot_spec import ContactFrame, RobotSpec

#: new frame names (the env's plan is not used: Stand-v0 and Push-v0 publish none)
FRAMES = {"left_foot": "sole_L", "right_foot": "sole_R", "left_hand": "palm_L", "right_hand": "palm_R",
          "left_knee": "pad_L", "right_knee": "pad_R"}


def renamed_spec(spec: RobotSpec, prefix: str = "bot7_") -> RobotSpec:
    """The same robot with every MJCF name (bodies, joints, sites, geoms) prefixed and the
    contact frames renamed: what a second robot with its own naming looks like to MCB."""
    m = mujoco.MjSpec.from_string(spec.mjcf)
    for group in (m.bodies, m.joints, m.sites, m.geoms, m.actuators, m.sensors):
        for el in group:
            if el.name and el.name != "world":
                el.name = prefix + el.name
    for a in m.actuators:
        a.target = prefix + a.target
    for s in m.sensors:
        if s.objname:
            s.objname = prefix + s.objname
    xml = m.to_xml()
    p = lambda n: prefix + n  # noqa: E731
    frames = {FRAMES[k]: dataclasses.replace(f, name=FRAMES[k], site=p(f.site), body=p(f.body),
                                             geoms=tuple(p(g) for g in f.geoms))
              for k, f in spec.contact_frames.items()}
    return dataclasses.replace(
        spec, name="bot7", base_body=p(spec.base_body), joint_names=tuple(p(n) for n in spec.joint_names),
        passive_joint_names=tuple(p(n) for n in spec.passive_joint_names),
        nominal_posture={p(k): v for k, v in spec.nominal_posture.items()}, contact_frames=frames,
        interaction_frames=tuple(FRAMES[n] for n in spec.interaction_frames),
        default_support=tuple(FRAMES[n] for n in spec.default_support), imu_site=p(spec.imu_site),
        ft_sites={FRAMES[k]: p(v) for k, v in spec.ft_sites.items()},
        end_effectors=tuple(FRAMES[n] for n in spec.end_effectors), mjcf=xml)


def test_renamed_robot_has_the_same_dynamics_model():
    spec = toro_like_spec()
    other = renamed_spec(spec)
    import re

    names = re.findall(r' name="([^"]+)"', other.mjcf)
    assert names and all(n.startswith("bot7_") for n in names if n != "world")  # no TORO-like name survives
    a, b = RobotModel(spec), RobotModel(other)
    q = stand_configuration(a)
    q[7:] += np.random.default_rng(0).uniform(-0.2, 0.2, a.n)
    v = np.random.default_rng(1).normal(0, 0.5, a.nv)
    sa, sb = a.update(q, v), b.update(q, v)
    np.testing.assert_array_equal(sa.M, sb.M)
    np.testing.assert_array_equal(sa.h_bar, sb.h_bar)
    np.testing.assert_array_equal(sa.x_c, sb.x_c)
    np.testing.assert_array_equal(sa.AdT_stack, sb.AdT_stack)
    np.testing.assert_array_equal(sa.Jp_stack, sb.Jp_stack)
    assert b.frames == tuple(other.contact_frames) and isinstance(other.contact("sole_L"), ContactFrame)


@pytest.mark.parametrize("env_id, kwargs", [("wbc_bench/Stand-v0", {}), ("wbc_bench/Push-v0", {"impulse": 20.0})])
def test_mcb_on_a_renamed_robot_gives_the_same_torques(env_id, kwargs):
    """MCB built on the renamed spec drives the TORO-like env (same joint order) with the
    same actions as MCB on the env's own spec, through a push: no name is matched."""
    env = gym.make(env_id, **kwargs)
    ref = make_policy("mcb", env)
    other = make_policy("mcb", env, spec=renamed_spec(env.unwrapped.robot_spec))
    assert other.ee == ("sole_L", "sole_R", "palm_L", "palm_R")
    obs, _ = env.reset(seed=0)
    ref.reset()
    other.reset()
    for t in range(1500):
        a = ref(obs)
        np.testing.assert_array_equal(other(obs), a, err_msg=f"tick {t}")
        obs, _, term, trunc, _ = env.step(a)
        assert not term
    assert other.diagnostics["n_fallbacks"] == 0


def test_the_estimator_anchors_by_role_not_by_name():
    spec = renamed_spec(toro_like_spec())
    env = gym.make("wbc_bench/Stand-v0")
    pol = make_policy("mcb", env, spec=spec)
    assert pol.ees.estimator_weights() == {"sole_L": 0.5, "sole_R": 0.5}
    pol.support[:] = [False, False, False, False]  # nothing supports: no sole, no knee pad
    with pytest.raises(ValueError, match="supporting sole or knee pad"):
        pol.ees.estimator_weights()
