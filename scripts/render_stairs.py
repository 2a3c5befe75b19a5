"""Render an image sequence of one reference stair climb into ``docs/img/stairs/``.

MCB+ follows Stairs-v0's reference contact sequence (step-to gait); one frame is
rendered at the end of each phase, plus a strip of all frames side by side. Usage::

    python scripts/render_stairs.py [--step-height 0.05] [--n-steps 1] [--toe-off 0] [--out docs/img/stairs]

E18's toe-off climb: ``--step-height 0.18 --toe-off 0.35 --out docs/img/stairs_toe_off``;
the hand on the rail: ``--rail --out docs/img/stairs_rail``; the trunk lean:
``--step-height 0.18 --lean 0.3 --out docs/img/stairs_lean``.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import wbc_bench  # noqa: F401  (first: it selects the headless GL backend before mujoco loads)

import gymnasium as gym  # noqa: E402
import imageio.v2 as imageio  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from wbc_bench.controllers import make_policy  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--step-height", type=float, default=0.05)
    ap.add_argument("--n-steps", type=int, default=1)
    ap.add_argument("--toe-off", type=float, default=0.0, help="toe-off inclination (rad) of the rear foot")
    ap.add_argument("--lean", type=float, default=0.0, help="forward hip pitch (rad) while the upper foot loads")
    ap.add_argument("--rail", action="store_true", help="the left hand grips the rail (rail_support)")
    ap.add_argument("--policy", default="mcb_plus")
    ap.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "docs" / "img" / "stairs"))
    ap.add_argument("--width", type=int, default=480)
    ap.add_argument("--height", type=int, default=480)
    a = ap.parse_args()
    out = Path(a.out)
    out.mkdir(parents=True, exist_ok=True)
    rail = dict(rail_support=True, rail_offset=0.45, rail_height=0.95) if a.rail else {}
    env = gym.make("wbc_bench/Stairs-v0", step_height=a.step_height, n_steps=a.n_steps, toe_off=a.toe_off,
                   lean=a.lean, **rail)
    u = env.unwrapped
    pol = make_policy(a.policy, env)
    obs, info = env.reset(seed=0)
    pol.reset()
    r = mujoco.Renderer(u.model, a.height, a.width)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.azimuth, cam.elevation, cam.distance = -60.0, -12.0, 2.8
    frames, names = [], []
    kinds = ("shift", "toe", "swing", "place", "stand_top", "hgrasp")
    term = trunc = False
    seq = None
    while not (term or trunc):
        obs, _, term, trunc, info = env.step(pol(obs))
        if u.sequence is not seq:  # the env re-plans after each step
            seq = u.sequence
            ends = {round(ph.t1, 3): ph.name for ph in seq.phases if ph.name.startswith(kinds)}
        t = round(info["time"], 3)
        if t in ends:
            cam.lookat[:] = (info["com_pos"][0], 0.0, 0.7 + 0.5 * a.step_height * a.n_steps)
            r.update_scene(u.data, camera=cam)
            img = r.render()
            name = f"{len(frames):02d}_{ends[t]}.png"
            imageio.imwrite(out / name, img)
            frames.append(img)
            names.append(name)
    r.close()
    strip = np.concatenate(frames, axis=1)
    imageio.imwrite(out / "strip.png", strip[:, :: max(1, len(frames) // 6)] if strip.shape[1] > 8000 else strip)
    print(f"{len(frames)} frames in {out} ({'fell' if term else 'climbed'}; steps climbed {info['steps_climbed']})")


if __name__ == "__main__":
    main()
