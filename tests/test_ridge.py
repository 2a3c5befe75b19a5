"""Ridge-v0: geometry as commanded, internal stress needed and produced by MCB, pd_hold slips."""

import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy
from wbc_bench.ladders import load_ladder
from helpers import run_policy

ENV = "wbc_bench/Ridge-v0"
M_G = 76.4 * 9.81


def _run(policy, seed=0, log=None, **kw):
    return run_policy(ENV, policy, seed=seed, log=log, **kw)


@pytest.mark.parametrize("angle", [0.0, 20.0, 30.0, 40.0])
def test_surfaces_are_inclined_inwards_as_commanded(angle):
    env = gym.make(ENV, angle=angle, init_noise=0.0)
    u = env.unwrapped
    obs, info = env.reset(seed=0)
    m, d = u.model, u.data
    b = math.radians(angle)
    for k, (side, s) in enumerate((("left", 1.0), ("right", -1.0))):
        n = d.geom_xmat[m.geom(f"ridge_{side}").id].reshape(3, 3)[:, 2]
        np.testing.assert_allclose(n, [0.0, -s * math.sin(b), math.cos(b)], atol=1e-12)  # inwards
        np.testing.assert_allclose(info["ridge_normals"][k], n, atol=1e-12)
        assert m.geom_friction[m.geom(f"ridge_{side}").id, 0] == pytest.approx(0.5)
        # the sole lies flat on its surface at t = 0
        site = m.site(f"{side}_sole_site").id
        assert d.site_xmat[site].reshape(3, 3)[:, 2] @ n == pytest.approx(1.0, abs=1e-12)
        g = m.geom(f"ridge_{side}").id
        top = d.geom_xpos[g] + n * m.geom_size[g, 2]  # a point of the top face
        assert (d.site_xpos[site] - top) @ n == pytest.approx(0.0, abs=1e-9)
    # MuJoCo's collision detection, with the robot lowered by 1 mm into its support
    d = mujoco.MjData(m)
    d.qpos[:] = u.data.qpos
    d.qpos[2] -= 0.001
    mujoco.mj_forward(m, d)
    foot_geoms = {m.geom(f"{s}_foot_geom").id for s in ("left", "right")}
    tilts = [math.degrees(math.acos(abs(d.contact.frame[i][2]))) for i in range(d.ncon)
             if set(d.contact.geom[i]) & foot_geoms]
    assert len(tilts) >= 4 and np.allclose(tilts, angle, atol=1e-6)


def test_mcb_presses_the_feet_outwards_with_the_predicted_internal_force():
    """Default level (30 deg, mu 0.5): a vertical support force would need |f_t|/f_n =
    tan 30 = 0.577 > 0.5. MCB keeps |f_t|/f_n at its model's 0.5/sqrt 2; statics then give
    N (cos b + mt sin b) = m g / 2 per foot and a squeeze N (sin b - mt cos b)."""
    lad = load_ladder("ridge")
    log = []
    term, info = _run("mcb", log=log, **lad.env_kwargs(lad.default_level))
    assert not term and info["time"] == pytest.approx(4.0)
    b, mt = math.radians(30.0), 0.5 / math.sqrt(2.0)
    N = 0.5 * M_G / (math.cos(b) + mt * math.sin(b))
    squeeze = N * (math.sin(b) - mt * math.cos(b))
    late = np.array([i["internal_force"] for i in log[2000:]])
    assert late.mean() == pytest.approx(squeeze, rel=0.05)  # ~70 N
    # the least squeeze that real friction 0.5 allows, which a vertical force lacks
    N5 = 0.5 * M_G / (math.cos(b) + 0.5 * math.sin(b))
    assert late.min() > N5 * (math.sin(b) - 0.5 * math.cos(b))  # ~22 N
    loc = np.array([i["contact_wrench_local"][[0, 3]] for i in log[2000:]])
    ratio = np.linalg.norm(loc[:, :, :2], axis=2) / loc[:, :, 2]
    assert ratio.max() < 0.5  # inside the real friction cone: no slip


@pytest.mark.parametrize("kw, match", [
    ({"angle": 60.0}, "angle"),
    ({"friction": 0.0}, "friction"),
    ({"friction": float("nan")}, "friction"),
])
def test_invalid_kwargs_name_the_value(kw, match):
    with pytest.raises(ValueError, match=match):
        gym.make(ENV, **kw)


def test_pd_hold_slips_and_falls_at_the_default_level():
    lad = load_ladder("ridge")
    term, _ = _run("pd_hold", **lad.env_kwargs(lad.default_level))
    assert term


def test_mcb_falls_at_the_hardest_level():
    lad = load_ladder("ridge")
    term, _ = _run("mcb", **lad.env_kwargs(len(lad.levels) - 1))
    assert term
