"""Trained stable-baselines3 agents as wbc-bench policies: ``make_policy("sb3:PATH", env)``.

A checkpoint is a directory (written by :mod:`wbc_bench.baselines.train`)::

    model.zip          SB3 model (weights, optimizer state, hyperparameters)
    vecnormalize.pkl   observation normalization statistics (VecNormalize)
    metadata.json      algo, env id and kwargs, observation keys, residual settings,
                       training budget, wall time, hardware, versions, sha256 of the files

``PATH`` is the directory, its ``model.zip`` or its ``metadata.json``; a relative path
that does not exist is also looked up under the shipped ``baselines/checkpoints/``
(``sb3:ppo_Push-v0_s0``).

Trust. ``model.zip`` holds cloudpickled objects and ``vecnormalize.pkl`` is a pickle:
loading them can run arbitrary code. Without an explicit ``trust=True``
(``make_policy("sb3:..", env, trust=True)``, CLI ``--trust``) or the environment variable
``WBC_BENCH_TRUST_CHECKPOINTS=1`` (for runners that build policies in worker processes)
a checkpoint loads only if (:func:`verify_checkpoint`, before anything is unpickled):

* both pickles are trusted files (:func:`is_trusted_file`): in a git checkout of the
  repository (the directory that holds the ``baselines`` package and ``pyproject.toml``)
  the files tracked by git (``git ls-files``, run once per process) — not untracked or
  ignored ones such as ``out/`` or ``.venv/``; without git (an installed package, no
  ``git`` executable, or ``git`` failing) the files under the package's own
  ``checkpoints/`` directory. Paths are resolved first, so a symlink to a file elsewhere
  is judged by its target;
* its ``metadata.json`` records the sha256 of both (``files: {name: {sha256, bytes}}``,
  as :mod:`wbc_bench.baselines.train` writes it), so that they can be verified.

Otherwise :class:`UntrustedCheckpointError` is raised. Recorded sha256 digests are
always checked, with or without trust (:class:`CheckpointError` when a file differs).

Plain models. A zip that ``model.save()`` wrote (e.g. rl_zoo3's ``logs/ALGO/ENV_1/ENV.zip``)
with no ``metadata.json`` beside it is scored too (:func:`plain_model`): the algorithm,
the steps trained and the observation/action spaces are read from the zip's ``data`` JSON
before anything is unpickled (:func:`plain_model_info`); a flat ``Box`` model gets the
env's observation flattened in the env's key order (the ``flat_obs=True`` layout), a
``Dict`` model the env's entries of its keys; ``vecnormalize.pkl`` beside the zip or in
the folder named after it is used if present. Nothing records its files' digests, so a
plain model always needs trust; its control mode is not recorded either (evaluate it in
the mode it was trained in).

The policy maps the env's observation (dict or flat) to an action exactly as in training:
it picks the checkpoint's observation keys (so a ``privileged=True`` env still works),
flattens them in training order, normalizes with the saved statistics and calls
``model.predict(deterministic=True)``. A checkpoint trained in pd mode needs a pd-mode
env (``wbc-bench evaluate ... --env control=pd``) and says so otherwise; a residual
checkpoint runs MCB + the agent (:class:`~wbc_bench.baselines.residual.ResidualMCBPolicy`)
in the torque-mode env.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import pickle
import shutil
import subprocess
import warnings
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["SB3Policy", "AgentFunction", "UntrustedCheckpointError", "CheckpointError", "resolve_checkpoint",
           "repository_root", "is_trusted_file", "checkpoints_dir", "load_metadata", "file_sha256",
           "TRUST_ENV_VAR", "METADATA_FORMAT", "agent_provenance", "verify_checkpoint", "check_trust",
           "check_file_digests", "plain_model", "plain_model_info", "read_model_data", "verify_plain_model"]

TRUST_ENV_VAR = "WBC_BENCH_TRUST_CHECKPOINTS"
METADATA_FORMAT = "wbc-bench/sb3-checkpoint"
MODEL_FILE, VECNORM_FILE, META_FILE = "model.zip", "vecnormalize.pkl", "metadata.json"


class CheckpointError(ValueError):
    """A missing, incomplete or inconsistent checkpoint (the message names the path)."""


class UntrustedCheckpointError(CheckpointError):
    """A pickle-based checkpoint from outside the repository, loaded without ``trust=True``."""


def repository_root() -> Path:
    """The repository (or installed package) directory whose checkpoints load without trust."""
    pkg = Path(__file__).resolve().parent
    root = pkg.parent
    return root if (root / "pyproject.toml").is_file() else pkg


def checkpoints_dir() -> Path:
    """The shipped checkpoints, ``baselines/checkpoints``."""
    return Path(__file__).resolve().parent / "checkpoints"


def _git_tracked(root: Path) -> frozenset[str] | None:
    """The paths (relative, POSIX) that git tracks in the checkout ``root``, or ``None``
    when ``root`` is not the top of a git checkout or git is missing or fails."""
    if not (root / ".git").exists() or shutil.which("git") is None:
        return None
    env = {k: v for k, v in os.environ.items() if not k.startswith("GIT_")}
    try:
        top = subprocess.run(["git", "-C", str(root), "rev-parse", "--show-toplevel"], capture_output=True,
                             text=True, timeout=30, env=env)
        if top.returncode != 0 or Path(top.stdout.strip()).resolve() != root:
            return None
        r = subprocess.run(["git", "-C", str(root), "ls-files", "-z"], capture_output=True, timeout=60, env=env)
    except (OSError, subprocess.SubprocessError):
        return None
    if r.returncode != 0:
        return None
    return frozenset(x for x in r.stdout.decode("utf-8", "surrogateescape").split("\0") if x)


@functools.lru_cache(maxsize=None)
def _trust_rule() -> tuple[Path, frozenset[str] | None, Path]:
    """(repository root, its git-tracked files or None, the package's checkpoints
    directory), resolved; computed once per process."""
    root = repository_root().resolve()
    return root, _git_tracked(root), checkpoints_dir().resolve()


def is_trusted_file(path: str | Path) -> bool:
    """Whether ``path`` (symlinks resolved) loads without trust: a file tracked by git in
    the repository checkout, or, without git, a file under the package's checkpoints
    directory."""
    rp = Path(path).resolve()
    root, tracked, ckpts = _trust_rule()
    base = root if tracked is not None else ckpts
    try:
        rel = rp.relative_to(base)
    except ValueError:
        return False
    return rel.as_posix() in tracked if tracked is not None else rp.is_file()


def resolve_checkpoint(path: str | Path) -> Path:
    """The checkpoint directory of ``path`` (a directory, its model.zip or metadata.json)."""
    p = Path(path).expanduser()
    if not p.exists() and not p.is_absolute() and (checkpoints_dir() / p).exists():
        p = checkpoints_dir() / p
    if p.is_file() and p.name in (MODEL_FILE, META_FILE):
        p = p.parent
    if not p.is_dir():
        raise CheckpointError(f"sb3 checkpoint {str(path)!r}: no such directory (nor under {checkpoints_dir()})")
    missing = [f for f in (MODEL_FILE, VECNORM_FILE, META_FILE) if not (p / f).is_file()]
    if missing:
        raise CheckpointError(f"sb3 checkpoint {p}: missing {missing} (expected {MODEL_FILE}, {VECNORM_FILE}, "
                              f"{META_FILE})")
    return p


#: SB3 algorithms by the module of a model's policy class (read from its zip's ``data``
#: JSON, no unpickling); an actor-critic policy is PPO's or A2C's (``clip_range``: PPO)
_ALGO_OF_POLICY_MODULE = {"stable_baselines3.sac.policies": "sac", "stable_baselines3.td3.policies": "td3"}


def plain_model(path: str | Path) -> tuple[Path, Path | None] | None:
    """``(model zip, its VecNormalize statistics or None)`` when ``path`` is a plain SB3
    model (a ``.zip`` saved by ``model.save``, e.g. by ``rl_zoo3 train``) rather than a
    wbc-bench checkpoint (no ``metadata.json`` beside it); else None. The statistics are
    ``vecnormalize.pkl`` beside the zip or in the folder named after it (rl_zoo3's
    ``logs/ALGO/ENV_1/ENV.zip`` with ``logs/ALGO/ENV_1/ENV/vecnormalize.pkl``)."""
    p = Path(path).expanduser()
    if p.is_dir():
        if (p / META_FILE).is_file():
            return None
        zips = sorted(p.glob("*.zip"))
        if len(zips) != 1:
            return None
        p = zips[0]
    if not (p.is_file() and p.suffix == ".zip") or (p.parent / META_FILE).is_file():
        return None
    for vn in (p.parent / VECNORM_FILE, p.parent / p.stem / VECNORM_FILE):
        if vn.is_file():
            return p, vn
    return p, None


def read_model_data(zip_path: Path) -> dict[str, Any]:
    """The JSON ``data`` of an SB3 model zip (plain JSON: read without unpickling)."""
    import zipfile

    try:
        with zipfile.ZipFile(zip_path) as z:
            return json.loads(z.read("data"))
    except (OSError, KeyError, zipfile.BadZipFile, json.JSONDecodeError) as e:
        raise CheckpointError(f"{zip_path}: not a stable-baselines3 model zip ({e})") from e


def plain_model_info(zip_path: Path) -> dict[str, Any]:
    """What a plain model's zip says of itself: algorithm, steps trained, observation and
    action spaces (type and shape), read from its ``data`` JSON."""
    d = read_model_data(zip_path)
    module = str((d.get("policy_class") or {}).get("__module__", ""))
    algo = _ALGO_OF_POLICY_MODULE.get(module)
    if algo is None and module == "stable_baselines3.common.policies":
        algo = "ppo" if "clip_range" in d else "a2c"
    if algo is None:
        raise CheckpointError(f"{zip_path}: policy class from {module or '?'!r}: only stable-baselines3's PPO, A2C, "
                              "SAC and TD3 models can be scored")

    def space(key: str) -> dict[str, Any]:
        s = d.get(key) or {}
        kind = str(s.get(":type:", ""))
        shape = s.get("_shape")
        return {"type": kind.split("'")[1].rsplit(".", 1)[-1] if "'" in kind else kind,
                "shape": json.loads(shape) if isinstance(shape, str) else shape}

    return {"algo": algo, "timesteps": d.get("num_timesteps"), "observation_space": space("observation_space"),
            "action_space": space("action_space")}


def file_sha256(path: str | Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


@functools.lru_cache(maxsize=64)
def _sha256_of(path: str, size: int, mtime_ns: int, ino: int) -> str:
    return file_sha256(path)


def _cached_sha256(path: Path) -> str:
    """:func:`file_sha256`, cached per (path, size, mtime, inode)."""
    st = path.stat()
    return _sha256_of(str(path.resolve()), st.st_size, st.st_mtime_ns, st.st_ino)


def load_metadata(run: str | Path) -> dict[str, Any]:
    """Read and check ``metadata.json`` (plain JSON: safe without trust)."""
    p = Path(run) / META_FILE
    try:
        meta = json.loads(p.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise CheckpointError(f"{p}: cannot read checkpoint metadata: {e}") from e
    if not isinstance(meta, dict) or meta.get("format") != METADATA_FORMAT:
        raise CheckpointError(f"{p}: not a wbc-bench SB3 checkpoint (field 'format' is not {METADATA_FORMAT!r})")
    for k in ("algo", "env_id", "env_kwargs", "obs_keys", "control"):
        if k not in meta:
            raise CheckpointError(f"{p}: field {k!r} missing")
    return meta


def agent_provenance(path: str | Path, meta: dict[str, Any] | None = None) -> dict[str, Any]:
    """What a results file records of an ``sb3:`` agent (metadata only, no unpickling):
    the run, algorithm, training env and kwargs, seed, steps, library versions, the
    sha256 of its files, and whether the simulation sources it was trained on
    (``env_source``) are the ones installed now (``env_source_matches``). ``meta``: the
    run's metadata if already loaded (``path`` is then the resolved run directory). Its
    training cost: ``learn_wall_s`` (wall time of learning, all segments) and
    ``cpu_hours`` (CPU time of all its processes; None where unknown)."""
    from wbc_bench.baselines.train import env_source_digest

    plain = plain_model(path) if meta is None else None
    if plain is not None:
        return _plain_provenance(*plain)
    run = resolve_checkpoint(path) if meta is None else Path(path)
    meta = load_metadata(run) if meta is None else meta
    trained = (meta.get("env_source") or {}).get("sha256")
    now = env_source_digest(meta["env_id"], residual=meta.get("residual") is not None,
                            env_kwargs=meta.get("env_kwargs"))["sha256"]
    return {
        "run": run.name, "algo": meta["algo"], "env_id": meta["env_id"], "env_kwargs": meta["env_kwargs"],
        "seed": meta.get("seed"), "timesteps": meta.get("timesteps"), "versions": meta.get("versions"),
        "files": {f: d.get("sha256") for f, d in (meta.get("files") or {}).items()},
        "env_source": trained, "env_source_now": now, "env_source_matches": trained == now,
        "trained_at_commit": (meta.get("env_source") or {}).get("git_commit"),
        "learn_wall_s": (meta.get("wall_time_s") or {}).get("learn"), "cpu_hours": meta.get("cpu_hours"),
    }


def _plain_provenance(zip_path: Path, vecnorm: Path | None) -> dict[str, Any]:
    """:func:`agent_provenance` of a plain model: what its zip says (no training record)."""
    info = plain_model_info(zip_path)
    return {
        "run": zip_path.name, "algo": info["algo"], "env_id": None, "env_kwargs": None, "seed": None,
        "timesteps": info["timesteps"], "versions": None, "plain": True,
        "files": {MODEL_FILE: _cached_sha256(zip_path), VECNORM_FILE: _cached_sha256(vecnorm) if vecnorm else None},
        "env_source": None, "env_source_now": None, "env_source_matches": None, "trained_at_commit": None,
        "learn_wall_s": None, "cpu_hours": None,
    }


def _trusted(trust: bool | None) -> bool:
    if trust:
        return True
    return os.environ.get(TRUST_ENV_VAR, "").strip().lower() in ("1", "true", "yes")


_TRUST_HINT = ("loading them unpickles Python objects, which can run arbitrary code. Load it only if you trust "
               f"its source: trust=True (CLI: --trust) or {TRUST_ENV_VAR}=1")


def check_trust(run: Path, trust: bool | None) -> None:
    """Raise :class:`UntrustedCheckpointError` unless trusted or both pickles of ``run``
    are trusted files (:func:`is_trusted_file`)."""
    if _trusted(trust):
        return
    untrusted = [f for f in (MODEL_FILE, VECNORM_FILE) if not is_trusted_file(run / f)]
    if untrusted:
        root, tracked, ckpts = _trust_rule()
        where = (f"files tracked by git in the repository {root}" if tracked is not None
                 else f"the shipped checkpoints under {ckpts}")
        verb = "is" if len(untrusted) == 1 else "are"
        raise UntrustedCheckpointError(f"sb3 checkpoint {run}: {', '.join(untrusted)} {verb} not among {where}; "
                                       f"{_TRUST_HINT}")


def check_file_digests(run: Path, meta: dict[str, Any], trust: bool | None) -> None:
    """Compare the pickles' sha256 with the ones ``metadata.json`` records
    (:class:`CheckpointError` on a difference). A digest that is not recorded cannot be
    verified: :class:`UntrustedCheckpointError` unless trusted (then that file is not checked)."""
    files = meta.get("files")
    recorded = {f: files[f]["sha256"] for f in (MODEL_FILE, VECNORM_FILE)
                if isinstance(files, dict) and isinstance(files.get(f), dict)
                and isinstance(files[f].get("sha256"), str)}
    unverifiable = [f for f in (MODEL_FILE, VECNORM_FILE) if f not in recorded]
    if unverifiable and not _trusted(trust):
        what = ("has no field 'files'" if files is None else
                f"field 'files' records no sha256 of {', '.join(unverifiable)}")
        raise UntrustedCheckpointError(f"{run / META_FILE}: {what}, so the checkpoint's files cannot be verified; "
                                       f"{_TRUST_HINT}")
    for f, want in recorded.items():
        if _cached_sha256(run / f) != want:
            raise CheckpointError(f"{run / f}: sha256 differs from {META_FILE} (the file was replaced or corrupted)")


def verify_plain_model(path: str | Path, trust: bool | None = None) -> tuple[Path, Path | None, dict[str, Any]]:
    """Every check before unpickling a plain model (:func:`plain_model`): trust (always
    needed: nothing records its files' digests) and a readable zip. Returns (zip,
    statistics or None, :func:`plain_model_info`)."""
    plain = plain_model(path)
    if plain is None:
        raise CheckpointError(f"{path}: not a plain SB3 model zip")
    zip_path, vecnorm = plain
    if not _trusted(trust):
        raise UntrustedCheckpointError(f"sb3 model {zip_path}: a plain model (no {META_FILE}) records no sha256 "
                                       f"of its files, so they cannot be verified; {_TRUST_HINT}")
    return zip_path, vecnorm, plain_model_info(zip_path)


def verify_checkpoint(path: str | Path, trust: bool | None = None) -> tuple[Path, dict[str, Any]]:
    """Every check before unpickling a checkpoint: resolve it, read its metadata, the
    trust rule and the files' sha256. Returns (run directory, metadata)."""
    run = resolve_checkpoint(path)
    meta = load_metadata(run)
    check_trust(run, trust)
    check_file_digests(run, meta, trust)
    return run, meta


class AgentFunction:
    """obs -> agent action of an SB3 model with (frozen) VecNormalize statistics.

    Args:
        env: the wbc_bench env whose observations are passed in.
        model: an SB3 model.
        vecnorm: a ``VecNormalize`` (only its statistics are used) or ``None``.
        obs_keys: observation keys the model was trained on, in training order.
        deterministic: ``model.predict(deterministic=...)``.
    """

    def __init__(self, env: Any, model: Any, vecnorm: Any, obs_keys: tuple[str, ...], deterministic: bool = True,
                 as_dict: bool = False):
        self.env = env
        self.model = model
        self.vecnorm = vecnorm
        self.obs_keys = tuple(obs_keys)
        self.deterministic = deterministic
        self.as_dict = bool(as_dict)  # the model observes a Dict of these keys (MultiInputPolicy)
        # the dtype the model was trained on: a float64 observation is cast as the training env cast it
        space = getattr(model, "observation_space", None)
        if as_dict:
            self._dtypes = {k: space.spaces[k].dtype if space is not None else np.dtype(np.float64)
                            for k in self.obs_keys}
        else:
            self._dtype = np.dtype(getattr(space, "dtype", None) or np.float64)

    def __call__(self, obs: Any) -> np.ndarray:
        from wbc_bench.baselines.residual import flatten_obs

        if self.as_dict:
            d = self.env.unwrapped.obs_as_dict(obs)
            x: Any = {k: np.asarray(d[k], dtype=np.float64).astype(self._dtypes[k])[None] for k in self.obs_keys}
        else:
            x = flatten_obs(self.env, obs, self.obs_keys).astype(self._dtype)[None]
        if self.vecnorm is not None:
            x = self.vecnorm.normalize_obs(x)
        a, _ = self.model.predict(x, deterministic=self.deterministic)
        return np.asarray(a[0], dtype=np.float64)


def _load_vecnormalize(path: Path) -> Any:
    with open(path, "rb") as f:
        vn = pickle.load(f)  # trust checked by the caller
    from stable_baselines3.common.vec_env import VecNormalize

    if not isinstance(vn, VecNormalize):
        raise CheckpointError(f"{path}: not a VecNormalize ({type(vn).__name__})")
    vn.training = False
    vn.norm_reward = False
    return vn


class SB3Policy:
    """A trained SB3 checkpoint as a policy: callable obs -> action with ``reset()``.

    Args:
        env: the wbc_bench env to act in (wrapped or not).
        path: the checkpoint (see the module docstring).
        trust: allow loading a checkpoint that is not a trusted file or whose files'
            sha256 are not recorded (it can run code; see the module docstring).
        deterministic: deterministic actions (the mean of the Gaussian for PPO/SAC).
        check_env: refuse an env whose control mode or observation does not match.
    """

    def __init__(self, env: Any, path: str | Path, trust: bool = False, deterministic: bool = True,
                 check_env: bool = True) -> None:
        if plain_model(path) is not None:
            self._init_plain(env, path, trust, deterministic)
            return
        run, meta = verify_checkpoint(path, trust)
        self.path = run
        self.metadata = meta
        self.env = env
        u = env.unwrapped
        residual = meta.get("residual")
        if check_env:
            self._check_env(u, meta, residual)
        self.provenance = agent_provenance(run, meta)
        if not self.provenance["env_source_matches"]:
            warnings.warn(f"sb3 checkpoint {run.name}: trained on other simulation sources than the installed ones "
                          f"({', '.join((meta.get('env_source') or {}).get('files', []))} at commit "
                          f"{str(self.provenance['trained_at_commit'])[:10]}): its scores measure it on physics it "
                          "was not trained on", stacklevel=2)
        from stable_baselines3 import PPO, SAC

        algo = {"ppo": PPO, "sac": SAC}.get(meta["algo"])
        if algo is None:
            raise CheckpointError(f"{run / META_FILE}: unknown algo {meta['algo']!r}")
        self.model = algo.load(run / MODEL_FILE, device="cpu")
        self.vecnorm = _load_vecnormalize(run / VECNORM_FILE)
        self.agent = AgentFunction(env, self.model, self.vecnorm, tuple(meta["obs_keys"]), deterministic)
        n_obs = self.model.observation_space.shape[0]
        n_in = sum(u._obs_sizes[k] for k in meta["obs_keys"])
        if n_obs != n_in:
            raise CheckpointError(f"{run}: the model expects {n_obs} observation values, the env's keys "
                                  f"{meta['obs_keys']} give {n_in}")
        if residual is not None:
            from wbc_bench.baselines.residual import ResidualMCBPolicy

            if "mcb_kwargs" not in residual:
                warnings.warn(f"sb3 checkpoint {run.name}: its metadata does not say how its base MCB was "
                              "configured (no residual.mcb_kwargs); using MCB's current defaults", stacklevel=2)
            self._impl: Any = ResidualMCBPolicy(env, self.agent, scale=residual["scale"],
                                                agent_every=residual["agent_every"],
                                                mcb_kwargs=residual.get("mcb_kwargs"))
        else:
            self._impl = self.agent

    def _init_plain(self, env: Any, path: str | Path, trust: bool, deterministic: bool) -> None:
        """A plain model (see the module docstring): conventions from its zip and the env."""
        zip_path, vecnorm, info = verify_plain_model(path, trust)
        u = env.unwrapped
        act_space = info["action_space"]
        if list(act_space.get("shape") or []) != list(env.action_space.shape):
            raise CheckpointError(f"{zip_path}: the model acts in a {act_space.get('type')} of shape "
                                  f"{act_space.get('shape')}, this env's actions are {tuple(env.action_space.shape)}")
        import stable_baselines3 as sb3
        from gymnasium import spaces

        self.path, self.metadata = zip_path, None
        self.provenance = _plain_provenance(zip_path, vecnorm)
        algo = {"ppo": sb3.PPO, "a2c": sb3.A2C, "sac": sb3.SAC, "td3": sb3.TD3}[info["algo"]]
        self.model = algo.load(zip_path, device="cpu")
        ms = self.model.observation_space
        if isinstance(ms, spaces.Dict):
            keys = tuple(ms.spaces)
            bad = [k for k in keys if k not in u.obs_keys or ms.spaces[k].shape != (u._obs_sizes[k],)]
            if bad:
                raise CheckpointError(f"{zip_path}: the model observes {bad} with shapes "
                                      f"{[ms.spaces[k].shape for k in bad]}, which this env does not provide as such "
                                      f"(it has {dict((k, u._obs_sizes[k]) for k in u.obs_keys)})")
        elif isinstance(ms, spaces.Box) and len(ms.shape) == 1:
            keys = tuple(u.obs_keys)
            n_in = sum(u._obs_sizes[k] for k in keys)
            if ms.shape[0] != n_in:
                raise CheckpointError(f"{zip_path}: the model expects {ms.shape[0]} observation values, this env gives "
                                      f"{n_in} ({', '.join(f'{k} {u._obs_sizes[k]}' for k in keys)}): it was trained "
                                      "on another env or observation set")
        else:
            raise CheckpointError(f"{zip_path}: observation space {ms} (a flat Box or a Dict is needed)")
        if not np.array_equal(self.model.action_space.low, env.action_space.low) or \
                not np.array_equal(self.model.action_space.high, env.action_space.high):
            raise CheckpointError(f"{zip_path}: the model's action bounds differ from this env's")
        self.vecnorm = _load_vecnormalize(vecnorm) if vecnorm is not None else None
        self.agent = AgentFunction(env, self.model, self.vecnorm, keys, deterministic,
                                   as_dict=isinstance(ms, spaces.Dict))
        self._impl = self.agent

    @staticmethod
    def _check_env(u: Any, meta: dict[str, Any], residual: dict[str, Any] | None) -> None:
        ctl, fs = u.cfg.control, u.frame_skip
        want_ctl = "torque" if residual is not None else meta["control"]
        want_fs = 1 if residual is not None else meta.get("frame_skip", fs)
        if ctl != want_ctl or fs != want_fs:
            hint = " (wbc-bench evaluate ... --env control=pd)" if want_ctl == "pd" else ""
            raise CheckpointError(
                f"sb3 checkpoint {meta.get('run', '')!s} was trained with control={want_ctl!r}, frame_skip={want_fs}"
                f"{' (MCB + residual at 1 kHz)' if residual is not None else ''}; this env has control={ctl!r}, "
                f"frame_skip={fs}: create the env with control={want_ctl!r}{hint}")
        if residual is None and want_ctl == "pd":  # what a = 1 commands must be what it was trained on
            trained = meta.get("action_scale")
            if trained is None:
                raise CheckpointError(f"sb3 checkpoint {meta.get('run', '')!s}: metadata has no 'action_scale' (the "
                                      "pd-mode joint-target offsets per unit action it was trained with); retrain it")
            now = u.action_scale
            if len(trained) != now.shape[0] or not np.allclose(trained, now, rtol=1e-9, atol=0.0):
                raise CheckpointError(
                    f"sb3 checkpoint {meta.get('run', '')!s} was trained with pd action scales "
                    f"{np.round(trained, 4).tolist()} rad, this env has {np.round(now, 4).tolist()}: create the env "
                    "with the training env's pd_action_scale / pd_kp (see its metadata env_kwargs)")
        missing = [k for k in meta["obs_keys"] if k not in u.obs_keys]
        if missing:
            raise CheckpointError(f"the checkpoint observes {missing}, which this env does not provide "
                                  f"(it has {list(u.obs_keys)}); e.g. create it with privileged=True")

    def reset(self) -> None:
        if hasattr(self._impl, "reset"):
            self._impl.reset()

    def __call__(self, obs: Any) -> np.ndarray:
        return self._impl(obs)
