"""Sweep over every registered env: API checks, determinism, pickling, bad input."""

import pickle

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import wbc_bench
from wbc_bench.registration import ENVS

ENV_IDS = sorted(ENVS)


@pytest.mark.parametrize("env_id", ENV_IDS)
@pytest.mark.parametrize("control", ["torque", "pd"])
def test_gymnasium_check_env(env_id, control):
    env = gym.make(env_id, control=control)
    check_env(env.unwrapped, skip_render_check=True)
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_sb3_check_env(env_id):
    sb3_env_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    env = gym.make(env_id, control="pd")
    sb3_env_checker.check_env(env.unwrapped, warn=True)
    env.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_flat_observation_matches_dict(env_id):
    env_d = gym.make(env_id)
    env_f = gym.make(env_id, flat_obs=True)
    od, _ = env_d.reset(seed=3)
    of, _ = env_f.reset(seed=3)
    assert env_f.observation_space.contains(of)
    flat = np.concatenate([od[k] for k in env_d.unwrapped.obs_keys])
    np.testing.assert_array_equal(of, flat)
    back = env_f.unwrapped.obs_as_dict(of)
    for k in od:
        np.testing.assert_array_equal(back[k], od[k])


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_same_seed_identical_rollouts(env_id):
    """Same seed -> bitwise-identical observations over 1000 steps; other seed -> different start."""
    rng = np.random.default_rng(0)
    actions = rng.uniform(-0.05, 0.05, (1000, 25))

    def rollout(seed):
        env = gym.make(env_id, sensor_noise=1.0)
        obs, _ = env.reset(seed=seed)
        out = [np.concatenate([obs[k] for k in sorted(obs)])]
        for a in actions:
            obs, *_ = env.step(a)
            out.append(np.concatenate([obs[k] for k in sorted(obs)]))
        return np.array(out)

    a, b = rollout(7), rollout(7)
    assert np.array_equal(a, b)
    c = rollout(8)
    assert not np.allclose(a[0], c[0])


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_pickle_round_trip(env_id):
    env = gym.make(env_id)
    env.reset(seed=1)
    env2 = pickle.loads(pickle.dumps(env.unwrapped))
    o1, _ = env.unwrapped.reset(seed=5)
    o2, _ = env2.reset(seed=5)
    for k in o1:
        np.testing.assert_array_equal(o1[k], o2[k])


def test_bad_actions_raise_or_clip():
    env = gym.make("wbc_bench/Stand-v0").unwrapped
    env.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        env.step(np.zeros(24))
    a = np.zeros(25)
    a[3] = np.nan
    with pytest.raises(ValueError, match="NaN"):
        env.step(a)
    a = np.zeros(25)
    a[[0, 5]] = [3.0, -2.0]
    _, _, _, _, info = env.step(a)
    assert info["n_clipped"] == 2 and info["clip_count"] == 2
    # clipped to the torque limit: the applied torque equals tau_max
    assert info["tau"][0] == pytest.approx(env.tau_max[0])


def test_unknown_kwarg_lists_valid_ones():
    with pytest.raises(TypeError, match="valid:.*control"):
        gym.make("wbc_bench/Stand-v0", contrl="torque")
    with pytest.raises(ValueError, match="control"):
        gym.make("wbc_bench/Stand-v0", control="velocity")
    # the render size is in pixels (Rocker-v0's board is `board_height`, not `height`)
    with pytest.raises(TypeError, match="height=0.15 must be an integer"):
        gym.make("wbc_bench/Rocker-v0", height=0.15)


def test_async_vector_env():
    envs = gym.make_vec("wbc_bench/Stand-v0", num_envs=2, vectorization_mode="async",
                        vector_kwargs={"context": "spawn"}, control="pd")
    obs, info = envs.reset(seed=[0, 1])
    assert obs["joint_pos"].shape == (2, 27)
    obs, r, term, trunc, info = envs.step(np.zeros((2, 25)))
    assert r.shape == (2,) and not term.any()
    assert info["com_pos"].shape == (2, 3)
    envs.close()


@pytest.mark.parametrize("env_id", ENV_IDS)
def test_rgb_render_headless(env_id):
    env = gym.make(env_id, render_mode="rgb_array", width=160, height=120)
    env.reset(seed=0)
    img = env.render()
    assert img.shape == (120, 160, 3)
    assert img.std() > 5  # not a blank frame
    env.close()


def test_standing_statics_match_weight():
    """At rest under pd_hold, measured support wrenches carry the weight: sum f_z = m g."""
    from wbc_bench.controllers import make_policy

    env = gym.make("wbc_bench/Stand-v0", control="pd")
    pol = make_policy("pd_hold", env)
    obs, _ = env.reset(seed=0)
    for _ in range(100):
        obs, _, _, _, info = env.step(pol(obs))
    fz = info["contact_wrench"][:, 2].sum()
    assert fz == pytest.approx(76.4 * 9.81, rel=5e-3)
    u = env.unwrapped
    feet = [u.contact_frame_names.index(n) for n in ("left_foot", "right_foot")]
    # statics: the overall CoP (world frame) lies under the CoM (within 5 mm), and each
    # foot's CoP lies inside its sole
    cop = info["cop"][feet]
    x_feet = u.quantities.frame_pos()[feet]
    fz_f = info["contact_wrench"][feet, 2]
    cop_world = (fz_f[:, None] * (x_feet[:, :2] + cop)).sum(axis=0) / fz_f.sum()
    assert np.linalg.norm(cop_world - info["com_pos"][:2]) < 0.005
    assert np.all((cop[:, 0] > -0.08) & (cop[:, 0] < 0.13))
    assert np.all(np.abs(cop[:, 1]) < 0.045)


def test_privileged_base_state_is_the_pelvis_frame():
    """The privileged base pose/twist is the pelvis *frame* (what the controllers use),
    in the world frame, not its centre of mass."""
    import mujoco

    env = gym.make("wbc_bench/Stand-v0", privileged=True).unwrapped
    obs, _ = env.reset(seed=0)
    for _ in range(5):
        obs, *_ = env.step(np.zeros(25))
    d, b = env.data, env.model.body("pelvis").id
    np.testing.assert_allclose(obs["base_pos"], d.xpos[b], atol=1e-12)
    np.testing.assert_allclose(obs["base_quat"], d.xquat[b], atol=1e-12)
    v = np.zeros(6)
    mujoco.mj_objectVelocity(env.model, d, mujoco.mjtObj.mjOBJ_XBODY, b, v, 0)  # world frame, (rot, lin)
    np.testing.assert_allclose(obs["base_angvel"], v[0:3], atol=1e-9)
    np.testing.assert_allclose(obs["base_linvel"], v[3:6], atol=1e-9)


def test_pd_fast_step_loop_equals_hooked_loop():
    """Without a substep hook the pd step runs mj_step2, mj_step x (n-1), mj_step1; with
    one it keeps the mj_step2/mj_step1 split per physics step. Both are the same physics
    bitwise (mj_step = mj_step1 + mj_step2), energy and torque-ratio bookkeeping included."""
    envs = [gym.make("wbc_bench/Stand-v0", control="pd").unwrapped for _ in range(2)]
    assert not envs[0]._has_substep_hook
    envs[1]._has_substep_hook = True
    rng = np.random.default_rng(3)
    for e in envs:
        e.reset(seed=4)
    for _ in range(15):
        a = rng.uniform(-0.2, 0.2, 25)
        out = [e.step(a) for e in envs]
        (o0, r0, _, _, i0), (o1, r1, _, _, i1) = out
        for k in o0:
            np.testing.assert_array_equal(o0[k], o1[k])
        assert r0 == r1
        for k in ("energy_in", "energy_abs", "tau_ratio_max"):
            assert i0[k] == i1[k]
        np.testing.assert_array_equal(i0["contact_wrench"], i1["contact_wrench"])


@pytest.mark.parametrize("hooked", [False, True])
def test_pd_step_skips_intermediate_sensors_only(hooked):
    """The pd step computes sensors only in its last physics step (mjDSBL_SENSOR in the
    others): state, sensordata and the per-step torques/velocities equal those of plain
    mj_step calls with every sensor computed, bitwise; the model's flags are restored."""
    import mujoco

    env, ref = (gym.make("wbc_bench/Stand-v0", control="pd").unwrapped for _ in range(2))
    env._has_substep_hook = hooked
    rng = np.random.default_rng(5)
    for e in (env, ref):
        e.reset(seed=2)
    flags = env.model.opt.disableflags
    m, d = ref.model, ref.data
    for _ in range(10):
        a = rng.uniform(-0.2, 0.2, 25)
        env.step(a)
        d.ctrl[ref._act_sl] = ref.q_nominal + a * ref.action_scale
        F = []
        mujoco.mj_step2(m, d)
        F.append(d.actuator_force[ref._act_sl].copy())
        for _ in range(ref.frame_skip - 1):
            mujoco.mj_step(m, d)
            F.append(d.actuator_force[ref._act_sl].copy())
        mujoco.mj_step1(m, d)
        np.testing.assert_array_equal(env._F, np.array(F))
        for field in ("qpos", "qvel", "sensordata", "cfrc_ext"):
            np.testing.assert_array_equal(getattr(env.data, field), getattr(d, field))
    assert env.model.opt.disableflags == flags


def test_step_outputs_are_fresh_arrays():
    """Observation and info arrays of one step are not overwritten by the next one."""
    env = gym.make("wbc_bench/Stand-v0").unwrapped
    env.reset(seed=0)
    o1, _, _, _, i1 = env.step(np.zeros(25))
    snap_o = {k: v.copy() for k, v in o1.items()}
    snap_i = {k: np.array(v, copy=True) for k, v in i1.items()}
    for _ in range(5):
        env.step(np.full(25, 0.05))
    for k, v in o1.items():
        np.testing.assert_array_equal(v, snap_o[k])
    for k, v in i1.items():
        np.testing.assert_array_equal(np.asarray(v), snap_i[k])


def test_cli_run_passes_env_kwargs(capsys):
    import json

    from wbc_bench.cli import main

    rc = main(["run", "wbc_bench/TablePush-v0", "--policy", "pd_hold", "--seconds", "0.05", "--quiet", "--json",
               "--env-kwarg", "table_mass=12.5", "--env-kwarg", "push_distance=0.1"])
    assert rc == 0
    s = json.loads(capsys.readouterr().out)
    assert s["env_kwargs"] == {"table_mass": 12.5, "push_distance": 0.1}
    assert s["survived"]
    rc = main(["run", "wbc_bench/Stand-v0", "--seconds", "0.01", "--quiet", "--env-kwarg", "nope=1"])
    assert rc == 2 and "unknown keyword argument(s) ['nope']" in capsys.readouterr().err


def test_compiled_contact_quantities_match_their_definitions():
    """The per-step kernels: contact wrench = cfrc_ext shifted from the subtree CoM to the
    frame origin, its contact-frame rotation and CoP (3.29)-(3.30), and the energy flow /
    torque-ratio sums, equal their NumPy definitions."""
    import mujoco

    from wbc_bench.envs.base import _energy_flow

    env = gym.make("wbc_bench/Stand-v0").unwrapped
    env.reset(seed=0)
    for _ in range(50):
        env.step(np.zeros(25))
    mujoco.mj_forward(env.model, env.data)
    q, d = env.quantities, env.data
    W = q.contact_wrenches().copy()
    ext = d.cfrc_ext[q.frame_body]
    r = d.subtree_com[q.root] - d.site_xpos[q.frame_site]
    np.testing.assert_allclose(W[:, :3], ext[:, 3:], atol=1e-12)
    np.testing.assert_allclose(W[:, 3:], ext[:, :3] + np.cross(r, ext[:, 3:]), atol=1e-9)
    assert W[:, 2].sum() > 100.0  # the feet carry the robot
    local, cop = q.local_wrenches_and_cop(W)
    R = d.site_xmat[q.frame_site].reshape(-1, 3, 3)
    np.testing.assert_allclose(local[:, :3], np.einsum("kji,kj->ki", R, W[:, :3]), atol=1e-9)
    np.testing.assert_allclose(local[:, 3:], np.einsum("kji,kj->ki", R, W[:, 3:]), atol=1e-9)
    on = local[:, 2] >= 5.0
    np.testing.assert_allclose(cop[on], np.c_[-local[on, 4], local[on, 3]] / local[on, 2:3], atol=1e-12)
    assert np.all(cop[~on] == 0.0) and on.sum() >= 2
    rng = np.random.default_rng(0)
    F, V, inv = rng.normal(size=(20, 25)), rng.normal(size=(20, 25)), rng.uniform(0.01, 0.1, 25)
    e_in, e_abs, ratio = _energy_flow(F, V, inv)
    assert e_in == pytest.approx(float((F * V).sum()), rel=1e-12)
    assert e_abs == pytest.approx(float((abs(F) * abs(V)).sum()), rel=1e-12)
    assert ratio == float((abs(F) * inv).max())


_NAN = float("nan")


@pytest.mark.parametrize("env_id, kwargs, match", [
    ("Stand-v0", {"init_noise": _NAN}, "init_noise"),
    ("Stand-v0", {"sensor_noise": _NAN}, "sensor_noise"),
    ("Stand-v0", {"pd_action_scale": _NAN}, "pd_action_scale"),
    ("Stand-v0", {"fall_height": _NAN}, "fall_height"),
    ("Stand-v0", {"fall_height": 1.0}, "fall_height"),
    ("Stand-v0", {"episode_seconds": _NAN}, "episode_seconds"),
    ("CoMTracking-v0", {"ramp_seconds": _NAN, "episode_seconds": 10.0}, "ramp_seconds"),
    ("TablePush-v0", {"push_seconds": _NAN, "episode_seconds": 10.0}, "push_seconds"),
    ("BoxLift-v0", {"box_height": -0.1}, "box_height"),
    ("BoxLift-v0", {"table_friction": -1.0}, "table_friction"),
    ("HandSupport-v0", {"balance_seconds": -5.0}, "balance_seconds"),
    ("HandSupport-v0", {"wall_friction": -1.0}, "wall_friction"),
    ("BodySwayPlatform-v0", {"kick_time": 100.0}, "kick_time"),
    ("Stairs-v0", {"rail_height": -2.0}, "rail_height"),
    ("Stairs-v0", {"rail_height": _NAN}, "rail_height"),
    ("Rocker-v0", {"drive": "flip", "flip_start": 100.0}, "flip_start"),
])
def test_bad_values_raise_naming_the_kwarg(env_id, kwargs, match):
    """NaN and out-of-range values are refused (NaN fails every comparison, so ranges are
    checked positively), naming the argument."""
    with pytest.raises(ValueError, match=match):
        gym.make(f"wbc_bench/{env_id}", **kwargs)


def test_reward_control_and_action_rate_terms():
    """``control`` = -dt w_c mean(a^2) and ``action_rate`` = -dt w_r mean((a - a_prev)^2) on
    the clipped action (a_prev = 0 after reset); the weights change only the reward."""
    env = gym.make("wbc_bench/Stand-v0", control="pd", ctrl_cost_weight=0.5, action_rate_cost_weight=2.0)
    env.reset(seed=0)
    dt, n = env.unwrapped.dt, env.unwrapped.n_act
    a1 = np.full(n, 0.2, np.float32)
    a1[0] = 3.0  # clipped to 1
    _, r, _, _, info = env.step(a1)
    c1 = np.clip(a1.astype(float), -1, 1)
    assert info["reward_control"] == pytest.approx(-dt * 0.5 * np.mean(c1 ** 2), rel=1e-12)
    assert info["reward_action_rate"] == pytest.approx(-dt * 2.0 * np.mean(c1 ** 2), rel=1e-12)
    a2 = np.full(n, -0.1, np.float32)
    _, _, _, _, info = env.step(a2)
    assert info["reward_action_rate"] == pytest.approx(-dt * 2.0 * np.mean((a2.astype(float) - c1) ** 2), rel=1e-12)
    env.reset(seed=0)
    _, _, _, _, info = env.step(a2)  # reset: the previous action is zero again
    assert info["reward_action_rate"] == pytest.approx(-dt * 2.0 * np.mean(a2.astype(float) ** 2), rel=1e-12)
    ref = gym.make("wbc_bench/Stand-v0", control="pd")
    ref.reset(seed=0)
    _, _, _, _, info_ref = ref.step(a2)
    assert info_ref["reward_action_rate"] == 0.0 and info_ref["com_pos"].tolist() == info["com_pos"].tolist()
    with pytest.raises(ValueError, match="action_rate_cost_weight=-1.0 must be finite and >= 0"):
        gym.make("wbc_bench/Stand-v0", action_rate_cost_weight=-1.0)


def test_observation_bounds_are_the_sensors_full_scale():
    """Finite bounds where a sensor has a range: encoders +-2 pi, joint torques +-tau_max
    (the motors' limits), quaternions +-1, gyro/accelerometer/F-T at their full scale
    (MuJoCo's sensor cutoff); joint velocities unbounded. The flat space is the keys' concatenation."""
    from wbc_bench.envs.base import SENSOR_FULL_SCALE as FS

    env = gym.make("wbc_bench/Stand-v0").unwrapped
    sp = env.observation_space
    mg = float(env.model.body_subtreemass[env.model.body(env.robot_spec.base_body).id]) * 9.80665
    assert np.all(sp["joint_pos"].high == 2 * np.pi) and np.all(sp["joint_vel"].high == np.inf)
    np.testing.assert_array_equal(sp["joint_torque"].high, env.tau_max)
    assert np.all(sp["imu_quat"].high == 1.0) and np.all(sp["imu_gyro"].high == FS["imu_gyro"])
    assert np.allclose(sp["left_foot_ft"].high, [5 * mg] * 3 + [0.5 * mg] * 3)
    for k in ("joint_pos", "joint_torque", "imu_gyro", "imu_acc", "left_foot_ft"):
        np.testing.assert_array_equal(sp[k].low, -sp[k].high)
    # the cutoffs are the bounds: a reading saturates there
    m = env.model
    assert m.sensor_cutoff[m.sensor("imu_acc").id] == FS["imu_acc"]
    assert np.isclose(m.sensor_cutoff[m.sensor("right_ft_force").id], 5 * mg)
    flat = gym.make("wbc_bench/Stand-v0", flat_obs=True, obs_dtype="float32").unwrapped.observation_space
    assert flat.dtype == np.float32
    np.testing.assert_array_equal(flat.high, np.concatenate([sp[k].high for k in env.obs_keys]).astype(np.float32))


@pytest.mark.parametrize("kwargs", [{}, {"sensor_noise": 3.0}, {"flat_obs": True, "obs_dtype": "float32", "sensor_noise": 1.0}])
def test_observations_stay_in_bounds_through_a_fall(kwargs):
    """Random torques throw the robot down (impacts, joints against their limits, torques
    at tau_max plus noise): every observation lies in the observation space."""
    env = gym.make("wbc_bench/Push-v0", **kwargs)
    rng = np.random.default_rng(0)
    obs, _ = env.reset(seed=0)
    assert env.observation_space.contains(obs)
    term = trunc = False
    n = 0
    while not (term or trunc):
        obs, _, term, trunc, info = env.step(rng.uniform(-0.8, 0.8, env.action_space.shape))
        assert env.observation_space.contains(obs), n
        n += 1
    assert info["termination_reason"] == "fallen"
