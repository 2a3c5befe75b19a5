"""Env step cost vs raw MuJoCo physics on the Stand scene; prints JSON.

Goals (issue [A]): torque-mode overhead <= 30 us per step over one raw ``mj_step``;
pd mode (20 physics steps per action) <= 15 % over 20 raw ``mj_step``.

Torque mode is timed on the first 250 ms after reset with zero torque (the robot is
still upright; it falls at ~0.3 s), raw physics on the very same protocol. pd mode is
timed standing (targets = nominal posture). Both with the default ``info_level="full"``
and with ``"minimal"`` (RL training). ``torque_mode_python_only*``: the step with its
physics calls made no-ops (the env's own work, measured directly). Usage:
``python benchmarks/bench_env.py``.
"""

from __future__ import annotations

import json
import platform
import time

import gymnasium as gym
import mujoco
import numpy as np

import wbc_bench  # noqa: F401
from _reference import reference_workload


def _best_pair(fn_a, fn_b, repeats=9):
    """Minimum time of each of two functions, run interleaved (a, b, a, b, ...) so that
    CPU-frequency drift and neighbours on a shared machine hit both alike."""
    ta, tb = [], []
    for _ in range(repeats):
        ta.append(fn_a())
        tb.append(fn_b())
    return min(ta), min(tb)


def bench_torque(n_resets: int = 2, horizon: int = 250, info_level: str = "full", repeats: int = 31) -> dict:
    env = gym.make("wbc_bench/Stand-v0", control="torque", info_level=info_level).unwrapped
    m, d = env.model, env.data
    a = np.zeros(env.n_act)

    def env_run():
        t = 0.0
        for k in range(n_resets):
            env.reset(seed=k)
            t0 = time.perf_counter()
            for _ in range(horizon):
                env.step(a)
            t += time.perf_counter() - t0
        return t / (n_resets * horizon)

    def raw_run():
        t = 0.0
        for k in range(n_resets):
            env.reset(seed=k)
            t0 = time.perf_counter()
            for _ in range(horizon):
                mujoco.mj_step(m, d)
            t += time.perf_counter() - t0
        return t / (n_resets * horizon)

    raw, stepped = _best_pair(raw_run, env_run, repeats)  # many short blocks: the min dodges the neighbours' bursts
    return {"raw_mj_step_us": 1e6 * raw, "env_step_us": 1e6 * stepped, "overhead_us": 1e6 * (stepped - raw),
            "goal_overhead_us": 30.0}


def bench_torque_python_only(info_level: str = "full", steps: int = 2000, repeats: int = 15) -> dict:
    """The env's own cost per torque-mode step measured directly: ``env.step`` with the
    physics calls (``mj_step1``/``mj_step2``) replaced by no-ops on a standing state — the
    Python/NumPy/kernel work of the step without the noise of subtracting two timings (it
    misses the cache misses a real physics step causes, so it is a lower bound of the
    overhead above)."""
    env = gym.make("wbc_bench/Stand-v0", control="torque", info_level=info_level).unwrapped
    a = np.zeros(env.n_act)
    env.reset(seed=0)
    for _ in range(50):
        env.step(a)
    step1, step2 = mujoco.mj_step1, mujoco.mj_step2
    mujoco.mj_step1 = mujoco.mj_step2 = lambda m, d: None
    try:
        best = float("inf")
        for _ in range(repeats):
            t0 = time.perf_counter()
            for _ in range(steps):
                env.step(a)
            best = min(best, (time.perf_counter() - t0) / steps)
    finally:
        mujoco.mj_step1, mujoco.mj_step2 = step1, step2
    return {"python_only_step_us": 1e6 * best, "goal_overhead_us": 30.0}


def bench_pd(n_steps: int = 200, info_level: str = "full") -> dict:
    env = gym.make("wbc_bench/Stand-v0", control="pd", info_level=info_level).unwrapped
    m, d = env.model, env.data
    a = np.zeros(env.n_act)
    k = env.frame_skip

    def env_run():
        env.reset(seed=0)
        t0 = time.perf_counter()
        for _ in range(n_steps):
            env.step(a)
        return (time.perf_counter() - t0) / n_steps

    def raw_run():
        env.reset(seed=0)
        t0 = time.perf_counter()
        for _ in range(n_steps):
            mujoco.mj_step(m, d, k)
        return (time.perf_counter() - t0) / n_steps

    raw, stepped = _best_pair(raw_run, env_run)
    return {"frame_skip": k, "raw_mj_steps_us": 1e6 * raw, "env_step_us": 1e6 * stepped,
            "overhead_pct": 100.0 * (stepped - raw) / raw, "goal_overhead_pct": 15.0,
            "env_steps_per_s": 1.0 / stepped, "raw_ceiling_steps_per_s": 1.0 / raw}


if __name__ == "__main__":
    out = {
        "benchmark": "bench_env",
        "machine": {"python": platform.python_version(), "cpu": platform.processor() or platform.machine(),
                    "mujoco": mujoco.__version__},
        "torque_mode": bench_torque(),
        "pd_mode": bench_pd(),
        "torque_mode_minimal_info": bench_torque(info_level="minimal"),
        "pd_mode_minimal_info": bench_pd(info_level="minimal"),
        "torque_mode_python_only": bench_torque_python_only(),
        "torque_mode_python_only_minimal_info": bench_torque_python_only(info_level="minimal"),
        "reference": reference_workload(),
    }
    print(json.dumps(out, indent=2))
