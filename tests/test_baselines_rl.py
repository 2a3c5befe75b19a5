"""RL baselines (issue [F]): training CLI, checkpoints, trust, residual RL, dm_env, rl_zoo3.

Trainings here are tiny (a few hundred to a few thousand steps, one env, small networks):
they test the machinery, not the agents' quality.
"""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import uuid
from pathlib import Path

import gymnasium as gym
import numpy as np
import pytest

import wbc_bench  # noqa: F401

pytest.importorskip("stable_baselines3")
pytest.importorskip("torch")

from wbc_bench.baselines.config import ConfigError, available_configs, load_config  # noqa: E402
from wbc_bench.baselines.evaluation import rollout_pis  # noqa: E402
from wbc_bench.baselines.residual import ResidualMCBPolicy, flatten_obs, make_residual_env  # noqa: E402
from wbc_bench.baselines.sb3_policy import (TRUST_ENV_VAR, CheckpointError, SB3Policy,  # noqa: E402
                                            UntrustedCheckpointError, checkpoints_dir, repository_root)
from wbc_bench.controllers import make_policy  # noqa: E402

TINY_PPO = """
algo: ppo
env: wbc_bench/Stand-v0
env_kwargs: {control: pd, flat_obs: true, info_level: minimal, episode_seconds: 2.0}
n_envs: 1
n_timesteps: 512
policy_kwargs: {net_arch: [32, 32], log_std_init: -1.0}
hyperparams: {n_steps: 128, batch_size: 64, n_epochs: 2}
eval: {freq: 0, n_episodes: 2, seed: 1000, env_kwargs: {episode_seconds: 1.0}}
"""

TINY_SAC = """
algo: sac
env: wbc_bench/Stand-v0
env_kwargs: {control: pd, flat_obs: true, info_level: minimal, episode_seconds: 2.0}
n_timesteps: 300
policy_kwargs: {net_arch: [32, 32]}
hyperparams: {learning_starts: 100, batch_size: 32, buffer_size: 1000}
eval: {freq: 0, n_episodes: 0}
"""


def _write(tmp_path: Path, text: str, name: str = "cfg.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def _train_cli(tmp_path: Path, cfg: Path, out: Path, algo: str = "ppo", seed: int = 0, timesteps: int = 512,
               n_envs: int | None = None) -> Path:
    from wbc_bench.cli import main

    argv = ["train", "--algo", algo, "--env", "wbc_bench/Stand-v0", "--timesteps", str(timesteps), "--seed",
            str(seed), "--config", str(cfg), "--out", str(out), "--no-progress"]
    if n_envs is not None:
        argv += ["--n-envs", str(n_envs)]
    assert main(argv) == 0
    return out


def _params(run: Path, algo: str = "ppo") -> dict[str, np.ndarray]:
    from stable_baselines3 import PPO, SAC

    model = {"ppo": PPO, "sac": SAC}[algo].load(run / "model.zip", device="cpu")
    return {k: v.detach().numpy().copy() for k, v in model.policy.state_dict().items()}


# --------------------------------------------------------------------------- configs
def test_shipped_configs_load_and_document_their_budget():
    names = available_configs()
    for n in ("ppo_Stand-v0", "sac_Stand-v0", "ppo_Push-v0", "sac_Push-v0", "residual_ppo_Push-v0"):
        assert n in names
    for n in names:
        algo, _, env = n.rpartition("_")
        env_id = f"wbc_bench/{env}" if env != "default" else "wbc_bench/Slope-v0"
        cfg = load_config(algo=algo, env_id=env_id)
        assert cfg.name == algo and cfg.env == env_id and cfg.n_timesteps > 0
    res = load_config(algo="residual_ppo", env_id="wbc_bench/Push-v0")
    assert res.residual is not None and res.residual.scale == 0.1 and res.residual.agent_every == 20
    assert load_config(algo="sac", env_id="wbc_bench/Push-v0").n_envs == 1


@pytest.mark.parametrize("bad, field", [
    ("algo: a2c\nenv: wbc_bench/Stand-v0\n", "algo"),
    ("algo: ppo\nenv: wbc_bench/Stand-v0\nhyperparams: {n_stepz: 5}\n", "hyperparams.n_stepz"),
    ("algo: ppo\nenv: wbc_bench/Stand-v0\nhyperparams: {n_steps: 100, batch_size: 64}\n", "hyperparams.batch_size"),
    ("algo: ppo\nenv: wbc_bench/Stand-v0\npolicy_kwargs: {activation_fn: sigmoid}\n", "policy_kwargs.activation_fn"),
    ("algo: ppo\nenv: wbc_bench/Stand-v0\npolicy_kwargs: {net_arch: [64, -1]}\n", "policy_kwargs.net_arch"),
    ("algo: sac\nenv: wbc_bench/Stand-v0\nn_envs: 4\n", "n_envs"),
    ("algo: ppo\nenv: wbc_bench/Stand-v0\nresidual: {scale: 2.0}\n", "residual.scale"),
    ("algo: ppo\nenv: wbc_bench/Stand-v0\nresidual: {scale: 0.1}\nenv_kwargs: {control: pd}\n", "env_kwargs.control"),
    ("algo: ppo\nenv: wbc_bench/Stand-v0\nlearning_rate: 0.1\n", "learning_rate"),
    ("algo: ppo\nenv: wbc_bench/Stand-v0\nnormalize: {norm_obs: 1}\n", "normalize.norm_obs"),
    ("algo: ppo\nenv: wbc_bench/Stand-v0\neval: {freq: -1}\n", "eval.freq"),
])
def test_config_errors_name_file_and_field(tmp_path, bad, field):
    p = _write(tmp_path, bad, "broken.yaml")
    with pytest.raises(ConfigError) as e:
        load_config(p)
    assert str(p) in str(e.value) and repr(field) in str(e.value)


def test_config_env_mismatch_and_unknown_pair(tmp_path):
    p = _write(tmp_path, TINY_PPO)
    with pytest.raises(ConfigError, match="wbc_bench/Push-v0"):
        load_config(p, env_id="wbc_bench/Push-v0")
    with pytest.raises(ConfigError, match="no config"):
        load_config(algo="residual_sac", env_id="wbc_bench/Push-v0")


# --------------------------------------------------------------------------- training
def test_smoke_train_save_load_evaluate_gives_the_same_pis(tmp_path):
    """wbc-bench train -> checkpoint; the loaded policy reproduces the PIs that the
    in-memory agent scored at the end of training (same seeds), bit for bit."""
    run = _train_cli(tmp_path, _write(tmp_path, TINY_PPO), tmp_path / "run", timesteps=1024)
    for f in ("model.zip", "vecnormalize.pkl", "metadata.json", "evaluations.json"):
        assert (run / f).is_file()
    assert any((run / "tb").rglob("events.out.tfevents.*")), "TensorBoard logs"
    meta = json.loads((run / "metadata.json").read_text())
    assert meta["timesteps"] == 1024 and meta["seed"] == 0 and meta["control"] == "pd" and meta["obs_dim"] == 101
    assert meta["wall_time_s"]["learn"] > 0 and meta["hardware"]["logical_cpus"] >= 1
    assert len(meta["env_source"]["sha256"]) == 64 and "envs/stand.py" in meta["env_source"]["files"]
    final = meta["final_eval"]
    assert final["scorer"] == "wbc_bench.scoring" and final["seeds"] == [1000, 1001]
    before = json.loads((run / "evaluations.json").read_text())[-1]["episodes"]
    # the return: alive 1/s plus tolerances in [0, 1]/s, less the small control costs
    assert all(0.5 * e["survival_time_s"] < e["return"] <= 3.0 * e["survival_time_s"] for e in before)
    kw = final["eval_env_kwargs"]
    for ep in before:
        after = rollout_pis("wbc_bench/Stand-v0", kw, lambda env: SB3Policy(env, run, trust=True), ep["seed"])
        for k, v in ep.items():
            if isinstance(v, float) or v is None:
                a = after[k]
                assert (v is None and not np.isfinite(a)) or a == v, (k, v, a)
    # the policy also works on a Dict-observation env (it flattens in training order)
    env = gym.make("wbc_bench/Stand-v0", control="pd", episode_seconds=0.2)
    pol = make_policy(f"sb3:{run}", env, trust=True)
    env_f = gym.make("wbc_bench/Stand-v0", control="pd", flat_obs=True, episode_seconds=0.2)
    pol_f = make_policy(f"sb3:{run}", env_f, trust=True)
    o, _ = env.reset(seed=4)
    of, _ = env_f.reset(seed=4)
    pol.reset()
    pol_f.reset()
    for _ in range(5):
        a, af = pol(o), pol_f(of)
        np.testing.assert_array_equal(a, af)
        assert a.shape == (25,) and np.all(np.abs(a) <= 1)
        o, *_ = env.step(a)
        of, *_ = env_f.step(af)


def test_loaded_checkpoint_gives_the_same_actions_as_the_trained_model(tmp_path):
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import DummyVecEnv, VecNormalize

    from wbc_bench.baselines.evaluation import make_eval_policy
    from wbc_bench.baselines.train import make_env

    cfg = load_config(_write(tmp_path, TINY_PPO))
    venv = VecNormalize(DummyVecEnv([lambda: make_env(cfg, 0, 0)]))
    model = PPO("MlpPolicy", venv, seed=0, device="cpu", policy_kwargs={"net_arch": [16]}, n_steps=64,
                batch_size=32, n_epochs=1)
    model.learn(128)
    env = gym.make("wbc_bench/Stand-v0", control="pd", flat_obs=True, episode_seconds=0.3)
    keys = tuple(env.unwrapped.obs_keys)
    live = make_eval_policy(env, model, venv, keys, None)
    run = tmp_path / "manual"
    run.mkdir()
    model.save(run / "model.zip")
    venv.save(str(run / "vecnormalize.pkl"))
    (run / "metadata.json").write_text(json.dumps({
        "format": "wbc-bench/sb3-checkpoint", "algo": "ppo", "env_id": "wbc_bench/Stand-v0",
        "env_kwargs": cfg.env_kwargs, "obs_keys": list(keys), "control": "pd", "frame_skip": 20, "residual": None,
        "action_scale": env.unwrapped.action_scale.tolist()}))
    loaded = SB3Policy(env, run, trust=True)
    obs, _ = env.reset(seed=11)
    live.reset()
    loaded.reset()
    for _ in range(15):
        a = live(obs)
        np.testing.assert_array_equal(a, loaded(obs))
        obs, *_ = env.step(a)


def test_same_seed_gives_identical_parameters(tmp_path):
    cfg = _write(tmp_path, TINY_PPO)
    a = _params(_train_cli(tmp_path, cfg, tmp_path / "a", seed=5))
    b = _params(_train_cli(tmp_path, cfg, tmp_path / "b", seed=5))
    c = _params(_train_cli(tmp_path, cfg, tmp_path / "c", seed=6))
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    assert any(not np.array_equal(a[k], c[k]) for k in a)
    na = json.loads((tmp_path / "a" / "metadata.json").read_text())["files"]
    nb = json.loads((tmp_path / "b" / "metadata.json").read_text())["files"]
    assert na["vecnormalize.pkl"]["sha256"] == nb["vecnormalize.pkl"]["sha256"]


def test_same_seed_gives_identical_parameters_sac(tmp_path):
    cfg = _write(tmp_path, TINY_SAC)
    a = _params(_train_cli(tmp_path, cfg, tmp_path / "a", algo="sac", seed=2, timesteps=300), "sac")
    b = _params(_train_cli(tmp_path, cfg, tmp_path / "b", algo="sac", seed=2, timesteps=300), "sac")
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


def test_same_seed_identical_with_subproc_envs(tmp_path):
    cfg = _write(tmp_path, TINY_PPO.replace("n_envs: 1", "n_envs: 2"))
    a = _params(_train_cli(tmp_path, cfg, tmp_path / "a", seed=1))
    b = _params(_train_cli(tmp_path, cfg, tmp_path / "b", seed=1))
    assert json.loads((tmp_path / "a" / "metadata.json").read_text())["vec_env"] == "subproc"
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


# --------------------------------------------------------------------------- trust
@pytest.fixture(scope="module")
def tiny_run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("tiny")
    return _train_cli(tmp, _write(tmp, TINY_SAC), tmp / "run", algo="sac", timesteps=150)


def test_trust_flag_is_enforced_outside_the_repository(tiny_run, monkeypatch):
    env = gym.make("wbc_bench/Stand-v0", control="pd")
    monkeypatch.delenv(TRUST_ENV_VAR, raising=False)
    with pytest.raises(UntrustedCheckpointError, match="trust=True"):
        make_policy(f"sb3:{tiny_run}", env)
    with pytest.raises(UntrustedCheckpointError):
        SB3Policy(env, tiny_run / "model.zip")
    assert make_policy(f"sb3:{tiny_run}", env, trust=True) is not None
    monkeypatch.setenv(TRUST_ENV_VAR, "1")
    assert make_policy(f"sb3:{tiny_run}", env) is not None


def test_cli_run_trust_flag_loads_an_outside_checkpoint(tiny_run, monkeypatch, capsys):
    from wbc_bench.cli import main

    monkeypatch.delenv(TRUST_ENV_VAR, raising=False)
    args = ["run", "wbc_bench/Stand-v0", "--policy", f"sb3:{tiny_run}", "--seconds", "0.04", "--quiet", "--json",
            "--env-kwarg", "control=pd"]
    assert main(args) == 2
    assert "CLI: --trust" in capsys.readouterr().err
    monkeypatch.setattr(os, "environ", dict(os.environ))  # the flag sets the variable for this process only
    assert main(args + ["--trust"]) == 0
    assert json.loads(capsys.readouterr().out)["time"] == pytest.approx(0.04)


def test_a_checkpoint_trained_on_other_simulation_sources_warns_and_results_record_the_agent(tiny_run, tmp_path):
    """The checkpoint's env_source digest is compared with the installed sources on load:
    a fresh run matches (no warning), one from other sources warns; an evaluation records
    the agent (files' sha256, training env, the match) under ``agent`` and refuses to resume
    after the checkpoint's files changed."""
    import shutil
    import warnings

    from wbc_bench.baselines.sb3_policy import agent_provenance
    from wbc_bench.scoring.evaluate import evaluate
    from wbc_bench.scoring.results import ResultsError

    env = gym.make("wbc_bench/Stand-v0", control="pd")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # a fresh checkpoint: no warning at all
        assert SB3Policy(env, tiny_run, trust=True).provenance["env_source_matches"] is True
    old = tmp_path / "old"
    shutil.copytree(tiny_run, old)
    meta = json.loads((old / "metadata.json").read_text())
    meta["env_source"]["sha256"] = "0" * 64
    (old / "metadata.json").write_text(json.dumps(meta))
    with pytest.warns(UserWarning, match="other simulation sources"):
        SB3Policy(env, old, trust=True)
    proto = tmp_path / "p.yaml"
    proto.write_text("name: p\ndescription: d\nepisode_seconds: 0.1\nbootstrap: {reps: 100, seed: 0}\n"
                     "entries:\n  - ladder: stand\n    levels: [nominal]\n    seeds: [0]\n")
    out = tmp_path / "res.json"
    os.environ[TRUST_ENV_VAR] = "1"
    try:
        doc = evaluate(f"sb3:{tiny_run}", proto, out=out, env_overrides={"control": "pd"}, progress=False)
        ag = doc["agent"]
        assert ag == agent_provenance(tiny_run) and ag["env_source_matches"] is True
        assert ag["files"]["model.zip"] == meta["files"]["model.zip"]["sha256"] and ag["algo"] == "sac"
        meta2 = json.loads((tiny_run / "metadata.json").read_text())
        meta2["files"]["model.zip"]["sha256"] = "f" * 64  # as if retrained at the same path
        moved = tmp_path / "moved"
        shutil.copytree(tiny_run, moved)
        (moved / "metadata.json").write_text(json.dumps(meta2))
        d = json.loads(out.read_text())
        d["policy"] = f"sb3:{moved}"
        out2 = tmp_path / "res2.json"
        out2.write_text(json.dumps(d))
        with pytest.raises(ResultsError, match="checkpoint's files changed"):
            evaluate(f"sb3:{moved}", proto, out=out2, env_overrides={"control": "pd"}, progress=False)
    finally:
        del os.environ[TRUST_ENV_VAR]


def test_untracked_checkpoints_inside_the_repository_and_symlinks_out_need_trust(tiny_run, monkeypatch):
    """out/ is inside the repository but not tracked by git: not trusted (tests/test_sb3_trust.py)."""
    monkeypatch.delenv(TRUST_ENV_VAR, raising=False)
    env = gym.make("wbc_bench/Stand-v0", control="pd")
    inside = repository_root() / "out" / f"test_trust_{uuid.uuid4().hex[:8]}"
    try:
        shutil.copytree(tiny_run, inside / "copy")
        with pytest.raises(UntrustedCheckpointError, match="not among files tracked by git"):
            SB3Policy(env, inside / "copy")
        assert SB3Policy(env, inside / "copy", trust=True) is not None
        (inside / "link").mkdir()
        for f in ("model.zip", "vecnormalize.pkl", "metadata.json"):
            os.symlink(tiny_run / f, inside / "link" / f)
        with pytest.raises(UntrustedCheckpointError):
            SB3Policy(env, inside / "link")
    finally:
        shutil.rmtree(inside, ignore_errors=True)


def test_checkpoint_errors_are_clear(tiny_run, tmp_path):
    env_t = gym.make("wbc_bench/Stand-v0")  # torque mode: the checkpoint is a pd agent
    with pytest.raises(CheckpointError, match="control='pd'"):
        SB3Policy(env_t, tiny_run, trust=True)
    with pytest.raises(CheckpointError, match="no such directory"):
        make_policy(f"sb3:{tmp_path / 'nope'}", env_t)
    broken = tmp_path / "broken"
    shutil.copytree(tiny_run, broken)
    (broken / "vecnormalize.pkl").unlink()
    with pytest.raises(CheckpointError, match="missing"):
        SB3Policy(env_t, broken, trust=True)
    tampered = tmp_path / "tampered"
    shutil.copytree(tiny_run, tampered)
    with open(tampered / "model.zip", "ab") as f:
        f.write(b"\0")
    with pytest.raises(CheckpointError, match="sha256"):
        SB3Policy(gym.make("wbc_bench/Stand-v0", control="pd"), tampered, trust=True)


def test_shipped_checkpoints_are_small_complete_and_load_without_trust(monkeypatch):
    monkeypatch.delenv(TRUST_ENV_VAR, raising=False)
    runs = sorted(p for p in checkpoints_dir().glob("*") if p.is_dir()) if checkpoints_dir().is_dir() else []
    if not runs:
        pytest.skip("no shipped checkpoints")
    for run in runs:
        total = sum(f.stat().st_size for f in run.iterdir() if f.is_file())
        assert total < 5 * 2**20, f"{run}: {total} bytes"
        meta = json.loads((run / "metadata.json").read_text())
        for k in ("timesteps", "wall_time_s", "hardware", "versions", "seed", "config"):
            assert k in meta, (run, k)
        ctl = "torque" if meta["residual"] else meta["control"]
        env = gym.make(meta["env_id"], control=ctl)
        pol = make_policy(f"sb3:{run}", env)
        obs, _ = env.reset(seed=0)
        pol.reset()
        a = pol(obs)
        assert a.shape == (25,) and np.all(np.isfinite(a)) and np.all(np.abs(a) <= 1)


# --------------------------------------------------------------------------- residual
def test_zero_residual_reproduces_mcb_exactly():
    kw = dict(info_level="full", episode_seconds=2.0)
    env = gym.make("wbc_bench/Push-v0", control="torque", **kw)
    mcb = make_policy("mcb", env)
    obs, _ = env.reset(seed=3)
    mcb.reset()
    ref_cmd, ref_tau = [], []
    for _ in range(5 * 20):
        u = mcb(obs)
        ref_cmd.append(u)
        obs, _, term, trunc, info = env.step(u)
        ref_tau.append(info["tau"])
    ref_q = env.unwrapped.data.qpos.copy()

    renv = make_residual_env("wbc_bench/Push-v0", scale=0.1, agent_every=20, **kw)
    assert renv.observation_space.shape == (101,) and renv.action_space.shape == (25,)
    ro, _ = renv.reset(seed=3)
    cmds, taus = [], []
    for _ in range(5):
        ro, r, term, trunc, info = renv.step(np.zeros(25))
        assert info["residual_ticks"] == 20
        cmds.append(renv.last_commands.copy())
        np.testing.assert_array_equal(renv.last_commands, renv.last_mcb_commands)
        taus.append(info["tau"])
    np.testing.assert_array_equal(np.concatenate(cmds), np.array(ref_cmd))
    np.testing.assert_array_equal(np.array(taus), np.array(ref_tau)[19::20])
    np.testing.assert_array_equal(renv.unwrapped.data.qpos, ref_q)
    np.testing.assert_array_equal(ro, flatten_obs(env, obs).astype(np.float32))  # the agent observes float32


def test_residual_is_bounded_and_the_eval_policy_matches_the_wrapper():
    kw = dict(info_level="minimal", episode_seconds=1.0, sensor_noise=1.0, push_time=0.03, impulse=40.0)
    renv = make_residual_env("wbc_bench/Push-v0", scale=0.1, agent_every=20, **kw)
    rng = np.random.default_rng(0)
    W = rng.normal(0.0, 0.05, (25, 101))

    def agent(obs):  # a fixed nonlinear agent on the raw flat observation
        return np.tanh(W @ obs) * 3.0  # saturates: tests the clip to [-1, 1]

    ro, _ = renv.reset(seed=1)
    wrapper_cmds = []
    for _ in range(4):
        ro, *_ = renv.step(np.clip(agent(ro), -1, 1))
        d = renv.last_commands - renv.last_mcb_commands
        assert np.all(np.abs(d) <= 0.1 + 1e-12)
        wrapper_cmds.append(renv.last_commands.copy())
    env = gym.make("wbc_bench/Push-v0", control="torque", **kw)
    pol = ResidualMCBPolicy(env, lambda o: agent(flatten_obs(env, o).astype(np.float32)), scale=0.1, agent_every=20)
    obs, _ = env.reset(seed=1)
    pol.reset()
    cmds = []
    for _ in range(80):
        u = pol(obs)
        cmds.append(u)
        obs, *_ = env.step(u)
    np.testing.assert_array_equal(np.array(cmds), np.concatenate(wrapper_cmds))


def test_residual_env_ids_are_registered_and_torque_only():
    env = gym.make("wbc_bench/ResidualPush-v0", info_level="minimal", episode_seconds=0.1, push_time=0.05)
    obs, _ = env.reset(seed=0)
    obs, r, term, trunc, info = env.step(np.zeros(25))
    assert obs.shape == (101,) and np.isfinite(r) and info["time"] == pytest.approx(0.02)
    assert r == pytest.approx(sum(v for k, v in info.items() if k.startswith("reward_")))
    obs, r, term, trunc, info = env.step(np.zeros(25))
    obs, r, term, trunc, info = env.step(np.zeros(25))
    obs, r, term, trunc, info = env.step(np.zeros(25))
    obs, r, term, trunc, info = env.step(np.zeros(25))
    assert trunc and not term  # 0.1 s = 5 agent steps
    with pytest.raises(ValueError, match="torque"):
        make_residual_env("wbc_bench/Stand-v0", control="pd")


def test_residual_env_checks_counts_clipping_and_keeps_its_info_keys():
    """The residual env's contract (the base env's, for the agent's action): a wrong shape
    or NaN raises ValueError naming it; entries outside [-1, 1] are clipped and counted;
    reset and step info carry the same keys; absolute-torque policies are refused."""
    renv = make_residual_env("wbc_bench/Stand-v0", scale=1.0, agent_every=5, info_level="minimal",
                             episode_seconds=0.2)
    _, info0 = renv.reset(seed=0)
    assert info0["residual_ticks"] == 0 and np.all(np.isnan(info0["mcb_action"]))
    assert info0["n_clipped"] == info0["clip_count"] == info0["n_saturated"] == 0
    with pytest.raises(ValueError, match=r"shape \(24,\), expected \(25,\)"):
        renv.step(np.zeros(24))
    bad = np.zeros(25)
    bad[3] = np.nan
    with pytest.raises(ValueError, match=r"NaN/inf at indices \[3\]"):
        renv.step(bad)
    a = np.zeros(25)
    a[0], a[1], a[2] = 5.0, -2.0, 1.0  # two outside [-1, 1], one on the bound
    _, _, _, _, info = renv.step(a)
    assert info["n_clipped"] == 2 and info["clip_count"] == 2
    assert set(info0) == {k for k in info if not k.startswith("reward_")}
    res = np.clip(a, -1.0, 1.0)  # scale 1: residual = clipped action
    np.testing.assert_array_equal(renv.last_commands, np.clip(renv.last_mcb_commands + res, -1.0, 1.0))
    # a full-scale residual of +-1 pushes every joint with an MCB command of its sign to the limit
    assert info["n_saturated"] == np.count_nonzero(np.abs(renv.last_mcb_commands + res) > 1.0) > 0
    _, _, _, _, info = renv.step(a)
    assert info["n_clipped"] == 2 and info["clip_count"] == 4
    _, info0 = renv.reset(seed=0)
    assert info0["clip_count"] == 0
    with pytest.raises(ValueError, match="residual env"):
        make_policy("mcb", renv)
    zero = make_policy("zero", renv)  # a zero residual: plain MCB
    assert np.all(zero(renv.reset(seed=0)[0]) == 0.0)


# --------------------------------------------------------------------------- dm_env
def test_dm_env_adapter_specs_and_episode_ends():
    import dm_env

    from wbc_bench import dm_env as wdm

    env = wdm.load("wbc_bench/Stand-v0", control="pd", episode_seconds=0.1, seed=0)
    spec = env.observation_spec()
    assert list(spec) == list(env.gym_env.unwrapped.obs_keys) and spec["joint_pos"].shape == (27,)
    assert env.action_spec().shape == (25,) and env.action_spec().minimum.min() == -1.0
    ts = env.step(np.zeros(25))  # fresh env: step() resets
    assert ts.first() and ts.reward is None and ts.discount is None
    for k, s in spec.items():
        s.validate(ts.observation[k])
    steps = [env.step(np.zeros(25)) for _ in range(5)]
    assert [s.step_type for s in steps] == [dm_env.StepType.MID] * 4 + [dm_env.StepType.LAST]
    assert steps[-1].discount == 1.0  # truncation: time limit
    assert env.step(np.zeros(25)).first()  # after LAST: a new episode
    # termination: zero torque falls (~0.3 s) -> discount 0
    env_t = wdm.load("wbc_bench/Stand-v0", control="torque", flat_obs=True, episode_seconds=3.0, seed=0)
    assert env_t.observation_spec().shape == (101,)
    ts = env_t.reset()
    while not ts.last():
        ts = env_t.step(np.zeros(25))
    assert ts.discount == 0.0 and env_t.last_info["fallen"]
    # same seed -> same first observation
    a = wdm.load("wbc_bench/Stand-v0", seed=7).reset().observation["joint_pos"]
    b = wdm.load("wbc_bench/Stand-v0", seed=7).reset().observation["joint_pos"]
    np.testing.assert_array_equal(a, b)


try:
    from absl.testing import absltest
    from dm_env import test_utils as _dm_test_utils
except ImportError:  # pragma: no cover
    _dm_test_utils = None

if _dm_test_utils is not None:
    class TestDmEnvConformance(_dm_test_utils.EnvironmentTestMixin, absltest.TestCase):
        """dm_env's own interface checks (reset/step contract, specs), episodes that end."""

        def make_object_under_test(self):
            from wbc_bench import dm_env as wdm

            return wdm.load("wbc_bench/Push-v0", control="pd", episode_seconds=0.2, push_time=0.1, seed=0)

        def make_action_sequence(self):
            for _ in range(25):  # 10 steps per episode: covers LAST -> FIRST twice
                yield np.zeros(25)


# --------------------------------------------------------------------------- rl_zoo3
def test_rl_zoo3_trains_a_suite_env(tmp_path):
    """A real external client: rl_zoo3's training script on wbc_bench/Stand-v0.

    rl_zoo3's default hyperparameters use ``MlpPolicy``, which SB3 refuses for the
    env's default ``Dict`` observation; ``--env-kwargs flat_obs:True`` selects the flat
    ``Box`` observation (the exact command without it fails with "You must use
    MultiInputPolicy")."""
    pytest.importorskip("rl_zoo3")
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "wbc_bench/Stand-v0", "--gym-packages",
           "wbc_bench", "-n", "2000", "--env-kwargs", "flat_obs:True", "info_level:'minimal'", "-f", str(tmp_path / "logs"),
           "--seed", "0"]
    r = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=600,
                       env={**os.environ, "OMP_NUM_THREADS": "1"})
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    zips = list((tmp_path / "logs").rglob("wbc_bench-Stand-v0.zip")) or list((tmp_path / "logs").rglob("*.zip"))
    assert zips, r.stdout[-2000:]


def test_the_rl_zoo3_hyperparameter_files_are_the_training_configs():
    """baselines/rl_zoo3/<algo>.yml is the export of baselines/configs/ (same env kwargs,
    normalisation, network, SB3 arguments and budget)."""
    r = subprocess.run([sys.executable, "scripts/export_rl_zoo3.py", "--check"], cwd=repository_root(),
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    import yaml

    zoo = yaml.safe_load((repository_root() / "baselines/rl_zoo3/ppo.yml").read_text())
    cfg = load_config(algo="ppo", env_id="wbc_bench/Push-v0")
    e = zoo["wbc_bench/Push-v0"]
    assert e["env_kwargs"] == cfg.env_kwargs and e["n_timesteps"] == cfg.n_timesteps and e["n_envs"] == cfg.n_envs
    assert {k: e[k] for k in cfg.hyperparams} == cfg.hyperparams
    assert zoo["wbc_bench/ResidualPush-v0"]["env_kwargs"]["scale"] == 0.1


def test_rl_zoo3_trains_from_the_shipped_hyperparameters(tmp_path):
    """rl_zoo3 with --conf-file baselines/rl_zoo3/ppo.yml trains PPO on Push-v0 in the
    configs' pd mode (one 2048-step rollout) and saves a model whose spaces are the env's."""
    pytest.importorskip("rl_zoo3")
    conf = repository_root() / "baselines" / "rl_zoo3" / "ppo.yml"
    cmd = [sys.executable, "-m", "rl_zoo3.train", "--algo", "ppo", "--env", "wbc_bench/Push-v0", "--gym-packages",
           "wbc_bench", "--conf-file", str(conf), "-n", "2048", "-f", str(tmp_path / "logs"), "--seed", "0",
           "--eval-freq", "-1"]
    r = subprocess.run(cmd, cwd=tmp_path, capture_output=True, text=True, timeout=600,
                       env={**os.environ, "OMP_NUM_THREADS": "1"})
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    zips = list((tmp_path / "logs").rglob("wbc_bench-Push-v0.zip"))
    assert zips, r.stdout[-2000:]
    from stable_baselines3 import PPO

    model = PPO.load(zips[0], device="cpu")
    env = gym.make("wbc_bench/Push-v0", control="pd", flat_obs=True, obs_dtype="float32")
    assert model.observation_space == env.observation_space and model.action_space == env.action_space
    assert model.num_timesteps == 2048


def test_residual_checkpoint_rebuilds_its_base_mcb(tmp_path):
    """A residual checkpoint stores MCB's resolved constructor kwargs; loading it rebuilds
    that MCB (the shipped agent has MCB's default input filters:
    100 Hz joint velocities, 0.1 s IMU filter), and a config's ``residual.mcb_kwargs``
    reach the training env's MCB."""
    from wbc_bench.baselines.residual import resolved_mcb_kwargs

    run = checkpoints_dir() / "residual_ppo_Push-v0_s0"
    if not run.is_dir():
        pytest.skip("no shipped residual checkpoint")
    meta = json.loads((run / "metadata.json").read_text())
    mk = meta["residual"]["mcb_kwargs"]
    assert mk["velocity_filter_hz"] == 100.0 and mk["imu_filter_tau"] == 0.1
    env = gym.make(meta["env_id"], control="torque")
    pol = make_policy(f"sb3:{run}", env)
    assert pol._impl.mcb.vel_filter is not None and pol._impl.mcb.imu_filter is not None
    f = pol._impl.mcb.imu_filter
    assert f.k == pytest.approx(f.dt / (0.1 + f.dt))  # tau 0.1 s
    kw = resolved_mcb_kwargs({"velocity_filter_hz": 50.0})
    assert kw["velocity_filter_hz"] == 50.0 and kw["imu_filter_tau"] == 0.1 and kw["solver"] == "daqp"
    with pytest.raises(ValueError, match="unknown MCB"):
        resolved_mcb_kwargs({"velocity_filter": 50.0})
    p = tmp_path / "c.yaml"
    p.write_text("algo: ppo\nenv: wbc_bench/Push-v0\nresidual: {scale: 0.1, mcb_kwargs: {velocity_filter_hz: null}}\n"
                 "env_kwargs: {control: torque}\n")
    cfg = load_config(p)
    assert cfg.residual.mcb_kwargs == {"velocity_filter_hz": None}
    from wbc_bench.baselines.train import make_env

    renv = make_env(cfg, monitor=False)
    assert renv.unwrapped is not None and _find_wrapper_mcb(renv).vel_filter is None


def _find_wrapper_mcb(env):
    e = env
    while not hasattr(e, "mcb"):
        e = e.env
    return e.mcb


# --------------------------------------------------------------------------- resuming
@pytest.mark.parametrize("algo", ["ppo", "sac"])
def test_a_run_resumes_from_its_checkpoint_to_a_larger_budget(tmp_path, algo):
    """--resume continues from the latest periodic checkpoint (model, VecNormalize
    statistics, SAC's replay buffer): the step count goes on, each segment is recorded, the
    older checkpoint's files are removed; another config or seed is refused."""
    from wbc_bench.baselines.train import RESUME_FILE, train

    text = (TINY_PPO if algo == "ppo" else TINY_SAC) + "checkpoint_freq: 128\n"
    cfg = _write(tmp_path, text)
    run = tmp_path / "run"
    train(algo, "wbc_bench/Stand-v0", timesteps=256, config=cfg, out=run, progress=False, tensorboard=False)
    ck = run / "checkpoints"
    st = json.loads((ck / RESUME_FILE).read_text())
    assert st["timesteps"] == 256 and (ck / st["model"]).is_file() and (ck / st["vecnormalize"]).is_file()
    assert (algo == "sac") == bool(st.get("replay_buffer")) and not (ck / "model_128_steps.zip").exists()
    vn_before = json.loads((run / "metadata.json").read_text())["timesteps"]
    assert vn_before == 256
    with pytest.raises(ValueError, match="seed is 0, not 1"):
        train(algo, "wbc_bench/Stand-v0", timesteps=512, config=cfg, out=run, seed=1, resume=True, progress=False,
              tensorboard=False)
    train(algo, "wbc_bench/Stand-v0", timesteps=512, config=cfg, out=run, resume=True, progress=False,
          tensorboard=False)
    meta = json.loads((run / "metadata.json").read_text())
    assert meta["timesteps"] == 512 and meta["resumed"] is True
    assert [(g["start_timesteps"], g["end_timesteps"]) for g in meta["segments"]] == [(0, 256), (256, 512)]
    assert meta["wall_time_s"]["learn"] == pytest.approx(sum(g["learn_s"] for g in meta["segments"]))
    assert meta["cpu_hours"] > 0
    env = gym.make("wbc_bench/Stand-v0", control="pd", flat_obs=True)
    pol = make_policy(f"sb3:{run}", env, trust=True)
    obs, _ = env.reset(seed=0)
    assert np.all(np.isfinite(pol(obs)))
    # a larger budget in the config itself is the same training setup
    more = _write(tmp_path, text.replace("n_timesteps: ", "n_timesteps: 9"), "more.yaml")
    assert train(algo, "wbc_bench/Stand-v0", timesteps=512, config=more, out=run, resume=True, progress=False,
                 tensorboard=False) == run
    with pytest.raises(ValueError, match="another config"):
        train(algo, "wbc_bench/Stand-v0", timesteps=1024, config=_write(tmp_path, text.replace("2.0", "3.0"), "b.yaml"),
              out=run, resume=True, progress=False, tensorboard=False)
    # resuming a finished run at its budget does nothing
    before = (run / "metadata.json").read_text()
    assert train(algo, "wbc_bench/Stand-v0", timesteps=512, config=cfg, out=run, resume=True, progress=False,
                 tensorboard=False) == run
    assert (run / "metadata.json").read_text() == before


def test_the_cpu_time_of_subprocess_envs_is_counted():
    """SB3 starts SubprocVecEnv workers from a forkserver (not this process' children):
    their CPU time is read from /proc while they run."""
    import sys

    from stable_baselines3.common.vec_env import SubprocVecEnv

    from wbc_bench.baselines.train import _env_workers_cpu_seconds

    if not sys.platform.startswith("linux"):
        pytest.skip("/proc")
    def make():
        import wbc_bench  # noqa: F401  (registers the envs in the worker)

        return gym.make("wbc_bench/Stand-v0", control="pd", episode_seconds=1.0)

    venv = SubprocVecEnv([make] * 2)
    try:
        c0 = _env_workers_cpu_seconds(venv)
        venv.reset()
        for _ in range(100):
            venv.step(np.zeros((2, 25), np.float32))
        c1 = _env_workers_cpu_seconds(venv)
    finally:
        venv.close()
    assert c1 - c0 > 0.05  # 2 x 100 steps of 20 ms simulated (~2000 physics steps each)
