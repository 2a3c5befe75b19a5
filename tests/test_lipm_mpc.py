"""LIPM-MPC (thesis 8.1): the lower body balanced by the LIPM's MPC through the ZMP
controller, the upper body by the hands' compliances, the momentum observer's
disturbance input; and its experiment E16 on TablePress-v0."""

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy
from wbc_bench.controllers.lipm_mpc import LIPMBalancer
from wbc_bench.experiments.thesis import LIPM_MPC, run_e16


def test_it_stands_and_reports_its_chain():
    """Quiet stance 2 s (no disturbance): the CoM stays within 5 mm, the measured CoP
    tracks the MPC's, the observer sees (almost) nothing on the hands."""
    env = gym.make("wbc_bench/Stand-v0", episode_seconds=2.0)
    pol = make_policy(LIPM_MPC, env)
    assert isinstance(pol, LIPMBalancer) and pol.ee == ("left_foot", "right_foot")
    obs, _ = env.reset(seed=0)
    pol.reset()
    com0, term, trunc = None, False, False
    while not (term or trunc):
        obs, _, term, trunc, info = env.step(pol(obs))
        com0 = info["com_pos"].copy() if com0 is None else com0
    assert not term
    assert np.linalg.norm(info["com_pos"][:2] - com0[:2]) < 0.005
    d = pol.diagnostics
    assert np.linalg.norm(d["p_des"] - d["p_measured"]) < 0.005
    assert np.abs(d["F_int_observed"][:, 0:3]).max() < 3.0 and np.abs(d["lipm_disturbance"]).max() < 3.0
    assert pol.mpc.pendulum.mass == pytest.approx(pol.model.mass)
    assert 0.8 < pol.mpc.pendulum.height < 1.1


def test_it_balances_on_the_feet_only():
    env = gym.make("wbc_bench/Kneel-v0")
    with pytest.raises(ValueError, match="feet only"):
        make_policy(LIPM_MPC, env)


def test_the_lower_body_does_not_see_the_hands_setpoints():
    """The hands belong to the upper-body controller: MCB (the lower body) gets the plan
    without them; the upper body keeps their setpoints."""
    env = gym.make("wbc_bench/TablePress-v0")
    pol = make_policy(LIPM_MPC, env)
    env.reset(seed=0)
    tr = pol.plan.trajectory()
    assert "left_hand" not in tr.ee and "right_hand" not in tr.ee
    assert set(pol.plan.upper) == {"left_hand", "right_hand"}


def test_the_table_press_scene():
    env = gym.make("wbc_bench/TablePress-v0")
    u = env.unwrapped
    env.reset(seed=0)
    c = u.cfg
    assert c.episode_seconds == pytest.approx(c.start_seconds + 2 * c.press_seconds + c.hold_seconds + 1.0)
    m, d = u.model, u.data
    g = m.geom("table").id
    near = d.geom_xpos[g][0] - m.geom_size[g][0]
    assert near == pytest.approx(u.table_near_x)
    hands = [d.site_xpos[m.site(f"{s}_palm_site").id] for s in ("left", "right")]
    for p in hands:  # the face spans the hands' height
        assert d.geom_xpos[g][2] - m.geom_size[g][2] < p[2] < d.geom_xpos[g][2] + m.geom_size[g][2]
    t_hold = c.start_seconds + c.press_seconds
    for t, dx, ph in ((0.5, 0.0, 0), (t_hold + 0.1, c.press_depth, 2), (c.episode_seconds - 0.1, 0.0, 4)):
        tr = u.trajectory(t)
        assert u.press_phase(t) == ph
        assert tr.ee["right_hand"].pos[0] - u._hand0[1, 0] == pytest.approx(dx, abs=1e-9)
    with pytest.raises(ValueError, match="press_depth"):
        gym.make("wbc_bench/TablePress-v0", press_depth=0.5)


@pytest.fixture(scope="module")
def e16():
    return run_e16()


@pytest.mark.slow
def test_e16_the_disturbance_input_leans_the_com_into_the_table(e16):
    """E16 (Fig. 8.4), within x2 (seed 0): with K_e the CoM moves forwards (thesis +1.5 cm;
    measured +1.7 cm), without it back (thesis -3.0 cm; -2.1 cm); with K_e the hands push
    harder and the CoP moves further back (the thesis' observation); MCB, which knows the
    hands' commanded forces, barely moves."""
    v = {q: m for q, _, m, _ in e16.rows}
    assert e16.survived
    assert 1.5 / 2 <= v["K_e != 0: CoM displacement, extreme in the hold"] <= 1.5 * 2
    assert -3.0 * 2 <= v["K_e = 0: CoM displacement, extreme in the hold"] <= -3.0 / 2
    assert (v["K_e != 0: hands' force on the table, mean over the hold"]
            > v["K_e = 0: hands' force on the table, mean over the hold"])
    assert v["K_e != 0: feet CoP x, extreme in the hold"] < v["K_e = 0: feet CoP x, extreme in the hold"]
    assert abs(v["MCB: CoM displacement, extreme in the hold"]) < 1.5


@pytest.mark.slow
@pytest.mark.xfail(strict=True, reason="E16: with K_e the CoM leans forwards for ~2 s of the hold and then drifts back "
                   "(+1.7 cm at 4 s, 0.0 cm at the hold's end, seed 0) while the hands' force on the table decays "
                   "from ~90 N to ~40 N: the lean and the hip-relative hand setpoints feed each other")
def test_e16_the_lean_lasts_the_whole_hold(e16):
    v = {q: m for q, _, m, _ in e16.rows}
    assert v["K_e != 0: CoM displacement, end of the hold"] >= 1.5 / 2
