"""A fixed reference workload that every timing benchmark records beside its results.

The machines that run these benchmarks are shared: the same run differs by 5-15 % between
runs and by up to 60 % between sessions (neighbours, a different host). A result alone
cannot say whether a change or the machine moved it; the reference can. It times, on the
same machine and in the same process, right before the benchmark:

* ``mj_step_us`` — one raw ``mujoco.mj_step`` of the Stand scene at its ``stand``
  keyframe (the robot standing, 8 sole contacts; the C physics speed);
* ``python_us`` — a fixed Python/NumPy loop shaped like the control tick's glue (small
  array ops, views, a dict, method calls; the interpreter speed that dominates the tick
  and the env's overhead).

Each is the minimum over ``repeats`` windows. Compare results across runs as ratios to
these (e.g. tick / python_us), not as absolute numbers.
"""

from __future__ import annotations

import time

import numpy as np


def _python_glue(n: int) -> float:
    a = np.arange(24.0)
    b = np.ones((6, 24))
    out = np.empty(6)
    acc = 0.0
    for _ in range(n):
        v = a[6:12]
        np.dot(b, a, out=out)
        d = {"x": v, "y": out[0:3], "z": float(out[3])}
        acc += d["z"] + v.sum()
    return acc


def reference_workload(repeats: int = 7) -> dict[str, float]:
    """Time the reference workload (see the module docstring); microseconds per unit."""
    import gymnasium as gym
    import mujoco

    import wbc_bench  # noqa: F401

    env = gym.make("wbc_bench/Stand-v0").unwrapped
    m, d = env.model, env.data
    key = m.key("stand").id
    steps, loops = 200, 2000
    t_mj, t_py = [], []
    for _ in range(repeats):
        mujoco.mj_resetDataKeyframe(m, d, key)
        t0 = time.perf_counter()
        for _ in range(steps):
            mujoco.mj_step(m, d)
        t_mj.append((time.perf_counter() - t0) / steps)
        t0 = time.perf_counter()
        _python_glue(loops)
        t_py.append((time.perf_counter() - t0) / loops)
    env.close()
    return {"mj_step_us": 1e6 * min(t_mj), "python_us": 1e6 * min(t_py), "repeats": repeats}
