"""MCB (thesis 6.1) in MuJoCo at 1 kHz with the estimated base state."""

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy


def _run(seconds, seed=0, on_tick=None, policy_kwargs=None, **env_kwargs):
    env = gym.make("wbc_bench/Stand-v0", episode_seconds=seconds, **env_kwargs)
    pol = make_policy("mcb", env, **(policy_kwargs or {}))
    obs, _ = env.reset(seed=seed)
    pol.reset()
    log = {"V": [], "com_err": [], "hip_err": [], "F_opt": [], "F_meas": [], "qp_ok": []}
    k = 0
    term = trunc = False
    while not (term or trunc):
        a = pol(obs)
        if on_tick is not None:
            on_tick(k, pol)
        obs, _, term, trunc, info = env.step(a)
        d = pol.diagnostics
        log["V"].append(d["V"])
        log["com_err"].append(np.linalg.norm(d["com_error"]))
        log["hip_err"].append(np.linalg.norm(d["hip_error"]))
        log["F_opt"].append(d["F_opt"][:2].copy())
        log["F_meas"].append(info["contact_wrench"][[0, 3]].copy())  # left_foot, right_foot
        log["qp_ok"].append(d["qp_ok"])
        k += 1
    return term, {k: np.array(v) for k, v in log.items()}, pol, env


def test_stands_30s_with_small_errors():
    """Quiet stance: CoM error < 5 mm, hip orientation error < 0.5 deg over 30 s."""
    term, log, pol, env = _run(30.0)
    assert not term
    assert log["com_err"].max() < 0.005
    assert np.degrees(log["hip_err"].max()) < 0.5
    assert log["qp_ok"].all() and pol.diagnostics["n_fallbacks"] == 0
    # steady state (6.20): the measured support wrenches equal the commanded ones
    np.testing.assert_allclose(log["F_meas"][-1][:, 2], log["F_opt"][-1][:, 2], atol=2.0)
    assert log["F_opt"][-1][:, 2].sum() == pytest.approx(76.4 * 9.81, rel=2e-3)


def test_com_step_is_passive():
    """After a 5 cm CoM setpoint step the storage V (6.23) does not increase (6.28).

    On MuJoCo's soft contacts the feet move slightly (v_sup != 0), so the port
    -v_sup^T F_sup of (6.27) is not exactly zero: V may rise by a small amount that
    shrinks as the contact stiffens (asserted), and stays below 1 % of the step's energy.
    """

    def step(k, pol):
        if k == 500:
            pol.set_com_target(pol.x_cd + np.array([0.0, 0.05, 0.0]))

    incr = {}
    for tc in (0.02, 0.005):
        env = gym.make("wbc_bench/Stand-v0", episode_seconds=3.0)
        u = env.unwrapped
        u.model.opt.o_solref[:] = [tc, 1.0]
        u.model.geom_solref[:] = [tc, 1.0]
        pol = make_policy("mcb", env)
        obs, _ = env.reset(seed=0)
        pol.reset()
        V = []
        for k in range(3000):
            a = pol(obs)
            step(k, pol)
            obs, _, term, _, _ = env.step(a)
            assert not term
            V.append(pol.diagnostics["V"])
        V = np.array(V)
        V0 = V[501]  # first tick after the step: potential of the 5 cm spring
        assert V0 > 1.0  # 1/2 K 0.05^2 = 2.5 J with K = 2000 N/m
        incr[tc] = V[501:].max() - V0
        assert incr[tc] < 0.01 * V0
        assert V[-1] < 0.05 * V0  # converged: the energy was dissipated
        assert np.linalg.norm(pol.diagnostics["com_error"]) < 0.005
    assert incr[0.005] < incr[0.02]


def test_robust_to_unknown_mass_error():
    term, log, pol, _ = _run(10.0, mass_scale=1.05)
    assert not term
    assert log["com_err"].max() < 0.02


def test_robust_to_sensor_noise():
    term, log, pol, _ = _run(10.0, sensor_noise=1.0)
    assert not term
    assert log["com_err"].max() < 0.01
    assert np.degrees(log["hip_err"].max()) < 1.0


def test_privileged_state_ablation_matches_estimate():
    """With rigid-ish feet the estimator and the true base state give the same behaviour:
    the true CoM trajectories of the two runs agree at every tick to < 1 mm (measured:
    0.46 mm at most over 2 s, seed 0)."""
    com = {}
    for priv in (False, True):
        env = gym.make("wbc_bench/Stand-v0", episode_seconds=2.0, privileged=priv)
        pol = make_policy("mcb", env, privileged=priv)
        obs, _ = env.reset(seed=0)
        pol.reset()
        c, term, trunc = [], False, False
        while not (term or trunc):
            obs, _, term, trunc, info = env.step(pol(obs))
            c.append(info["com_pos"])
        assert not term
        com[priv] = np.array(c)
    assert np.abs(com[False] - com[True]).max() < 1e-3


def test_rejects_pd_mode():
    env = gym.make("wbc_bench/Stand-v0", control="pd")
    with pytest.raises(ValueError, match="torque"):
        make_policy("mcb", env)


def test_input_filters_reduce_the_chatter_under_sensor_noise():
    """Sensor noise 1 (Stand-v0, 1 s): MCB's default input filters (IMU complementary
    filter, 100 Hz joint-velocity and gyro low-pass) cut the tick-to-tick jitter of the
    commanded contact wrenches (cQP solution) by more than 3x (the torques' jitter over
    2.8 s: 1.20 -> 0.28 Nm RMS, benchmarks/bench_noise.py)."""
    jitter = {}
    for name, kw in (("filtered", {}), ("raw", {"imu_filter_tau": None, "velocity_filter_hz": None})):
        taus = []
        term, *_ = _run(1.0, sensor_noise=1.0, policy_kwargs=kw,
                        on_tick=lambda k, pol: taus.append(pol.diagnostics["F_opt"].copy()))
        assert not term
        F = np.array(taus)[200:]
        jitter[name] = float(np.sqrt((np.diff(F, axis=0) ** 2).mean()))
    assert jitter["filtered"] < jitter["raw"] / 3


def test_support_defaults_and_edge_supports_are_validated():
    env = gym.make("wbc_bench/Stand-v0")
    pol = make_policy("mcb", env)
    with pytest.raises(ValueError, match="6 finite"):
        pol.set_support_default("left_hand", [0, 0, 100])
    with pytest.raises(KeyError):
        pol.set_support_default("nose", np.zeros(6))
    with pytest.raises(ValueError, match="point-contact"):
        pol.set_edge_support(["left_foot"])
    pol.set_edge_support(["left_hand"])
    assert pol.edge_support == frozenset({"left_hand"})


def test_cop_margin_shrinks_the_sole_rectangle():
    """``cop_margin`` keeps the commanded CoP that far inside the sole (3.42's bounds)."""
    env = gym.make("wbc_bench/Stand-v0")
    spec = env.unwrapped.robot_spec
    px, py = spec.contact("left_foot").px, spec.contact("left_foot").py
    pol = make_policy("mcb", env, cop_margin=0.02)
    cm = pol.contact_models[pol.ee.index("left_foot")]
    assert (cm.px_min, cm.px_max, cm.py_min, cm.py_max) == pytest.approx((px[0] + 0.02, px[1] - 0.02, py[0] + 0.02, py[1] - 0.02))
    with pytest.raises(ValueError, match="cop_margin"):
        make_policy("mcb", env, cop_margin=0.05)


def _standing_mcb(seed: int, ticks: int):
    """Stand-v0 with MCB after ``ticks`` control ticks: (env, policy, last observation)."""
    env = gym.make("wbc_bench/Stand-v0")
    pol = make_policy("mcb", env)
    obs, _ = env.reset(seed=seed)
    pol.reset()
    for _ in range(ticks):
        obs, *_ = env.step(pol(obs))
    return env, pol, obs


@pytest.mark.parametrize("actuated", [False, True])
def test_null_space_torque_is_dynamically_consistent(actuated):
    """The compiled null-space torque N_null tau (6.31), (6.32) equals the explicit
    projector's, and it accelerates no end-effector: J' M_qq^-1 N tau = 0 (to the
    projector's damping) - over all joints, or (``null_space_actuated``) over the
    torque-controlled ones with the position-servoed neck held rigid (their block of M_qq;
    N tau is 0 on the neck). The env drops the neck's torques: over all joints that
    leaks ~0.3 % into the tasks of the rigid-neck robot, with the actuated block ~1e-7."""
    env = gym.make("wbc_bench/Stand-v0", episode_seconds=5.0)
    pol = make_policy("mcb", env, null_space_actuated=actuated)
    obs, _ = env.reset(seed=3)
    pol.reset()
    for _ in range(30):
        obs, *_ = env.step(pol(obs))
    st = pol._state(env.unwrapped.obs_as_dict(obs))
    pol._control(st)
    tau = np.random.default_rng(0).normal(scale=10.0, size=pol.n)
    Ntau = pol._null_projected(st, tau)
    np.testing.assert_allclose(Ntau, pol.null_projector(st) @ tau, atol=1e-10 * np.abs(tau).max())
    k = pol._n_null
    assert k == (len(pol.act) if actuated else pol.n) and np.all(Ntau[k:] == 0.0)
    M_qq = np.triu(st.M_qq) + np.triu(st.M_qq, 1).T
    acc = pol._JT[:k].T @ np.linalg.solve(M_qq[:k, :k], Ntau[:k])  # end-effector accelerations of N tau
    acc_raw = pol._JT[:k].T @ np.linalg.solve(M_qq[:k, :k], tau[:k])
    assert np.abs(acc).max() < 1e-5 * np.abs(acc_raw).max()
    a = len(pol.act)  # the rigid-neck robot: what reaches the tasks of the torques the env applies
    leak = pol._JT[:a].T @ np.linalg.solve(M_qq[:a, :a], Ntau[:a])
    ratio = np.abs(leak).max() / np.abs(pol._JT[:a].T @ np.linalg.solve(M_qq[:a, :a], tau[:a])).max()
    assert (ratio < 1e-5) if actuated else (1e-4 < ratio < 0.1)
    assert np.abs(Ntau - tau).max() > 0.1  # it does project something out


def test_policy_survives_a_pickle_round_trip():
    """A running MCB (e.g. sent to a worker process) pickles; the copy's next action and
    its stacked setpoints equal the original's."""
    import pickle

    _, pol, obs = _standing_mcb(seed=0, ticks=20)
    twin = pickle.loads(pickle.dumps(pol))
    np.testing.assert_array_equal(twin(obs), pol(obs))
    x_d, _ = twin.ee_target["left_foot"]
    assert np.shares_memory(x_d, twin.ees.stack.Xd)  # the entries still view the kernel's arrays


@pytest.mark.parametrize("policy", ["mcb", "mcb_act"])
def test_pickled_policy_runs_in_lockstep_through_a_contact_switch(policy):
    """A pickled running controller is the same controller: on HandSupport-v0 (right hand
    to support at 1 s, the fader's 1.5 s) the copy, run on a second env in the same state,
    gives bit-identical actions tick for tick through the switch. (Views on stacked
    buffers - the model's per-frame dicts, the cQP's blocks, MCB's per end-effector rows
    - unpickle as copies unless they are bound again: then the copy drifted from the first
    transition on.)"""
    import pickle

    envs = [gym.make("wbc_bench/HandSupport-v0", episode_seconds=3.0) for _ in range(2)]
    pol = make_policy(policy, envs[0])
    obs = [e.reset(seed=0)[0] for e in envs]
    pol.reset()
    for _ in range(100):
        a = pol(obs[0])
        obs = [e.step(a)[0] for e in envs]
    np.testing.assert_array_equal(envs[0].unwrapped.data.qpos, envs[1].unwrapped.data.qpos)
    twin = pickle.loads(pickle.dumps(pol))
    twin.env = envs[1].unwrapped
    twin.plan = twin.env.plan_source()  # the copy follows the second env's plan
    assert np.shares_memory(twin.model.pin_arrays[0], twin.model.data.M)
    assert np.shares_memory(twin.model._views["pos"]["left_foot"], twin.model._buf["frame_pos"])
    for k in range(2600):  # to 2.7 s: through the switch and the fader (1 + 1.5 s)
        a, b = pol(obs[0]), twin(obs[1])
        np.testing.assert_array_equal(a, b, err_msg=f"tick {100 + k}")
        obs = [envs[0].step(a)[0], envs[1].step(b)[0]]
    assert not twin.transitions and twin.support[twin.ee.index("right_hand")]  # the switch happened


def test_tick_diagnostics_are_their_definitions():
    """The per-tick diagnostics (one compiled pass into one buffer) are what their names
    say: F_opt the cQP solution, com_error x_c - x_cd, hip_error the rotation vector of
    R_b R_cd^T, com_residual Ad^T F_opt - (m g0 + F_com) (6.6), (6.9) — and fresh arrays
    each tick (a later tick does not overwrite a kept one)."""
    from wbc_bench.wbc.qp import G0
    from wbc_bench.wbc.spatial import rotation_error

    env, pol, obs = _standing_mcb(seed=1, ticks=30)
    st = pol._state(env.unwrapped.obs_as_dict(obs))
    tau, F = pol._control(st)
    d = pol.diagnostics
    np.testing.assert_array_equal(d["F_opt"].ravel(), F)
    np.testing.assert_array_equal(d["com_error"], st.x_c - pol.x_cd)
    np.testing.assert_allclose(d["hip_error"], rotation_error(st.R_b, pol.R_cd), atol=1e-15)
    np.testing.assert_allclose(d["com_residual"], st.AdT_stack @ F - (st.mass * G0 + d["F_com"]), atol=1e-9)
    assert np.abs(d["com_residual"]).max() < 1.0  # N, Nm: the cQP meets the CoM wrench (Q_c >> Q)
    kept = {k: d[k].copy() for k in ("F_opt", "com_error", "com_residual")}
    held = {k: d[k] for k in kept}
    obs, *_ = env.step(pol(obs))
    pol(obs)
    for k in kept:
        np.testing.assert_array_equal(held[k], kept[k])


def test_fused_velocity_filter_equals_the_low_pass():
    """The joint-vector kernel with the velocity low-pass (the tick's one call) gives
    bitwise the joint vectors and then LowPass on them."""
    from wbc_bench.controllers.state_observer import _joint_vectors, _joint_vectors_lowpass
    from wbc_bench.wbc.estimation import LowPass

    rng = np.random.default_rng(0)
    act, passive = np.array([0, 2, 3, 5]), np.array([1, 4])
    y = rng.normal(size=6)
    lp = LowPass(0.3)
    lp.reset(y)
    for _ in range(5):
        pos, vel = rng.normal(size=6), rng.normal(size=6)
        qa, dqa, qb = np.empty(6), np.empty(6), np.empty(6)
        _joint_vectors(pos, vel, act, passive, qa, dqa)
        _joint_vectors_lowpass(pos, vel, act, passive, qb, y, 0.3)
        np.testing.assert_array_equal(qb, qa)
        np.testing.assert_array_equal(y, lp(dqa))


def test_feet_in_toe_off_or_release_stay_out_of_the_base_estimation():
    """5.2: a foot in toe-off or being released has no weight in the base estimate until
    it is anchored again — also when another contact's transition ends and the weights
    are rebuilt (the rebuild must not give such a foot its weight back)."""
    env = gym.make("wbc_bench/Stand-v0")
    pol = make_policy("mcb", env)
    obs, _ = env.reset(seed=0)
    pol.reset()
    for _ in range(3):
        obs, *_ = env.step(pol(obs))
    pol.set_toe_off("left_foot", 0.2)
    assert pol.estimator.weights == {"right_foot": 1.0}
    pol._update_estimator_weights()  # what the end of another contact's fader does
    assert pol.estimator.weights == {"right_foot": 1.0}
    pol.set_toe_off("left_foot", 0.0)
    pol.start_transition("right_foot", "interaction")  # released: support[i] stays True while it fades
    pol._update_estimator_weights()
    assert pol.estimator.weights == {"left_foot": 1.0}
