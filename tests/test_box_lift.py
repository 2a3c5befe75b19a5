"""BoxLift-v0 (thesis E2 / E8, bearing weight): modes, the handover profile and where the
box's weight goes."""

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy


def test_handover_profile_and_modes():
    env = gym.make("wbc_bench/BoxLift-v0", mode="handover", box_mass=20.0).unwrapped
    w = 20.0 * 9.81
    assert env.human_force(1.0) == pytest.approx(w)
    assert env.human_force(0.5 * (3.3 + 6.5)) == pytest.approx(0.5 * w)
    assert env.human_force(7.0) == 0.0
    tr = env.trajectory(0.5 * (3.3 + 6.5))
    np.testing.assert_allclose(tr.F_def["left_hand"], [0, 0, 0.25 * w, 0, 0, 0])
    names = [env.model.geom(i).name for i in range(env.model.ngeom)]
    assert "table" not in names
    table_env = gym.make("wbc_bench/BoxLift-v0").unwrapped
    assert "table" in [table_env.model.geom(i).name for i in range(table_env.model.ngeom)]
    assert table_env.trajectory is not None and table_env.human_force(1.0) == 0.0
    with pytest.raises(ValueError, match="mode"):
        gym.make("wbc_bench/BoxLift-v0", mode="juggle")
    with pytest.raises(ValueError, match="handover_start"):
        gym.make("wbc_bench/BoxLift-v0", mode="handover", handover_start=5.0, handover_end=4.0)


def test_box_weight_ends_up_on_the_hands_and_feet():
    """After the handover (MCB, 20 kg) the hands carry the box's weight (within 5 %) and
    the feet carry robot + box (within 2 %): nothing else holds the box up."""
    env = gym.make("wbc_bench/BoxLift-v0", mode="handover", box_mass=20.0, handover_start=0.5,
                   handover_end=1.5, episode_seconds=2.5)
    u = env.unwrapped
    pol = make_policy("mcb", env)
    obs, info = env.reset(seed=0)
    pol.reset()
    feet = [u.contact_frame_names.index(n) for n in ("left_foot", "right_foot")]
    hands, fz_feet = [], []
    term = trunc = False
    while not (term or trunc):
        obs, _, term, trunc, info = env.step(pol(obs))
        if info["time"] > 2.0:
            hands.append(-info["hand_force"][:, 2].sum())
            fz_feet.append(info["contact_wrench"][feet, 2].sum())
    assert not term
    w_box = 20.0 * 9.81
    assert np.mean(hands) == pytest.approx(w_box, rel=0.05)
    m_robot = float(u.model.body_subtreemass[u.model.body("pelvis").id])
    assert np.mean(fz_feet) == pytest.approx((m_robot + 20.0) * 9.81, rel=0.02)


def _handover(policy: str, mass: float):
    env = gym.make("wbc_bench/BoxLift-v0", mode="handover", box_mass=mass, handover_start=0.5, handover_end=2.5,
                   episode_seconds=5.0)
    pol = make_policy(policy, env)
    obs, info = env.reset(seed=0)
    pol.reset()
    assert info["box_drop"] == pytest.approx(0.0, abs=1e-9) and not info["box_dropped"]
    term = trunc = False
    drop = 0.0
    while not (term or trunc):
        obs, _, term, trunc, info = env.step(pol(obs))
        drop = max(drop, info["box_drop"])
    return term, info, drop


def test_mcb_holds_50_kg_and_drops_55_kg():
    """The ladder's failure levels (fast handover over 0.5-2.5 s): MCB holds 50 kg (the box
    sags 2.8 cm at most, measured) and its arms give way under 55 kg: the box sinks 10 cm
    and the episode ends as a failure (measured at 4.6 s; default profile: 8.3 s). (Before
    the box stopped colliding with the forearms, their penetration contacts carried part
    of the load and MCB "held" 57.5 kg.)"""
    term, info, drop = _handover("mcb", 50.0)
    assert not term and drop < 0.04  # measured 2.8 cm
    term, info, _ = _handover("mcb", 55.0)
    assert term and info["box_dropped"] and info["fallen"]
    assert info["box_drop"] > 0.10


def test_the_forearms_do_not_collide_with_the_box():
    """The grasp is the weld; the forearm capsules reach into the box's sides in the E2
    posture, so box-forearm (and box-hand) contacts are excluded: no contact at reset, and
    the hands track their setpoints within 5 mm while the human holds the box (they sat
    4-6 cm off before)."""
    env = gym.make("wbc_bench/BoxLift-v0", mode="handover", box_mass=25.0, episode_seconds=2.0)
    u = env.unwrapped
    pol = make_policy("mcb", env)
    obs, _ = env.reset(seed=0)
    pol.reset()
    m, d = u.model, u.data
    box_geoms = set(np.flatnonzero(m.geom_bodyid == u._box).tolist())
    assert not any(c.geom1 in box_geoms or c.geom2 in box_geoms for c in d.contact[:d.ncon])
    term = trunc = False
    while not (term or trunc):
        obs, _, term, trunc, _ = env.step(pol(obs))
    for n in ("left_hand", "right_hand"):
        x = d.site_xpos[m.site(u.robot_spec.contact(n).site).id]
        assert np.linalg.norm(x - pol.ee_target[n][0]) < 0.005


def test_drop_height_is_validated():
    with pytest.raises(ValueError, match="drop_height"):
        gym.make("wbc_bench/BoxLift-v0", drop_height=0.0)


def test_the_drop_criterion_waits_for_the_handover():
    """Before ``handover_start`` the human holds the box: a box lowered by the hands is not
    a failure yet (the robot does not bear it); after it, the same sag ends the episode."""
    env = gym.make("wbc_bench/BoxLift-v0", mode="handover", box_mass=25.0, handover_start=3.3)
    u = env.unwrapped
    env.reset(seed=0)
    u.data.xpos[u._box, 2] -= 0.2  # as if the box had sagged 20 cm
    info = u._task_info()
    assert info["box_drop"] == pytest.approx(0.2) and not info["box_dropped"]
    u.data.time = 3.3
    info = u._task_info()
    assert info["box_dropped"] and info["fallen"]
