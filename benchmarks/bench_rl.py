"""RL-side throughput of the suite: env steps per second per core in pd mode; prints JSON.

Measured (one process = one core; issue [F] goal: >= 1000 env steps/s per core):

* ``pd_full`` / ``pd_minimal``: ``env.step`` of ``wbc_bench/Stand-v0`` in pd mode at 50 Hz
  (20 physics steps of 1 ms per action) with ``info_level="full"`` (what the scorers need)
  and ``"minimal"`` (RL training), flat observation, through ``gymnasium.make`` (so with the
  order-enforcing/checker wrappers an RL library sees);
* ``raw_ceiling``: the same states advanced by a bare ``mujoco.mj_step(m, d, 20)`` — the
  scene's physics ceiling for one 50 Hz action with every sensor computed in every step;
* ``raw_ceiling_sensors_last``: ``mj_step(m, d, 19)`` with sensors disabled, then one step
  with them — the physics the env runs (it computes sensors only in the last physics step
  of an action, bitwise the same states), so the env can beat ``raw_ceiling``;
* ``residual``: agent steps/s of ``wbc_bench/ResidualPush-v0`` (MCB at 1 kHz underneath:
  20 MCB ticks + 20 torque-mode steps per agent action);
* ``training``: the throughput the shipped checkpoints recorded (``baselines/checkpoints``).

The action is the constant pd_hold gravity offset of the nominal posture (the robot keeps
standing; a zero offset falls after ~1.7 s, which would time a lying robot), episodes are
reset when they end. Rates are given per wall second and per CPU second of this process
(``time.process_time``): on a shared machine the CPU-time rate is the per-core rate. For
comparison (issue [F], measured on this kind of machine): HumanoidBench ``h1-stand`` (19
actuators, 10 physics steps of 2 ms per action) ~1760 steps/s, ``h1hand-balance_simple``
(61 actuators) ~470 steps/s. Usage: ``python benchmarks/bench_rl.py [--quick]``.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import time
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy

GOAL_STEPS_PER_S = 1000.0
HUMANOIDBENCH = {
    "h1-stand": {"actuators": 19, "physics_steps_per_action": 10, "physics_dt_s": 0.002, "steps_per_s": 1760},
    "h1hand-balance_simple": {"actuators": 61, "steps_per_s": 470},
    "note": "numbers quoted in issue [F] for this kind of machine, not re-measured here",
}


def _hold_action() -> np.ndarray:
    env = gym.make("wbc_bench/Stand-v0", control="pd")
    obs, _ = env.reset(seed=0)
    pol = make_policy("pd_hold", env)
    pol.reset()
    a = np.asarray(pol(obs), dtype=np.float64)
    env.close()
    return a


def _rate(step_fn, reset_fn, seconds: float) -> dict:
    reset_fn()
    n = 0
    w0, c0 = time.perf_counter(), time.process_time()
    while True:
        for _ in range(50):
            if step_fn():
                reset_fn()
        n += 50
        if time.perf_counter() - w0 >= seconds:
            break
    w, c = time.perf_counter() - w0, time.process_time() - c0
    return {"steps": n, "wall_s": w, "cpu_s": c, "steps_per_wall_s": n / w, "steps_per_cpu_s": n / c}


def bench_pd(info_level: str, action: np.ndarray, seconds: float) -> dict:
    env = gym.make("wbc_bench/Stand-v0", control="pd", flat_obs=True, info_level=info_level)
    st = {"seed": 0}

    def reset():
        env.reset(seed=st["seed"])
        st["seed"] += 1

    def step():
        _, _, te, tr, _ = env.step(action)
        return te or tr

    out = _rate(step, reset, seconds)
    out["frame_skip"] = env.unwrapped.frame_skip
    env.close()
    return out


def bench_raw(action: np.ndarray, seconds: float, sensors_last: bool = False) -> dict:
    """Bare MuJoCo for one 50 Hz action: ``mj_step(m, d, 20)`` with every sensor, or
    (``sensors_last``) 19 steps without sensors and one with them, as the env runs it."""
    env = gym.make("wbc_bench/Stand-v0", control="pd", flat_obs=True).unwrapped
    m, d = env.model, env.data
    k = env.frame_skip
    flags = m.opt.disableflags
    off = flags | int(mujoco.mjtDisableBit.mjDSBL_SENSOR)
    st = {"seed": 0, "t": 0}

    def reset():
        env.reset(seed=st["seed"])
        st["seed"] += 1
        st["t"] = 0
        d.ctrl[: env.n_act] = env.q_nominal + action * env.action_scale

    def step():
        if sensors_last:
            m.opt.disableflags = off
            mujoco.mj_step(m, d, k - 1)
            m.opt.disableflags = flags
            mujoco.mj_step(m, d)
        else:
            mujoco.mj_step(m, d, k)
        st["t"] += 1
        return st["t"] >= env.max_steps

    return _rate(step, reset, seconds)


def bench_residual(seconds: float) -> dict:
    env = gym.make("wbc_bench/ResidualPush-v0", info_level="minimal")
    a = np.zeros(25)
    st = {"seed": 0}

    def reset():
        env.reset(seed=st["seed"])
        st["seed"] += 1

    def step():
        _, _, te, tr, _ = env.step(a)
        return te or tr

    reset()
    n = 0
    w0, c0 = time.perf_counter(), time.process_time()
    while time.perf_counter() - w0 < seconds:
        if step():
            reset()
        n += 1
    w, c = time.perf_counter() - w0, time.process_time() - c0
    env.close()
    return {"agent_steps": n, "wall_s": w, "cpu_s": c, "agent_steps_per_wall_s": n / w, "agent_steps_per_cpu_s": n / c,
            "mcb_ticks_per_cpu_s": 20 * n / c}


def training_throughput() -> dict:
    d = Path(__file__).resolve().parents[1] / "baselines" / "checkpoints"
    out = {}
    for meta in sorted(d.glob("*/metadata.json")):
        m = json.loads(meta.read_text())
        out[meta.parent.name] = {"timesteps": m.get("timesteps"), "learn_wall_s": (m.get("wall_time_s") or {}).get("learn"),
                                 "env_steps_per_s": m.get("env_steps_per_s"), "n_envs": m.get("n_envs")}
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="1 s per measurement instead of 5 s")
    args = ap.parse_args()
    secs = 1.0 if args.quick else 5.0
    a = _hold_action()
    full = bench_pd("full", a, secs)
    minimal = bench_pd("minimal", a, secs)
    raw = bench_raw(a, secs)
    raw_last = bench_raw(a, secs, sensors_last=True)
    res = bench_residual(secs)
    best = max(full["steps_per_cpu_s"], minimal["steps_per_cpu_s"])
    try:
        load = os.getloadavg()
    except OSError:
        load = None
    out = {
        "benchmark": "bench_rl",
        "machine": {"python": platform.python_version(), "cpu": platform.processor() or platform.machine(),
                    "logical_cpus": os.cpu_count(), "loadavg_1_5_15": load, "mujoco": mujoco.__version__},
        "env": "wbc_bench/Stand-v0, control=pd (50 Hz, 20 x 1 ms physics steps per action), flat_obs",
        "pd_full": full,
        "pd_minimal": minimal,
        "raw_ceiling_mj_step_x20": raw,
        "raw_ceiling_sensors_last": raw_last,
        "env_overhead_pct_cpu": {  # relative to the physics the env runs (sensors in the last step)
            "full": 100.0 * (raw_last["steps_per_cpu_s"] / full["steps_per_cpu_s"] - 1.0),
            "minimal": 100.0 * (raw_last["steps_per_cpu_s"] / minimal["steps_per_cpu_s"] - 1.0)},
        "goal_steps_per_s_per_core": GOAL_STEPS_PER_S,
        "goal_met": bool(best >= GOAL_STEPS_PER_S),
        "residual_push_mcb": res,
        "training_recorded": training_throughput(),
        "humanoidbench_reference": HUMANOIDBENCH,
    }
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
