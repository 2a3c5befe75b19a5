"""Render one PNG per env (the category envs and TablePush, BoxLift, HandSupport, TaskCoupling, Kneel,
KneeSupport) into
``docs/img/<EnvName>.png``.

Each env runs its ladder's default level (with the perturbation moved early) under MCB
for a fraction of a second, then one frame is rendered headless (``MUJOCO_GL=egl`` is
set by ``wbc_bench`` when no display is present). The push image shows the push force
as a red arrow (1 mm per N). Usage::

    python scripts/render_envs.py [--out docs/img] [--width 800 --height 600]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import wbc_bench  # noqa: F401  (first: it selects the headless GL backend before mujoco loads)

import gymnasium as gym  # noqa: E402
import imageio.v2 as imageio  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from wbc_bench.controllers import make_policy
from wbc_bench.ladders import load_ladder

#: env name -> (ladder, kwargs overriding the default level, seconds to run, camera)
SHOTS = {
    "Push": ("push", {"push_time": 0.2}, 0.25, dict(azimuth=-60, elevation=-12, distance=3.2, lookat=(0, 0, 0.8))),
    "PlatformTilt": ("platform_tilt", {"profile": "step", "amplitude": 10.0, "start_time": 0.05, "duration": 0.3},
                     0.6, dict(azimuth=-90, elevation=-5, distance=3.0, lookat=(0, 0, 0.7))),
    "PlatformTranslation": ("platform_translation", {"start_time": 0.05}, 0.8,
                            dict(azimuth=-90, elevation=-10, distance=3.2, lookat=(0.15, 0, 0.7))),
    "Slope": ("slope", {"angle": 15.0}, 0.3, dict(azimuth=-90, elevation=-5, distance=3.2, lookat=(0, 0, 0.6))),
    "RoughTerrain": ("rough_terrain", {"max_height": 0.06}, 0.3,
                     dict(azimuth=-35, elevation=-30, distance=2.2, lookat=(0, 0, 0.35))),
    "Ridge": ("ridge", {}, 0.3, dict(azimuth=0, elevation=-8, distance=3.0, lookat=(0, 0, 0.8))),
    "TablePush": ("table_push", {"table_mass": 10.0, "start_seconds": 0.1, "push_seconds": 1.5}, 1.8,
                  dict(azimuth=-125, elevation=-15, distance=3.2, lookat=(0.3, 0, 0.7))),
    "BoxLift": ("box_lift", {"handover_start": 0.1, "handover_end": 0.6}, 1.0,
                dict(azimuth=-125, elevation=-15, distance=3.0, lookat=(0.15, 0, 0.8))),
    "HandSupport": ("hand_support", {"switch_time": 0.2, "release_time": 0.8, "lift_time": 3.0, "lift_seconds": 0.5,
                                     "lift_height": 0.10}, 3.6,
                    dict(azimuth=-150, elevation=-10, distance=3.2, lookat=(0, -0.2, 0.8))),
    "TaskCoupling": ("task_coupling", {"step_time": 0.1}, 1.5,
                     dict(azimuth=-150, elevation=-10, distance=2.6, lookat=(0.1, 0, 0.8))),
    "Kneel": ("kneel", {"push_impulse": 0.0}, 0.5, dict(azimuth=-120, elevation=-12, distance=2.8, lookat=(0, 0, 0.6))),
    "KneeSupport": ("knee_support", {}, 6.0,
                    dict(azimuth=-90, elevation=-5, distance=2.6, lookat=(0.1, 0, 0.7))),
}


def _arrow(scene: mujoco.MjvScene, start: np.ndarray, force: np.ndarray, scale: float = 1e-3) -> None:
    if scene.ngeom >= scene.maxgeom or np.linalg.norm(force) < 1e-9:
        return
    g = scene.geoms[scene.ngeom]
    mujoco.mjv_initGeom(g, mujoco.mjtGeom.mjGEOM_ARROW, np.zeros(3), np.zeros(3), np.eye(3).ravel(),
                        np.array([0.9, 0.1, 0.1, 1.0], dtype=np.float32))
    # the arrow ends at the application point (it pushes the body)
    mujoco.mjv_connector(g, mujoco.mjtGeom.mjGEOM_ARROW, 0.02, start - scale * force, start)
    scene.ngeom += 1


def render(name: str, out: Path, width: int, height: int) -> Path:
    ladder, extra, seconds, cam_kw = SHOTS[name]
    lad = load_ladder(ladder)
    kw = {**lad.env_kwargs(lad.default_level), **extra, "episode_seconds": max(seconds + 0.5, 1.0)}
    env = gym.make(f"wbc_bench/{name}-v0", render_mode="rgb_array", width=width, height=height, **kw)
    u = env.unwrapped
    pol = make_policy("mcb", env)
    obs, info = env.reset(seed=0)
    pol.reset()
    for _ in range(int(round(seconds / u.dt))):
        obs, _, term, _, info = env.step(pol(obs))
        if term:
            break
    r = mujoco.Renderer(u.model, height, width)
    cam = mujoco.MjvCamera()
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.azimuth, cam.elevation, cam.distance = cam_kw["azimuth"], cam_kw["elevation"], cam_kw["distance"]
    cam.lookat[:] = cam_kw["lookat"]
    r.update_scene(u.data, camera=cam)
    if name == "Push":
        _arrow(r.scene, info["push_point"], info["push_force"])
    img = r.render()
    r.close()
    env.close()
    path = out / f"{name}.png"
    imageio.imwrite(path, img)
    return path


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", default=str(Path(__file__).resolve().parents[1] / "docs" / "img"))
    ap.add_argument("--width", type=int, default=800)
    ap.add_argument("--height", type=int, default=600)
    ap.add_argument("--only", nargs="*", default=None, help="env names (default: all)")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for name in args.only or SHOTS:
        print(render(name, out, args.width, args.height))


if __name__ == "__main__":
    main()
