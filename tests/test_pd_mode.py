"""pd mode: the default gains follow the documented gravity-load rule, a zero action holds
the nominal posture for 10 s on every env's default level, and ``render_fps`` is the env
step's rate."""

import math

import gymnasium as gym
import mujoco
import numpy as np
import pytest

import wbc_bench  # noqa: F401  (registers the envs)
from wbc_bench.envs.base import (PD_ACTION_SCALE_MAX, PD_DAMPING_RATIO, PD_GROUPS, PD_SAG, default_pd_gains,
                                 pd_action_scales, pd_gains_from_loads, pd_joint_loads)
from wbc_bench.registration import ENVS
from wbc_bench.robots.toro_like import JOINTS, build_robot_spec, stand_qpos, toro_like_spec

#: Default levels where a fixed posture falls for a physical reason (measured with the
#: derived gains, zero action, 10 s, seeds 0-9; with ~6x stiffer gains, seeds 0-4, they
#: fall as often). These run their scene without the perturbation instead (``None``: no
#: such scene).
PHYSICAL_FALLS: dict[str, tuple[str, dict | None]] = {
    "wbc_bench/PlatformTilt-v0": (
        "4 deg pitch sine at 0.5 Hz: the plate tilts the rigid posture with it, static CoM shift "
        "0.95 m sin 4 deg = 6.6 cm plus the sway's dynamic ZMP, beyond the 8 cm heel range; "
        "falls at 2.9-3.1 s, every seed (pd_hold falls from 3 deg)", {"amplitude": 0.0}),
    "wbc_bench/PlatformTranslation-v0": (
        "0.3 m step in 1 s (peak 1.73 m/s^2): ZMP shift a h / g = 17 cm, beyond the sole; "
        "6 of seeds 0-9 fall at 2.7-3.5 s (3 of 5 with 6x stiffer gains)", {"amplitude": 0.0}),
    "wbc_bench/RoughTerrain-v0": (
        "the legs start re-posed to the blocks under each sole (up to 4 cm apart) while pd mode's "
        "target is the level-ground posture: a zero action pulls the soles level and one tips off "
        "its block; 5 of seeds 0-9 fall at 1.7-2.2 s", {"max_height": 0.0}),
    "wbc_bench/BodySwayPlatform-v0": (
        "sway-referenced plate (gain 1): it pitches with the CoM's sway, so the ankles' PD cannot "
        "restore it; falls at 1.7-5.4 s, every seed, with or without the 20 N s push",
        {"gain": 0.0, "kick_impulse": 0.0}),
    "wbc_bench/CompliantMat-v0": (
        "foam under the soles: its rotational support stiffness (E/h times the soles' area moments, "
        "~40 Nm/rad in pitch, ~120 in roll) is far below the toppling stiffness M g h ~ 700 Nm/rad; "
        "falls at 1.9-2.2 s with any gains (pd_hold at 2.05 s)", None),
    "wbc_bench/KneeSupport-v0": (
        "not a fall: a fixed posture does not move its CoM 15 cm forwards, so the last step ends the "
        "episode as the task's failure (reach_failed)", {"com_shift": 0.0}),
    "wbc_bench/KneeRest-v0": (
        "not a fall: a fixed posture does not put its knee on the rest, so the last step ends the episode "
        "as the task's failure (knee_failed)", {"knee_min_contact": 0.0}),
    "wbc_bench/TablePress-v0": (
        "not a fall: a fixed posture does not press on the table, so the last step ends the episode as "
        "the task's failure (press_failed)", {"min_press_force": 0.0}),
    "wbc_bench/WallStep-v0": (
        "not a fall: a fixed posture does not follow the CoM and pitch steps, so the last step ends the "
        "episode as the task's failure (tracking_failed)", {"com_step": 0.0, "pitch_step": 0.0}),
}
STAND_IDS = [e for e in sorted(ENVS) if e not in PHYSICAL_FALLS]


def _zero_action_survival(env_id: str, seconds: float = 10.0, **kwargs) -> tuple[float, str]:
    env = gym.make(env_id, control="pd", episode_seconds=seconds, **kwargs)
    u = env.unwrapped
    env.reset(seed=0)
    a = np.zeros(u.n_act)
    while True:
        _, _, terminated, truncated, info = env.step(a)
        if terminated or truncated:
            env.close()
            return info["time"] - u._time0, info["termination_reason"]


# --------------------------------------------------------------------------- the rule
def test_default_gains_follow_the_gravity_load_rule():
    """kp = min(m g l, tau_max) / sag per joint (the group's largest), kd = 2 zeta sqrt(kp I)
    (the group's largest I), from the compiled nominal robot at the stand keyframe."""
    kp, kd = default_pd_gains()
    assert set(kp) == set(kd) == set(PD_GROUPS)
    m = build_robot_spec().compile()
    d = mujoco.MjData(m)
    d.qpos[:] = stand_qpos(m)
    mujoco.mj_forward(m, d)
    spec = toro_like_spec()
    loads = pd_joint_loads(m, d, JOINTS, spec.base_body, tuple(spec.contact(n).body for n in spec.default_support))
    assert (kp, kd) == pd_gains_from_loads(loads, PD_SAG, PD_DAMPING_RATIO)
    # a leg joint carries its leg's half of the robot less its distal subtree, an arm joint its subtree
    M = m.body_subtreemass[m.body("pelvis").id]
    knee = loads["left_knee"]
    assert knee.mass == pytest.approx(M / 2 - m.body_subtreemass[m.body("left_shank").id])
    assert loads["left_elbow"].mass == pytest.approx(m.body_subtreemass[m.body("left_forearm").id])
    for j in JOINTS:
        ld = loads[j.name]
        assert ld.torque == pytest.approx(min(ld.mass * 9.81 * ld.lever, j.tau_max))
        assert kp[j.group] * PD_SAG >= ld.torque - 1e-9  # every joint reaches its load at the sag angle
        assert kd[j.group] >= 2 * PD_DAMPING_RATIO * math.sqrt(kp[j.group] * ld.inertia) - 1e-9
    # the knee's torque limit sets the legs (194 Nm of load > 176 Nm), the shoulders the arms
    assert kp["leg"] == pytest.approx(176.0 / PD_SAG)
    expected_kp = {"leg": 3520.0, "torso": 42.73, "arm": 195.85, "wrist": 7.377}
    expected_kd = {"leg": 705.67, "torso": 13.04, "arm": 19.60, "wrist": 0.6444}
    for g in PD_GROUPS:
        assert kp[g] == pytest.approx(expected_kp[g], rel=1e-3) and kd[g] == pytest.approx(expected_kd[g], rel=1e-3)


def test_pd_actuators_get_the_default_gains_and_torque_mode_none():
    kp, kd = default_pd_gains()
    env = gym.make("wbc_bench/Stand-v0", control="pd").unwrapped
    assert env.cfg.pd_kp == kp and env.cfg.pd_kd == kd
    m = env.model
    for j in JOINTS:
        a = m.actuator(j.name).id
        assert m.actuator_gainprm[a, 0] == kp[j.group]
        assert m.actuator_biasprm[a, 1] == -kp[j.group] and m.actuator_biasprm[a, 2] == -kd[j.group]
        assert m.actuator_forcerange[a, 1] == j.tau_max  # the PD is clamped at tau_max
    t = gym.make("wbc_bench/Stand-v0").unwrapped.model
    assert np.all(t.actuator_gainprm[: len(JOINTS), 0] == 1.0) and np.all(t.actuator_biasprm[: len(JOINTS), :3] == 0.0)


def test_default_gains_are_fresh_dicts():
    kp, _ = default_pd_gains()
    kp["leg"] = 1.0
    assert default_pd_gains()[0]["leg"] == pytest.approx(3520.0)
    assert gym.make("wbc_bench/Stand-v0", control="pd").unwrapped.cfg.pd_kp["leg"] == pytest.approx(3520.0)


# --------------------------------------------------------------------------- zero action stands
@pytest.mark.parametrize("env_id", STAND_IDS)
def test_zero_action_holds_the_nominal_posture_10s(env_id):
    t, why = _zero_action_survival(env_id)
    assert why == "time_limit" and t == pytest.approx(10.0), f"{env_id}: {why} at {t:.2f} s"


@pytest.mark.parametrize("env_id", [e for e, (_, kw) in PHYSICAL_FALLS.items() if kw is not None])
def test_zero_action_stands_in_the_scene_without_its_perturbation(env_id):
    """Default levels that a fixed posture cannot take (:data:`PHYSICAL_FALLS`): their scene
    without the perturbation stands 10 s, so the perturbation is what topples the posture."""
    t, why = _zero_action_survival(env_id, **PHYSICAL_FALLS[env_id][1])
    assert why == "time_limit" and t == pytest.approx(10.0), f"{env_id}: {why} at {t:.2f} s"


def test_every_env_is_covered():
    assert "wbc_bench/Stand-v0" in STAND_IDS
    assert set(PHYSICAL_FALLS) <= set(ENVS)
    assert not any("Residual" in e for e in ENVS)  # the residual wrappers are not category envs


def test_explicit_gains_still_apply_exactly():
    """Gains given for every group replace the defaults: 400 Nm/rad legs fall at 1.72 s."""
    gains = {"pd_kp": {"leg": 400.0, "torso": 400.0, "arm": 100.0, "wrist": 20.0},
             "pd_kd": {"leg": 12.0, "torso": 12.0, "arm": 3.0, "wrist": 0.5}}
    m = gym.make("wbc_bench/Stand-v0", control="pd", **gains).unwrapped.model
    assert m.actuator_gainprm[m.actuator("left_knee").id, 0] == 400.0
    assert m.actuator_biasprm[m.actuator("right_wrist_pitch").id, 2] == -0.5
    t, why = _zero_action_survival("wbc_bench/Stand-v0", **gains)
    assert why == "fallen" and t == pytest.approx(1.72)


# --------------------------------------------------------------------------- action scale
def test_default_action_scale_is_each_joints_torque_authority():
    """a = 1 offsets each target by min(tau_max / kp, 0.5 rad): at rest, the PD's torque
    then is tau_max exactly (capped joints: less), never beyond it."""
    env = gym.make("wbc_bench/Stand-v0", control="pd", init_noise=0.0).unwrapped
    kp = np.array([env.cfg.pd_kp[j.group] for j in JOINTS])
    s = env.action_scale
    np.testing.assert_allclose(s, np.minimum(env.tau_max / kp, PD_ACTION_SCALE_MAX), rtol=0, atol=0)
    assert s[[j.name for j in JOINTS].index("left_knee")] == pytest.approx(176.0 / 3520.0)
    assert np.all(kp * s <= env.tau_max * (1 + 1e-12))
    env.reset(seed=0)
    q = env.data.qpos[env._act_qadr].copy()
    np.testing.assert_allclose(q, env.q_nominal, atol=1e-12)
    env.data.qvel[:] = 0.0
    env._apply_action(np.ones(env.n_act))  # target q_nom + s: at rest, torque kp (q_nom + s - q)
    np.testing.assert_allclose(env.data.ctrl[env._act_ids], env.q_nominal + s)
    mujoco.mj_forward(env.model, env.data)
    tau = env.data.actuator_force[env._act_ids]
    legs = [i for i, j in enumerate(JOINTS) if j.group == "leg"]
    np.testing.assert_allclose(tau[legs], env.tau_max[legs], rtol=1e-9)
    assert np.array_equal(gym.make("wbc_bench/Stand-v0").unwrapped.action_scale, env.tau_max)  # torque mode


def test_a_given_action_scale_applies_to_every_joint():
    env = gym.make("wbc_bench/Stand-v0", control="pd", pd_action_scale=0.2).unwrapped
    assert np.array_equal(env.action_scale, np.full(25, 0.2))
    np.testing.assert_array_equal(pd_action_scales(np.ones(3), np.ones(3), 0.3), [0.3, 0.3, 0.3])


def test_a_pd_checkpoint_refuses_an_env_with_other_action_scales(tmp_path):
    """An SB3 checkpoint trained with the default scales refuses pd_action_scale=0.5."""
    from wbc_bench.baselines.sb3_policy import CheckpointError, SB3Policy

    env = gym.make("wbc_bench/Stand-v0", control="pd", flat_obs=True, pd_action_scale=0.5)
    meta = {"run": "r", "control": "pd", "frame_skip": 20, "obs_keys": list(env.unwrapped.obs_keys),
            "action_scale": gym.make("wbc_bench/Stand-v0", control="pd").unwrapped.action_scale.tolist()}
    with pytest.raises(CheckpointError, match="pd action scales"):
        SB3Policy._check_env(env.unwrapped, meta, None)
    with pytest.raises(CheckpointError, match="no 'action_scale'"):
        SB3Policy._check_env(env.unwrapped, {k: v for k, v in meta.items() if k != "action_scale"}, None)
    meta["action_scale"] = env.unwrapped.action_scale.tolist()
    SB3Policy._check_env(env.unwrapped, meta, None)


# --------------------------------------------------------------------------- render_fps
@pytest.mark.parametrize("kwargs, fps", [({}, 1000), ({"control": "pd"}, 50), ({"control": "pd", "frame_skip": 4}, 250),
                                         ({"frame_skip": 3}, 1000 / 3)])
def test_render_fps_is_the_step_rate(kwargs, fps):
    env = gym.make("wbc_bench/Push-v0", **kwargs)
    assert env.metadata["render_fps"] == pytest.approx(fps) == pytest.approx(1.0 / env.unwrapped.dt)
    assert env.unwrapped.metadata["render_modes"] == ["rgb_array", "human"]
    if float(fps).is_integer():
        assert isinstance(env.metadata["render_fps"], int)


def test_render_fps_is_per_instance():
    a = gym.make("wbc_bench/Stand-v0", control="pd")
    b = gym.make("wbc_bench/Stand-v0")
    assert (a.metadata["render_fps"], b.metadata["render_fps"]) == (50, 1000)
    assert type(a.unwrapped).metadata["render_fps"] == 1000  # the class keeps the default (torque) mode's


def test_record_video_plays_in_real_time(tmp_path):
    pytest.importorskip("moviepy")
    from gymnasium.wrappers import RecordVideo

    env = RecordVideo(gym.make("wbc_bench/Stand-v0", control="pd", render_mode="rgb_array"), str(tmp_path / "videos"))
    assert env.frames_per_sec * env.unwrapped.dt == pytest.approx(1.0)
    env.close()


# --------------------------------------------------------------------------- dtypes
@pytest.mark.parametrize("kwargs", [{"flat_obs": True}, {}, {"flat_obs": True, "sensor_noise": 2.0},
                                    {"privileged": True, "sensor_noise": 1.0}])
def test_float32_observations_are_the_float64_ones_cast(kwargs):
    """obs_dtype="float32": the spaces and arrays are float32 and equal the float64
    observation of the same episode cast (noise drawn in float64 from the same RNG)."""
    envs = [gym.make("wbc_bench/Push-v0", control="pd", obs_dtype=dt, **kwargs) for dt in ("float64", "float32")]
    obs = [e.reset(seed=4)[0] for e in envs]
    for _ in range(3):
        for i, e in enumerate(envs):
            o, *_ = e.step(np.full(25, 0.3, np.float32))
            obs[i] = o
    o64, o32 = obs
    if isinstance(o32, dict):
        assert all(envs[1].observation_space[k].dtype == np.float32 for k in o32)
        for k in o32:
            assert o32[k].dtype == np.float32
            np.testing.assert_array_equal(o32[k], o64[k].astype(np.float32))
    else:
        assert envs[1].observation_space.dtype == np.float32 and o32.dtype == np.float32
        np.testing.assert_array_equal(o32, o64.astype(np.float32))
    assert envs[0].observation_space.contains(o64) and envs[1].observation_space.contains(o32)


def test_spaces_pass_sb3s_env_checker_without_a_dtype_warning():
    import warnings

    check_env = pytest.importorskip("stable_baselines3.common.env_checker").check_env

    env = gym.make("wbc_bench/Stand-v0", control="pd", flat_obs=True, obs_dtype="float32", episode_seconds=0.2)
    assert env.action_space.dtype == np.float32
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        check_env(env.unwrapped, warn=True)
    assert not [x for x in w if "dtype" in str(x.message)], [str(x.message) for x in w]
