"""Evaluation throughput of the local backend with 1 and 2 workers; prints JSON.

Goal (issue [D]): >= 1.7x episodes per second from 1 to 2 workers. The protocol is
``--episodes`` episodes of ``wbc_bench/Stand-v0`` for ``--seconds`` simulated seconds
with ``--policy`` (default pd_hold), evaluated end to end by
:func:`wbc_bench.scoring.evaluate.evaluate` into a temporary directory: 1 worker runs
in-process; 2 workers are the calling process plus one spawn-context pool process, so
the 2-worker time includes starting that process (importing MuJoCo/Pinocchio). The 1-load average is
printed because the cores may be shared, and so is ``cores_used`` (CPU seconds of the
process and its workers / wall seconds: 2 workers reach ~2 only if both cores are free);
each worker count is run ``--repeats`` times
(interleaved) and the fastest run is reported. Usage::

    python benchmarks/bench_eval.py [--episodes 16] [--seconds 1.0] [--policy pd_hold] [--repeats 2]
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import tempfile
import time
from pathlib import Path

from wbc_bench.scoring.evaluate import evaluate


def _cpu() -> float:
    """User + system CPU seconds of this process and its finished children."""
    a, b = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return a.ru_utime + a.ru_stime + b.ru_utime + b.ru_stime


def _protocol(d: Path, episodes: int, seconds: float) -> Path:
    p = d / "bench.yaml"
    p.write_text(f"name: bench\ndescription: bench_eval\nepisode_seconds: {seconds}\n"
                 f"bootstrap: {{reps: 200, seed: 0}}\n"
                 f"entries:\n  - {{ladder: stand, levels: [nominal], seeds: {{start: 0, count: {episodes}}}}}\n")
    return p


def run(workers: int, episodes: int, seconds: float, policy: str) -> dict:
    with tempfile.TemporaryDirectory() as d:
        proto = _protocol(Path(d), episodes, seconds)
        c0 = _cpu()
        t0 = time.perf_counter()
        doc = evaluate(policy, proto, workers=workers, out=Path(d) / "r.json", progress=False)
        wall = time.perf_counter() - t0
        cpu = _cpu() - c0
    ep = [e["wall_s"] for e in doc["episodes"]]
    return {"workers": workers, "episodes": episodes, "wall_s": wall, "episodes_per_s": episodes / wall,
            "cpu_s": cpu, "cores_used": cpu / wall,
            "mean_episode_wall_s": sum(ep) / len(ep), "pis": {e["key"]: e["pis"] for e in doc["episodes"]}}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--episodes", type=int, default=16)
    ap.add_argument("--seconds", type=float, default=1.0)
    ap.add_argument("--policy", default="pd_hold")
    ap.add_argument("--repeats", type=int, default=2, help="best of this many runs per worker count")
    a = ap.parse_args()
    load0 = os.getloadavg()[0]
    # best of --repeats (interleaved), since other processes may share the cores
    runs1, runs2 = [], []
    for _ in range(a.repeats):
        runs1.append(run(1, a.episodes, a.seconds, a.policy))
        runs2.append(run(2, a.episodes, a.seconds, a.policy))
    r1 = min(runs1, key=lambda r: r["wall_s"])
    r2 = min(runs2, key=lambda r: r["wall_s"])
    same = r1.pop("pis") == r2.pop("pis")
    speedup = r2["episodes_per_s"] / r1["episodes_per_s"]
    print(json.dumps({
        "benchmark": "bench_eval",
        "machine": {"python": platform.python_version(), "cpu_count": os.cpu_count(),
                    "loadavg_1min_before": load0, "loadavg_1min_after": os.getloadavg()[0]},
        "protocol": {"env": "wbc_bench/Stand-v0", "policy": a.policy, "episodes": a.episodes,
                     "episode_seconds": a.seconds, "best_of": a.repeats},
        "workers_1": r1, "workers_2": r2,
        "speedup_2_over_1": speedup, "goal_speedup": 1.7, "goal_met": speedup >= 1.7,
        "same_pis_1_and_2_workers": same,
    }, indent=2))


if __name__ == "__main__":
    main()
