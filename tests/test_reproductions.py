"""Thesis experiments with MCB: qualitative outcomes (numbers printed by scripts/reproduce.py)."""

import numpy as np
import pytest

from wbc_bench.controllers.mcb import MCB
from wbc_bench.envs.thesis_scenes import HandWallScene
from wbc_bench.experiments.thesis import run_e1


def test_e1_hand_force_follows_the_com():
    """E1: the hand force rises when the CoM moves toward the hand and stays at f_min (20 N)
    when it moves away; the feet CoP stays near the centre in the first case."""
    r = run_e1(t_ramp_right=2.0, t_hold=1.5, t_ramp_left=3.0)
    assert r.survived
    vals = {q: m for q, _, m, _ in r.rows}
    assert vals["CoM right: hand normal force (measured)"] > 40.0
    assert vals["CoM right: hand normal force (commanded)"] > 40.0
    assert abs(vals["CoM right: feet CoP y"]) < 3.0  # cm: the hand carries the moment
    assert vals["CoM left: hand normal force (commanded)"] == pytest.approx(20.0, abs=1.0)
    assert vals["CoM left: feet CoP y"] > 8.0  # cm
    # static CoM error below the thesis' 3 cm on both sides
    assert abs(vals["CoM right: CoM y (commanded -17 cm)"] + 17.0) < 3.0
    assert abs(vals["CoM left: CoM y (commanded +10 cm)"] - 10.0) < 3.0


def _switch_hand(fade: bool):
    env = HandWallScene(episode_seconds=6.0)
    pol = MCB(env, support=("left_foot", "right_foot"))
    obs, _ = env.reset(seed=0)
    pol.reset()
    taus = []
    for k in range(2800):
        if k == 1000:
            if fade:
                pol.start_transition("right_hand", "support", durations=(0.5, 0.5, 0.5))
            else:  # switch all cQP parameters at once
                pol.ees.switch("right_hand", "support")
        a = pol(obs)
        obs, _, term, _, info = env.step(a)
        assert not term
        taus.append(info["tau"].copy())
    jumps = np.abs(np.diff(np.array(taus), axis=0)).max(axis=1)  # jumps[k] = |tau_{k+1} - tau_k|
    f_hand = info["contact_wrench_local"][env.contact_frame_names.index("right_hand"), 2]
    return pol, jumps[500:999].max(), jumps[999:].max(), f_hand


def test_fader_switches_hand_to_support_without_torque_jump():
    """6.7.3: interaction -> support for the right hand; the per-tick joint-torque change
    stays below 1 Nm with the fader, while switching the cQP parameters at once jumps by
    several Nm; afterwards the hand is a support loaded with about f_min."""
    pol, quiet, during, f_hand = _switch_hand(fade=True)
    assert during < 1.0
    assert pol.support[pol.ee.index("right_hand")] and "right_hand" not in pol.transitions
    assert f_hand == pytest.approx(20.0, abs=5.0)
    _, _, during_instant, _ = _switch_hand(fade=False)
    assert during_instant > 5.0 > during


def test_transition_rejects_bad_requests():
    env = HandWallScene(episode_seconds=1.0)
    pol = MCB(env, support=("left_foot", "right_foot"))
    with pytest.raises(ValueError, match="already"):
        pol.start_transition("left_foot", "support")
    with pytest.raises(KeyError):
        pol.start_transition("nose", "support")


def test_e2_box_lift_keeps_the_com_and_shifts_the_cop_forward():
    """E2: lifting 12.2 kg raises the CoM error by < 1.5 cm; the feet CoP moves 2-8 cm forward."""
    from wbc_bench.experiments.thesis import run_e2

    r = run_e2(t_ramp=2.0, t_hold=1.0)
    assert r.survived
    vals = {q: m for q, _, m, _ in r.rows}
    assert vals["box lifted by"] > 5.0  # cm (setpoint +10 cm, compliance sag)
    assert vals["CoM error rise (max during lift - before)"] < 1.5
    assert 2.0 < vals["feet CoP moves forward by"] < 8.0
