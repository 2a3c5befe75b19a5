"""Train a stable-baselines3 agent on a wbc-bench env: ``wbc-bench train``.

::

    wbc-bench train --algo ppo --env wbc_bench/Stand-v0 --timesteps 100000 --seed 0
    wbc-bench train --algo residual_ppo --env wbc_bench/Push-v0 --timesteps 5000 --out out/train/res
    python -m wbc_bench.baselines.train --algo sac --env wbc_bench/Push-v0 --config my.yaml

What a run does (config: :mod:`wbc_bench.baselines.config`):

* training envs: ``gym.make(env, **env_kwargs)`` (residual configs:
  :func:`~wbc_bench.baselines.residual.make_residual_env`) in a ``Monitor``; ``n_envs`` of
  them in a ``SubprocVecEnv`` (a ``DummyVecEnv`` for one env or ``vec_env: dummy``), env
  ``i`` seeded ``seed + i``;
* observation (and reward) normalization with ``VecNormalize``, saved with the checkpoint;
* the SB3 algorithm with the config's hyperparameters, ``seed`` (python, numpy, torch and
  the action space), ``torch_threads`` learner threads, on the CPU;
* TensorBoard logs in ``<out>/tb`` (when tensorboard is installed), periodic checkpoints in
  ``<out>/checkpoints``, the PI evaluation callback
  (:class:`~wbc_bench.baselines.evaluation.EvalPIsCallback`, ``<out>/evaluations.json``)
  and a progress bar;
* the result ``<out>/model.zip``, ``<out>/vecnormalize.pkl`` and ``<out>/metadata.json``
  (algo, env, kwargs, observation keys, timesteps, wall time, hardware, versions, the
  resolved config, the final evaluation, sha256 of the files): a checkpoint for
  ``make_policy("sb3:<out>", env)``.

Determinism: the same config, seed, number of envs and library versions give identical
parameters (tested with a short run); a ``--max-minutes`` cap stops on wall time and is
therefore not reproducible (the metadata says when it triggered).

Long runs (millions of steps on a small machine) go in segments: ``--resume`` continues
the run in ``--out`` from its latest periodic checkpoint (``checkpoints/``: the model,
the VecNormalize statistics, SAC's replay buffer, and ``resume.json`` with the config, the
seed and the simulation-source digest it was trained on) up to ``--timesteps`` in total.
A resumed run refuses other sources, another seed or another training setup (the config
but for its budget and description), records each segment (steps, wall time, CPU time,
hardware) in the metadata, and is not bit-identical to an uninterrupted one (the training
envs restart their episodes, seeded ``seed + steps done``). Resuming a run that finished at
the budget returns it unchanged.
"""

from __future__ import annotations

import argparse
import functools
import json
import math
import os
import platform
import sys
import time
from importlib import metadata as _md
from pathlib import Path
from typing import Any, Sequence

import numpy as np

from wbc_bench.baselines.config import TrainConfig, load_config
from wbc_bench.scoring.results import sanitize
from wbc_bench.baselines.sb3_policy import META_FILE, METADATA_FORMAT, MODEL_FILE, VECNORM_FILE, file_sha256

__all__ = ["train", "make_env", "env_source_digest", "default_run_dir", "json_ready", "hardware_info", "add_train_parser", "main"]


#: JSON-ready copy of metadata (numpy -> Python, nan/inf -> None): the scoring results' sanitizer.
json_ready = sanitize


def hardware_info() -> dict[str, Any]:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    try:
        load = list(os.getloadavg())
    except OSError:
        load = None
    return {"cpu": cpu, "logical_cpus": os.cpu_count(), "platform": platform.platform(),
            "python": platform.python_version(), "loadavg_1_5_15": load}


def _versions() -> dict[str, str]:
    out = {}
    for p in ("wbc-bench", "stable_baselines3", "torch", "gymnasium", "mujoco", "numpy"):
        try:
            out[p] = _md.version(p)
        except _md.PackageNotFoundError:
            pass
    return out


def env_source_digest(env_id: str, residual: bool = False, env_kwargs: dict[str, Any] | None = None) -> dict[str, Any]:
    """sha256 over what defines the task an agent trains on: the env's registration (entry
    point and kwargs), its module and every ``wbc_bench`` module that runs
    (:func:`wbc_bench.sources.source_closure`: the env base class, scene, physics, robot builder and the
    library parts they import; not the package's registry of the other envs); for a
    residual agent also those of the residual wrapper and of MCB (``baselines.residual``,
    ``controllers.mcb``); for the category mixture (:mod:`wbc_bench.baselines.mixture`)
    also those of each env it draws from (``env_kwargs["env_ids"]``, else its default set),
    and their ids. Equal digests: the checkpoint was trained on the simulation code
    now installed; the working tree may hold uncommitted changes, hence a content digest
    rather than only the git commit."""
    import hashlib

    import gymnasium as gym

    import wbc_bench
    from wbc_bench.sources import source_closure

    entry = gym.spec(env_id).entry_point
    if not isinstance(entry, str):
        raise RuntimeError(f"env_source_digest: {env_id} has no module entry point ({entry!r})")
    roots = [entry.split(":")[0]] + (["wbc_bench.controllers.mcb", "wbc_bench.baselines.residual"] if residual else [])
    core = Path(wbc_bench.__file__).resolve().parent
    spec = gym.spec(env_id)
    h = hashlib.sha256(json.dumps({"id": env_id, "entry_point": entry, "kwargs": json_ready(spec.kwargs)},
                                  sort_keys=True).encode())
    if entry.split(":")[0] == "wbc_bench.baselines.mixture":
        from wbc_bench.baselines.mixture import BALANCE_ENV_IDS

        ids = list((env_kwargs or {}).get("env_ids") or spec.kwargs.get("env_ids") or BALANCE_ENV_IDS)
        roots += [gym.spec(i).entry_point.split(":")[0] for i in ids]
        h.update(json.dumps({"mixture_env_ids": ids}).encode())
    names = []
    for f in source_closure(roots, exclude=("wbc_bench", "wbc_bench.registration")):
        rel = f.relative_to(core if f.is_relative_to(core) else f.parents[1])
        h.update(rel.as_posix().encode())
        h.update(f.read_bytes())
        names.append(rel.as_posix())
    commit = None
    try:
        from wbc_bench.scoring.results import git_commit

        commit = git_commit()
    except ImportError:
        pass
    return {"sha256": h.hexdigest(), "files": names, "git_commit": commit}


def make_env(cfg: TrainConfig, rank: int = 0, seed: int = 0, monitor: bool = True) -> Any:
    """One training env of ``cfg`` (a ``Monitor`` around it), action space seeded ``seed + rank``."""
    import gymnasium as gym

    import wbc_bench  # noqa: F401

    if cfg.residual is not None:
        from wbc_bench.baselines.residual import make_residual_env

        env = make_residual_env(cfg.env, scale=cfg.residual.scale, agent_every=cfg.residual.agent_every,
                                mcb_kwargs=cfg.residual.mcb_kwargs, **cfg.env_kwargs)
    else:
        env = gym.make(cfg.env, **cfg.env_kwargs)
        if not isinstance(env.observation_space, gym.spaces.Box):
            from gymnasium.wrappers import FlattenObservation

            env = FlattenObservation(env)  # Dict keys in sorted order: use flat_obs=True instead
    env.action_space.seed(seed + rank)
    if monitor:
        from stable_baselines3.common.monitor import Monitor

        env = Monitor(env)
    return env


def _obs_keys(cfg: TrainConfig) -> tuple[tuple[str, ...], dict[str, Any]]:
    """Observation keys (training order) and the env's control facts, from one env instance."""
    env = make_env(cfg, monitor=False)
    try:
        u = env.unwrapped
        if cfg.residual is None and not u.cfg.flat_obs:
            keys = tuple(sorted(u.obs_keys))  # FlattenObservation order
        else:
            keys = tuple(u.obs_keys)
        facts = {"control": u.cfg.control, "frame_skip": u.frame_skip, "dt_agent": float(
            u.dt * (cfg.residual.agent_every if cfg.residual else 1)), "obs_dim": int(env.observation_space.shape[0]),
            "action_dim": int(env.action_space.shape[0]),
            "action_scale": [float(x) for x in u.action_scale]}
    finally:
        env.close()
    return keys, facts


def default_run_dir(cfg: TrainConfig, seed: int) -> Path:
    return Path("out") / "train" / f"{cfg.name}_{cfg.env.split('/')[-1]}_s{seed}"


def _wall_clock_callback(max_s: float) -> Any:
    from stable_baselines3.common.callbacks import BaseCallback

    class WallClockLimit(BaseCallback):
        """Stops training after ``max_s`` seconds of wall time."""

        def __init__(self) -> None:
            super().__init__()
            self.triggered = False
            self._t0 = 0.0

        def _on_training_start(self) -> None:
            self._t0 = time.perf_counter()

        def _on_step(self) -> bool:
            if time.perf_counter() - self._t0 > max_s:
                self.triggered = True
                return False
            return True

    return WallClockLimit()


RESUME_FILE = "resume.json"


def _cpu_seconds() -> float:
    """User + system CPU time of this process, s."""
    import resource

    a = resource.getrusage(resource.RUSAGE_SELF)
    return a.ru_utime + a.ru_stime


def _env_workers_cpu_seconds(venv: Any) -> float | None:
    """User + system CPU time of a SubprocVecEnv's worker processes so far, s (read from
    /proc while they run: SB3 starts them from a forkserver, so they are not this process'
    children and ``RUSAGE_CHILDREN`` never sees them); 0 for in-process envs, None where
    /proc cannot be read."""
    inner = venv
    while hasattr(inner, "venv"):  # VecNormalize and other wrappers
        inner = inner.venv
    procs = getattr(inner, "processes", None)
    if not procs:
        return 0.0
    tck = os.sysconf("SC_CLK_TCK")
    total = 0.0
    for p in procs:
        try:
            stat = Path(f"/proc/{p.pid}/stat").read_text()
        except OSError:
            return None
        rest = stat[stat.rfind(")") + 2:].split()  # fields 3...: utime and stime are fields 14, 15
        total += (int(rest[11]) + int(rest[12])) / tck
    return total


def _training_setup(config: dict[str, Any]) -> dict[str, Any]:
    """A config without what may change between the segments of one run: its budget
    (``n_timesteps``; ``--timesteps`` overrides it anyway) and its ``description``."""
    return {k: v for k, v in config.items() if k not in ("n_timesteps", "description", "source")}


def _resume_state(ckpt_dir: Path, cfg: TrainConfig, seed: int, env_src: dict[str, Any]) -> dict[str, Any]:
    """The latest checkpoint of a run to resume (its ``resume.json``), checked against this
    call's config, seed and simulation sources."""
    p = ckpt_dir / RESUME_FILE
    if not p.is_file():
        raise FileNotFoundError(f"--resume: no {p} (a run with periodic checkpoints, checkpoint_freq > 0, writes it)")
    st = json.loads(p.read_text())
    if _training_setup(st["config"]) != _training_setup(json_ready(cfg.to_dict())):
        raise ValueError(f"--resume: {p} was written with another config than {cfg.source} (other than in "
                         f"its budget n_timesteps or description)")
    if st["seed"] != seed:
        raise ValueError(f"--resume: the run's seed is {st['seed']}, not {seed}")
    if st["env_source"] != env_src["sha256"]:
        raise ValueError(f"--resume: the run was trained on other simulation sources ({st['env_source'][:12]}, "
                         f"now {env_src['sha256'][:12]}): start a new run")
    for k in ("model", "vecnormalize", "replay_buffer"):
        if st.get(k) and not (ckpt_dir / st[k]).is_file():
            raise FileNotFoundError(f"--resume: {ckpt_dir / st[k]} missing")
    return st


try:
    from stable_baselines3.common.callbacks import BaseCallback as _BaseCallback
except ImportError:  # pragma: no cover - the rl extra is required for training
    _BaseCallback = object  # type: ignore[misc,assignment]


class ResumableCheckpoint(_BaseCallback):  # type: ignore[misc]
    """Every ``every`` calls: the model, its VecNormalize statistics and (off-policy) the
    replay buffer into ``ckpt_dir``, then ``resume.json`` naming them (written last, so a
    run killed while saving resumes from the previous complete checkpoint); the older
    checkpoint's files are removed."""

    def __init__(self, every: int, ckpt_dir: Path, cfg: TrainConfig, seed: int, env_src: dict[str, Any],
                 segments: list[dict[str, Any]], segment: dict[str, Any]) -> None:
        super().__init__()
        self.every, self.dir, self.cfg, self.seed, self.env_src = every, Path(ckpt_dir), cfg, seed, env_src
        self.segments, self.segment, self.t0 = segments, segment, time.perf_counter()

    def _on_training_start(self) -> None:
        self.t0 = time.perf_counter()

    def _on_step(self) -> bool:
        if self.n_calls % self.every == 0:
            self.save()
        return True

    def save(self, final: dict[str, Any] | None = None) -> None:
        """A checkpoint now; ``final``: the record of the segment that ends here (else one
        of a segment that may still be killed, without its CPU time)."""
        d = self.dir
        d.mkdir(parents=True, exist_ok=True)
        n = int(self.num_timesteps)
        old = json.loads((d / RESUME_FILE).read_text()) if (d / RESUME_FILE).is_file() else {}
        names = {"model": f"model_{n}_steps.zip", "vecnormalize": f"model_vecnormalize_{n}_steps.pkl"}
        self.model.save(d / names["model"])
        self.model.get_vec_normalize_env().save(str(d / names["vecnormalize"]))
        if hasattr(self.model, "replay_buffer") and self.model.replay_buffer is not None:
            names["replay_buffer"] = f"model_replay_buffer_{n}_steps.pkl"
            self.model.save_replay_buffer(d / names["replay_buffer"])
        # a segment that ends here (the run killed later) has no complete CPU time: the
        # training envs' processes are still running
        seg = final if final is not None else {**self.segment, "end_timesteps": n,
                                               "learn_s": time.perf_counter() - self.t0,
                                               "eval_callback_s": None, "cpu_s": None}
        st = {"timesteps": n, **names, "seed": self.seed, "config": json_ready(self.cfg.to_dict()),
              "env_source": self.env_src["sha256"],
              "segments": list(self.segments) if final is not None else [*self.segments, seg],
              "written": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
        tmp = d / (RESUME_FILE + ".tmp")
        tmp.write_text(json.dumps(json_ready(st), indent=1) + "\n")
        os.replace(tmp, d / RESUME_FILE)
        for k in ("model", "vecnormalize", "replay_buffer"):
            if old.get(k) and old[k] != st.get(k):
                (d / old[k]).unlink(missing_ok=True)


def train(algo: str, env_id: str, *, timesteps: int | None = None, seed: int = 0, config: str | Path | None = None,
          out: str | Path | None = None, n_envs: int | None = None, progress: bool = True, verbose: int = 0,
          max_minutes: float | None = None, tensorboard: bool = True, eval_episodes: int | None = None,
          notes: str = "", resume: bool = False) -> Path:
    """Train and save a checkpoint; returns the run directory.

    Args:
        algo: config name: ``ppo``, ``sac``, ``residual_ppo`` (MCB + PPO residual), ...
        env_id: Gymnasium id (e.g. ``wbc_bench/Stand-v0``).
        timesteps: env steps (agent steps) to train; default the config's ``n_timesteps``.
        seed: master seed.
        config: a YAML file; default the shipped config of (algo, env).
        out: run directory (default ``out/train/<algo>_<Env>_s<seed>``).
        n_envs: override the config's number of training envs.
        progress: SB3's progress bar (tqdm + rich).
        verbose: SB3 verbosity.
        max_minutes: stop after this much wall time (not reproducible; recorded).
        tensorboard: write TensorBoard logs (if tensorboard is installed).
        eval_episodes: override the config's ``eval.n_episodes``.
        notes: free text stored in the metadata.
        resume: continue the run in ``out`` from its latest checkpoint (module docstring).
    """
    import importlib.util

    import torch as th
    from stable_baselines3 import PPO, SAC
    from stable_baselines3.common.callbacks import CallbackList
    from stable_baselines3.common.utils import set_random_seed
    from stable_baselines3.common.vec_env import DummyVecEnv, SubprocVecEnv, VecNormalize

    from wbc_bench.baselines.evaluation import EvalPIsCallback

    cfg = load_config(config, algo=algo, env_id=env_id)
    import wbc_bench  # noqa: F401  (registers the envs)

    if n_envs is not None:
        if cfg.algo == "sac" and n_envs != 1:
            raise ValueError(f"n_envs={n_envs}: the SAC baseline trains on 1 env")
        cfg.n_envs = int(n_envs)
    if eval_episodes is not None:
        cfg.eval.n_episodes = int(eval_episodes)
    total = int(timesteps if timesteps is not None else cfg.n_timesteps)
    if total < 1:
        raise ValueError(f"timesteps={total} must be >= 1")
    run = Path(out) if out is not None else default_run_dir(cfg, seed)
    run.mkdir(parents=True, exist_ok=True)
    t_start = time.perf_counter()
    hw0 = hardware_info()
    th.set_num_threads(cfg.torch_threads)
    set_random_seed(seed)
    obs_keys, facts = _obs_keys(cfg)
    env_src = env_source_digest(cfg.env, residual=cfg.residual is not None, env_kwargs=cfg.env_kwargs)
    ckpt_dir = run / "checkpoints"
    state = _resume_state(ckpt_dir, cfg, seed, env_src) if resume else None  # (refusals before any env starts)
    if state is not None and int(state["timesteps"]) >= total:
        done = json.loads((run / META_FILE).read_text()) if (run / META_FILE).is_file() else {}
        if done.get("timesteps") == int(state["timesteps"]) and (run / MODEL_FILE).is_file():
            return run  # finished at this budget: nothing to do (resuming is idempotent)
        raise ValueError(f"--resume: the run's checkpoint has {state['timesteps']} steps already, >= --timesteps {total}")
    fns = [functools.partial(make_env, cfg, i, seed) for i in range(cfg.n_envs)]
    if cfg.n_envs == 1 or cfg.vec_env == "dummy":
        venv = DummyVecEnv(fns)
    else:
        venv = SubprocVecEnv(fns)
    hp = dict(cfg.hyperparams)
    norm = {"gamma": hp.get("gamma", 0.99), **cfg.normalize}
    tb = None
    if tensorboard and importlib.util.find_spec("tensorboard") is not None:
        tb = str(run / "tb")
    cls = {"ppo": PPO, "sac": SAC}[cfg.algo]
    segments: list[dict[str, Any]] = [] if state is None else list(state["segments"])
    if state is None:
        venv = VecNormalize(venv, **norm)
        venv.seed(seed)
        model = cls("MlpPolicy", venv, seed=seed, device="cpu", verbose=verbose, tensorboard_log=tb,
                    policy_kwargs=cfg.sb3_policy_kwargs(), **hp)
    else:
        venv = VecNormalize.load(str(ckpt_dir / state["vecnormalize"]), venv)
        venv.seed(seed + int(state["timesteps"]))
        model = cls.load(ckpt_dir / state["model"], env=venv, device="cpu", tensorboard_log=tb)
        if state.get("replay_buffer"):
            model.load_replay_buffer(ckpt_dir / state["replay_buffer"])
        model.set_random_seed(seed + int(state["timesteps"]))
    steps0 = int(model.num_timesteps)
    if cfg.residual is not None:
        from wbc_bench.baselines.residual import resolved_mcb_kwargs

        residual = {"scale": cfg.residual.scale, "agent_every": cfg.residual.agent_every,
                    "mcb_kwargs": resolved_mcb_kwargs(cfg.residual.mcb_kwargs)}
    else:
        residual = None
    if cfg.eval.env is not None:  # another env than the training one: its kwargs alone
        eval_env_id, eval_kwargs = cfg.eval.env, dict(cfg.eval.env_kwargs)
    elif cfg.residual is not None:
        eval_env_id, eval_kwargs = cfg.env, {**cfg.env_kwargs, "control": "torque", **cfg.eval.env_kwargs}
    else:
        eval_env_id, eval_kwargs = cfg.env, {**cfg.env_kwargs, **cfg.eval.env_kwargs}
    eval_cb = EvalPIsCallback(eval_env_id, eval_kwargs, obs_keys, residual, cfg.eval.freq, cfg.eval.n_episodes,
                              cfg.eval.seed, log_path=run / "evaluations.json", verbose=verbose)
    if state is not None and (run / "evaluations.json").is_file():  # the curve goes on
        eval_cb.history = [h for h in json.loads((run / "evaluations.json").read_text()) if h["timesteps"] <= steps0]
    cbs: list[Any] = [eval_cb]
    seg = {"start_timesteps": steps0, "hardware": hw0, "started": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
    ckpt_cb = None
    if cfg.checkpoint_freq > 0:
        ckpt_cb = ResumableCheckpoint(max(cfg.checkpoint_freq // cfg.n_envs, 1), ckpt_dir, cfg, seed, env_src,
                                      segments, seg)
        cbs.append(ckpt_cb)
    wall_cb = None
    if max_minutes is not None:
        wall_cb = _wall_clock_callback(60.0 * float(max_minutes))
        cbs.append(wall_cb)
    t_learn, cpu0, wcpu0 = time.perf_counter(), _cpu_seconds(), _env_workers_cpu_seconds(venv)
    wcpu1 = None
    try:
        model.learn(total_timesteps=total - steps0, callback=CallbackList(cbs), progress_bar=progress,
                    tb_log_name="run", reset_num_timesteps=state is None)
        wcpu1 = _env_workers_cpu_seconds(venv)
    finally:
        learn_s = time.perf_counter() - t_learn
        venv.close()
    cpu_s = None if wcpu0 is None or wcpu1 is None else _cpu_seconds() - cpu0 + (wcpu1 - wcpu0)
    segments.append({**seg, "end_timesteps": int(model.num_timesteps), "learn_s": learn_s,
                     "cpu_s": cpu_s,  # this process and the training envs' worker processes
                     "eval_callback_s": float(sum(h["wall_s"] for h in eval_cb.history
                                                  if h["timesteps"] > steps0))})
    if ckpt_cb is not None:  # the end of this segment: a later --resume with a larger budget starts here
        ckpt_cb.save(segments[-1])
    model.save(run / MODEL_FILE)
    venv.save(str(run / VECNORM_FILE))
    final = eval_cb.history[-1] if eval_cb.history else None
    eval_s = float(sum(h["wall_s"] for h in eval_cb.history))
    learn_total = float(sum(g["learn_s"] for g in segments))
    meta = {
        "format": METADATA_FORMAT,
        "format_version": 1,
        "run": run.name,
        "algo": cfg.algo,
        "config_name": cfg.name,
        "description": cfg.description,
        "env_id": cfg.env,
        "env_kwargs": cfg.env_kwargs,
        "residual": residual,
        "obs_keys": list(obs_keys),
        **facts,
        "seed": seed,
        "n_envs": cfg.n_envs,
        "vec_env": "dummy" if (cfg.n_envs == 1 or cfg.vec_env == "dummy") else "subproc",
        "timesteps_requested": total,
        "timesteps": int(model.num_timesteps),
        "simulated_seconds": float(model.num_timesteps * facts["dt_agent"]),
        "stopped_by_wall_clock": bool(wall_cb.triggered) if wall_cb is not None else False,
        "max_minutes": max_minutes,
        "wall_time_s": {"learn": learn_total, "of_which_eval_callback": eval_s,
                        "total": time.perf_counter() - t_start if len(segments) == 1 else None},
        "env_steps_per_s": float(model.num_timesteps / max(learn_total - eval_s, 1e-9)),
        # CPU time of all processes (None when a killed segment's is unknown)
        "cpu_hours": (None if any(g.get("cpu_s") is None for g in segments)
                      else float(sum(g["cpu_s"] for g in segments) / 3600.0)),
        "segments": segments,
        "resumed": len(segments) > 1,
        "hardware": {**hw0, "loadavg_at_end": hardware_info()["loadavg_1_5_15"], "torch_threads": cfg.torch_threads,
                     "device": "cpu"},
        "versions": _versions(),
        "env_source": env_src,
        "config_file": cfg.source,
        "config": cfg.to_dict(),
        "final_eval": None if final is None else {"timesteps": final["timesteps"], "scorer": final["scorer"],
                                                  "eval_env_id": eval_env_id, "eval_env_kwargs": eval_kwargs,
                                                  "mean": final["mean"],
                                                  "seeds": [e["seed"] for e in final["episodes"]]},
        "notes": notes,
        "created": time.strftime("%Y-%m-%dT%H:%M:%S%z"),
        "files": {f: {"sha256": file_sha256(run / f), "bytes": (run / f).stat().st_size}
                  for f in (MODEL_FILE, VECNORM_FILE)},
    }
    (run / META_FILE).write_text(json.dumps(json_ready(meta), indent=1) + "\n")
    return run


def add_train_parser(sub: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """The ``train`` subcommand (used by :func:`wbc_bench.cli.main`)."""
    t = sub.add_parser("train", help="train a stable-baselines3 agent (PPO/SAC, or residual on top of MCB)")
    _train_args(t)
    t.set_defaults(fn=_cmd_train)
    return t


def _train_args(t: argparse.ArgumentParser) -> None:
    t.add_argument("--algo", required=True, help="ppo | sac | residual_ppo: the prefix of a config in baselines/configs/ (<algo>_<Env>.yaml, else <algo>_default.yaml)")
    t.add_argument("--env", required=True, help="environment id, e.g. wbc_bench/Stand-v0")
    t.add_argument("--timesteps", type=int, default=None, help="agent steps to train (default: the config's)")
    t.add_argument("--seed", type=int, default=0)
    t.add_argument("--config", default=None, help="YAML config (default baselines/configs/<algo>_<Env>.yaml)")
    t.add_argument("--out", default=None, help="run directory (default out/train/<algo>_<Env>_s<seed>)")
    t.add_argument("--n-envs", type=int, default=None, help="override the config's number of training envs")
    t.add_argument("--max-minutes", type=float, default=None, help="stop after this wall time (not reproducible)")
    t.add_argument("--eval-episodes", type=int, default=None, help="override the config's eval.n_episodes")
    t.add_argument("--notes", default="", help="free text stored in the checkpoint metadata")
    t.add_argument("--resume", action="store_true",
                   help="continue the run in --out (default out/train/<algo>_<Env>_s<seed>) from its latest "
                        "periodic checkpoint, up to --timesteps in total")
    t.add_argument("--verbose", type=int, default=0)
    t.add_argument("--no-progress", action="store_true", help="no progress bar")
    t.add_argument("--no-tensorboard", action="store_true")


def _cmd_train(a: argparse.Namespace) -> int:
    try:
        import stable_baselines3  # noqa: F401
    except ImportError:
        print("wbc-bench train: error: needs stable-baselines3 and torch: pip install 'wbc-bench[rl]'",
              file=sys.stderr)
        return 2
    run = train(a.algo, a.env, timesteps=a.timesteps, seed=a.seed, config=a.config, out=a.out, n_envs=a.n_envs,
                progress=not a.no_progress, verbose=a.verbose, max_minutes=a.max_minutes,
                tensorboard=not a.no_tensorboard, eval_episodes=a.eval_episodes, notes=a.notes, resume=a.resume)
    meta = json.loads((run / META_FILE).read_text())
    fe = (meta.get("final_eval") or {}).get("mean") or {}
    print(f"trained {meta['config_name']} on {meta['env_id']}: {meta['timesteps']} steps in "
          f"{meta['wall_time_s']['learn']:.0f} s; final eval: survival {fe.get('survival_time_s')} s, "
          f"fall rate {fe.get('fall_rate')}")
    print(f"checkpoint: {run}  (policy: sb3:{run})")
    return 0


def main(argv: Sequence[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m wbc_bench.baselines.train", description=__doc__.splitlines()[0])
    _train_args(p)
    return _cmd_train(p.parse_args(argv))


if __name__ == "__main__":
    sys.exit(main())
