"""Where the physics step's time goes, and what each MuJoCo setting buys in accuracy; prints JSON.

The states: MCB balancing Stand-v0 (seed 0) for 2 s, a push of 25 N s at 0.5 s (Push-v0's
J25 level) so that the feet's contacts see both quiet stance and a transient. From each
recorded state (qpos, qvel, ctrl, the solver's warm start) one ``mj_step`` is taken with
each setting of :data:`VARIANTS`, timed (the minimum over interleaved repeats) and
compared with a reference step of tight settings (Newton, elliptic cones, tolerance 1e-12,
1000 iterations, 10 noslip iterations): the error of each foot's contact wrench (its f_z,
relative; its CoP, mm) and of the next state's velocities. ``stages_us``: the env's step
stage by stage (mj_forward's parts and the integrator). ``humanoid_v5``:
Gymnasium's Humanoid-v5 ``mj_step`` on the same machine, in the same process (its first 30
steps after a reset, upright without contact, and its first 400, falling onto the floor),
with its settings (3 ms timestep, PGS, pyramidal cones, RK4) and the cost ratio per
simulated second. Usage:
``python benchmarks/bench_physics.py [--seconds 2] [--repeats 5]``.
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from typing import Any, Callable

import gymnasium as gym
import mujoco
import numpy as np

import wbc_bench  # noqa: F401
from _reference import reference_workload
from wbc_bench.controllers import make_policy

#: name -> a function that changes the model's options (applied to a copy of the env's model)
VARIANTS: dict[str, Callable[[mujoco.MjModel], None]] = {
    "env": lambda m: None,
    "no_sensors": lambda m: setattr(m.opt, "disableflags", m.opt.disableflags | mujoco.mjtDisableBit.mjDSBL_SENSOR),
    "pyramidal": lambda m: setattr(m.opt, "cone", mujoco.mjtCone.mjCONE_PYRAMIDAL),
    "impratio_1": lambda m: setattr(m.opt, "impratio", 1.0),
    "tolerance_1e-6": lambda m: setattr(m.opt, "tolerance", 1e-6),
    "iterations_10": lambda m: setattr(m.opt, "iterations", 10),
    "noslip_2": lambda m: setattr(m.opt, "noslip_iterations", 2),
    "euler": lambda m: setattr(m.opt, "integrator", mujoco.mjtIntegrator.mjINT_EULER),
    "solver_cg": lambda m: setattr(m.opt, "solver", mujoco.mjtSolver.mjSOL_CG),
    "jacobian_dense": lambda m: setattr(m.opt, "jacobian", mujoco.mjtJacobian.mjJAC_DENSE),
    "jacobian_sparse": lambda m: setattr(m.opt, "jacobian", mujoco.mjtJacobian.mjJAC_SPARSE),
}


def _reference_settings(m: mujoco.MjModel) -> None:
    m.opt.solver = mujoco.mjtSolver.mjSOL_NEWTON
    m.opt.cone = mujoco.mjtCone.mjCONE_ELLIPTIC
    m.opt.tolerance = 1e-12
    m.opt.iterations = 1000
    m.opt.ls_iterations = 100
    m.opt.noslip_iterations = 10


def record_states(seconds: float) -> tuple[Any, list[dict[str, np.ndarray]]]:
    """MCB on Push-v0 (J25: 25 N s at 0.5 s), the physics state before each step."""
    env = gym.make("wbc_bench/Push-v0", impulse=25.0, push_time=0.5, episode_seconds=seconds + 0.1)
    pol = make_policy("mcb", env)
    obs, _ = env.reset(seed=0)
    pol.reset()
    u = env.unwrapped
    states = []
    for _ in range(int(seconds / u.dt)):
        a = pol(obs)
        d = u.data
        states.append({"qpos": d.qpos.copy(), "qvel": d.qvel.copy(), "act": d.act.copy(), "time": d.time,
                       "warm": d.qacc_warmstart.copy(), "xfrc": d.xfrc_applied.copy()})
        obs, _, term, _, _ = env.step(a)
        states[-1]["ctrl"] = d.ctrl.copy()  # what the env applied in that step
        if term:
            break
    return u, states


def _foot_wrenches(m: mujoco.MjModel, d: mujoco.MjData, feet: list[int]) -> np.ndarray:
    """Per foot geom: (f_z, CoP x, CoP y) in the world from its contacts (mj_contactForce)."""
    out = np.zeros((len(feet), 3))
    f6 = np.zeros(6)
    for k, g in enumerate(feet):
        fz = mx = my = 0.0
        for i in range(d.ncon):
            c = d.contact[i]
            if g not in (c.geom1, c.geom2):
                continue
            mujoco.mj_contactForce(m, d, i, f6)
            f_world = c.frame.reshape(3, 3).T @ f6[:3]
            f_world = f_world if c.geom2 == g else -f_world  # the force on the foot
            fz += f_world[2]
            mx += c.pos[0] * f_world[2]
            my += c.pos[1] * f_world[2]
        out[k] = (fz, mx / fz if fz > 1.0 else 0.0, my / fz if fz > 1.0 else 0.0)
    return out


def _step_from(m: mujoco.MjModel, d: mujoco.MjData, s: dict[str, np.ndarray]) -> None:
    d.qpos[:], d.qvel[:], d.act[:] = s["qpos"], s["qvel"], s["act"]
    d.time = s["time"]
    d.qacc_warmstart[:] = s["warm"]
    d.xfrc_applied[:] = s["xfrc"]
    d.ctrl[:] = s["ctrl"]
    mujoco.mj_step(m, d)


#: mj_step's pipeline (mj_forward, then the integrator), stage by stage
STAGES: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("position: kinematics, inertia, collision, constraint rows", ("mj_fwdPosition",)),
    ("sensors", ("mj_sensorPos", "mj_sensorVel")),
    ("velocity, actuation, acceleration", ("mj_fwdVelocity", "mj_fwdActuation", "mj_fwdAcceleration")),
    ("constraint solver", ("mj_fwdConstraint",)),
    ("acceleration sensors", ("mj_sensorAcc",)),
    ("integrator", ("mj_implicit",)),
)


def stage_times(m: mujoco.MjModel, d: mujoco.MjData, states: list[dict[str, np.ndarray]], repeats: int) -> dict[str, float]:
    """Microseconds per step of each stage of :data:`STAGES` (the minimum over ``repeats``)."""
    best = {name: float("inf") for name, _ in STAGES}
    fns = [(name, [getattr(mujoco, f) for f in fs]) for name, fs in STAGES]
    for _ in range(repeats):
        acc = dict.fromkeys(best, 0.0)
        for s in states:
            d.qpos[:], d.qvel[:], d.act[:] = s["qpos"], s["qvel"], s["act"]
            d.time = s["time"]
            d.qacc_warmstart[:] = s["warm"]
            d.xfrc_applied[:] = s["xfrc"]
            d.ctrl[:] = s["ctrl"]
            for name, calls in fns:
                t0 = time.perf_counter()
                for f in calls:
                    f(m, d)
                acc[name] += time.perf_counter() - t0
        for name in best:
            best[name] = min(best[name], acc[name] / len(states))
    return {name: 1e6 * v for name, v in best.items()}


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--seconds", type=float, default=2.0)
    p.add_argument("--repeats", type=int, default=5)
    a = p.parse_args()
    ref_work = reference_workload()
    u, states = record_states(a.seconds)
    base = u.model
    feet = [mujoco.mj_name2id(base, mujoco.mjtObj.mjOBJ_GEOM, n) for n in ("left_foot_geom", "right_foot_geom")]
    # the reference step of every state
    m_ref = _copy(base)
    _reference_settings(m_ref)
    d = mujoco.MjData(m_ref)
    ref = []
    for s in states:
        _step_from(m_ref, d, s)
        ref.append((_foot_wrenches(m_ref, d, feet), d.qvel.copy()))
    out: dict[str, Any] = {}
    models = {name: _copy(base) for name in VARIANTS}
    for name, fn in VARIANTS.items():
        fn(models[name])
    datas = {name: mujoco.MjData(models[name]) for name in VARIANTS}
    best = dict.fromkeys(VARIANTS, float("inf"))
    sub = states[:: max(1, len(states) // 400)]
    for _ in range(a.repeats):  # interleaved, so that a neighbour's burst hits all alike
        for name in VARIANTS:
            m, dd = models[name], datas[name]
            t0 = time.perf_counter()
            for s in sub:
                _step_from(m, dd, s)
            best[name] = min(best[name], (time.perf_counter() - t0) / len(sub))
    # the cost of setting the state, to subtract: the same loop without mj_step
    t_set = float("inf")
    for _ in range(a.repeats):
        t0 = time.perf_counter()
        for s in sub:
            dd = datas["env"]
            dd.qpos[:], dd.qvel[:], dd.act[:] = s["qpos"], s["qvel"], s["act"]
            dd.time = s["time"]
            dd.qacc_warmstart[:] = s["warm"]
            dd.xfrc_applied[:] = s["xfrc"]
            dd.ctrl[:] = s["ctrl"]
        t_set = min(t_set, (time.perf_counter() - t0) / len(sub))
    for name in VARIANTS:
        m, dd = models[name], datas[name]
        fz_err, cop_err, v_err = [], [], []
        for s, (w_ref, v_ref) in zip(states, ref):
            _step_from(m, dd, s)
            w = _foot_wrenches(m, dd, feet)
            on = w_ref[:, 0] > 50.0
            if on.any():
                fz_err.append(float(np.max(np.abs(w[on, 0] - w_ref[on, 0]) / w_ref[on, 0])))
                cop_err.append(float(np.max(np.linalg.norm(w[on, 1:] - w_ref[on, 1:], axis=1))))
            v_err.append(float(np.max(np.abs(dd.qvel - v_ref))))
        out[name] = {"step_us": 1e6 * (best[name] - t_set), "fz_rel_err_p99": float(np.percentile(fz_err, 99)),
                     "cop_err_mm_p99": 1e3 * float(np.percentile(cop_err, 99)),
                     "qvel_err_max": float(np.max(v_err))}
    stages = stage_times(models["env"], datas["env"], sub, a.repeats)
    hum = gym.make("Humanoid-v5")
    hm, hd = hum.unwrapped.model, hum.unwrapped.data
    h_best = {30: float("inf"), 400: float("inf")}  # upright without contacts / falling onto the floor
    for n in h_best:
        for _ in range(a.repeats):
            hum.reset(seed=0)
            t0 = time.perf_counter()
            for _ in range(n):
                mujoco.mj_step(hm, hd)
            h_best[n] = min(h_best[n], (time.perf_counter() - t0) / n)
    ho = hm.opt
    humanoid = {"step_us_first_30": 1e6 * h_best[30], "step_us_first_400": 1e6 * h_best[400],
                "timestep_s": float(ho.timestep), "solver": int(ho.solver), "cone": int(ho.cone),
                "iterations": int(ho.iterations), "integrator": int(ho.integrator), "nv": int(hm.nv)}
    h_best = h_best[400]
    o = base.opt
    print(json.dumps({
        "benchmark": "bench_physics", "env": "wbc_bench/Push-v0 (J25) under MCB, seed 0",
        "states": len(states), "timed_states": len(sub),
        "machine": {"python": platform.python_version(), "cpu": platform.machine()},
        "env_settings": {"solver": int(o.solver), "cone": int(o.cone), "iterations": int(o.iterations),
                         "tolerance": float(o.tolerance), "noslip_iterations": int(o.noslip_iterations),
                         "impratio": float(o.impratio), "integrator": int(o.integrator), "nv": int(base.nv),
                         "nsensor": int(base.nsensor)},
        "stages_us": stages, "variants": out, "humanoid_v5_step_us": 1e6 * h_best, "humanoid_v5": humanoid,
        "env_over_humanoid_v5": out["env"]["step_us"] / (1e6 * h_best),
        "env_over_humanoid_v5_per_simulated_s": (out["env"]["step_us"] / float(o.timestep))
        / (1e6 * h_best / humanoid["timestep_s"]),
        "reference": ref_work,
    }, indent=2))


def _copy(m: mujoco.MjModel) -> mujoco.MjModel:
    import copy

    return copy.deepcopy(m)


if __name__ == "__main__":
    main()
