"""Bad observations (NaN, inf, a zero-norm quaternion) in the reference policies.

The policies screen the observation entries they read (controllers/observation_guard.py):
``on_bad_obs="hold"`` (default) uses each bad entry's last valid value for the tick,
``"raise"`` raises ValueError naming the key and indices; either way nothing bad reaches
their state. The lock-step runs here compare a run with one bad sample at tick ``K``
against runs without it:

* exactly (bitwise) against the run whose observation at ``K`` carries the held values
  (hold) or whose policy is not called at ``K`` (raise, the previous action applied):
  the rejected values leave no trace;
* within ``TOL`` against the clean run. A held sample is 1 ms stale, and a rejected tick
  repeats the previous action for 1 ms, so the deviation scales with how much the entry
  changes in 1 ms. The largest measured over the ticks after a fault at ``K`` (every
  policy and key read) is 2.1e-5 (hold, MCB-ACT, imu_gyro) and 2.5e-4 (raise, MCB-ACT)
  of tau_max, decaying over the following ticks. TOL = 1e-3 of tau_max is 4x the worst of
  these. (In the landing transient right after reset the same fault deviates up to 5e-3
  for a few ticks, hence ``K`` = 100.)
"""

from __future__ import annotations

import functools

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401  (registers the envs)
from wbc_bench.controllers import POLICIES, make_policy

ENV = "wbc_bench/Stand-v0"
K = 100  # the tick with the bad sample (in quiet stance, after the landing transient)
N = 140  # ticks of a lock-step run
TOL = 1e-3  # normalized action (fraction of tau_max); see the module docstring

#: the observation keys each policy reads (all entries, unless noted in the tests)
READS = {
    "zero": set(),
    "pd_hold": {"joint_pos", "joint_vel", "imu_quat"},
    "mcb": {"joint_pos", "joint_vel", "imu_quat", "imu_gyro"},
    "mcb_plus": {"joint_pos", "joint_vel", "imu_quat", "imu_gyro"},
    "mcb_pc": {"joint_pos", "joint_vel", "imu_quat", "imu_gyro"},
    "mcb_act": {"joint_pos", "joint_vel", "imu_quat", "imu_gyro"},
    "hmcb": {"joint_pos", "joint_vel", "imu_quat", "imu_gyro"},
    "lipm_mpc": {"joint_pos", "joint_vel", "imu_quat", "imu_gyro", "joint_torque", "left_foot_ft", "right_foot_ft"},
    "li_mpc": {"joint_pos", "joint_vel", "imu_quat", "imu_gyro"},
    "reference": {"joint_pos", "joint_vel", "imu_quat", "imu_gyro"},  # MCB on Stand-v0
}
BALANCERS = [n for n in POLICIES if n != "zero"]


def test_every_registered_policy_is_covered():
    assert set(READS) == set(POLICIES)


@functools.lru_cache(maxsize=None)
def _setup(name: str, on_bad_obs: str = "hold", env_kwargs: tuple = (), **policy_kwargs):
    env = gym.make(ENV, **dict(env_kwargs))
    return env, make_policy(name, env, on_bad_obs=on_bad_obs, **policy_kwargs)


def _with(obs, key, idx, value):
    """A copy of the dict observation ``obs`` with ``obs[key][idx] = value``."""
    out = dict(obs)
    out[key] = np.array(obs[key], dtype=float)
    out[key][idx] = value
    return out


def _rollout(env, pol, n=N, faults=None, skip=()):
    """Actions of ``n`` ticks from ``reset(seed=0)``. ``faults``: tick -> function(obs,
    previous obs) -> the observation the policy gets; ``skip``: ticks at which the policy
    is not called. A ValueError of the policy (recorded in ``errors``) and a skipped tick
    apply the previous action. Returns (actions, errors, terminated)."""
    faults = faults or {}
    obs, _ = env.reset(seed=0)
    pol.reset()
    prev_obs, a = obs, None
    acts, errors = [], {}
    for k in range(n):
        if k in skip:
            pass
        else:
            o = faults[k](obs, prev_obs) if k in faults else obs
            try:
                a = pol(o)
            except ValueError as e:
                errors[k] = str(e)
        acts.append(np.array(a, dtype=float))
        prev_obs = obs
        obs, _, term, _, _ = env.step(a)
        if term:
            break
    return np.array(acts), errors, term


def _clean(name, env_kwargs=()):
    env, pol = _setup(name, env_kwargs=env_kwargs)
    return _rollout(env, pol)[0]


@pytest.mark.parametrize("name", list(POLICIES))
def test_one_bad_sample_is_held(name):
    """Hold (default): a NaN / inf in any key for one tick gives a finite action; a read
    key's entry takes its previous value (bitwise the run with that value, so nothing else
    of the sample is used), the tick is counted, and later actions match the clean run."""
    env, pol = _setup(name)
    clean = _clean(name)
    for key in env.unwrapped.obs_keys:
        for bad in (np.nan, np.inf):
            acts, errors, term = _rollout(env, pol, faults={K: lambda o, p: _with(o, key, 0, bad)})
            assert not errors and not term and np.isfinite(acts).all(), (key, bad, errors)
            np.testing.assert_array_equal(acts[:K], clean[:K])
            dg = pol.diagnostics
            if key in READS[name]:
                assert dg["bad_obs_ticks"] == 1 and dg["bad_obs_keys"] == {key: 1}, (key, dg)
                assert f"'{key}'[0] is {'NaN' if np.isnan(bad) else 'inf'}" in dg["bad_obs_last"]
                if key == "imu_quat":  # a quaternion is held as a whole
                    held = lambda o, p: {**o, key: np.array(p[key])}  # noqa: E731
                else:
                    held = lambda o, p: _with(o, key, 0, p[key][0])  # noqa: E731
                np.testing.assert_array_equal(acts, _rollout(env, pol, faults={K: held})[0], err_msg=key)
                np.testing.assert_allclose(acts[K + 1:], clean[K + 1:], rtol=0, atol=TOL, err_msg=key)
            else:  # a key the policy does not read changes nothing
                assert dg["bad_obs_ticks"] == 0 and dg["bad_obs_keys"] == {}, (key, dg)
                np.testing.assert_array_equal(acts, clean, err_msg=key)


@pytest.mark.parametrize("name", list(POLICIES))
def test_one_bad_sample_raises_in_strict_mode(name):
    """``on_bad_obs="raise"``: ValueError naming the key and index; the rejected call
    leaves the policy as it was (bitwise the run that skips that call), the next clean
    tick goes on, and the call is counted."""
    env, pol = _setup(name, "raise")
    clean = _clean(name)
    skipped = _rollout(env, pol, skip={K})[0]
    for key in env.unwrapped.obs_keys:
        for bad, word in ((np.nan, "NaN"), (-np.inf, "inf")):
            acts, errors, term = _rollout(env, pol, faults={K: lambda o, p: _with(o, key, 0, bad)})
            assert not term and np.isfinite(acts).all()
            if key in READS[name]:
                assert list(errors) == [K], (key, errors)
                assert f"observation '{key}'[0] is {word}" in errors[K]
                assert pol.diagnostics["bad_obs_ticks"] == 1 and pol.diagnostics["bad_obs_keys"] == {key: 1}
                np.testing.assert_array_equal(acts, skipped, err_msg=key)
                np.testing.assert_allclose(acts[K + 1:], clean[K + 1:], rtol=0, atol=TOL, err_msg=key)
            else:
                assert not errors and pol.diagnostics["bad_obs_ticks"] == 0
                np.testing.assert_array_equal(acts, clean, err_msg=key)


def test_message_names_every_bad_key():
    env, pol = _setup("mcb", "raise")
    obs, _ = env.reset(seed=0)
    pol.reset()
    pol(obs)
    o = _with(_with(obs, "joint_vel", [3, 7], np.nan), "imu_gyro", 1, np.inf)
    o["joint_vel"][8] = -np.inf
    with pytest.raises(ValueError, match=r"MCB: observation 'joint_vel'\[3, 7\] is NaN, \[8\] is inf; "
                                         r"'imu_gyro'\[1\] is inf"):
        pol(o)


@pytest.mark.parametrize("on_bad_obs", ["hold", "raise"])
@pytest.mark.parametrize("name", BALANCERS)
def test_stands_1s_through_bad_samples(name, on_bad_obs):
    """A NaN and an inf in every key (at different ticks and entries) within 1 s: every
    action finite, the robot still stands, and the diagnostics count each bad tick."""
    env, pol = _setup(name, on_bad_obs)
    faults = {}
    for j, key in enumerate(env.unwrapped.obs_keys):
        i = (5 * j) % env.observation_space[key].shape[0]
        faults[100 + 100 * j] = lambda o, p, key=key, i=i: _with(o, key, i, np.nan)
        faults[150 + 100 * j] = lambda o, p, key=key, i=i: _with(o, key, i, np.inf)
    acts, errors, term = _rollout(env, pol, n=1000, faults=faults)
    assert not term and len(acts) == 1000 and np.isfinite(acts).all()
    read = sorted(READS[name])
    assert pol.diagnostics["bad_obs_ticks"] == 2 * len(read)
    assert pol.diagnostics["bad_obs_keys"] == {k: 2 for k in read}
    assert len(errors) == (2 * len(read) if on_bad_obs == "raise" else 0)
    pos = env.unwrapped.data.xpos[env.unwrapped.model.body(env.unwrapped.robot_spec.base_body).id]
    assert pos[2] > 0.7  # the pelvis stands (it starts at ~0.9 m)


def test_pd_hold_nan_joint_quantities_no_lapack_crash():
    """NaN joint velocities / angles / IMU quaternion: pd_hold's gravity compensation
    (a least-squares solve) never sees them: finite torques (hold) or a ValueError naming
    the key (raise), never LinAlgError or NaN. The neck's velocities (not read in torque
    mode) change nothing."""
    env, pol = _setup("pd_hold")
    _, strict = _setup("pd_hold", "raise")
    obs, _ = env.reset(seed=0)
    for p in (pol, strict):
        p.reset()
        p(obs)
    a_clean = pol(obs)
    for key in ("joint_vel", "joint_pos", "imu_quat"):
        o = _with(obs, key, slice(None), np.nan)
        a = pol(o)
        assert np.isfinite(a).all()
        np.testing.assert_array_equal(a, a_clean)  # all of it held: the previous sample
        with pytest.raises(ValueError, match=rf"pd_hold: observation '{key}'\[0, 1, 2, "):
            strict(o)
    n = pol.diagnostics["bad_obs_ticks"]
    np.testing.assert_array_equal(pol(_with(obs, "joint_vel", [25, 26], np.nan)), a_clean)
    assert pol.diagnostics["bad_obs_ticks"] == n == 3


def test_pd_hold_reads_without_gravity_compensation_and_in_pd_mode():
    env, pol = _setup("pd_hold", gravity_compensation=False)
    assert {k: n for k, n in pol.obs_guard.reads} == {"joint_pos": 25, "joint_vel": 25}
    env, pol = _setup("pd_hold", env_kwargs=(("control", "pd"),))
    assert {k for k, _ in pol.obs_guard.reads} == {"joint_pos", "imu_quat"}
    obs, _ = env.reset(seed=0)
    pol.reset()
    a = pol(obs)
    np.testing.assert_array_equal(pol(_with(obs, "joint_vel", 0, np.nan)), a)  # not read in pd mode
    b = pol(_with(obs, "imu_quat", 0, np.nan))
    np.testing.assert_array_equal(b, a)
    assert pol.diagnostics["bad_obs_keys"] == {"imu_quat": 1}


@pytest.mark.parametrize("name", ["mcb", "pd_hold"])
def test_flat_observations(name):
    """``flat_obs=True``: the entries read are screened in the flat vector; the message
    gives the key's index and the flat index."""
    kw = (("flat_obs", True),)
    env, pol = _setup(name, env_kwargs=kw)
    _, strict = _setup(name, "raise", env_kwargs=kw)
    clean = _clean(name, kw)
    start = env.unwrapped.obs_as_dict(np.arange(env.observation_space.shape[0], dtype=float))["joint_vel"][0]
    i = int(start) + 2  # joint_vel[2]

    def fault(o, p):
        o = np.array(o)
        o[i] = np.nan
        return o

    acts, errors, term = _rollout(env, pol, faults={K: fault})
    assert not errors and np.isfinite(acts).all() and pol.diagnostics["bad_obs_keys"] == {"joint_vel": 1}
    np.testing.assert_allclose(acts, clean, rtol=0, atol=TOL)
    acts, errors, _ = _rollout(env, strict, faults={K: fault})
    assert list(errors) == [K] and np.isfinite(acts).all()
    assert f"observation 'joint_vel'[2] is NaN (flat observation indices [{i}])" in errors[K]


@pytest.mark.parametrize("name", BALANCERS)
def test_first_tick_has_nothing_to_hold(name):
    """A bad sample on the first tick after reset raises in hold mode too (there is no
    valid value to hold); the next valid tick starts the policy as if it were the first."""
    env, pol = _setup(name)
    obs, _ = env.reset(seed=0)
    pol.reset()
    a0 = pol(obs)
    pol.reset()
    key = "imu_quat" if name == "pd_hold" else "imu_gyro"
    with pytest.raises(ValueError, match=rf"'{key}'\[1\] is NaN, and there is no valid sample to hold"):
        pol(_with(obs, key, 1, np.nan))
    np.testing.assert_array_equal(pol(obs), a0)


def test_persistent_fault_raises_after_max_hold_ticks():
    """Up to ``max_hold_ticks`` consecutive bad ticks are held (a dropout); the next one
    raises (a failed sensor). A valid tick restarts the count."""
    env, pol = _setup("mcb", max_hold_ticks=3)
    obs, _ = env.reset(seed=0)
    pol.reset()
    a = pol(obs)
    bad = _with(obs, "joint_pos", 4, np.nan)
    for _ in range(2):
        for _ in range(3):
            assert np.isfinite(pol(bad)).all()
        pol(obs)
    for _ in range(3):
        pol(bad)
    with pytest.raises(ValueError, match=r"'joint_pos'\[4\] is NaN: 4 consecutive bad ticks, more than "
                                         r"max_hold_ticks=3"):
        pol(bad)
    assert pol.diagnostics["bad_obs_ticks"] == 10
    assert np.isfinite(a).all() and np.isfinite(pol(obs)).all()
    pol.reset()
    assert pol.diagnostics["bad_obs_ticks"] == 0 and pol.diagnostics["bad_obs_keys"] == {}


@pytest.mark.parametrize("name", ["mcb", "pd_hold"])
def test_zero_norm_quaternion_is_bad(name):
    """A finite quaternion of (near) zero norm is no rotation (its normalisation gives
    NaN): held as a whole, or ValueError naming the key."""
    env, pol = _setup(name)
    _, strict = _setup(name, "raise")
    clean = _clean(name)
    zero = {K: lambda o, p: _with(o, "imu_quat", slice(None), 0.0)}
    acts, errors, _ = _rollout(env, pol, faults=zero)
    assert not errors and pol.diagnostics["bad_obs_keys"] == {"imu_quat": 1}
    np.testing.assert_allclose(acts, clean, rtol=0, atol=TOL)
    _, errors, _ = _rollout(env, strict, faults=zero)
    assert "'imu_quat' has norm 0 (not a rotation)" in errors[K]


def test_privileged_base_state_is_screened():
    env, pol = _setup("mcb", privileged=True, env_kwargs=(("privileged", True),))
    _, strict = _setup("mcb", "raise", privileged=True, env_kwargs=(("privileged", True),))
    clean = _rollout(env, pol)[0]
    for key in ("base_angvel", "base_quat", "imu_gyro"):
        fault = {K: lambda o, p: _with(o, key, 2, np.nan)}
        acts, errors, _ = _rollout(env, pol, faults=fault)
        assert not errors and pol.diagnostics["bad_obs_keys"] == {key: 1}
        np.testing.assert_allclose(acts, clean, rtol=0, atol=TOL)
        _, errors, _ = _rollout(env, strict, faults=fault)
        assert f"'{key}'[2] is NaN" in errors[K]


@pytest.mark.parametrize("name", list(POLICIES))
def test_bad_options(name):
    env, _ = _setup("zero")
    with pytest.raises(ValueError, match="on_bad_obs='ignore'"):
        make_policy(name, env, on_bad_obs="ignore")
    with pytest.raises(ValueError, match="max_hold_ticks"):
        make_policy(name, env, max_hold_ticks=-1)


def test_non_finite_torques_never_become_actions(monkeypatch):
    """The last line of defence: torques that come out non-finite (here forced) raise
    instead of an action (an inf would otherwise pass the clip as +-1)."""
    env, pol = _setup("mcb", max_hold_ticks=7)  # a fresh instance (not shared with other tests)
    obs, _ = env.reset(seed=0)
    pol.reset()
    pol(obs)
    monkeypatch.setattr(pol, "_control", lambda st: (np.full(pol.n, np.inf), None))
    with pytest.raises(FloatingPointError, match="MCB: non-finite joint torques"):
        pol(obs)
    env, pd = _setup("pd_hold", max_hold_ticks=7)
    monkeypatch.setattr(pd, "gravity_torques", lambda q, quat: np.full(25, np.nan))
    with pytest.raises(FloatingPointError, match="pd_hold: non-finite torques"):
        pd(obs)
