"""Step cost of the category envs of issue [C] relative to ``Stand-v0`` (torque mode); prints JSON.

Goal: the scene objects and perturbations add <= 25 % physics cost over ``Stand-v0``.

Protocol (per env, torque mode, the ladder's default level; pushes and platform motion
start at t = 0.2 s so that they fall inside the timed window):

* ``env_step_us``: reset with seed k, then ``steps`` steps of 1 ms with MCB balancing
  the robot (it survives every default level); only the ``env.step`` calls are timed
  (not the policy);
* ``mj_step_us``: the raw MuJoCo step (``mujoco.mj_step``, no Python hooks: the platform
  is not driven) from a state reached after 0.3 s of MCB, controls held, with the
  scene's contact options as configured;
* ``mj_step_default_contact_us``: the same with MuJoCo's default contact options
  (pyramidal cones, no noslip) — the cost of the scene objects alone. The difference
  to ``mj_step_us`` is the cost of the exact Coulomb friction that Slope, Ridge and the
  platforms use (:func:`wbc_bench.envs.stance.use_exact_friction`).

Times are thread CPU times (``time.thread_time``), so that other processes on a shared
machine disturb them less; the envs are measured round robin, best of ``repeats``
rounds. Usage::

    python benchmarks/bench_envs.py [--repeats 5] [--steps 600] [--out FILE]

The tile bed of ``CompliantMat-v0`` is exempt from the goal (issue [C]: its cost is reported).
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import gymnasium as gym
import mujoco
import numpy as np

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy
from wbc_bench.ladders import load_ladder

#: env id -> (ladder, kwargs overriding the ladder's default level)
ENVS = {
    "wbc_bench/Stand-v0": (None, {}),
    "wbc_bench/Push-v0": ("push", {"push_time": 0.2}),
    "wbc_bench/PlatformTilt-v0": ("platform_tilt", {"start_time": 0.2, "fade_in": 0.0}),
    "wbc_bench/PlatformTranslation-v0": ("platform_translation", {"start_time": 0.2}),
    "wbc_bench/Slope-v0": ("slope", {}),
    "wbc_bench/RoughTerrain-v0": ("rough_terrain", {}),
    "wbc_bench/Ridge-v0": ("ridge", {}),
    "wbc_bench/CompliantMat-v0": ("compliant_mat", {}),  # the tile bed: its cost is reported, not a goal
    "wbc_bench/Rocker-v0": ("rocker", {}),
    "wbc_bench/BodySwayPlatform-v0": ("body_sway", {}),
}
#: envs whose physics cost is reported but exempt from the 25 % goal (issue [C])
EXEMPT = {"wbc_bench/CompliantMat-v0"}
_FULL = mujoco.mjtState.mjSTATE_FULLPHYSICS


def _kwargs(env_id: str) -> dict:
    ladder, extra = ENVS[env_id]
    kw = {}
    if ladder is not None:
        lad = load_ladder(ladder)
        kw = lad.env_kwargs(lad.default_level)
    kw.update(extra)
    kw["episode_seconds"] = 10.0
    return kw


class EnvBench:
    """Timers of one env; each returns seconds per step."""

    def __init__(self, env_id: str, steps: int, n_resets: int) -> None:
        self.env = gym.make(env_id, control="torque", **_kwargs(env_id))
        self.u = self.env.unwrapped
        self.pol = make_policy("mcb", self.env)
        self.steps, self.n_resets = steps, n_resets
        # a standing state for the raw physics timing
        obs, _ = self.env.reset(seed=0)
        self.pol.reset()
        for _ in range(300):
            obs, *_ = self.env.step(self.pol(obs))
        m, d = self.u.model, self.u.data
        self.state = np.empty(mujoco.mj_stateSize(m, _FULL))
        mujoco.mj_getState(m, d, self.state, _FULL)
        self.ctrl = self.pol(obs) * self.u.tau_max
        self.options = (int(m.opt.cone), int(m.opt.noslip_iterations))

    def env_step(self) -> float:
        env, pol, t = self.env, self.pol, 0.0
        for k in range(self.n_resets):
            obs, _ = env.reset(seed=k)
            pol.reset()
            for _ in range(self.steps):
                a = pol(obs)
                t0 = time.thread_time()
                obs, _, term, _, _ = env.step(a)
                t += time.thread_time() - t0
                if term:
                    raise RuntimeError(f"{self.u.spec.id if self.u.spec else self.u}: MCB fell in the benchmark")
        return t / (self.n_resets * self.steps)

    def mj_step(self, default_contact: bool = False) -> float:
        m, d = self.u.model, self.u.data
        if default_contact:
            m.opt.cone, m.opt.noslip_iterations = mujoco.mjtCone.mjCONE_PYRAMIDAL, 0
        mujoco.mj_setState(m, d, self.state, _FULL)
        d.ctrl[: self.u.n_act] = self.ctrl
        n = min(self.steps, 300)
        t0 = time.thread_time()
        for _ in range(n):
            mujoco.mj_step(m, d)
        t = (time.thread_time() - t0) / n
        m.opt.cone, m.opt.noslip_iterations = self.options
        return t


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--resets", type=int, default=2)
    ap.add_argument("--out", default=str(Path(__file__).parent / "results" / "bench_envs.json"),
                    help="also write the JSON here ('' = print only)")
    args = ap.parse_args()
    benches = {e: EnvBench(e, args.steps, args.resets) for e in ENVS}
    best = {e: np.full(3, np.inf) for e in ENVS}
    for _ in range(args.repeats):  # round robin: every env sees the same machine load
        for e, b in benches.items():
            best[e] = np.minimum(best[e], [b.env_step(), b.mj_step(), b.mj_step(default_contact=True)])
    base = best["wbc_bench/Stand-v0"]
    res = {}
    for e, b in benches.items():
        m = b.u.model
        s = best[e]
        res[e] = {
            "env_step_us": 1e6 * s[0], "mj_step_us": 1e6 * s[1], "mj_step_default_contact_us": 1e6 * s[2],
            "env_step_rel_stand": s[0] / base[0], "mj_step_rel_stand": s[1] / base[1],
            "mj_step_default_contact_rel_stand": s[2] / base[1],
            "contact": {"cone": "elliptic" if m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC else "pyramidal",
                        "noslip_iterations": int(m.opt.noslip_iterations)},
            "ngeom": int(m.ngeom), "nv": int(m.nv),
        }
        b.env.close()
    out = {
        "benchmark": "bench_envs",
        "protocol": (f"torque mode, default levels, MCB; env.step: {args.steps} steps x {args.resets} resets; "
                     f"mj_step: 300 steps from a standing state; thread CPU time, best of {args.repeats} rounds"),
        "goal_rel_stand": 1.25,
        "machine": {"python": platform.python_version(), "mujoco": mujoco.__version__,
                    "cpu": platform.processor() or platform.machine()},
        "envs": res,
        "exempt_from_goal": sorted(EXEMPT),
        "scene_objects_within_goal": {e: bool(r["mj_step_default_contact_rel_stand"] <= 1.25)
                                      for e, r in res.items() if e not in EXEMPT},
        "env_step_within_goal": {e: bool(r["env_step_rel_stand"] <= 1.25) for e, r in res.items() if e not in EXEMPT},
    }
    text = json.dumps(out, indent=2)
    print(text)
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(text + "\n")


if __name__ == "__main__":
    main()
