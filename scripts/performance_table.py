"""Write docs/performance.md from the committed benchmark JSONs (benchmarks/results/).

    python scripts/performance_table.py

Each table is one benchmark run; its numbers are compared with the references measured in
the same process (``reference.mj_step_us``: one raw ``mj_step`` of the Stand scene;
``humanoid_v5_step_us``: Gymnasium's Humanoid-v5), since the machines are shared and
absolute microseconds move by 5-60 % between runs.
"""

from __future__ import annotations

import json
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
RES = ROOT / "benchmarks" / "results"
STAGE_POS = "position: kinematics, inertia, collision, constraint rows"


def _load(name: str) -> dict:
    return json.loads((RES / f"{name}.json").read_text())


def _f(x: float, fmt: str = ".1f") -> str:
    return format(x, fmt)


def controller_section(c: dict) -> list[str]:
    v, s, ref = c["variants"], c["stage_median_us"], c["reference"]
    mj = v.get("mj_step_us", ref["mj_step_us"])
    rows = ["| controller | median (µs) | p99 (µs) | max (µs) | / MCB | / mj_step |", "|---|---|---|---|---|---|"]
    for name in ("mcb", "mcb_plus", "mcb_pc", "mcb_act", "hmcb", "lipm_mpc", "li_mpc"):
        if f"{name}_call_us" not in v:
            continue
        med = v[f"{name}_call_us"]
        # the ratios within the benchmark's interleaved rounds where it gives them
        over_mcb = 1.0 if name == "mcb" else v.get(f"{name}_over_mcb", med / v["mcb_call_us"])
        over_mj = over_mcb * v["mcb_over_mj_step"] if "mcb_over_mj_step" in v else med / mj
        rows.append(f"| `{name}` | {_f(med)} | {_f(v[f'{name}_call_p99_us'])} | {_f(v[f'{name}_call_max_us'])} | "
                    f"{_f(over_mcb, '.2f')} | {_f(over_mj, '.2f')} |")
    stages = ["| MCB stage | median (µs) |", "|---|---|"] + [f"| {k} | {_f(x)} |" for k, x in s.items()]
    w = c.get("wall_step")
    wall = [] if w is None else [
        f"WallStep-v0 (E17: feet and both hands supporting, previewed steps), one episode: LI-MPC's cQP "
        f"({w['li_mpc_mpc_variables']} variables, {w['li_mpc_mpc_rows']} rows) solved {w['li_mpc_mpc_solves']} times "
        f"at 20 Hz in {_f(w['li_mpc_mpc_solve_median_ms'], '.2f')} ms median, {_f(w['li_mpc_mpc_solve_max_ms'], '.2f')} ms "
        f"max; its call {_f(w['li_mpc_call_us'])} µs median (p99 {_f(w['li_mpc_call_p99_us'])}, max "
        f"{_f(w['li_mpc_call_max_us'])}) against MCB's {_f(w['mcb_call_us'])} µs (p99 {_f(w['mcb_call_p99_us'])}, max "
        f"{_f(w['mcb_call_max_us'])}); closed-loop real-time factor {_f(w['li_mpc_realtime_factor'], '.1f')} "
        f"(MCB {_f(w['mcb_realtime_factor'], '.1f')}).", ""]
    return ["## The control tick (`benchmarks/bench_controller.py`)", "",
            "Stand-v0, one call of the policy (estimation, model, tasks, cQP, torques): " +
            (f"the times of the best of {v['rounds']} interleaved rounds, the ratios the median over the rounds of "
             f"each round's ratio (a raw `mj_step` window before each round's MCB; best {_f(mj)} µs)."
             if "rounds" in v else f"best of interleaved repeats; the same run's raw `mj_step`: {_f(mj)} µs.") +
            f" Closed loop (env step + MCB): real-time "
            f"factor {_f(c['realtime_factor'], '.1f')} (minimal info {_f(c['realtime_factor_minimal_info'], '.1f')}); "
            f"MCB tick / mj_step {_f(c['tick_over_mj_step'], '.2f')}. MCB-ACT's feasibility polyhedron "
            f"({v.get('polyhedron_facets', '?')} facets) takes {_f(v.get('polyhedron_rebuild_ms', float('nan')))} ms "
            "to build (uncached); after the first tick it is built beside the control loop (below).", "",
            *rows, "", *stages, "", *wall, *beside_section(c.get("beside_the_loop"))]


def beside_section(b: dict | None) -> list[str]:
    """The work of the helper process (wbc/feasibility/background.py) against the same work in the ticks."""
    if not b:
        return []
    rows = ["| controller, env | work | median (µs) | p99 (µs) | max (µs) | max less waits (µs) | waits (s) | "
            "builds in a tick |", "|---|---|---|---|---|---|---|---|"]
    for key, label, work in (("mcb_act", "`mcb_act`, HandSupport-v0", "polyhedra beside the loop"),
                             ("mcb_act_in_tick", "`mcb_act`, HandSupport-v0", "polyhedra in the ticks"),
                             ("li_mpc", "`li_mpc`, WallStep-v0", "MPC solves beside the loop"),
                             ("li_mpc_in_tick", "`li_mpc`, WallStep-v0", "MPC solves in the ticks")):
        if f"{key}_call_us" not in b:
            continue
        rows.append(f"| {label} | {work} | {_f(b[f'{key}_call_us'])} | {_f(b[f'{key}_call_p99_us'])} | "
                    f"{_f(b[f'{key}_call_max_us'])} | {_f(b[f'{key}_call_max_less_waits_us'])} | "
                    f"{b[f'{key}_waits']} ({_f(b[f'{key}_wait_s'], '.3f')}) | {b[f'{key}_tick_builds']} |")
    return ["### Work beside the control loop", "",
            "MCB-ACT's polyhedra (a planned support's from the poses when its transition starts, used when "
            "its rows come on; the releases' when a configuration is adopted; an unplanned configuration's "
            "used 0.5 s after it appears; a release's CoM shift points) and LI-MPC's cQP (its plan used 10 ms "
            "after the state it is solved from) run in a helper process, "
            "`wbc_bench.wbc.feasibility.background`; each "
            "result is collected at a tick fixed when it was submitted, so the runs are the same on any "
            "machine. One episode each, calls after the first 20 ticks; \"max less waits\" leaves out "
            "the time a call waited for the helper (the simulation, faster than real time, catching up "
            "with work a real-time system runs beside its loop); \"builds in a tick\": polyhedra "
            "built inside a tick after the first; the polyhedron caches are emptied before each episode "
            "(cold builds).", "", *rows, ""]


def physics_section(p: dict) -> list[str]:
    st = p["stages_us"]
    rows = ["| stage | µs per step |", "|---|---|"] + [f"| {k} | {_f(x)} |" for k, x in st.items()]
    var = ["| setting | µs per step | f_z error (p99, relative) | CoP error (p99, mm) | max qvel error |",
           "|---|---|---|---|---|"]
    for k, x in p["variants"].items():
        var.append(f"| `{k}` | {_f(x['step_us'])} | {x['fz_rel_err_p99']:.1e} | {x['cop_err_mm_p99']:.4f} | "
                   f"{x['qvel_err_max']:.1e} |")
    e, h = p["env_settings"], p["humanoid_v5"]
    return ["## The physics step (`benchmarks/bench_physics.py`)", "",
            f"{p['env']}: {p['states']} recorded states, one `mj_step` from each ({p['timed_states']} timed). "
            f"The envs' settings: Newton solver, elliptic cones, impratio {e['impratio']:g}, tolerance "
            f"{e['tolerance']:g}, {e['iterations']} iterations, no noslip, implicitfast, nv {e['nv']}, "
            f"{e['nsensor']} sensors, 1 ms timestep (the 1 kHz control rate). Gymnasium's Humanoid-v5 in the "
            f"same process (nv {h['nv']}, {h['timestep_s'] * 1e3:g} ms timestep, PGS solver, pyramidal cones, "
            f"{h['iterations']} iterations, RK4): {_f(h['step_us_first_30'])} µs per `mj_step` upright without "
            f"contacts, {_f(h['step_us_first_400'])} µs over its first 400 steps (falling onto the floor). Ours "
            f"/ theirs: {_f(p['env_over_humanoid_v5'], '.2f')} per `mj_step`, "
            f"{_f(p['env_over_humanoid_v5_per_simulated_s'], '.2f')} per simulated second.", "",
            "Where the step's time goes (mj_forward stage by stage, then the integrator; the stages' sum "
            "exceeds one `mj_step` by the Python calls):", "", *rows, "",
            "What each setting costs and buys, against a reference step of tight settings (Newton, elliptic, "
            "tolerance 1e-12, 1000 iterations, 10 noslip iterations) from the same state: the error of each "
            "loaded foot's f_z and CoP, and of the next velocities.", "", *var, "",
            _physics_reading(p), ""]


def _physics_reading(p: dict) -> str:
    v = p["variants"]
    env = v["env"]["step_us"]

    def pct(k: str) -> str:
        return f"{100.0 * (v[k]['step_us'] / env - 1.0):+.0f} %"

    return (f"Reading: the constraint solver and the position stage (collision, constraint rows) are "
            f"{100.0 * (p['stages_us']['constraint solver'] + p['stages_us'][STAGE_POS]) / sum(p['stages_us'].values()):.0f} % "
            f"of the step. The envs' settings are at the accurate end of what costs the same: tolerance 1e-6 "
            f"({pct('tolerance_1e-6')}) or Euler ({pct('euler')}) save little; pyramidal cones cost "
            f"{pct('pyramidal')} and give a {100 * v['pyramidal']['fz_rel_err_p99']:.0f} % f_z error; impratio 1 "
            f"(soft friction) a {v['impratio_1']['cop_err_mm_p99']:.1f} mm CoP error; the CG solver costs "
            f"{pct('solver_cg')}; 10 Newton iterations cost the same (Newton converges in a few) but leave "
            f"velocity errors of {v['iterations_10']['qvel_err_max']:.2f} m/s or rad/s on some states; noslip "
            f"costs {pct('noslip_2')}. Skipping the sensors saves {pct('no_sensors')}.")


def rl_section(r: dict, e: dict) -> list[str]:
    res = r["residual_push_mcb"]
    return ["## RL stepping (`benchmarks/bench_rl.py`, `benchmarks/bench_env.py`)", "",
            "| what | steps/s per core |", "|---|---|",
            f"| pd mode, full info | {_f(r['pd_full']['steps_per_cpu_s'], '.0f')} |",
            f"| pd mode, minimal info | {_f(r['pd_minimal']['steps_per_cpu_s'], '.0f')} |",
            f"| raw physics ceiling (20 x mj_step) | {_f(r['raw_ceiling_mj_step_x20']['steps_per_cpu_s'], '.0f')} |",
            f"| residual RL on MCB (agent steps) | {_f(res['agent_steps_per_cpu_s'], '.0f')} |", "",
            f"Torque-mode env step over one raw `mj_step`: {_f(e['torque_mode']['overhead_us'])} µs "
            f"(python-only step {_f(e['torque_mode_python_only']['python_only_step_us'])} µs).", ""]


def main() -> None:
    out = ["# Performance", "",
           "Measured on this project's machines (2 shared x86_64 cores); regenerate with the benchmark "
           "scripts, then `python scripts/performance_table.py`. Compare runs as ratios to the same run's "
           "references, not in absolute microseconds.", ""]
    out += controller_section(_load("bench_controller"))
    if (RES / "bench_physics.json").is_file():
        out += physics_section(_load("bench_physics"))
    out += rl_section(_load("bench_rl"), _load("bench_env"))
    (ROOT / "docs" / "performance.md").write_text("\n".join(out) + "\n")


if __name__ == "__main__":
    main()
