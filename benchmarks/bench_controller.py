"""MCB control-tick cost per stage and closed-loop real-time factor; prints JSON.

Stages (issue [B]): estimation (incl. the Pinocchio pass it shares with the model),
model terms, compliances + QP build, QP solve, torque mapping (incl. null space).
Real-time factor: simulated seconds per wall-clock second for MCB + physics at 1 kHz on
Stand-v0, one core, through ``env.step`` with the default full info (and with
``info_level="minimal"``). Goals: >= 5x real time (stretch 10x), QP
solve <= 30 us for 4 end-effectors; the calls of MCB-ACT (issue [G], with the time to
rebuild its polyhedron on a contact change), MCB+ and MCB-PC (issue [E]) within 1.5x of
MCB's, HMCB, LIPM-MPC (issue [K]: MCB's tick plus the disturbance observer and the
offline MPC gains) and LI-MPC (its cQP solved at 20 Hz, the plan tracked at 1 kHz) beside
them; on WallStep-v0 (E17, feet and both hands supporting) LI-MPC's MPC solve time
(median, max) and call time against MCB's, and both closed-loop real-time factors; each
call time with its 99th percentile and maximum over the ticks of that run, and MCB's call
over the same run's raw ``mj_step`` (``tick_over_mj_step``). ``beside_the_loop``: the
work that runs in the helper process (MCB-ACT's polyhedra on HandSupport-v0's contact
switches, LI-MPC's solves on WallStep-v0) against the same work inside the ticks: each
episode's call median, p99, max after 20 ticks, the max less the time a call waited for
the helper (a simulation faster than real time catching up), and the waits. Each number is the median over ticks of the best of
``--repeats`` runs, the real-time factors the best of ``max(3 repeats, 9)`` runs of
``--seconds`` (default 1 s) each (the machines here are shared and noisy). Usage:
``python benchmarks/bench_controller.py [--ticks 2000] [--repeats 3]``.
"""

from __future__ import annotations

import argparse
import json
import platform
import time

import gymnasium as gym
import numpy as np

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy
from _reference import reference_workload

#: LIPM-MPC (thesis 8.1; no online solve: its gains are offline), built by module path
LIPM_MPC = "wbc_bench.controllers.lipm_mpc:LIPMBalancer"
#: LI-MPC (thesis 8.2), built by module path
LI_MPC = "wbc_bench.controllers.li_mpc:LockedInertiaBalancer"
KEYS = {LIPM_MPC: "lipm_mpc", LI_MPC: "li_mpc"}


def stage_times(ticks: int) -> dict[str, float]:
    env = gym.make("wbc_bench/Stand-v0", episode_seconds=1e3)
    pol = make_policy("mcb", env)
    obs, _ = env.reset(seed=0)
    pol.reset()
    for _ in range(20):
        obs, *_ = env.step(pol(obs))
    rec = {k: [] for k in ("estimation", "model_terms", "compliance_qp_build", "qp_solve", "torque_mapping", "tick")}
    o = env.unwrapped.obs_as_dict(obs)
    pc = time.perf_counter
    for _ in range(ticks):
        t0 = pc()
        q = o  # the state stage, split into estimator and model update
        na = len(pol.act)
        qj = np.empty(pol.n); dq = np.empty(pol.n)
        qj[pol.act] = q["joint_pos"][:na]; qj[pol.model.passive_idx] = q["joint_pos"][na:]
        dq[pol.act] = q["joint_vel"][:na]; dq[pol.model.passive_idx] = q["joint_vel"][na:]
        # the tick's path: one Pinocchio pass (base at the origin) for estimator and model
        est = pol.estimator.update_from_model(qj, dq, q["imu_quat"], q["imu_gyro"])
        t1 = pc()
        qq, vv = pol.estimator.to_pinocchio(est, qj, dq)
        st = pol.model.update_from_relative(qq, vv, est.R_b, est.x_b)
        t2 = pc()
        pol._control(st)  # compliances + QP build + solve + mapping
        t3 = pc()
        rec["estimation"].append(t1 - t0)
        rec["model_terms"].append(t2 - t1)
        solve = pol.diagnostics["solve_time_s"]
        rec["qp_solve"].append(solve)
        # torque mapping measured separately below; QP build = rest of _control
        t4 = pc()
        tau_pose = -pol.K_pose * (st.q[7:] - pol.q_d) - pol.D_pose * st.v[6:]
        _ = -pol._JT @ pol.diagnostics["F_opt"].ravel() + pol._null_projected(st, tau_pose)
        t5 = pc()
        rec["torque_mapping"].append(t5 - t4)
        rec["compliance_qp_build"].append((t3 - t2) - solve - (t5 - t4))
        rec["tick"].append((t3 - t0))
        obs, *_ = env.step(pol(obs))
        o = env.unwrapped.obs_as_dict(obs)
    return {k: 1e6 * float(np.median(v)) for k, v in rec.items()}


def realtime_factor(seconds: float, info_level: str = "full") -> float:
    env = gym.make("wbc_bench/Stand-v0", episode_seconds=seconds, info_level=info_level)
    pol = make_policy("mcb", env)
    obs, _ = env.reset(seed=0)
    pol.reset()
    t0 = time.perf_counter()
    done = False
    while not done:
        obs, _, term, trunc, _ = env.step(pol(obs))
        done = term or trunc
    return seconds / (time.perf_counter() - t0)


def _drain_helper() -> None:
    """Wait until the helper process (MCB-ACT's polyhedra, LI-MPC's solves) has finished
    the work submitted so far: it runs its jobs in order, so a trivial job's return means
    it is idle. On a 2-core machine a busy helper slows the measured ticks by up to 1.5x."""
    from wbc_bench.wbc.feasibility import background

    if background.helper_pid() is not None:
        background.collect(background.submit(len, ()))


def _mj_step_window(env: gym.Env, steps: int = 200) -> float:
    """Median seconds of a raw ``mj_step`` of ``env``'s scene over ``steps`` steps from its
    ``stand`` keyframe (the reference of :mod:`_reference`, timed where it is needed; the
    median, as for the ticks, so that a preempted step does not count)."""
    import mujoco

    m, d = env.unwrapped.model, env.unwrapped.data
    mujoco.mj_resetDataKeyframe(m, d, m.key("stand").id)
    dts = np.empty(steps)
    for k in range(steps):
        t0 = time.perf_counter()
        mujoco.mj_step(m, d)
        dts[k] = time.perf_counter() - t0
    return float(np.median(dts))


def variants_vs_mcb(ticks: int, repeats: int) -> dict[str, float]:
    """Median policy-call time of MCB-ACT, MCB+ and MCB-PC vs MCB on Stand-v0 (goals:
    each ratio <= 1.5, issues [G] and [E]), and the time to rebuild the feet's
    feasible-wrench polyhedron (uncached), as on a contact change.

    The controllers run interleaved, ``repeats`` rounds of one window each, with a raw
    ``mj_step`` window (Stand keyframe) before each round's MCB. The ratios
    (``*_over_mcb``, ``mcb_over_mj_step``) are the median over the rounds of the ratio
    within a round (seconds apart: a neighbour's burst that slows a round slows both
    sides); the absolute times are the best round's (context only)."""
    from wbc_bench.wbc.feasibility import FeasibleWrenchPolyhedron

    out = {}
    names = ("mcb", "mcb_act", "mcb_plus", "mcb_pc", "hmcb", LIPM_MPC, LI_MPC)
    best = dict.fromkeys(names, float("inf"))
    meds: dict[str, list[float]] = {n: [] for n in names}
    mj: list[float] = []
    tails: dict[str, tuple[float, float]] = {}
    ref_env = gym.make("wbc_bench/Stand-v0")
    for _ in range(repeats):  # the controllers interleaved, so that a neighbour's burst hits them alike
        for name in names:
            env = gym.make("wbc_bench/Stand-v0", episode_seconds=1e3)
            pol = make_policy(name, env)
            obs, _ = env.reset(seed=0)
            pol.reset()
            for _ in range(20):
                obs, *_ = env.step(pol(obs))
            _drain_helper()  # an earlier controller's helper work must not share the cores with this one's ticks
            if name == "mcb":
                mj.append(_mj_step_window(ref_env))
            dts = []
            for _ in range(ticks):
                t0 = time.perf_counter()
                a = pol(obs)
                dts.append(time.perf_counter() - t0)
                obs, *_ = env.step(a)
            med = float(np.median(dts))
            meds[name].append(med)
            if med < best[name]:  # the tail of the run with the best median (a 1 kHz loop lives by its worst tick)
                best[name] = med
                tails[name] = (float(np.percentile(dts, 99)), float(np.max(dts)))
            if name == "mcb_act" and "polyhedron_rebuild_ms" not in out:
                t0 = time.perf_counter()
                FeasibleWrenchPolyhedron(pol.poly.contacts)
                out["polyhedron_rebuild_ms"] = 1e3 * (time.perf_counter() - t0)
                out["polyhedron_facets"] = pol.poly.n_facets
    for name in names:
        key = KEYS.get(name, name)
        out[f"{key}_call_us"] = 1e6 * best[name]
        out[f"{key}_call_p99_us"] = 1e6 * tails[name][0]
        out[f"{key}_call_max_us"] = 1e6 * tails[name][1]
    mcb = np.array(meds["mcb"])
    for name in names[1:]:
        out[f"{KEYS.get(name, name)}_over_mcb"] = float(np.median(np.array(meds[name]) / mcb))
    out["mj_step_us"] = 1e6 * min(mj)
    out["mcb_over_mj_step"] = float(np.median(mcb / np.array(mj)))
    out["rounds"] = repeats
    out["goal_over_mcb"] = 1.5
    ref_env.close()
    return out


def wall_step(repeats: int) -> dict[str, float]:
    """LI-MPC vs MCB on WallStep-v0 (E17: both feet and hands supporting, the previewed
    steps): per controller the median, p99 and max call over a whole episode (6.5 s), the
    closed-loop real-time factor through ``env.step`` (minimal info), and LI-MPC's MPC
    solve time (median, max over its solves); the best of ``repeats`` episodes."""
    out: dict[str, float] = {}
    for name, key in (("mcb", "mcb"), (LI_MPC, "li_mpc")):
        best = None
        for _ in range(repeats):
            env = gym.make("wbc_bench/WallStep-v0", info_level="minimal")
            pol = make_policy(name, env)
            obs, _ = env.reset(seed=0)
            pol.reset()
            dts, solves = [], []
            t_start = time.perf_counter()
            done = False
            while not done:
                t0 = time.perf_counter()
                a = pol(obs)
                dts.append(time.perf_counter() - t0)
                n = pol.diagnostics.get("mpc_solves", 0)
                if n > len(solves):
                    solves.append(pol.diagnostics["mpc_solve_time_s"])
                obs, _, term, trunc, _ = env.step(a)
                done = term or trunc
            wall = time.perf_counter() - t_start
            r = {"call_us": 1e6 * float(np.median(dts)), "call_p99_us": 1e6 * float(np.percentile(dts, 99)),
                 "call_max_us": 1e6 * float(np.max(dts)), "realtime_factor": env.unwrapped.data.time / wall}
            if solves:
                r.update(mpc_solve_median_ms=1e3 * float(np.median(solves)), mpc_solve_max_ms=1e3 * float(np.max(solves)),
                         mpc_solves=len(solves), mpc_variables=pol.mpc.n_vars, mpc_rows=pol.mpc.n_rows)
            if best is None or r["call_us"] < best["call_us"]:
                best = r
        out.update({f"{key}_{k}": v for k, v in best.items()})
    out["li_mpc_over_mcb"] = out["li_mpc_call_us"] / out["mcb_call_us"]
    return out


def _episode_ticks(env_id: str, name: str, kwargs: dict, waits: tuple[str, str]) -> dict[str, float]:
    """One episode of ``name`` on ``env_id``: the calls' median, p99 and max after the
    first 20 ticks, the max less the time a call waited for the helper process
    (``waits``: the diagnostics' count and seconds), those counts, and the real-time factor."""
    from wbc_bench.wbc.feasibility import background, clear_cache

    env = gym.make(env_id, info_level="minimal")
    pol = make_policy(name, env, **kwargs)
    clear_cache()  # every polyhedron built anew, here and in the helper (not from an earlier repeat)
    background.collect(background.submit(clear_cache))
    obs, _ = env.reset(seed=0)
    pol.reset()
    dts, own = [], []
    t_start = time.perf_counter()
    done = False
    while not done:
        w0 = pol.diagnostics.get(waits[1], 0.0)
        t0 = time.perf_counter()
        a = pol(obs)
        dt = time.perf_counter() - t0
        dts.append(dt)
        own.append(dt - (pol.diagnostics.get(waits[1], 0.0) - w0))
        obs, _, term, trunc, _ = env.step(a)
        done = term or trunc
    wall = time.perf_counter() - t_start
    d, o = np.array(dts[20:]), np.array(own[20:])
    return {"call_us": 1e6 * float(np.median(d)), "call_p99_us": 1e6 * float(np.percentile(d, 99)),
            "call_max_us": 1e6 * float(d.max()), "call_max_less_waits_us": 1e6 * float(o.max()),
            "first_call_ms": 1e3 * dts[0], "waits": int(pol.diagnostics.get(waits[0], 0)),
            "wait_s": float(pol.diagnostics.get(waits[1], 0.0)),
            "tick_builds": int(pol.diagnostics.get("polyhedron_tick_builds", 0)),
            "realtime_factor": env.unwrapped.data.time / wall}


def contact_switch(repeats: int) -> dict[str, float]:
    """MCB-ACT on HandSupport-v0 (E10: the hand becomes a support at 1 s, the right foot is
    released at 3 s and lifted), its polyhedra built beside the loop (default) and inside
    the ticks that need them (``polyhedron_delay=None``); and LI-MPC on WallStep-v0 solving
    beside the loop (default) and inside its solve ticks (``solve_delay=None``). Per case
    the episode with the smallest max call of ``repeats``."""
    cases = {"mcb_act": ("wbc_bench/HandSupport-v0", "mcb_act", {}, ("polyhedron_waits", "polyhedron_wait_s")),
             "mcb_act_in_tick": ("wbc_bench/HandSupport-v0", "mcb_act", {"polyhedron_delay": None},
                                 ("polyhedron_waits", "polyhedron_wait_s")),
             "li_mpc": ("wbc_bench/WallStep-v0", LI_MPC, {}, ("mpc_waits", "mpc_wait_s")),
             "li_mpc_in_tick": ("wbc_bench/WallStep-v0", LI_MPC, {"solve_delay": None}, ("mpc_waits", "mpc_wait_s"))}
    out: dict[str, float] = {}
    for key, args in cases.items():
        best = min((_episode_ticks(*args) for _ in range(repeats)), key=lambda r: r["call_max_us"])
        out.update({f"{key}_{k}": v for k, v in best.items()})
    return out


def main() -> None:
    p = argparse.ArgumentParser()
    p.add_argument("--ticks", type=int, default=2000)
    p.add_argument("--repeats", type=int, default=3)
    p.add_argument("--seconds", type=float, default=1.0)
    a = p.parse_args()
    runs = [stage_times(a.ticks) for _ in range(a.repeats)]
    stages = {k: min(r[k] for r in runs) for k in runs[0]}
    # the best of many short runs, full and minimal info interleaved: on a shared machine a
    # neighbour's burst lasts seconds, and one long run rarely misses all of them
    n_rtf = max(3 * a.repeats, 9)
    rtf = rtf_min = 0.0
    for _ in range(n_rtf):
        rtf = max(rtf, realtime_factor(a.seconds))
        rtf_min = max(rtf_min, realtime_factor(a.seconds, "minimal"))
    out = {
        "benchmark": "bench_controller", "controller": "mcb", "env": "wbc_bench/Stand-v0",
        "end_effectors": 4, "machine": {"python": platform.python_version(), "cpu": platform.machine()},
        "stage_median_us": stages, "realtime_factor": rtf, "realtime_factor_minimal_info": rtf_min,
        "variants": variants_vs_mcb(min(a.ticks, 1000), max(a.repeats, 5)),
        "wall_step": wall_step(a.repeats),
        "beside_the_loop": contact_switch(a.repeats),
        "goals": {"realtime_factor": 5.0, "realtime_factor_stretch": 10.0, "qp_solve_us": 30.0},
        "reference": reference_workload(),
    }
    out["tick_over_mj_step"] = out["variants"]["mcb_over_mj_step"]  # within the variants' rounds
    print(json.dumps(out, indent=2))


if __name__ == "__main__":
    main()
