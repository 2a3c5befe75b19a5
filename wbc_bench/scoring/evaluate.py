"""Run a policy on an evaluation protocol and write one results JSON (resumable).

::

    wbc-bench evaluate --policy mcb --protocol quick --workers 2 --out results/mcb.json
    wbc-bench evaluate --policy pkg.mod:Agent --protocol full --backend ray --address auto

Each episode (ladder level x seed) is one task: a worker builds the env (wrapped in
:class:`~wbc_bench.scoring.wrapper.ScoreWrapper`) and a fresh policy, resets with the
episode's seed, runs until terminated or truncated and returns the PIs of the final
``info``. Backends: ``local`` (the calling process plus ``workers - 1`` processes of a
``multiprocessing`` pool with the spawn context; in-process only for one worker) and ``ray`` (a real Ray runtime: ``ray.init()`` locally with ``workers``
CPUs, or ``--address`` of a running cluster whose nodes have wbc-bench installed). The
per-episode numbers do not depend on the backend or the worker count.

Files: the results file is written once, atomically, when every episode is done. After
each finished episode the checkpoint ``<out>.ckpt`` (same schema, ``"complete": false``)
is rewritten atomically, so killing the evaluation leaves at most the checkpoint, never a
partial results file, and re-running the same command resumes: finished episodes are
skipped. A results or checkpoint file of another policy/protocol, or a corrupt one, is an
error naming the file (:class:`~wbc_bench.scoring.results.ResultsError`).
"""

from __future__ import annotations

import importlib
import io
import math
import os
import random
import re
import sys
import time
from pathlib import Path
from typing import Any, Iterator, Sequence

import numpy as np

from wbc_bench.scoring.aggregate import aggregate
from wbc_bench.scoring.protocol import Protocol, load_protocol
from wbc_bench.scoring.results import (SCHEMA, SCHEMA_VERSION, ResultsError, atomic_write_json, check_header,
                                       git_commit, now_iso, package_versions, platform_info, read_results,
                                       source_hash)

__all__ = ["evaluate", "run_episode_task", "default_out", "policy_slug", "ENV_OVERRIDE_KEYS", "checkpoint_path"]

#: Env kwargs a user may override for all episodes (the agent's interface, not the task).
ENV_OVERRIDE_KEYS = ("control", "frame_skip", "flat_obs", "privileged")
_THREAD_VARS = ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")


def policy_slug(policy: str) -> str:
    return re.sub(r"[^A-Za-z0-9_-]+", "_", policy).strip("_")


def default_out(policy: str, protocol_name: str) -> Path:
    return Path("out") / "eval" / f"{policy_slug(policy)}_{protocol_name}.json"


def checkpoint_path(out: str | Path) -> Path:
    out = Path(out)
    return out.with_name(out.name + ".ckpt")


def _check_policy(policy: str) -> None:
    from wbc_bench.controllers import POLICIES

    if policy in POLICIES:
        return
    if policy.startswith("sb3:"):  # a stable-baselines3 checkpoint (wbc_bench.baselines)
        from wbc_bench.baselines.sb3_policy import resolve_checkpoint

        try:
            resolve_checkpoint(policy[4:])
        except Exception as e:  # noqa: BLE001 - report any loading problem by name
            raise ValueError(f"cannot load policy {policy!r}: {e}") from e
        return
    mod, _, cls = policy.partition(":")
    if not cls:
        raise ValueError(f"unknown policy {policy!r}; registered: {sorted(POLICIES)} (or give 'module:Class')")
    try:
        getattr(importlib.import_module(mod), cls)
    except (ImportError, AttributeError) as e:
        raise ValueError(f"cannot load policy {policy!r}: {e}") from e


def _check_agent(path: Path, data: dict[str, Any], agent: dict[str, Any] | None) -> None:
    """Refuse to resume results of an sb3 agent whose checkpoint files changed since."""
    old = (data.get("agent") or {}).get("files")
    if agent is not None and old is not None and old != agent["files"]:
        raise ResultsError(f"{path}: foreign results file: the checkpoint's files changed since it was written "
                           "(retrained at the same path?); choose another --out or delete it")


def _traj_name(task: dict[str, Any]) -> str:
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", f"{task['category']}__{task['level']}__seed{task['seed']}") + ".npz"


def _save_npz(path: Path, arrays: dict[str, np.ndarray]) -> None:
    buf = io.BytesIO()
    np.savez_compressed(buf, **arrays)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    with open(tmp, "wb") as f:  # open(): mode 0666 & ~umask
        f.write(buf.getvalue())
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def run_episode_task(task: dict[str, Any], policy: str, env_overrides: dict[str, Any] | None = None,
                     traj_dir: str | None = None) -> dict[str, Any]:
    """Run one episode (a :meth:`EpisodeTask.to_dict`) and return its record with ``pis``."""
    import gymnasium as gym

    import wbc_bench  # noqa: F401  (registers the envs)
    from wbc_bench.controllers import make_policy
    from wbc_bench.robot import JOINTS, NECK_JOINTS
    from wbc_bench.scoring.wrapper import ScoreWrapper

    t0 = time.perf_counter()
    seed = int(task["seed"])
    random.seed(seed)
    np.random.seed(seed)
    if "torch" in sys.modules:
        sys.modules["torch"].manual_seed(seed)
    kw = {**task["env_kwargs"], **(env_overrides or {})}
    env = ScoreWrapper(gym.make(task["env"], **kw), settle_s=float(task.get("settle_s", 0.2)),
                       keep_trajectory=traj_dir is not None)
    try:
        pol = make_policy(policy, env)
        obs, _ = env.reset(seed=seed)
        pol.reset()
        while True:
            obs, _, term, trunc, info = env.step(pol(obs))
            if term or trunc:
                break
        rec = dict(task)
        rec["pis"] = {k: float(v) for k, v in info["pis"].items()}
        pert = {k: float(v) for k, v in info["perturbation"].items()}
        if not all(math.isnan(v) for v in pert.values()):
            rec["perturbation"] = pert  # BenchBalance's description of the push (export-eurobench)
        rec["trajectory"] = None
        if traj_dir is not None:
            tr = dict(env.last_trajectory or {})
            tr["joint_names"] = np.array([j.name for j in JOINTS] + [n for n, _, _ in NECK_JOINTS])
            tr["dt"] = np.array(env.unwrapped.dt)
            name = _traj_name(task)
            _save_npz(Path(traj_dir) / name, tr)
            rec["trajectory"] = name
    finally:
        env.close()
    rec["wall_s"] = time.perf_counter() - t0
    return rec


def _run_star(args: tuple) -> dict[str, Any]:
    return run_episode_task(*args)


def _limit_threads() -> None:
    for v in _THREAD_VARS:
        os.environ.setdefault(v, "1")


def _local_backend(tasks: list[dict], policy: str, overrides: dict, traj_dir: str | None,
                   workers: int) -> Iterator[dict[str, Any]]:
    """Run ``tasks`` on ``workers`` cores: this process plus ``workers - 1`` spawned processes.

    The parent works too (in a thread; its main thread only collects results), so it
    starts on the first episode while the spawned workers import MuJoCo/Pinocchio. Every
    task is taken from one queue by whichever worker is free; results come in the order
    they finish.
    """
    if workers <= 1 or len(tasks) <= 1:
        for t in tasks:
            yield run_episode_task(t, policy, overrides, traj_dir)
        return
    import collections
    import multiprocessing as mp
    import queue
    import threading

    _limit_threads()  # inherited by the spawned workers: one BLAS thread per worker
    todo = collections.deque(tasks)
    lock = threading.Lock()
    stop = threading.Event()
    results: queue.Queue = queue.Queue()

    def take() -> dict | None:
        with lock:
            return todo.popleft() if todo and not stop.is_set() else None

    def in_process() -> None:
        while (t := take()) is not None:
            try:
                results.put((True, run_episode_task(t, policy, overrides, traj_dir)))
            except BaseException as e:  # noqa: BLE001  (re-raised by the collector)
                results.put((False, e))
                return

    ctx = mp.get_context("spawn")
    with ctx.Pool(min(workers - 1, len(tasks) - 1)) as pool:
        def submit() -> None:
            t = take()
            if t is not None:
                pool.apply_async(run_episode_task, (t, policy, overrides, traj_dir), callback=done,
                                 error_callback=lambda e: results.put((False, e)))

        def done(rec: dict) -> None:
            results.put((True, rec))
            submit()

        for _ in range(min(workers - 1, len(tasks) - 1)):
            submit()
        th = threading.Thread(target=in_process, name="wbc-bench-episode", daemon=True)
        th.start()
        try:
            for _ in range(len(tasks)):
                ok, val = results.get()
                if not ok:
                    raise val
                yield val
        finally:
            stop.set()


def _ray_backend(tasks: list[dict], policy: str, overrides: dict, traj_dir: str | None, workers: int,
                 address: str | None) -> Iterator[dict[str, Any]]:
    try:
        import ray
    except ImportError as e:
        raise ValueError("the ray backend needs Ray: pip install 'wbc-bench[ray]'") from e
    started = False
    if not ray.is_initialized():
        env_vars = {v: os.environ.get(v, "1") for v in _THREAD_VARS}
        if os.environ.get("WBC_BENCH_TRUST_CHECKPOINTS"):  # --trust reaches the Ray workers too
            env_vars["WBC_BENCH_TRUST_CHECKPOINTS"] = os.environ["WBC_BENCH_TRUST_CHECKPOINTS"]
        if address:
            ray.init(address=address, runtime_env={"env_vars": env_vars}, log_to_driver=False)
        else:
            ray.init(num_cpus=max(1, workers), include_dashboard=False, runtime_env={"env_vars": env_vars},
                     log_to_driver=False)
        started = True
    try:
        remote = ray.remote(num_cpus=1, max_retries=0)(run_episode_task)
        pending = [remote.remote(t, policy, overrides, traj_dir) for t in tasks]
        while pending:
            done, pending = ray.wait(pending, num_returns=1)
            yield ray.get(done[0])
    finally:
        if started:
            ray.shutdown()


def _doc(policy: str, proto: Protocol, overrides: dict, episodes: list[dict], prov: dict[str, Any],
         complete: bool, traj_dir: str | None, agent: dict[str, Any] | None = None) -> dict[str, Any]:
    doc = {
        "schema": SCHEMA,
        "schema_version": SCHEMA_VERSION,
        "complete": complete,
        "policy": policy,
        "env_overrides": overrides,
        "protocol": proto.to_dict(),
        "provenance": prov,
        "trajectories_dir": traj_dir,
        "episodes": episodes,
    }
    if agent is not None:
        doc["agent"] = agent
    if complete:
        doc["aggregates"] = aggregate(doc["protocol"], episodes)
    return doc


def _clean_tmp(path: Path) -> None:
    for p in path.parent.glob(f".{path.name}.*.tmp"):
        try:
            p.unlink()
        except OSError:
            pass


def evaluate(policy: str, protocol: str | Path | Protocol, *, workers: int = 1, backend: str = "local",
             address: str | None = None, out: str | Path | None = None, save_trajectories: str | Path | None = None,
             env_overrides: dict[str, Any] | None = None, progress: bool = True,
             max_episodes: int | None = None) -> dict[str, Any]:
    """Evaluate ``policy`` on ``protocol``; returns the results document (also written to ``out``).

    Args:
        policy: a registered policy name or ``module:Class``.
        protocol: a protocol name, a path or a loaded :class:`Protocol`.
        workers: parallel episodes (local processes or Ray CPUs).
        backend: ``"local"`` or ``"ray"``.
        address: Ray cluster address (``ray`` backend; default: start a local runtime).
        out: results file (default ``out/eval/<policy>_<protocol>.json``).
        save_trajectories: directory for one compressed ``.npz`` per episode (for
            ``wbc-bench export-eurobench``).
        env_overrides: env kwargs applied to every episode, keys of
            :data:`ENV_OVERRIDE_KEYS` (e.g. ``{"control": "pd"}`` for pd-mode agents).
        progress: show a progress bar (stderr).
        max_episodes: stop after this many new episodes (leaves a checkpoint; testing).
    """
    if backend not in ("local", "ray"):
        raise ValueError(f"backend={backend!r}; valid: 'local', 'ray'")
    if workers < 1:
        raise ValueError(f"workers={workers} must be >= 1")
    overrides = dict(env_overrides or {})
    bad = sorted(set(overrides) - set(ENV_OVERRIDE_KEYS))
    if bad:
        raise ValueError(f"env override(s) {bad} not allowed; valid: {list(ENV_OVERRIDE_KEYS)} (they would change the task)")
    _check_policy(policy)
    proto = protocol if isinstance(protocol, Protocol) else load_protocol(protocol)
    out = Path(out) if out is not None else default_out(policy, proto.name)
    ckpt = checkpoint_path(out)
    traj_dir = None
    if save_trajectories is not None:
        tdir = Path(save_trajectories)
        tdir.mkdir(parents=True, exist_ok=True)
        traj_dir = str(tdir.resolve())
    keys = [t.key for t in proto.episodes]
    agent = None
    if policy.startswith("sb3:"):  # what the results record of the agent (sb3_policy.agent_provenance)
        from wbc_bench.baselines.sb3_policy import agent_provenance

        agent = agent_provenance(policy[4:])
    if out.exists():
        data = read_results(out)
        check_header(out, data, policy, proto.hash, overrides)
        _check_agent(out, data, agent)
        if sorted(e["key"] for e in data["episodes"]) != sorted(keys):
            raise ResultsError(f"{out}: corrupt results file (its episodes do not match protocol {proto.name!r})")
        if progress:
            print(f"evaluate: {out} is complete ({len(keys)} episodes of {proto.name!r}); nothing to run "
                  "(delete it to re-evaluate)", file=sys.stderr)
        if data["provenance"].get("source_hash") != source_hash():
            print(f"evaluate: warning: {out} was computed by other wbc-bench sources (source_hash differs); "
                  "delete it to score the code as it is", file=sys.stderr)
        return data
    _clean_tmp(out)
    _clean_tmp(ckpt)
    finished: dict[str, dict] = {}
    prov = {"versions": package_versions(("ray",) if backend == "ray" else ()), **platform_info(),
            "git_commit": git_commit(), "source_hash": source_hash(), "created": now_iso()}
    if ckpt.exists():
        data = read_results(ckpt, require_complete=False)
        check_header(ckpt, data, policy, proto.hash, overrides)
        _check_agent(ckpt, data, agent)
        unknown = sorted({e["key"] for e in data["episodes"]} - set(keys))
        if unknown:
            raise ResultsError(f"{ckpt}: corrupt checkpoint (episodes {unknown[:3]} are not in protocol {proto.name!r})")
        finished = {e["key"]: e for e in data["episodes"]}
        if progress:
            print(f"evaluate: resuming {ckpt}: {len(finished)} of {len(keys)} episodes done", file=sys.stderr)
        prov["created"] = data["provenance"].get("created", prov["created"])
        old_src = data["provenance"].get("source_hash")
        if old_src and old_src != prov["source_hash"]:
            prov["source_hash_at_start"] = old_src
            print(f"evaluate: warning: the wbc-bench sources changed since {ckpt} was started; the results mix "
                  "both versions (delete the checkpoint to start over)", file=sys.stderr)
        if traj_dir is None:
            traj_dir = data.get("trajectories_dir")
    todo = [t.to_dict() for t in proto.episodes if t.key not in finished]
    if max_episodes is not None:
        todo = todo[:max_episodes]
    prov.update(backend=backend, workers=workers)
    t0 = time.perf_counter()
    from tqdm import tqdm

    with tqdm(total=len(keys), initial=len(finished), desc=f"{policy} / {proto.name}", unit="ep",
              disable=not progress, file=sys.stderr, dynamic_ncols=True) as bar:
        if backend == "local":
            it = _local_backend(todo, policy, overrides, traj_dir, workers)
        else:
            it = _ray_backend(todo, policy, overrides, traj_dir, workers, address)
        for rec in it:
            finished[rec["key"]] = rec
            eps = [finished[k] for k in keys if k in finished]
            atomic_write_json(ckpt, _doc(policy, proto, overrides, eps, prov, False, traj_dir, agent))
            bar.update(1)
            bar.set_postfix_str(f"{rec['key']}: {'fell' if rec['pis']['fall_check'] else 'ok'}")
    if len(finished) < len(keys):
        return _doc(policy, proto, overrides, [finished[k] for k in keys if k in finished], prov, False, traj_dir, agent)
    prov["finished"] = now_iso()
    prov["wall_s_last_run"] = time.perf_counter() - t0
    prov["episode_wall_s_total"] = float(sum(e.get("wall_s", 0.0) for e in finished.values()))
    doc = _doc(policy, proto, overrides, [finished[k] for k in keys], prov, True, traj_dir, agent)
    atomic_write_json(out, doc)
    try:
        ckpt.unlink()
    except FileNotFoundError:
        pass
    from wbc_bench.scoring.results import sanitize

    return sanitize(doc)


def parse_env_overrides(items: Sequence[str] | None) -> dict[str, Any]:
    """``["control=pd", "flat_obs=true"]`` -> ``{"control": "pd", "flat_obs": True}`` (YAML scalars)."""
    import yaml

    out: dict[str, Any] = {}
    for it in items or ():
        k, sep, v = it.partition("=")
        if not sep or not k:
            raise ValueError(f"--env {it!r}: expected KEY=VALUE")
        out[k.strip()] = yaml.safe_load(v)
    return out
