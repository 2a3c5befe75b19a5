"""Kneel-v0 (thesis 7.3.2, E15): the kneeling scene, balance on the knee pads alone, and
E15's outcome (the hip on a circle about the knees, the CoP over the pads' full length)."""

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy
from wbc_bench.experiments.thesis import run_e15

G = 9.81


def test_the_keyframe_kneels_on_the_pads_with_the_feet_in_the_air():
    env = gym.make("wbc_bench/Kneel-v0", init_noise=0.0)
    u = env.unwrapped
    env.reset(seed=0)
    m, d = u.model, u.data
    spec = u.robot_spec
    assert spec.default_support == ("left_knee", "right_knee")
    assert {"left_knee", "right_knee", "left_foot", "right_foot"} <= set(spec.end_effectors)
    for k in ("left_knee", "right_knee"):
        s = m.site(spec.contact(k).site).id
        assert d.site_xpos[s][2] == pytest.approx(u.cfg.bench_height, abs=1e-6)
        assert d.site_xmat[s].reshape(3, 3)[:, 2] == pytest.approx([0, 0, 1], abs=1e-6)  # the pad faces down
    geoms = {m.geom(g).name for c in d.contact[:d.ncon] for g in (c.geom1, c.geom2)}
    assert geoms <= {"bench", "left_knee_pad", "right_knee_pad"}
    assert np.allclose(u.stance_origin, [0.0, 0.0, u.cfg.bench_height])
    com = d.subtree_com[m.body("pelvis").id]
    assert abs(com[0]) < 0.03  # above the pads' middle (they span +-9 cm along the shins)


def test_mcb_balances_on_the_knees_alone():
    """3 s of quiet kneeling, the base estimated from the knee pads: the knees carry the
    robot's weight (the feet touch nothing), the CoM stays within 1 cm of its setpoint."""
    env = gym.make("wbc_bench/Kneel-v0", episode_seconds=3.0)
    u = env.unwrapped
    pol = make_policy("mcb", env)
    obs, _ = env.reset(seed=0)
    pol.reset()
    term = trunc = False
    info = {}
    while not (term or trunc):
        obs, _, term, trunc, info = env.step(pol(obs))
    assert not term and pol.diagnostics["n_fallbacks"] == 0
    knees = [u.contact_frame_names.index(k) for k in ("left_knee", "right_knee")]
    feet = [u.contact_frame_names.index(k) for k in ("left_foot", "right_foot")]
    weight = u.model.body_subtreemass[u.quantities.root] * G
    assert info["contact_wrench"][knees, 2].sum() == pytest.approx(weight, rel=0.03)
    assert np.abs(info["contact_wrench"][feet, 2]).max() < 1.0
    assert np.linalg.norm(pol.diagnostics["com_error"]) < 0.01


@pytest.mark.slow
def test_e15_the_hip_circles_about_the_knees_and_the_cop_spans_the_pads():
    """E15 (Fig. 7.9): HMCB ("confined") survives a 15 N s push forwards and a pull
    backwards; the pads' CoP reaches both ends of the 18 cm pads (measured -9.0 / +9.0 cm,
    seed 0); the pelvis turns 5.0 deg about the knee joints while its distance to them
    varies by 0.14 cm (the CoM 4.7 deg / 0.18 cm): a circle."""
    rep = run_e15()
    assert rep.survived
    v = {q: m for q, _, m, _ in rep.rows}
    assert v["knee CoP along the pad: min"] < -8.0 and v["knee CoP along the pad: max"] > 8.0
    for key in ("hip", "CoM"):
        assert v[f"{key}: angle about the knees, range"] > 2.0
        assert v[f"{key}: distance to the knees, range"] < 0.5
