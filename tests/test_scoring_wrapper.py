"""ScoreWrapper: PIs in the final info, equal to the PIs of the recorded arrays; vector envs."""

import math

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy
from wbc_bench.scoring import pis
from wbc_bench.scoring.wrapper import ScoreWrapper

SECONDS = 0.03  # 30 steps of 1 ms


def _make(seconds=SECONDS, **kw):
    return ScoreWrapper(gym.make("wbc_bench/Stand-v0", episode_seconds=seconds), settle_s=0.0, **kw)


def _single(seed, seconds=SECONDS):
    env = _make(seconds)
    env.reset(seed=seed)
    a = np.zeros(env.action_space.shape)
    while True:
        _, _, term, trunc, info = env.step(a)
        if term or trunc:
            return info["pis"]
        assert "pis" not in info


def _equal(a, b):
    assert set(a) == set(b)
    for k in a:
        x, y = float(a[k]), float(b[k])
        assert (math.isnan(x) and math.isnan(y)) or x == y, k


def test_pis_only_at_the_final_step_and_consistent_with_the_trajectory():
    env = _make(keep_trajectory=True)
    obs, _ = env.reset(seed=3)
    pol = make_policy("pd_hold", env)
    n = 0
    while True:
        obs, _, term, trunc, info = env.step(pol(obs))
        n += 1
        if term or trunc:
            break
        assert "pis" not in info
    p = info["pis"]
    assert set(p) == set(pis.PI_KEYS)
    assert p["n_steps"] == n == 30 and p["fall_check"] == 0.0 and p["success"] == 1.0
    tr = env.last_trajectory
    assert tr["time"].shape == (31,) and tr["joint_pos"].shape == (31, 27) and tr["contact_wrench"].shape == (31, 6, 6)
    # the PIs are those of the recorded arrays (pure functions)
    assert p["energy_mech_J"] == pytest.approx(tr["energy_abs"].sum())
    assert p["tau_ratio_max"] == pytest.approx(tr["tau_ratio_max"].max())
    rms, emax = pis.com_tracking_error(tr["com_pos"][1:], tr["com_pos"][0])
    assert p["com_error_rms_m"] == pytest.approx(rms) and p["com_error_max_m"] == pytest.approx(emax)
    # the ankle points are the ankle joints, 9 cm above the soles of the stand keyframe
    np.testing.assert_allclose(tr["ankle_pos"][0, :, 2] - tr["contact_pos"][0, [0, 3], 2], 0.09, atol=2e-3)


def test_zero_torque_fall_is_scored():
    p = _single(0, seconds=1.0)
    assert p["fall_check"] == 1.0 and 0.2 < p["time_to_fall_s"] < 1.0
    assert p["survival_time_s"] == p["time_to_fall_s"] and math.isnan(p["recovery_time_s"])


@pytest.mark.parametrize("vec", ["sync", "async"])
def test_wrapper_inside_vector_envs_with_autoreset(vec):
    fns = [lambda: _make() for _ in range(2)]
    envs = gym.vector.SyncVectorEnv(fns) if vec == "sync" else gym.vector.AsyncVectorEnv(fns)
    try:
        envs.reset(seed=[11, 12])
        a = np.zeros(envs.action_space.shape)
        finals = {0: [], 1: []}
        for _ in range(2 * (int(SECONDS * 1000) + 1)):  # two episodes each (NextStep autoreset)
            _, _, term, trunc, info = envs.step(a)
            if "pis" in info:
                for i in np.flatnonzero(info["_pis"]):
                    finals[i].append({k: info["pis"][k][i] for k in pis.PI_KEYS})
        assert [len(finals[0]), len(finals[1])] == [2, 2]
        # the first episode of each sub-env equals a single-env run with its seed
        _equal(finals[0][0], _single(11))
        _equal(finals[1][0], _single(12))
        assert finals[0][1]["n_steps"] == 30
    finally:
        envs.close()


def test_wrapper_in_same_step_autoreset_mode():
    from gymnasium.vector import AutoresetMode

    envs = gym.vector.SyncVectorEnv([lambda: _make()], autoreset_mode=AutoresetMode.SAME_STEP)
    envs.reset(seed=[5])
    a = np.zeros(envs.action_space.shape)
    for _ in range(int(SECONDS * 1000)):
        _, _, term, trunc, info = envs.step(a)
    assert trunc[0]
    fi = info["final_info"]
    _equal({k: fi["pis"][k][0] for k in pis.PI_KEYS}, _single(5))
    envs.close()


def _run_policy(env, policy, seed=0):
    obs, _ = env.reset(seed=seed)
    pol = make_policy(policy, env)
    pol.reset()
    while True:
        obs, _, term, trunc, info = env.step(pol(obs))
        if term or trunc:
            return info["pis"]


def test_push_window_sets_rest_and_recovery_reference():
    env = ScoreWrapper(gym.make("wbc_bench/Push-v0", impulse=10.0, push_time=0.1, duration=0.1, episode_seconds=0.6),
                       keep_trajectory=True)
    p = _run_policy(env, "pd_hold")
    tr = env.last_trajectory
    on = tr["time"][tr["perturbation"]]
    assert on.min() == pytest.approx(0.101, abs=1.5e-3) and on.max() == pytest.approx(0.2, abs=1.5e-3)
    assert p["fall_check"] == 0.0 and p["body_sway_ap_deg"] > 5 * p["body_sway_ml_deg"]  # a forward push


def test_slip_on_a_translating_platform_is_relative_to_the_platform():
    env = ScoreWrapper(gym.make("wbc_bench/PlatformTranslation-v0", profile="step", amplitude=0.05, start_time=0.05,
                                duration=0.3, episode_seconds=0.5), keep_trajectory=True)
    p = _run_policy(env, "pd_hold")
    tr = env.last_trajectory
    moved = np.abs(tr["contact_pos"][-1, 0, 0] - tr["contact_pos"][0, 0, 0])
    assert moved > 0.04  # the feet travel with the platform...
    assert p["fall_check"] == 0.0 and p["contact_slip_max_m"] < 0.005  # ...but do not slide on it


def test_kicks_and_a_driven_rocker_mark_the_perturbation_window():
    """CompliantMat-v0's kick (``kick_force``) and Rocker-v0's driven board
    (``board_drive_velocity``) are perturbations; a perturbation still active at the end
    (the board mid-flip) has no recovery time (nan, not 0)."""
    env = ScoreWrapper(gym.make("wbc_bench/CompliantMat-v0", kick_impulse=5.0, kick_time=0.2, kick_duration=0.1,
                                episode_seconds=0.5), keep_trajectory=True)
    _run_policy(env, "pd_hold")
    on = env.last_trajectory["time"][env.last_trajectory["perturbation"]]
    assert on.min() == pytest.approx(0.2, abs=2.5e-3) and on.max() == pytest.approx(0.3, abs=2.5e-3)
    env = ScoreWrapper(gym.make("wbc_bench/Rocker-v0", drive="flip", flip_start=0.1, episode_seconds=0.4),
                       keep_trajectory=True)
    p = _run_policy(env, "mcb")
    tr = env.last_trajectory
    assert not tr["perturbation"][tr["time"] < 0.099].any() and tr["perturbation"][-1]
    assert p["fall_check"] == 0.0 and np.isnan(p["recovery_time_s"])
