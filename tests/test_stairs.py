"""Stairs-v0 (thesis 9.1.2): scene, the reference contact sequence, and MCB+ climbing."""

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.contact_sequence import stair_climb_sequence
from wbc_bench.contacts import RectangularContact
from wbc_bench.controllers import make_policy
from wbc_bench.feasibility import static_support_polygon


def test_scene_treads_and_rail():
    env = gym.make("wbc_bench/Stairs-v0", step_height=0.08, step_depth=0.25, n_steps=2).unwrapped
    m = env.model
    for k in (1, 2):
        g = m.geom(f"step{k}")
        top = m.geom_pos[g.id][2] + m.geom_size[g.id][2]
        assert top == pytest.approx(0.08 * k)
    assert m.geom("rail").id >= 0
    assert env.first_riser_x == pytest.approx(0.13 + 0.03)
    with pytest.raises(ValueError, match="step_depth"):
        gym.make("wbc_bench/Stairs-v0", step_depth=0.2)


def test_reference_sequence_is_statically_balanced():
    """Every CoM target of a one-foot phase lies in the static support polygon (3.52-3.56)
    of the stance foot; the contact plan alternates feet; swing targets land on treads."""
    env = gym.make("wbc_bench/Stairs-v0", n_steps=2).unwrapped
    env.reset(seed=0)
    seq = env.sequence
    foot = RectangularContact(-0.08, 0.13, -0.045, 0.045, 0.5, 50.0)
    mass = 76.4
    feet = {n: env.data.site_xpos[s].copy() for n, s in env._sole.items()}
    R = np.eye(3)
    for ph in seq.phases:
        free = [n for n, s in ph.support.items() if not s]
        assert len(free) <= 1
        for n, pts in ph.swing.items():
            feet[n] = pts[-1]
        if free and ph.name.startswith(("swing", "land")):
            stance = "left_foot" if free[0] == "right_foot" else "right_foot"
            poly = static_support_polygon([(foot, R, feet[stance])], mass)
            assert poly.margin(ph.com[0:2]) >= 0.01 - 1e-9, ph.name
    land = [ph for ph in seq.phases if ph.name.startswith("land")]
    assert len(land) == 4
    for ph in land:
        (n, pts), = ph.swing.items()
        k = int(ph.name[4])
        assert pts[0][2] == pytest.approx(0.05 * k)
    with pytest.raises(ValueError, match="not statically"):
        stair_climb_sequence(feet, {n: R for n in feet}, env.data.sensordata[env._com_sl], env.first_riser_x,
                             0.05, 0.28, 1, (-0.08, 0.13), foot_model=foot, toe_shift=0.2)


def _climb(policy, **kw):
    env = gym.make("wbc_bench/Stairs-v0", **kw)
    pol = make_policy(policy, env)
    obs, info = env.reset(seed=0)
    pol.reset()
    term = trunc = False
    knee = []
    while not (term or trunc):
        obs, _, term, trunc, info = env.step(pol(obs))
        knee.append(info["knee_torque_ratio"])
    return term, info, np.asarray(knee)


def test_mcb_plus_climbs_one_5cm_step():
    """One 5 cm x 28 cm step, step-to gait, no toe-off: both feet end on the tread and the
    robot stands. The knee torque (ratio to its 176 Nm limit) has a 99th percentile of
    0.85 and touches the limit for 0.1 % of the ticks, while the hips rise onto the upper
    foot (seed 0)."""
    term, info, knee = _climb("mcb_plus", n_steps=1)
    assert not term and info["success"] and info["steps_climbed"] == 1
    assert info["max_step_height"] == pytest.approx(0.05)
    assert np.percentile(knee, 99) < 0.9 and (knee > 0.99).mean() < 0.01


@pytest.mark.slow
def test_mcb_plus_climbs_two_5cm_steps():
    term, info, _ = _climb("mcb_plus", n_steps=2)
    assert not term and info["success"]


@pytest.mark.slow
@pytest.mark.xfail(reason="third 5 cm step: the swing foot hovers 4 cm above the top tread during 'land' "
                          "(CoM 5-6 cm behind its target), lands tilted on the tread's edge, and the robot "
                          "falls in the following shift (seed 0, ~45 s)", strict=True)
def test_mcb_plus_climbs_three_5cm_steps():
    term, info, _ = _climb("mcb_plus", n_steps=3)
    assert not term and info["success"]
