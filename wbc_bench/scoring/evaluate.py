"""Run a policy on an evaluation protocol and write one results JSON (resumable).

::

    wbc-bench evaluate --policy mcb --protocol quick --workers 2 --out results/mcb.json
    wbc-bench evaluate --policy pkg.mod:Agent --protocol full --backend ray --address auto

Each episode (ladder level x seed) is one task: a worker builds the env (wrapped in
:class:`~wbc_bench.scoring.wrapper.ScoreWrapper`) and a fresh policy, resets with the
episode's seed, runs until terminated or truncated and returns the PIs of the final
``info``. Backends: ``local`` (in-process for one worker; otherwise the calling process,
in a thread, plus ``workers - 1`` worker processes of the spawn context, each with its own
pipe) and ``ray`` (a real Ray runtime: ``ray.init()`` locally with ``workers`` CPUs, or
``--address`` of a running cluster whose nodes have wbc-bench installed). The per-episode
numbers do not depend on the backend or the worker count.

Files: the results file is written once, atomically, when every episode is done. After
each finished episode the checkpoint ``<out>.ckpt`` (same schema, ``"complete": false``)
is rewritten atomically, so killing the evaluation leaves at most the checkpoint, never a
partial results file, and re-running the same command resumes: finished episodes are
skipped. A results or checkpoint file of another policy/protocol, or a corrupt one, is an
error naming the file (:class:`~wbc_bench.scoring.results.ResultsError`).

Failures (:mod:`wbc_bench.scoring.errors`); in each case the checkpoint of the episodes
finished before is left intact, so re-running resumes:

- an episode that raises (policy error, NaN action, controller exception), in a worker or
  in-process, is an :class:`~wbc_bench.scoring.errors.EvaluationError` whose ``key`` names
  the episode and ``cause_type`` the exception's type; its message has the type, the
  message and, from a worker process or Ray task, the remote traceback (in-process the
  original exception is chained as ``__cause__``);
- a worker that dies while running an episode (killed, segfault, out of memory) is
  detected by its process sentinel (``local``) or by Ray's ``WorkerCrashedError`` and
  kin (``ray``); the episode is run once more on a fresh worker process (never in the
  calling process) and, lost again, is a :class:`~wbc_bench.scoring.errors.WorkerLost`
  naming the episode and the workers' exit codes or signals;
- Ctrl-C (SIGINT): the local worker processes have SIGINT blocked from their start and
  then ignored, so a terminal's Ctrl-C (sent to the whole process group) is handled by
  the calling process alone: it stops its in-process episode at the next control tick,
  terminates and joins its worker processes (``ray``: cancels the pending tasks and shuts
  down a runtime it started), then :class:`KeyboardInterrupt` propagates. A second Ctrl-C
  during that cleanup, or one during a checkpoint write, takes effect when it is done.

On a failure the other running episodes are stopped too (``ray``: cancelled); episodes
that finished in the same instant still reach the checkpoint before the error is raised.
"""

from __future__ import annotations

import collections
import contextlib
import importlib
import io
import math
import os
import queue
import random
import re
import signal
import sys
import threading
import time
import traceback
from pathlib import Path
from typing import Any, Iterator, Sequence

import numpy as np

from wbc_bench.scoring.aggregate import aggregate
from wbc_bench.scoring.errors import EvaluationError, WorkerLost
from wbc_bench.scoring.protocol import Protocol, load_protocol
from wbc_bench.scoring.results import (SCHEMA, SCHEMA_VERSION, ResultsError, atomic_write_json, check_header,
                                       git_commit, now_iso, package_versions, platform_info, read_results,
                                       source_hash)

__all__ = ["evaluate", "run_episode_task", "default_out", "policy_slug", "ENV_OVERRIDE_KEYS", "checkpoint_path"]

#: Env kwargs a user may override for all episodes: the agent's interface, not the task, and
#: the simulated robot (``robot``: part of a result's identity, a leaderboard table per robot).
ENV_OVERRIDE_KEYS = ("control", "frame_skip", "flat_obs", "privileged", "robot")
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
        from wbc_bench.baselines.sb3_policy import plain_model, plain_model_info, resolve_checkpoint

        try:
            plain = plain_model(policy[4:])
            if plain is None:
                resolve_checkpoint(policy[4:])
            else:  # a plain SB3 model zip: readable as one (no unpickling here)
                plain_model_info(plain[0])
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


class _Cancelled(Exception):
    """Raised by :func:`run_episode_task` when its ``cancel`` event is set."""


def controller_pis(policy: Any) -> dict[str, float]:
    """The episode's controller-health PIs (:data:`~wbc_bench.scoring.pis.CONTROLLER_PI_KEYS`)
    from a policy's ``diagnostics`` (the reference controllers'): ``qp_fallback_ticks``
    (ticks whose wrench-distribution cQP failed and the last optimal or, before any, the
    least-squares solution was used), ``qp_ls_fallback_ticks`` (those of them with the
    least-squares solution), ``null_space_fallback_ticks`` (ticks without the posture
    torque: its projection's inertia was not positive definite), ``estimator_faults``
    (contact changes after which no sole or knee pad was left to anchor the base
    estimation on), ``bad_obs_ticks`` (ticks with a held non-finite observation entry).
    ``nan`` for a policy that does not report them."""
    from wbc_bench.scoring.pis import CONTROLLER_PI_KEYS

    d = getattr(policy, "diagnostics", None) or {}
    src = {"qp_fallback_ticks": d.get("n_fallbacks"), "qp_ls_fallback_ticks": d.get("n_ls_fallbacks"),
           "null_space_fallback_ticks": d.get("null_space_fallbacks"), "estimator_faults": d.get("estimator_faults"),
           "bad_obs_ticks": d.get("bad_obs_ticks")}
    return {k: float(src[k]) if src.get(k) is not None else math.nan for k in CONTROLLER_PI_KEYS}


def run_episode_task(task: dict[str, Any], policy: str, env_overrides: dict[str, Any] | None = None,
                     traj_dir: str | None = None, cancel: threading.Event | None = None) -> dict[str, Any]:
    """Run one episode (a :meth:`EpisodeTask.to_dict`) and return its record with ``pis``.

    ``cancel``: an event checked before every step; once set, the episode stops (the env
    is closed) with a private ``_Cancelled`` exception.
    """
    import gymnasium as gym

    import wbc_bench  # noqa: F401  (registers the envs)
    from wbc_bench.controllers import make_policy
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
            if cancel is not None and cancel.is_set():
                raise _Cancelled(task["key"])
            obs, _, term, trunc, info = env.step(pol(obs))
            if term or trunc:
                break
        rec = dict(task)
        rec["pis"] = {k: float(v) for k, v in info["pis"].items()}
        rec["pis"].update(controller_pis(pol))
        pert = {k: float(v) for k, v in info["perturbation"].items()}
        if not all(math.isnan(v) for v in pert.values()):
            rec["perturbation"] = pert  # BenchBalance's description of the push (export-eurobench)
        rec["trajectory"] = None
        if traj_dir is not None:
            tr = dict(env.last_trajectory or {})
            rob = env.unwrapped.robot
            tr["joint_names"] = np.array(list(rob.joint_names) + [n for n, _ in rob.passive])
            tr["dt"] = np.array(env.unwrapped.dt)
            name = _traj_name(task)
            _save_npz(Path(traj_dir) / name, tr)
            rec["trajectory"] = name
    finally:
        env.close()
    rec["wall_s"] = time.perf_counter() - t0
    return rec


def _limit_threads() -> None:
    for v in _THREAD_VARS:
        os.environ.setdefault(v, "1")


def _exit_text(code: int | None) -> str:
    """``-9`` -> ``'killed by signal SIGKILL'``, ``1`` -> ``'exit code 1'``."""
    if code is None:
        return "exit status unknown"
    if code < 0:
        try:
            return f"killed by signal {signal.Signals(-code).name}"
        except ValueError:
            return f"killed by signal {-code}"
    return f"exit code {code}"


def _episode_error(key: str, cause_type: str, cause: str, where: str, tb: str | None = None) -> EvaluationError:
    """The :class:`EvaluationError` of episode ``key`` that raised ``cause_type: cause``."""
    msg = f"{cause_type}: {cause} (episode {key}, {where})"
    if tb:
        msg += "\n\nremote traceback:\n" + tb.rstrip()
    return EvaluationError(msg, key=key, cause_type=cause_type)


def _worker_lost(key: str, how: list[str]) -> WorkerLost:
    return WorkerLost(f"episode {key}: its worker died {len(how)} times ({'; '.join(how)}); the episodes finished "
                      "before are in the checkpoint, re-running resumes", key=key)


@contextlib.contextmanager
def _sigint_deferred() -> Iterator[None]:
    """Hold back a SIGINT (Ctrl-C) while the block runs; it raises :class:`KeyboardInterrupt`
    after the block. Only in the main thread with Python's own handler; elsewhere a no-op."""
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    got: list[int] = []
    old = signal.getsignal(signal.SIGINT)
    if old is not signal.default_int_handler:
        yield
        return
    signal.signal(signal.SIGINT, lambda signum, frame: got.append(signum))
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, old)
    if got:
        raise KeyboardInterrupt


def _worker_main(conn: Any, policy: str, overrides: dict, traj_dir: str | None) -> None:
    """A spawned worker of the local backend: runs each task it receives on ``conn`` and
    sends back ``("ok", record)`` or ``("err", type name, message, traceback)``; ``None``
    or a closed pipe (the parent is gone) ends it. SIGINT is ignored: the parent decides."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        try:
            msg: tuple = ("ok", run_episode_task(task, policy, overrides, traj_dir))
        except BaseException as e:  # noqa: BLE001  (reported to the parent)
            msg = ("err", type(e).__name__, str(e), traceback.format_exc())
        try:
            conn.send(msg)
        except (OSError, ValueError):
            return


class _Proc:
    """One spawned worker process, its pipe and the task it runs (``None``: idle)."""

    def __init__(self, proc: Any, conn: Any, task: dict | None) -> None:
        self.proc, self.conn, self.task = proc, conn, task
        self.eof = False  # its pipe is closed: only its sentinel is waited for


class _LocalPool:
    """The local backend with ``workers >= 2``: this process (a thread) and spawned processes.

    The main thread only schedules and collects: it waits on the processes' result pipes,
    their sentinels (a process that died) and a wake-up pipe of the in-process thread.
    """

    def __init__(self, tasks: list[dict], policy: str, overrides: dict, traj_dir: str | None, workers: int) -> None:
        import multiprocessing as mp

        self.args = (policy, overrides, traj_dir)
        self.ctx = mp.get_context("spawn")
        self.n_tasks = len(tasks)
        self.n_procs = min(workers - 1, len(tasks) - 1)
        self.todo = collections.deque(tasks)  # taken by the thread and by the processes
        self.retry: collections.deque = collections.deque()  # lost episodes: for a fresh process only
        self.lost: dict[str, list[str]] = {}
        self.lock = threading.Lock()
        self.cancel = threading.Event()
        self.inbox: queue.Queue = queue.Queue()
        self.wake_r, self.wake_w = self.ctx.Pipe(duplex=False)
        self.procs: list[_Proc] = []
        self.thread: threading.Thread | None = None
        self.failure: EvaluationError | None = None

    # -- scheduling (main thread) -------------------------------------------------------------
    def _take(self) -> dict | None:
        with self.lock:
            return self.todo.popleft() if self.todo else None

    def _start(self, task: dict) -> None:
        """Start a fresh worker process on ``task``. SIGINT is blocked while it starts,
        so the new interpreter has it blocked (then ignored) from its first instruction."""
        conn, child = self.ctx.Pipe()
        proc = self.ctx.Process(target=_worker_main, args=(child, *self.args), name="wbc-bench-worker", daemon=True)
        mask = getattr(signal, "pthread_sigmask", None)  # POSIX
        if mask:
            from multiprocessing import resource_tracker

            resource_tracker.ensure_running()  # now: its first start unblocks SIGINT in this thread
        old = mask(signal.SIG_BLOCK, {signal.SIGINT}) if mask else None
        try:
            proc.start()
        finally:
            if mask:
                mask(signal.SIG_SETMASK, old)
            child.close()
        self.procs.append(_Proc(proc, conn, None))
        self._assign(self.procs[-1], task)

    def _assign(self, p: _Proc, task: dict | None) -> None:
        p.task = task
        try:
            p.conn.send(task)  # None: stop
        except OSError:  # it died meanwhile: its sentinel reports it
            pass

    def _fill(self) -> None:
        """Give lost episodes, then new ones, to fresh processes up to ``n_procs`` busy ones."""
        while sum(p.task is not None for p in self.procs) < self.n_procs and self.failure is None:
            task = self.retry.popleft() if self.retry else self._take()
            if task is None:
                return
            self._start(task)

    def _on_message(self, p: _Proc, msg: tuple, out: list[dict], alive: bool = True) -> None:
        task, p.task = p.task, None
        if msg[0] == "err":
            _, typ, text, tb = msg
            self._fail(_episode_error(task["key"], typ, text, f"in worker process {p.proc.pid}", tb))
            return
        out.append(msg[1])
        if alive and self.failure is None:
            self._assign(p, self._take())  # a healthy process goes on with new episodes

    def _fail(self, err: EvaluationError) -> None:
        """Record the evaluation's first failure; no new episodes start from now on."""
        if self.failure is None:
            self.failure = err
        self.cancel.set()

    def _on_exit(self, p: _Proc, out: list[dict]) -> None:
        p.proc.join()
        self.procs.remove(p)
        if p.task is None:
            p.conn.close()
            return
        try:  # its result may have arrived just before it died
            if p.conn.poll():
                self._on_message(p, p.conn.recv(), out, alive=False)
                return
        except (EOFError, OSError):
            pass
        finally:
            p.conn.close()
        key = p.task["key"]
        how = self.lost.setdefault(key, [])
        how.append(f"pid {p.proc.pid} {_exit_text(p.proc.exitcode)}")
        if len(how) >= 2:
            self._fail(_worker_lost(key, how))
        else:
            self.retry.append(p.task)

    # -- the in-process worker (a thread) -------------------------------------------------------
    def _thread_main(self) -> None:
        while not self.cancel.is_set() and (t := self._take()) is not None:
            try:
                self.inbox.put(("ok", t, run_episode_task(t, *self.args, cancel=self.cancel)))
            except _Cancelled:
                return
            except BaseException as e:  # noqa: BLE001  (re-raised by the main thread)
                self.inbox.put(("err", t, e))
                return
            finally:
                try:
                    self.wake_w.send_bytes(b"\0")
                except OSError:
                    pass

    def run(self) -> Iterator[dict[str, Any]]:
        from multiprocessing.connection import wait

        _limit_threads()  # inherited by the spawned workers: one BLAS thread per worker
        self._fill()
        self.thread = threading.Thread(target=self._thread_main, name="wbc-bench-episode", daemon=True)
        self.thread.start()
        done = 0
        while done < self.n_tasks:
            objs = {self.wake_r: None}
            for p in self.procs:
                if not p.eof:
                    objs[p.conn] = p
                objs[p.proc.sentinel] = p
            ready = wait(list(objs))
            out: list[dict] = []
            if self.wake_r in ready:
                self.wake_r.recv_bytes()
            while True:
                try:
                    status, task, val = self.inbox.get_nowait()
                except queue.Empty:
                    break
                if status == "ok":
                    out.append(val)
                else:
                    err = _episode_error(task["key"], type(val).__name__, str(val), "in the evaluating process")
                    err.__cause__ = val
                    self._fail(err)
            for r in ready:  # results first: a process may send its result and then die
                p = objs[r]
                if p is not None and r is p.conn and p in self.procs:
                    try:
                        msg = p.conn.recv()
                    except (EOFError, OSError):
                        p.eof = True  # it died or stopped: its sentinel reports it
                        continue
                    self._on_message(p, msg, out)
            for r in ready:
                p = objs[r]
                if p is not None and r is p.proc.sentinel and p in self.procs:
                    self._on_exit(p, out)
            self._fill()
            for rec in out:  # the episodes finished so far reach the checkpoint, then a failure is raised
                done += 1
                yield rec
            if self.failure is not None:
                raise self.failure

    def close(self) -> None:
        """Stop everything: the thread at its next control tick, idle processes by their
        pipe, busy ones by SIGTERM (SIGKILL after 5 s); every process is joined."""
        self.cancel.set()
        for p in self.procs:
            if p.task is None:
                self._assign(p, None)
            elif p.proc.is_alive():
                p.proc.terminate()
        deadline = time.monotonic() + 5.0
        for p in self.procs:
            p.proc.join(max(0.0, deadline - time.monotonic()))
            if p.proc.is_alive():
                p.proc.kill()
                p.proc.join(5.0)
            p.conn.close()
        self.procs.clear()
        if self.thread is not None:
            self.thread.join(60.0)  # an episode checks the cancel flag every step
        self.wake_r.close()
        self.wake_w.close()


def _local_backend(tasks: list[dict], policy: str, overrides: dict, traj_dir: str | None,
                   workers: int) -> Iterator[dict[str, Any]]:
    """Run ``tasks`` on ``workers`` cores: this process plus ``workers - 1`` spawned processes.

    The parent works too (in a thread; its main thread only collects results), so it
    starts on the first episode while the spawned workers import MuJoCo/Pinocchio. Every
    task is taken from one queue by whichever worker is free; results come in the order
    they finish. An episode whose process died is run again once on a fresh process (never
    in this one: it might crash it); lost twice, it is :class:`WorkerLost`. An episode that
    raises is an :class:`EvaluationError`. On any exit (done, failure, KeyboardInterrupt or
    the generator's close) the workers are stopped and joined.
    """
    if workers <= 1 or len(tasks) <= 1:
        for t in tasks:
            try:
                rec = run_episode_task(t, policy, overrides, traj_dir)
            except Exception as e:
                raise _episode_error(t["key"], type(e).__name__, str(e), "in the evaluating process") from e
            yield rec
        return
    pool = _LocalPool(tasks, policy, overrides, traj_dir, workers)
    try:
        yield from pool.run()
    finally:
        with _sigint_deferred():  # a second Ctrl-C does not cut the cleanup short
            pool.close()


def _ray_backend(tasks: list[dict], policy: str, overrides: dict, traj_dir: str | None, workers: int,
                 address: str | None) -> Iterator[dict[str, Any]]:
    """Run ``tasks`` as Ray tasks (one CPU each); results come in the order they finish.

    A task that raises is an :class:`EvaluationError` (with the remote traceback); a task
    whose Ray worker died (crash, kill, out of memory, node lost) is submitted once more,
    lost twice it is :class:`WorkerLost`. At most ``workers`` tasks are submitted at a
    time (a pool; the runtime may hold more CPUs). On any exit the tasks still running are
    cancelled (``ray.cancel(force=True)``) and a runtime this function started is shut down.

    Only running, unfinished tasks are cancelled, and none is queued: Ray's core worker
    aborts the driver (``Check failed: it != submissible_tasks_.end() Tried to complete
    task that was not pending``) when a cancellation races with a task's completion or
    with a queued task being pushed to a freed worker.
    """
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
    lost_types = tuple(getattr(ray.exceptions, n) for n in
                       ("WorkerCrashedError", "OutOfMemoryError", "NodeDiedError", "LocalRayletDiedError")
                       if hasattr(ray.exceptions, n))
    remote = ray.remote(num_cpus=1, max_retries=0)(run_episode_task)
    queue = list(reversed(tasks))  # popped from the end: submission in protocol order
    pending: dict[Any, dict] = {}
    lost: dict[str, list[str]] = {}
    try:
        while queue or pending:
            while queue and len(pending) < workers:
                t = queue.pop()
                pending[remote.remote(t, policy, overrides, traj_dir)] = t
            done, _ = ray.wait(list(pending), num_returns=1)
            t = pending.pop(done[0])
            try:
                rec = ray.get(done[0])
            except ray.exceptions.RayTaskError as e:
                cause = getattr(e, "cause", None)
                typ = type(cause).__name__ if cause is not None else type(e).__name__
                text = str(cause) if cause is not None else str(e)
                tb = re.sub(r"\x1b\[[0-9;]*m", "", getattr(e, "traceback_str", None) or str(e))  # no colours
                pid = re.search(r"\bpid=(\d+)", tb)
                raise _episode_error(t["key"], typ, text, f"in Ray worker pid {pid[1]}" if pid else "in a Ray task",
                                     tb) from e
            except lost_types as e:
                how = lost.setdefault(t["key"], [])
                how.append(f"{type(e).__name__}: {(str(e).strip().splitlines() or [''])[0]}")
                if len(how) >= 2:
                    raise _worker_lost(t["key"], how) from e
                queue.append(t)  # submitted again next
                continue
            yield rec
    finally:
        with _sigint_deferred():
            refs = list(pending)
            running = ray.wait(refs, num_returns=len(refs), timeout=0)[1] if refs else []
            for ref in running:  # finished ones are left alone (see the docstring)
                try:
                    ray.cancel(ref, force=True)
                except Exception:  # noqa: BLE001  (finished or gone meanwhile)
                    pass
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
        try:
            for rec in it:
                finished[rec["key"]] = rec
                eps = [finished[k] for k in keys if k in finished]
                with _sigint_deferred():  # a finished episode reaches the checkpoint
                    atomic_write_json(ckpt, _doc(policy, proto, overrides, eps, prov, False, traj_dir, agent))
                bar.update(1)
                bar.set_postfix_str(f"{rec['key']}: {'fell' if rec['pis']['fall_check'] else 'ok'}")
        finally:
            it.close()  # stops the workers now, also when the exception came from this loop's body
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
