"""Render one image per scene of the mats / rocker / body-sway envs into docs/img/.

Usage: MUJOCO_GL=egl python scripts/render_scenes_mats.py [out_dir]

Each scene runs MCB (estimated state) from the reset to an instant that shows the scene
at work, then renders a 640 x 480 frame from a free camera:

* ``CompliantMat-v0``: default mats, 0.8 s after the reset (feet sunk ~1.8 cm into the
  tile bed; the tiles are drawn as foam columns);
* ``Rocker-v0``: the E5 level (board hinged 30 cm behind the left sole, flipped by
  10.8 deg), at the top of the first flip;
* ``BodySwayPlatform-v0``: gain 4 (ladder level G4), 20 N s push forward at 0.5 s,
  at the platform's largest tilt.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import gymnasium as gym  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402
from PIL import Image  # noqa: E402

import wbc_bench  # noqa: E402,F401
from wbc_bench.controllers import make_policy  # noqa: E402

SCENES = [
    # id, kwargs, seconds (or None: until the tracked info key peaks), info key to peak, camera
    ("CompliantMat-v0", {}, 0.8, None, dict(lookat=(0.05, 0.0, 0.75), distance=3.3, azimuth=140, elevation=-22)),
    ("Rocker-v0", dict(drive="flip", pivot_offset=-0.30, flip_angle=10.8, flip_start=0.3, flip_duration=1.5,
                       flips=1), 1.05, None, dict(lookat=(-0.05, 0.0, 0.8), distance=3.3, azimuth=125, elevation=-15)),
    ("BodySwayPlatform-v0", dict(gain=4.0, kick_time=0.5), 2.0, "platform_angle",
     dict(lookat=(0.0, 0.0, 0.8), distance=3.3, azimuth=90, elevation=-8)),
]


def render(env_id: str, kwargs: dict, seconds: float, peak_key: str | None, cam: dict, out: Path) -> Path:
    env = gym.make(f"wbc_bench/{env_id}", episode_seconds=seconds + 0.5, **kwargs)
    u = env.unwrapped
    pol = make_policy("mcb", env)
    obs, _ = env.reset(seed=0)
    pol.reset()
    best, state = -1.0, None
    for _ in range(int(round(seconds / u.dt))):
        obs, _, term, _, info = env.step(pol(obs))
        if term:
            raise RuntimeError(f"{env_id}: the robot fell at t = {info['time']:.2f} s")
        if peak_key is not None and abs(info[peak_key]) > best:
            best = abs(info[peak_key])
            state = np.empty(mujoco.mj_stateSize(u.model, mujoco.mjtState.mjSTATE_FULLPHYSICS))
            mujoco.mj_getState(u.model, u.data, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
    if state is not None:
        mujoco.mj_setState(u.model, u.data, state, mujoco.mjtState.mjSTATE_FULLPHYSICS)
        mujoco.mj_forward(u.model, u.data)
    renderer = mujoco.Renderer(u.model, 480, 640)
    c = mujoco.MjvCamera()
    c.type = mujoco.mjtCamera.mjCAMERA_FREE
    c.lookat[:] = cam["lookat"]
    c.distance, c.azimuth, c.elevation = cam["distance"], cam["azimuth"], cam["elevation"]
    renderer.update_scene(u.data, camera=c)
    img = renderer.render()
    renderer.close()
    path = out / f"{env_id}.png"
    Image.fromarray(img).save(path)
    env.close()
    return path


def main(out_dir: str = "docs/img") -> None:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    for env_id, kw, sec, key, cam in SCENES:
        print(render(env_id, kw, sec, key, cam, out))


if __name__ == "__main__":
    main(*sys.argv[1:])
