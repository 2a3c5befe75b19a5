"""LI-MPC (thesis 8.2) on WallStep-v0 (E17): anticipation through the plan's preview, the
hands' forces while the CoM accelerates, the solve rate, and E17's outcome (slow)."""

import numpy as np
import pytest

from wbc_bench.controllers.li_mpc import LockedInertiaBalancer
from wbc_bench.envs.wall_step import WallStepEnv


def _run(env_kwargs, **policy_kwargs):
    env = WallStepEnv(info_level="full", **env_kwargs)
    pol = LockedInertiaBalancer(env, **policy_kwargs)
    obs, info = env.reset(seed=0)
    pol.reset()
    rec = []
    for _ in range(env.max_steps):
        obs, _, term, trunc, info = env.step(pol(obs))
        rec.append((env.data.time, info["com_pos"][0], info["hand_force"].mean()))
        if term or trunc:
            break
    return np.array(rec), term, pol


def test_the_previewed_step_moves_the_com_and_unloads_the_hands_before_it():
    """A 5 cm forward CoM step at 1.0 s: with the preview the CoM is on its way and the
    hands' force is below its level before the step's horizon (thesis 8.2.2: the MPC
    reacts 0.5 s ahead, the hands drop from 15 N towards 9 N to accelerate); without
    the preview nothing happens before the step."""
    kw = dict(com_step_time=1.0, pitch_step_time=60.0, episode_seconds=1.0)
    rec, term, pol = _run(kw)
    assert not term
    t, x, f = rec.T
    x0, f0 = x[(t > 0.3) & (t <= 0.4)].mean(), f[(t > 0.3) & (t <= 0.4)].mean()
    assert 12.0 < f0 < 18.0  # the 15 N default
    assert x[-1] - x0 > 0.005  # moved > 5 mm forwards before the step
    assert f[(t > 0.5) & (t <= 1.0)].min() < f0 - 3.0
    d = pol.diagnostics
    assert d["mpc_failures"] == 0 and d["mpc_preview"] is True
    assert d["mpc_solves"] == len(rec) // pol.solve_every + (len(rec) % pol.solve_every > 0)
    rec_np, _, pol_np = _run(kw, use_preview=False)
    t, x, _ = rec_np.T
    assert abs(x[-1] - x[(t > 0.3) & (t <= 0.4)].mean()) < 0.001
    assert pol_np.diagnostics["mpc_preview"] is False


def test_rate_and_feedback_are_checked():
    env = WallStepEnv()
    with pytest.raises(ValueError, match="rate_hz"):
        LockedInertiaBalancer(env, rate_hz=5000.0)
    with pytest.raises(ValueError, match="feedback"):
        LockedInertiaBalancer(env, feedback=-1.0)
    assert LockedInertiaBalancer(env).solve_every == 50  # T = 50 ms at 1 kHz
    assert LockedInertiaBalancer(env, rate_hz=1000.0).solve_every == 1


@pytest.mark.slow
def test_e17_reproduces_within_a_factor_two():
    """E17 (REPRODUCTION.md): the reaction 0.5 s before each step, the hands' drop from
    15 N towards 9 N while accelerating, steady after ~1.5 s (CoM) and ~2.5 s (pitch),
    each within x2; without the preview and with MCB no reaction before the steps."""
    from wbc_bench.experiments.thesis import run_e17

    rep = run_e17()
    m = {q: v for q, _, v, _ in rep.rows}
    assert rep.survived
    li = "LI-MPC: "
    assert 0.25 <= m[li + "CoM step, lead of the hands' force change (1 N)"] <= 1.0
    assert m[li + "CoM step, lead of the CoM's motion (4 %)"] > 0.1
    assert m[li + "pitch step, lead of the pitch's motion (4 %)"] > 0.1
    assert 0.75 <= m[li + "CoM step, settling time (5 %)"] <= 3.0
    assert 1.25 <= m[li + "pitch step, settling time (5 %)"] <= 5.0
    f0 = m[li + "hand force before the CoM step (mean of both)"]
    assert 7.5 <= f0 <= 30.0
    assert 4.5 <= m[li + "hand force, minimum while accelerating"] <= min(18.0, f0 - 3.0)
    assert not m["LI-MPC, no preview: CoM step, lead of the hands' force change (1 N)"] > 0.0  # at the step or later
    for other in ("LI-MPC, no preview: ", "MCB: "):
        assert m[other + "CoM step, lead of the CoM's motion (4 %)"] <= 0.0
        assert m[other + "pitch step, lead of the pitch's motion (4 %)"] <= 0.0
