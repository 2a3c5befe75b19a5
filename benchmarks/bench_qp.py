"""Speed and accuracy of the wrench-distribution cQP backends; prints JSON.

Scenario: TORO-sized multi-contact stance, psi = 4 support end-effectors (two
feet, two hands on a table), 11 contact rows each (thesis 3.42) = 44 rows,
n = 25 joints -> 25 two-sided torque rows (= 2n one-sided rows of 6.14),
24 variables.  A sequence of ``--ticks`` warm problems is generated first (CoM
random walk, smoothly varying CoM compliance wrench with pushes, slowly
drifting J'^T), then every backend runs ``update(); solve()`` over the same
sequence.  Times are wall-clock per tick (perf_counter_ns).

    python benchmarks/bench_qp.py [--ticks 2000] [--seed 0] [--repeats 3]
"""

from __future__ import annotations

import argparse
import gc
import json
import platform
import time
from importlib import metadata

import numpy as np

from wbc_bench.wbc.qp import (
    G0,
    QPStatus,
    WrenchDistributionQP,
    available_backends,
    stacked_contact_map,
)

MASS = 76.4
MG = MASS * 9.81
N_JOINTS = 25


def rect_contact_rows(px, py, mu, f_min):
    """(3.42), CoP rows with tau = p x f (see tests/test_wrench_qp.py)."""
    (pxn, pxx), (pyn, pyx) = px, py
    m = mu / np.sqrt(2.0)
    A = np.array([
        [0, 0, -1, 0, 0, 0],
        [0, 0, pxn, 0, 1, 0],
        [0, 0, -pxx, 0, -1, 0],
        [0, 0, pyn, -1, 0, 0],
        [0, 0, -pyx, 1, 0, 0],
        [1, 0, -m, 0, 0, 0],
        [-1, 0, -m, 0, 0, 0],
        [0, -pxn, m * pxn, 0, -m, 1],
        [0, pxn, m * pxn, 0, -m, -1],
        [0, pxx, -m * pxx, 0, m, -1],
        [0, -pxx, -m * pxx, 0, m, 1],
    ], dtype=float)
    b = np.zeros(11)
    b[0] = -f_min
    return A, b


def joint_map(rng, x_ee):
    """A J'^T with humanoid structure (n = 25: 2 x 6 legs, 3 waist, 2 x 5 arms).

    Joint j with axis a_j at p_j on the chain of end-effector i sees
    tau_j = a_j . (tau_i + (x_i - p_j) x f_i), i.e. row block
    [a_j^T S(x_i - p_j), a_j^T]; waist joints see both hands.
    """
    JT = np.zeros((N_JOINTS, 24))
    axes = np.eye(3)

    def chain(rows, ee, base, tip):
        for k, j in enumerate(rows):
            a = axes[k % 3] + rng.normal(0, 0.1, 3)
            a /= np.linalg.norm(a)
            p = base + (tip - base) * (k + 0.5) / len(rows) + rng.normal(0, 0.03, 3)
            r = x_ee[ee] - p
            JT[j, 6 * ee:6 * ee + 3] = -np.cross(r, a)  # a . (r x f) = -(r x a) . f
            JT[j, 6 * ee + 3:6 * ee + 6] = a

    hip = np.array([0.0, 0.0, 0.9])
    chain(range(0, 6), 0, hip + [0, 0.1, 0], x_ee[0])
    chain(range(6, 12), 1, hip + [0, -0.1, 0], x_ee[1])
    chain(range(15, 20), 2, np.array([0.0, 0.2, 1.35]), x_ee[2])
    chain(range(20, 25), 3, np.array([0.0, -0.2, 1.35]), x_ee[3])
    for k, j in enumerate(range(12, 15)):  # waist: carries both arms
        a = axes[k]
        for ee in (2, 3):
            r = x_ee[ee] - (hip + [0, 0, 0.1])
            JT[j, 6 * ee:6 * ee + 3] = -np.cross(r, a)
            JT[j, 6 * ee + 3:6 * ee + 6] = a
    return JT


def make_sequence(n_ticks: int, seed: int) -> list[dict]:
    rng = np.random.default_rng(seed)
    foot_A, foot_b = rect_contact_rows((-0.08, 0.13), (-0.045, 0.045), 0.5, 50.0)
    hand_A, hand_b = rect_contact_rows((-0.03, 0.03), (-0.03, 0.03), 0.5, 10.0)
    x_ee = np.array([[0.0, 0.1, 0.0], [0.0, -0.1, 0.0], [0.4, 0.25, 0.9], [0.4, -0.25, 0.9]])
    A_c = np.vstack([foot_A, foot_A, hand_A, hand_A])
    b_c = np.concatenate([foot_b, foot_b, hand_b, hand_b])
    F_def = np.concatenate([[0, 0, 0.4 * MG, 0, 0, 0]] * 2 + [[0, 0, 0.1 * MG, 0, 0, 0]] * 2)
    weights = np.tile([1.0, 1.0, 1.0, 10.0, 10.0, 10.0], 4)
    Q_c = np.full(6, 1e4)
    JT0 = joint_map(rng, x_ee)
    tau_max = np.full(N_JOINTS, 150.0)
    tau_max[15:] = 40.0  # arms
    amp = np.array([80.0, 80.0, 100.0, 40.0, 40.0, 15.0])
    phase = rng.uniform(0, 2 * np.pi, 6)
    freq = rng.uniform(0.3, 2.0, 6)
    x_c = np.array([0.1, 0.0, 0.85])
    seq = []
    push = np.zeros(6)
    for k in range(n_ticks):
        t = k * 1e-3
        x_c = x_c + rng.normal(0.0, 2e-4, 3)
        x_c = np.clip(x_c, [0.0, -0.08, 0.8], [0.2, 0.08, 0.9])
        if k % 500 == 250:  # a push every 0.5 s, decaying
            push = rng.normal(0.0, 1.0, 6) * amp
        push *= 0.995
        F_cpl = amp * np.sin(2 * np.pi * freq * t + phase) * 0.5 + push
        JT = JT0 + 0.02 * np.sin(2 * np.pi * 0.5 * t)
        seq.append(dict(AdT=stacked_contact_map(x_ee, x_c), F_c_des=MG * G0 / 9.81 + F_cpl,
                        F_ref=F_def, weights=weights, Q_c=Q_c, A_contact=A_c, b_contact=b_c,
                        support=np.ones(4, bool), JT=JT, tau_max=tau_max))
    return seq


def stats_us(ns: np.ndarray) -> dict:
    us = ns / 1e3
    return {"mean": round(float(us.mean()), 2), "median": round(float(np.median(us)), 2),
            "p99": round(float(np.percentile(us, 99)), 2), "max": round(float(us.max()), 2)}


def run_backend(name: str, seq: list[dict], options: dict | None = None) -> tuple[dict, np.ndarray]:
    qp = WrenchDistributionQP(4, [11] * 4, N_JOINTS, solver=name, solver_options=options)
    t_up = np.empty(len(seq), dtype=np.int64)
    t_sol = np.empty(len(seq), dtype=np.int64)
    F = np.empty((len(seq), 24))
    iters = []
    viol = []
    n_active = []
    gc.collect()
    gc.disable()  # no collector pauses inside the timed loop
    for k, p in enumerate(seq):
        t0 = time.perf_counter_ns()
        qp.update(**p)
        t1 = time.perf_counter_ns()
        s = qp.solve()
        t2 = time.perf_counter_ns()
        t_up[k], t_sol[k] = t1 - t0, t2 - t1
        F[k] = s.F
        if s.iterations is not None:
            iters.append(s.iterations)
        if s.status is QPStatus.OPTIMAL:
            viol.append(s.max_violation)
            Ax = qp.A @ s.F
            n_active.append(int(np.sum((Ax >= qp.ub - 1e-6) | (Ax <= qp.lb + 1e-6))))
    gc.enable()
    return {
        "update_us": stats_us(t_up),
        "solve_us": stats_us(t_sol),
        "update_plus_solve_us": stats_us(t_up + t_sol),
        "fallbacks": qp.n_fallbacks,
        "iterations_median": float(np.median(iters)) if iters else None,
        "max_row_violation": float(max(viol)) if viol else None,
        "active_rows_median": float(np.median(n_active)) if n_active else None,
        "active_rows_max": int(max(n_active)) if n_active else None,
    }, F


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ticks", type=int, default=2000)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--repeats", type=int, default=3,
                    help="runs per backend, in rotating order; the run with the lowest "
                         "median update+solve time is reported (shared-CPU noise)")
    args = ap.parse_args()
    seq = make_sequence(args.ticks, args.seed)
    variants = [(b, b, None) for b in available_backends()]
    if "daqp" in available_backends():
        variants.insert(1, ("daqp[daqp.Model reused, warm start]", "daqp", {"reuse_model": True}))
    results = {}
    forces = {}
    medians: dict[str, list[float]] = {label: [] for label, _, _ in variants}
    for label, name, opts in variants:
        run_backend(name, seq[:50], opts)  # warm-up (imports, caches)
    for r in range(args.repeats):
        order = variants[r % len(variants):] + variants[:r % len(variants)]
        for label, name, opts in order:
            res, F = run_backend(name, seq, opts)
            med = res["update_plus_solve_us"]["median"]
            medians[label].append(med)
            if label not in results or med < results[label]["update_plus_solve_us"]["median"]:
                results[label], forces[label] = res, F
    for label in results:
        results[label]["update_plus_solve_median_us_per_repeat"] = medians[label]
    ref_label = "quadprog" if "quadprog" in forces else variants[0][0]
    AdT = np.stack([p["AdT"] for p in seq])
    com_ref = np.einsum("kij,kj->ki", AdT, forces[ref_label])
    for label in results:
        com = np.einsum("kij,kj->ki", AdT, forces[label])
        results[label][f"max_com_wrench_diff_vs_{ref_label}_N"] = float(np.abs(com - com_ref).max())
        results[label][f"max_F_diff_vs_{ref_label}_N"] = float(np.abs(forces[label] - forces[ref_label]).max())
    versions = {}
    for pkg in ("numpy", "scipy", "daqp", "osqp", "quadprog"):
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            versions[pkg] = None
    print(json.dumps({
        "benchmark": "wrench_qp",
        "problem": {"n_ee": 4, "n_var": 24, "contact_rows": 44, "torque_rows_two_sided": N_JOINTS,
                    "torque_rows_one_sided": 2 * N_JOINTS, "ticks": args.ticks, "seed": args.seed,
                    "repeats": args.repeats, "Q_c": 1e4, "Q_sup": [1, 1, 1, 10, 10, 10]},
        "machine": {"python": platform.python_version(), "processor": platform.processor() or platform.machine()},
        "versions": versions,
        "backends": results,
    }, indent=2))


if __name__ == "__main__":
    main()
