"""MCB's contact-wrench chatter under sensor noise, with and without its input filters;
prints JSON (and writes ``benchmarks/results/bench_noise.json``).

Stand-v0, MCB, ``--seconds`` simulated per run (the first 0.2 s skipped: spawn transient),
``sensor_noise`` 0, 1, 3 (the env's noise model, ``SENSOR_NOISE_STD``). Measured per run:
the path length of the combined feet CoP (m, BEAT's CoP path), the RMS tick-to-tick
change of the joint torques (Nm) and the CoM's standard deviation (mm). Variants: the
default filters (IMU complementary filter tau 0.1 s, joint velocities and gyro low-passed
at 100 Hz) and none (``imu_filter_tau=None, velocity_filter_hz=None``).

    python benchmarks/bench_noise.py [--seconds 3] [--seed 0]
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import gymnasium as gym
import numpy as np
from tqdm import tqdm

import wbc_bench  # noqa: F401
from wbc_bench.controllers import make_policy

VARIANTS = {"filtered (default)": {}, "unfiltered": {"imu_filter_tau": None, "velocity_filter_hz": None}}


def run(noise: float, policy_kwargs: dict, seconds: float, seed: int) -> dict[str, float]:
    env = gym.make("wbc_bench/Stand-v0", sensor_noise=noise, episode_seconds=seconds)
    u = env.unwrapped
    pol = make_policy("mcb", env, **policy_kwargs)
    obs, info = env.reset(seed=seed)
    pol.reset()
    names = u.contact_frame_names
    feet = [names.index("left_foot"), names.index("right_foot")]
    cops, taus, coms = [], [], []
    term = trunc = False
    while not (term or trunc):
        obs, _, term, trunc, info = env.step(pol(obs))
        fz = info["contact_wrench"][feet, 2]
        P = info["contact_pos"][feet, :2] + info["cop"][feet]
        cops.append(fz @ P / fz.sum())
        taus.append(info["tau"].copy())
        coms.append(info["com_pos"].copy())
    k = int(0.2 / u.dt)
    c, t, x = np.array(cops)[k:], np.array(taus)[k:], np.array(coms)[k:]
    return {"fell": bool(term), "cop_path_m": float(np.abs(np.diff(c, axis=0)).sum()),
            "tau_jitter_rms_Nm": float(np.sqrt((np.diff(t, axis=0) ** 2).mean())),
            "com_std_mm": float(1000 * x.std(axis=0).max())}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seconds", type=float, default=3.0)
    ap.add_argument("--seed", type=int, default=0)
    a = ap.parse_args()
    out: dict = {"seconds": a.seconds, "seed": a.seed, "runs": {}}
    jobs = [(v, n) for v in VARIANTS for n in (0.0, 1.0, 3.0)]
    for v, n in tqdm(jobs, desc="bench_noise"):
        out["runs"].setdefault(v, {})[f"sensor_noise={n:g}"] = run(n, VARIANTS[v], a.seconds, a.seed)
    text = json.dumps(out, indent=2)
    path = Path(__file__).resolve().parent / "results" / "bench_noise.json"
    path.write_text(text + "\n")
    print(text)


if __name__ == "__main__":
    main()
