"""TaskCoupling-v0 (thesis 7.2.3, E11 and E12): the scene's weights and setpoints, and the
thesis' outcomes: which task a CoM step or a hand step disturbs under MCB and the two HMCB
hierarchies (E11), and where the unmodelled weight on the hands shows up (E12, 7.29)."""

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.envs.task_coupling import G
from wbc_bench.experiments.thesis import run_e11, run_e12


def _env(**kw):
    env = gym.make("wbc_bench/TaskCoupling-v0", **kw)
    env.reset(seed=0)
    return env, env.unwrapped


def test_bad_kwargs_are_refused_with_the_valid_values():
    with pytest.raises(ValueError, match="disturbance"):
        gym.make("wbc_bench/TaskCoupling-v0", disturbance="kick")
    with pytest.raises(ValueError, match="hand_mass"):
        gym.make("wbc_bench/TaskCoupling-v0", hand_mass=-1.0)


def test_the_weights_are_part_of_the_robot_and_borne_after_the_release():
    """The weights hang rigidly from the hands (the simulated robot weighs 2 x 5 kg more);
    the robot's CoM without them is the one of the scene without weights; the human holds
    them until ``step_time`` and lets go within ``release_seconds``; the ground then
    carries robot + weights."""
    env, u = _env(hand_mass=5.0, step_time=0.05, release_seconds=0.02, episode_seconds=0.3)
    light, ul = _env(disturbance="com_step", episode_seconds=0.3)
    root = u.quantities.root
    assert u.model.body_subtreemass[root] == pytest.approx(ul.model.body_subtreemass[root] + 10.0, abs=1e-2)
    assert np.allclose(u.robot_com(), ul.robot_com(), atol=1e-6)
    assert u.human_force(0.0) == pytest.approx(5.0 * G) and u.human_force(0.1) == 0.0
    zero = np.zeros(u.action_space.shape)
    info = {}
    for _ in range(300):
        _, _, term, trunc, info = env.step(zero)  # zero torque: it sags, the weights stay attached
        if term or trunc:
            break
    assert info["hand_load"] == pytest.approx(2 * 5.0 * G)
    M = u.model.body_subtreemass[root]
    assert info["contact_wrench"][:2, 2].sum() == pytest.approx(M * G, rel=0.05) or info["fallen"]


def test_the_setpoints_step_at_step_time():
    env, u = _env(disturbance="hand_step", hand_step=0.1, step_time=0.5)
    com0, hands0 = u.setpoints(0.49)
    com1, hands1 = u.setpoints(0.5)
    assert np.allclose(hands1 - hands0, [[0, 0, 0.1]] * 2) and np.allclose(com1, com0)
    tr = u.trajectory(0.6)
    assert np.allclose(tr.ee["right_hand"].pos, hands1[1]) and np.allclose(tr.com.pos, com0)
    env, u = _env(disturbance="com_step", com_step=-0.05, step_time=0.5)
    c0, _ = u.setpoints(0.0)
    c1, _ = u.setpoints(1.0)
    assert np.allclose(c1 - c0, [0, 0, -0.05])
    obs = u._extra_obs()["task_target"]
    assert obs.shape == (9,) and np.allclose(obs[:3], c0 - u.stance_origin)


@pytest.mark.slow
def test_e11_the_priority_decides_which_task_a_step_disturbs():
    """E11 (Fig. 7.3c/d): after the 5 cm CoM step "Int over CoM" has the smallest hand
    error, "CoM over Int" the largest (measured peaks 0.23 / 0.41 / 0.67 cm, seed 0); after
    the 10 cm hand step "CoM over Int" has by far the smallest CoM error (0.18 cm vs MCB
    1.42 and "Int over CoM" 2.31 cm)."""
    rep = run_e11()
    assert rep.survived
    v = {q: m for q, _, m, _ in rep.rows}
    h = {n: v[f"CoM step 5 cm: hand error peak, {n}"] for n in ("Int over CoM", "MCB", "CoM over Int")}
    c = {n: v[f"hand step 10 cm: CoM error peak, {n}"] for n in ("Int over CoM", "MCB", "CoM over Int")}
    assert h["Int over CoM"] < 0.75 * h["MCB"] and h["MCB"] < h["CoM over Int"] < 2.5 * h["MCB"]
    assert c["CoM over Int"] < 0.25 * min(c["MCB"], c["Int over CoM"])


@pytest.mark.slow
def test_e12_the_weights_move_the_com_only_with_the_com_task_above_the_hands():
    """E12 (Fig. 7.4, 7.29/7.30): 5 kg on each hand. "CoM over Int" keeps a steady error
    within x2 of the thesis' 2.3 cm / 1.5 deg (measured 4.12 cm / 2.77 deg, seed 0); MCB and
    "Int over CoM" a negligible one: below a quarter of it (0.62 cm / 0.33 deg and 0.79 cm
    / 0.04 deg)."""
    rep = run_e12()
    assert rep.survived
    v = {q: m for q, _, m, _ in rep.rows}
    com, hip = v["CoM over Int: CoM error (steady)"], v["CoM over Int: hip rotation (steady)"]
    assert 2.3 / 2 <= com <= 2.3 * 2 and 1.5 / 2 <= hip <= 1.5 * 2
    for n in ("MCB", "Int over CoM"):
        assert v[f"{n}: CoM error (steady)"] < 0.25 * com
        assert v[f"{n}: hip rotation (steady)"] < 0.25 * hip
