"""KneeRest-v0 (thesis 7.3.2, E14): feet -> right hand on the wall -> lift the right foot ->
right knee (a point contact) on a rest -> release the hand."""

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy
from wbc_bench.envs.knee_rest import KneeRestConfig, knee_rest_posture
from wbc_bench.experiments.thesis import run_e14
from wbc_bench.wbc.contacts import PointContact
from helpers import run_policy


@pytest.fixture(scope="module")
def env():
    e = gym.make("wbc_bench/KneeRest-v0")
    e.reset(seed=0)
    yield e
    e.close()


def test_the_knee_is_a_point_contact_end_effector_and_the_shelf_lies_under_the_planned_pad(env):
    u = env.unwrapped
    spec, m = u.robot_spec, u.model
    assert "right_knee" in spec.end_effectors and "left_knee" not in spec.end_effectors
    assert spec.contact("right_knee").kind == "point" and spec.contact("right_knee").f_min == 50.0
    assert spec.contact("right_hand").kind == "point"
    assert set(u.cfg.allowed_contacts) == {"left_foot", "right_foot", "right_hand", "right_knee"}
    pol = make_policy("mcb", env)
    assert isinstance(pol.contact_models[pol.ee.index("right_knee")], PointContact)
    # the shelf's top face is the pad's plane in the rest posture: its normal = the pad's
    # z (into the shin: the force on the robot points up, tilted by the hip roll)
    g = m.geom("knee_rest").id
    R = u.data.geom_xmat[g].reshape(3, 3)
    assert R[:, 2] @ u.rest_normal == pytest.approx(1.0)
    assert np.degrees(np.arccos(u.rest_normal[2])) == pytest.approx(np.degrees(abs(u.cfg.hip_roll)), abs=0.5)
    top = u.data.geom_xpos[g] + m.geom_size[g, 2] * R[:, 2]
    assert (u.rest_top - top) @ R[:, 2] == pytest.approx(0.0, abs=1e-9)
    # the planned pad (press posture, from the reset state) lies press_depth below the top
    p, Rp = u._plan["press"]["right_knee"]
    assert (p - top) @ R[:, 2] == pytest.approx(-u.cfg.press_depth, abs=3e-3)
    assert Rp[:, 2] @ R[:, 2] > np.cos(np.radians(2.0))
    # the shelf's inner edge clears the standing right foot by >= 2 cm
    assert abs(top[1] + m.geom_size[g, 1] * R[1, 1]) > 0.1475 + 0.02 - 0.005


def test_the_contact_plan_follows_the_phases(env):
    u = env.unwrapped
    c = u.cfg
    times = [c.switch_time, c.release_time, c.lift_time, c.abduct_time, c.place_time, c.knee_time,
             c.hand_release_time]
    assert times == sorted(times) and c.episode_seconds == pytest.approx(c.hand_release_time + 1.5 + 0.5 + 3.0)
    want = {0: (False, True, False), 1: (True, True, False), 2: (True, False, False), 5: (True, False, False),
            6: (True, False, True), 7: (False, False, True)}  # (hand, right foot, knee) support
    for ph, (hand, foot, knee) in want.items():
        t = (times[ph - 1] if ph else 0.0) + 0.01
        tr = u.trajectory(t)
        assert u.phase(t) == ph
        assert (tr.support["right_hand"], tr.support["right_foot"], tr.support["right_knee"]) == (hand, foot, knee)
    # the swing's setpoints are continuous at the phase boundaries and end in the postures
    for t in (c.abduct_time, c.place_time):
        a, b = u.trajectory(t - 1e-6).ee["right_foot"], u.trajectory(t + 1e-6).ee["right_foot"]
        assert np.allclose(a.pos, b.pos, atol=1e-5) and np.allclose(a.rot, b.rot, atol=1e-5)
    end = u.trajectory(c.knee_time - 0.1).ee["right_foot"]
    assert np.allclose(end.pos, u._plan["press"]["right_foot"][0]) and np.allclose(end.vel, 0.0)
    assert "right_knee" not in u.trajectory(c.knee_time + 0.1).ee  # a support: no interaction setpoint
    # the palm's setpoint leaves the wall once the default fader has released the hand
    assert np.allclose(u.trajectory(c.retreat_time).ee["right_hand"].pos, u._touch)
    off = u.trajectory(c.episode_seconds).ee["right_hand"].pos - u._touch
    assert np.linalg.norm(off) == pytest.approx(c.hand_retreat)
    assert np.allclose(u.trajectory(c.episode_seconds).F_def["right_hand"], 0.0)


def test_knee_rest_posture_puts_the_shin_horizontal():
    q = knee_rest_posture(-0.3, 0.3)
    assert q["right_hip_pitch"] + q["right_knee"] == pytest.approx(0.5 * np.pi)


def test_contact_plans_the_robot_cannot_take_raise():
    with pytest.raises(ValueError, match="outside its range"):
        gym.make("wbc_bench/KneeRest-v0", lean=0.6, hover_lean=0.3)  # knee pi/2 + 0.9 > 2.4 rad
    with pytest.raises(ValueError, match="cannot take"):
        gym.make("wbc_bench/KneeRest-v0", hip_roll=-0.2)  # the shelf would reach the standing foot
    with pytest.raises(ValueError, match="wall"):
        gym.make("wbc_bench/KneeRest-v0", support="handle")


def test_a_policy_that_holds_its_posture_fails_the_task():
    """pd_hold does not follow the sequence: the knee never reaches the rest, the last step
    ends the episode as a failure (``knee_failed``)."""
    term, info = run_policy("wbc_bench/KneeRest-v0", "pd_hold", control="pd")
    assert term and info["knee_failed"] and info["fallen"] and not info["knee_contact"] and info["knee_force"] == 0.0
    assert info["time"] == pytest.approx(KneeRestConfig(control="pd").episode_seconds)


@pytest.mark.slow
def test_e14_reproduces_the_load_shifts_of_fig_7_8():
    """E14 (Fig. 7.8b), within x2 of the thesis (seed 0, HMCB "confined" and MCB): the left
    foot's load rises to the robot's weight when the right foot lifts (thesis 474 -> 810 N,
    our robot weighs 750 N), the hand pushes 25-50 N; with the knee on the rest the knee
    carries ~120 N, the foot ~705 N and the hand goes back to its f_min of 20 N; the robot
    then balances on the foot and the knee."""
    rep = run_e14()
    v = {q: m for q, _, m, _ in rep.rows}
    assert rep.survived
    for n in ("HMCB", "MCB"):
        w = v[f"{n}: robot's weight"]
        assert 0.4 * w <= v[f"{n}: left foot f_z, both feet (before the release)"] <= 0.6 * w
        assert v[f"{n}: left foot f_z, right foot lifted"] == pytest.approx(w, rel=0.05)
        assert 25.0 / 2 <= v[f"{n}: hand force, right foot lifted"] <= 50.0 * 2
        assert 120.0 / 2 <= v[f"{n}: knee force, with the hand"] <= 120.0 * 2
        assert 705.0 / 2 <= v[f"{n}: left foot f_z, with the knee"] <= 705.0 * 2
        assert v[f"{n}: hand force, with the knee"] <= 20.0 * 2
        assert v[f"{n}: hand force, with the knee"] < 0.6 * v[f"{n}: hand force, right foot lifted"]
        assert v[f"{n}: knee force, hand released"] > 50.0
        assert v[f"{n}: survives on foot + knee"] == 1.0
        # once it supports, the knee stays on the rest
        on = rep.trace[f"{n}|phase"] >= 6
        assert rep.trace[f"{n}|knee_contact"][on].all()
