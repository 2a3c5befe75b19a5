"""Push limits of MCB and pd_hold on every robot (docs/robots.json, rendered by
scripts/robots_page.py): Push-v0's 0.1 s push on the pelvis at t = 1 s, 4 s episodes,
impulses of dv x the robot's mass for dv = 0.20 ... 0.50 m/s, seeds 0-3; a level fails
when >= 30 % of its seeds fall (the leaderboard's DYSTURBANCE rule). The largest survived
level is the robot's push limit for that controller.

    python scripts/robot_zoo_limits.py [--workers 2]
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
OUT = ROOT / "docs" / "robots.json"
DV = (0.20, 0.25, 0.30, 0.35, 0.40, 0.45, 0.50)
SEEDS = (0, 1, 2, 3)
POLICIES = ("mcb", "pd_hold")


def _episode(task: tuple[str, str, float, int]) -> dict:
    import gymnasium as gym

    import wbc_bench  # noqa: F401
    from wbc_bench.controllers import make_policy
    from wbc_bench.robots import get_robot

    robot, policy, dv, seed = task
    impulse = round(dv * get_robot(robot).mass, 1)
    env = gym.make("wbc_bench/Push-v0", robot=robot, impulse=impulse, episode_seconds=4.0)
    pol = make_policy(policy, env)
    obs, _ = env.reset(seed=seed)
    pol.reset()
    while True:
        obs, _, term, trunc, info = env.step(pol(obs))
        if term or trunc:
            break
    return {"robot": robot, "policy": policy, "dv": dv, "impulse": impulse, "seed": seed, "fallen": bool(term),
            "time": float(info["time"])}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args(argv)
    from wbc_bench.robots import list_robots

    tasks = [(r, p, dv, s) for r in list_robots() for p in POLICIES for dv in DV for s in SEEDS]
    t0 = time.time()
    with ProcessPoolExecutor(args.workers) as ex:
        eps = list(ex.map(_episode, tasks))
    limits = {}
    for r in list_robots():
        for p in POLICIES:
            levels = []
            for dv in DV:
                e = [x for x in eps if x["robot"] == r and x["policy"] == p and x["dv"] == dv]
                rate = sum(x["fallen"] for x in e) / len(e)
                levels.append({"dv": dv, "impulse": e[0]["impulse"], "fall_rate": rate, "failed": rate >= 0.3})
            ok = [lv for lv in levels if not lv["failed"]]
            first_fail = next((lv for lv in levels if lv["failed"]), None)
            limits.setdefault(r, {})[p] = {"levels": levels, "max_survived_impulse": ok[-1]["impulse"] if ok else None,
                                           "max_survived_dv": ok[-1]["dv"] if ok else None,
                                           "first_failed_impulse": first_fail["impulse"] if first_fail else None}
    OUT.write_text(json.dumps({"command": "python scripts/robot_zoo_limits.py", "seeds": list(SEEDS), "dv": list(DV),
                               "wall_s": round(time.time() - t0, 1), "limits": limits}, indent=1) + "\n")
    print(f"wrote {OUT.relative_to(ROOT)} ({len(eps)} episodes, {time.time() - t0:.0f} s)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
