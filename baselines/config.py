"""Training configs: one YAML file per (algo, env), validated on load.

``baselines/configs/<algo>_<EnvName>.yaml`` (e.g. ``ppo_Stand-v0.yaml``,
``residual_ppo_Push-v0.yaml``) is what ``wbc-bench train --algo ALGO --env ID`` uses; a
(algo, env) pair without its own file falls back to ``<algo>_default.yaml`` with the env
id substituted. Hyperparameters are data (rl-baselines3-zoo's ``hyperparams/*.yml``): the
comments in each file document every value. Schema (all keys but ``algo``/``env`` have
defaults)::

    algo: ppo                 # SB3 algorithm: ppo | sac
    env: wbc_bench/Stand-v0   # Gymnasium id
    description: ...          # one line, copied into the checkpoint metadata
    env_kwargs: {control: pd, flat_obs: true, info_level: minimal}
    residual: null            # or {scale: 0.1, agent_every: 20}: MCB + bounded torques
    n_envs: 4                 # parallel training envs
    vec_env: subproc          # subproc | dummy (dummy is used whenever n_envs == 1)
    n_timesteps: 100000       # default budget (``--timesteps`` overrides)
    normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0, clip_reward: 10.0}
    policy_kwargs: {net_arch: [256, 256], activation_fn: tanh, log_std_init: -1.0}
    hyperparams: {learning_rate: 3.0e-4, ...}   # keyword arguments of the SB3 class
    eval: {freq: 25000, n_episodes: 3, seed: 1000, env_kwargs: {episode_seconds: 5.0}}
                              # env: ID evaluates on another env than the training one (the
                              # category mixture: on a category env), with env_kwargs alone
    checkpoint_freq: 50000    # periodic checkpoints (0: none)
    torch_threads: 1          # torch intra-op threads of the learner

Errors are :class:`ConfigError` (a ``ValueError``) and name the file and the field.
"""

from __future__ import annotations

import copy
import inspect
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import yaml

__all__ = ["ConfigError", "TrainConfig", "ResidualConfig", "EvalConfig", "load_config", "config_path",
           "configs_dir", "available_configs", "ALGOS", "ACTIVATIONS"]

#: SB3 algorithms by config name.
ALGOS = ("ppo", "sac")
#: ``policy_kwargs.activation_fn`` names -> ``torch.nn`` class names.
ACTIVATIONS = {"tanh": "Tanh", "relu": "ReLU", "elu": "ELU", "leaky_relu": "LeakyReLU", "silu": "SiLU"}
_POLICY_KWARGS = {"net_arch", "activation_fn", "log_std_init", "ortho_init", "squash_output", "share_features_extractor",
                  "n_critics", "use_expln", "clip_mean"}
_TOP = {"algo", "env", "description", "env_kwargs", "residual", "n_envs", "vec_env", "n_timesteps", "normalize",
        "policy_kwargs", "hyperparams", "eval", "checkpoint_freq", "torch_threads"}
_NORMALIZE = {"norm_obs", "norm_reward", "clip_obs", "clip_reward", "gamma", "epsilon"}
#: SB3 constructor arguments that the trainer sets itself (not hyperparameters).
_RESERVED = {"self", "policy", "env", "tensorboard_log", "policy_kwargs", "verbose", "seed", "device",
             "_init_setup_model", "rollout_buffer_class", "replay_buffer_class", "action_noise"}


class ConfigError(ValueError):
    """A training config that does not follow the schema (the message names file and field)."""


@dataclass
class ResidualConfig:
    """Residual RL on top of MCB (:mod:`wbc_bench.baselines.residual`).

    Attributes:
        scale: bound of the residual torque as a fraction of tau_max (a = +-1 -> +-scale tau_max).
        agent_every: physics ticks (1 ms) per agent action; MCB runs every tick underneath.
        mcb_kwargs: constructor kwargs of the base controller (:class:`~wbc_bench.controllers.mcb.MCB`,
            e.g. ``{velocity_filter_hz: null}``); stored in the checkpoint, so that evaluation
            rebuilds the MCB the agent was trained on even after MCB's defaults change.
    """

    scale: float = 0.1
    agent_every: int = 20
    mcb_kwargs: dict[str, Any] = field(default_factory=dict)


@dataclass
class EvalConfig:
    """The evaluation callback (PIs of :mod:`wbc_bench.scoring` on fixed seeds).

    Attributes:
        freq: evaluate every ``freq`` env steps (summed over the training envs; 0: only at the end).
        n_episodes: episodes per evaluation, seeds ``seed .. seed + n_episodes - 1``.
        seed: first evaluation seed (kept apart from the training seeds).
        env_kwargs: overrides of the training env kwargs for evaluation (e.g. shorter
            episodes); ``info_level`` is always ``"full"`` (the scorer needs every key).
        env: the id of the evaluation env when it is not the training env (a training env
            that is no category env, e.g. ``wbc_bench/BalanceMixture-v0``); it is then
            created with ``env_kwargs`` alone (nothing taken from the training kwargs).
    """

    freq: int = 25_000
    n_episodes: int = 3
    seed: int = 1000
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    env: str | None = None


@dataclass
class TrainConfig:
    """One validated training config (see the module docstring for the file format)."""

    algo: str
    env: str
    description: str = ""
    env_kwargs: dict[str, Any] = field(default_factory=dict)
    residual: ResidualConfig | None = None
    n_envs: int = 1
    vec_env: str = "subproc"
    n_timesteps: int = 100_000
    normalize: dict[str, Any] = field(default_factory=lambda: {"norm_obs": True, "norm_reward": True})
    policy_kwargs: dict[str, Any] = field(default_factory=dict)
    hyperparams: dict[str, Any] = field(default_factory=dict)
    eval: EvalConfig = field(default_factory=EvalConfig)
    checkpoint_freq: int = 0
    torch_threads: int = 1
    source: str = "<dict>"

    @property
    def name(self) -> str:
        """``<algo>`` or ``residual_<algo>``: the prefix of config and run names."""
        return ("residual_" if self.residual is not None else "") + self.algo

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d.pop("source")
        return d

    def sb3_policy_kwargs(self) -> dict[str, Any]:
        """``policy_kwargs`` with ``activation_fn`` resolved to the ``torch.nn`` class."""
        import torch.nn as nn

        pk = copy.deepcopy(self.policy_kwargs)
        if "activation_fn" in pk:
            pk["activation_fn"] = getattr(nn, ACTIVATIONS[pk["activation_fn"]])
        return pk


def configs_dir() -> Path:
    return Path(__file__).resolve().parent / "configs"


def _env_name(env_id: str) -> str:
    return env_id.split("/")[-1]


def config_path(algo: str, env_id: str) -> Path:
    """The shipped config of (algo, env), else ``<algo>_default.yaml``."""
    d = configs_dir()
    p = d / f"{algo}_{_env_name(env_id)}.yaml"
    if p.is_file():
        return p
    p = d / f"{algo}_default.yaml"
    if p.is_file():
        return p
    raise ConfigError(f"no config for algo {algo!r} and env {env_id!r} in {d} (available: {available_configs()})")


def available_configs() -> list[str]:
    return sorted(p.stem for p in configs_dir().glob("*.yaml"))


def _err(src: str, fld: str, msg: str) -> ConfigError:
    return ConfigError(f"{src}: field {fld!r}: {msg}")


def _check_int(src: str, fld: str, v: Any, lo: int) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, float)) or int(v) != v or v < lo:
        raise _err(src, fld, f"{v!r} must be an integer >= {lo}")
    return int(v)


def _check_mapping(src: str, fld: str, v: Any) -> dict[str, Any]:
    if v is None:
        return {}
    if not isinstance(v, dict):
        raise _err(src, fld, f"must be a mapping, got {type(v).__name__}")
    return dict(v)


def _algo_params(algo: str) -> set[str]:
    from stable_baselines3 import PPO, SAC

    cls = {"ppo": PPO, "sac": SAC}[algo]
    return set(inspect.signature(cls.__init__).parameters) - _RESERVED


def _validate(raw: Any, src: str, env_id: str | None = None) -> TrainConfig:
    if not isinstance(raw, dict):
        raise ConfigError(f"{src}: a training config must be a mapping, got {type(raw).__name__}")
    unknown = sorted(set(raw) - _TOP)
    if unknown:
        raise _err(src, unknown[0], f"unknown key; valid: {sorted(_TOP)}")
    algo = raw.get("algo")
    if algo not in ALGOS:
        raise _err(src, "algo", f"{algo!r}; valid: {list(ALGOS)}")
    env = env_id if env_id is not None else raw.get("env")
    if not isinstance(env, str) or not env:
        raise _err(src, "env", f"{env!r} must be a Gymnasium id such as 'wbc_bench/Stand-v0'")
    cfg = TrainConfig(algo=algo, env=env, source=src)
    cfg.description = str(raw.get("description", ""))
    cfg.env_kwargs = _check_mapping(src, "env_kwargs", raw.get("env_kwargs"))
    res = raw.get("residual")
    if res is not None:
        res = _check_mapping(src, "residual", res)
        bad = sorted(set(res) - {"scale", "agent_every", "mcb_kwargs"})
        if bad:
            raise _err(src, f"residual.{bad[0]}", "unknown key; valid: ['agent_every', 'mcb_kwargs', 'scale']")
        if "mcb_kwargs" in res:
            res["mcb_kwargs"] = _check_mapping(src, "residual.mcb_kwargs", res["mcb_kwargs"])
        rc = ResidualConfig(**res)
        if isinstance(rc.scale, bool) or not isinstance(rc.scale, (int, float)) or not (0.0 < rc.scale <= 1.0):
            raise _err(src, "residual.scale", f"{rc.scale!r} must be in (0, 1] (fraction of tau_max)")
        rc.scale = float(rc.scale)
        rc.agent_every = _check_int(src, "residual.agent_every", rc.agent_every, 1)
        if cfg.env_kwargs.get("control", "torque") != "torque":
            raise _err(src, "env_kwargs.control", "residual RL runs MCB in torque mode: control must be 'torque'")
        cfg.residual = rc
    elif cfg.env_kwargs.get("control") not in (None, "torque", "pd"):
        raise _err(src, "env_kwargs.control", f"{cfg.env_kwargs.get('control')!r}; valid: 'torque', 'pd'")
    cfg.n_envs = _check_int(src, "n_envs", raw.get("n_envs", 1), 1)
    cfg.vec_env = raw.get("vec_env", "subproc")
    if cfg.vec_env not in ("subproc", "dummy"):
        raise _err(src, "vec_env", f"{cfg.vec_env!r}; valid: 'subproc', 'dummy'")
    if algo == "sac" and cfg.n_envs != 1:
        raise _err(src, "n_envs", f"{cfg.n_envs}: the SAC baseline trains on 1 env")
    cfg.n_timesteps = _check_int(src, "n_timesteps", raw.get("n_timesteps", 100_000), 1)
    norm = _check_mapping(src, "normalize", raw.get("normalize", cfg.normalize))
    bad = sorted(set(norm) - _NORMALIZE)
    if bad:
        raise _err(src, f"normalize.{bad[0]}", f"unknown key; valid: {sorted(_NORMALIZE)}")
    for k in ("norm_obs", "norm_reward"):
        if k in norm and not isinstance(norm[k], bool):
            raise _err(src, f"normalize.{k}", f"{norm[k]!r} must be true or false")
    for k in ("clip_obs", "clip_reward", "gamma", "epsilon"):
        if k in norm and (isinstance(norm[k], bool) or not isinstance(norm[k], (int, float)) or norm[k] <= 0):
            raise _err(src, f"normalize.{k}", f"{norm[k]!r} must be a positive number")
    cfg.normalize = norm
    pk = _check_mapping(src, "policy_kwargs", raw.get("policy_kwargs"))
    bad = sorted(set(pk) - _POLICY_KWARGS)
    if bad:
        raise _err(src, f"policy_kwargs.{bad[0]}", f"unknown key; valid: {sorted(_POLICY_KWARGS)}")
    if "activation_fn" in pk and pk["activation_fn"] not in ACTIVATIONS:
        raise _err(src, "policy_kwargs.activation_fn", f"{pk['activation_fn']!r}; valid: {sorted(ACTIVATIONS)}")
    if "net_arch" in pk:
        na = pk["net_arch"]
        layers = list(na.values()) if isinstance(na, dict) else [na]
        if isinstance(na, dict) and not set(na) <= {"pi", "vf", "qf"}:
            raise _err(src, "policy_kwargs.net_arch", f"keys {sorted(na)}; valid: 'pi', 'vf', 'qf'")
        for lay in layers:
            if not isinstance(lay, list) or not all(isinstance(n, int) and not isinstance(n, bool) and n > 0
                                                   for n in lay):
                raise _err(src, "policy_kwargs.net_arch", f"{na!r} must be a list of positive layer sizes "
                           "(or a mapping pi/vf/qf -> such lists)")
    cfg.policy_kwargs = pk
    hp = _check_mapping(src, "hyperparams", raw.get("hyperparams"))
    valid = _algo_params(algo)
    bad = sorted(set(hp) - valid)
    if bad:
        raise _err(src, f"hyperparams.{bad[0]}", f"not a {algo.upper()} hyperparameter; valid: {sorted(valid)}")
    for k, v in hp.items():
        if k == "train_freq" and isinstance(v, list):
            hp[k] = tuple(v)
        elif isinstance(v, str) and k not in ("ent_coef", "target_entropy", "train_freq"):
            raise _err(src, f"hyperparams.{k}", f"{v!r}: expected a number")
    for k in ("n_steps", "batch_size", "n_epochs", "buffer_size", "learning_starts", "gradient_steps"):
        if k in hp:
            lo = 0 if k == "learning_starts" else 1
            hp[k] = _check_int(src, f"hyperparams.{k}", hp[k], lo)
    if algo == "ppo" and "n_steps" in hp and "batch_size" in hp and (hp["n_steps"] * cfg.n_envs) % hp["batch_size"]:
        raise _err(src, "hyperparams.batch_size", f"{hp['batch_size']} must divide n_steps x n_envs = "
                   f"{hp['n_steps'] * cfg.n_envs} (PPO minibatches)")
    cfg.hyperparams = hp
    ev = _check_mapping(src, "eval", raw.get("eval"))
    bad = sorted(set(ev) - {"freq", "n_episodes", "seed", "env_kwargs", "env"})
    if bad:
        raise _err(src, f"eval.{bad[0]}", "unknown key; valid: ['env', 'env_kwargs', 'freq', 'n_episodes', 'seed']")
    eval_env = ev.get("env")
    if eval_env is not None and not (isinstance(eval_env, str) and "/" in eval_env):
        raise _err(src, "eval.env", f"expected a Gymnasium id like 'wbc_bench/Push-v0', got {eval_env!r}")
    cfg.eval = EvalConfig(
        freq=_check_int(src, "eval.freq", ev.get("freq", 25_000), 0),
        n_episodes=_check_int(src, "eval.n_episodes", ev.get("n_episodes", 3), 0),
        seed=_check_int(src, "eval.seed", ev.get("seed", 1000), 0),
        env_kwargs=_check_mapping(src, "eval.env_kwargs", ev.get("env_kwargs")), env=eval_env)
    cfg.checkpoint_freq = _check_int(src, "checkpoint_freq", raw.get("checkpoint_freq", 0), 0)
    cfg.torch_threads = _check_int(src, "torch_threads", raw.get("torch_threads", 1), 1)
    return cfg


def load_config(path: str | Path | None = None, *, algo: str | None = None, env_id: str | None = None) -> TrainConfig:
    """Load and validate a config file.

    Args:
        path: a YAML file; ``None``: the shipped config of (``algo``, ``env_id``).
        algo: config name (``ppo``, ``sac``, ``residual_ppo``, ...), needed without ``path``;
            with ``path`` it must agree with the file.
        env_id: overrides the file's ``env`` (e.g. a ``*_default.yaml`` config).
    """
    if path is None:
        if algo is None or env_id is None:
            raise ConfigError("load_config needs a path, or algo and env_id")
        path = config_path(algo, env_id)
    p = Path(path)
    try:
        raw = yaml.safe_load(p.read_text())
    except OSError as e:
        raise ConfigError(f"{p}: cannot read config: {e}") from e
    except yaml.YAMLError as e:
        raise ConfigError(f"{p}: not valid YAML: {e}") from e
    raw_env = raw.get("env") if isinstance(raw, dict) else None
    if raw_env == "<any>":  # a *_default.yaml config: the env comes from the caller
        if env_id is None:
            raise _err(str(p), "env", "this default config needs an env id (--env)")
        cfg = _validate(raw, str(p), env_id)
    else:
        cfg = _validate(raw, str(p))
        if env_id is not None and cfg.env != env_id:
            raise _err(str(p), "env", f"{cfg.env!r} but the env asked for is {env_id!r}")
    if algo is not None and cfg.name != algo:
        raise _err(str(p), "algo", f"config is for {cfg.name!r}, not {algo!r}")
    return cfg


#: Keys of an rl_zoo3 hyperparameter entry that are not SB3 constructor arguments.
_ZOO_HEADER = ("n_envs", "n_timesteps", "policy", "env_kwargs", "normalize", "policy_kwargs")


def rl_zoo3_env_id(cfg: TrainConfig) -> str:
    """The Gymnasium id rl_zoo3 trains ``cfg`` on: the config's env, or for a residual
    config its registered residual wrapper (``wbc_bench/Residual<Env>``)."""
    if cfg.residual is None:
        return cfg.env
    from wbc_bench.registration import RESIDUAL_ENVS

    ids = [rid for rid, (base, _) in RESIDUAL_ENVS.items() if base == cfg.env]
    if not ids:
        raise ConfigError(f"{cfg.source}: no registered residual env wraps {cfg.env!r} (rl_zoo3 needs an env id)")
    return ids[0]


def _py_literal(v: Any) -> str:
    """``v`` as Python source (rl_zoo3 ``eval``s the string forms of kwargs)."""
    if isinstance(v, dict):
        return "dict(" + ", ".join(f"{k}={_py_literal(x)}" for k, x in v.items()) + ")"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_py_literal(x) for x in v) + "]"
    return repr(v)


def rl_zoo3_hyperparams(cfg: TrainConfig) -> dict[str, Any]:
    """``cfg`` as one entry of an rl_zoo3 hyperparameter file (``hyperparams/<algo>.yml``
    format: ``{env_id: {n_envs, n_timesteps, policy, env_kwargs, normalize, policy_kwargs,
    <SB3 arguments>}}``), so that ``python -m rl_zoo3.train --algo ALGO --env ID
    --gym-packages wbc_bench --conf-file FILE`` trains with the same env, normalisation,
    network and hyperparameters as ``wbc-bench train``. The zoo keeps its own evaluation
    callback and vec env choice (``--vec-env subproc`` for the configs' subprocess envs);
    the PI evaluations, ``metadata.json`` and checkpoint layout are ``wbc-bench train``'s.
    A residual config maps to its residual env id, with ``scale``, ``agent_every`` and
    ``mcb_kwargs`` as env kwargs."""
    env_kwargs = dict(cfg.env_kwargs)
    if cfg.residual is not None:
        env_kwargs.pop("control", None)  # the residual env is torque mode by construction
        env_kwargs.update(scale=cfg.residual.scale, agent_every=cfg.residual.agent_every)
        if cfg.residual.mcb_kwargs:
            env_kwargs["mcb_kwargs"] = dict(cfg.residual.mcb_kwargs)
    pk = dict(cfg.policy_kwargs)
    act = pk.pop("activation_fn", None)
    pk_src = _py_literal(pk)
    if act is not None:  # rl_zoo3 evaluates the string in rl_zoo3.exp_manager, which imports torch as th
        pk_src = pk_src[:-1] + (", " if pk else "") + f"activation_fn=th.nn.{ACTIVATIONS[act]})"
    entry: dict[str, Any] = {
        "n_envs": cfg.n_envs,
        "n_timesteps": cfg.n_timesteps,
        "policy": "MlpPolicy",
        "env_kwargs": env_kwargs,
        "normalize": repr({k: v for k, v in cfg.normalize.items()}) if cfg.normalize else False,
        "policy_kwargs": pk_src,
    }
    entry.update(cfg.hyperparams)
    return {rl_zoo3_env_id(cfg): entry}
