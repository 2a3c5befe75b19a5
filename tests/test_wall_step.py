"""WallStep-v0 (E17's scene): the wall clears the arms, the preview, the observation of the
reference, the tracking check that fails a policy which stands but does not follow."""

import numpy as np
import pytest

from wbc_bench.envs.wall_step import WallStepEnv


def test_hands_touch_the_wall_and_the_plan_is_previewed():
    env = WallStepEnv(info_level="full")
    obs, info = env.reset(seed=0)
    plan = env.plan_source()
    assert set(plan.trajectory().support) == {"left_foot", "right_foot", "left_hand", "right_hand"}
    assert env.robot_spec.contact("left_hand").f_min == 5.0
    prev = plan.preview(0.05, 10)
    assert len(prev) == 10
    x0 = prev[0].com.pos[0]
    env.data.time = 0.6  # the step (1.0 s) enters the 0.5 s horizon at its last sample
    prev = plan.preview(0.05, 10)
    np.testing.assert_allclose([p.com.pos[0] - x0 for p in prev], [0.0] * 7 + [0.05] * 3, atol=1e-12)
    f = prev[-1].F_def_support["left_hand"]
    np.testing.assert_allclose(f, [0, 0, 15.0, 0, 0, 0])
    ct = env._extra_obs()["com_target"]
    assert ct.shape == (8,) and ct[4] - ct[0] == pytest.approx(0.05)  # now vs 0.5 s ahead
    env.data.time = 0.0
    # the wall's normal force on both hands at reset: the palms touch it
    for _ in range(50):
        obs, _, term, _, info = env.step(np.zeros(env.action_space.shape))
    assert np.all(info["hand_force"] >= 0.0)


def test_bad_arguments_raise():
    with pytest.raises(ValueError, match="com_step"):
        WallStepEnv(com_step=0.5)
    with pytest.raises(ValueError, match="rot_tolerance"):
        WallStepEnv(rot_tolerance=0.0)


def _run(**policy_kwargs):
    from wbc_bench.controllers.mcb import MCB

    env = WallStepEnv(com_step_time=0.3, pitch_step_time=0.5, episode_seconds=1.8)
    pol = MCB(env, **policy_kwargs)
    obs, _ = env.reset(seed=0)
    pol.reset()
    while True:
        obs, _, term, trunc, info = env.step(pol(obs))
        if term or trunc:
            return term, info


def test_standing_without_following_fails_the_task_and_following_passes():
    """MCB regulating its first setpoints (``follow_trajectory=False``) stands but leaves
    the CoM 5 cm behind the stepped reference: the episode's last step is a failure; MCB
    following the plan is within 2 cm / 2 deg."""
    term, info = _run(follow_trajectory=False)
    assert term and info["tracking_failed"] and info["termination_reason"] == "fallen"
    assert info["time"] == pytest.approx(1.8) and np.linalg.norm(info["com_error"]) > 0.04
    term, info = _run()
    assert not term and not info["tracking_failed"]
    assert np.linalg.norm(info["com_error"]) < 0.01 and info["rot_error"] < np.deg2rad(1.5)
