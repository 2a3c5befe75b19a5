"""``wbc_bench/RoughTerrain-v0``: stance on seeded random height blocks (static, uneven).

What it models
    A square patch of ``patch_size`` m around the stance is tiled by a grid of rigid
    square blocks of side ``block_size``; the top of each block lies at a height drawn
    uniformly from [0, ``max_height``] with the env RNG at every reset (same seed, same
    terrain; the floor at z = 0 surrounds the patch). The geometry is built once at
    construction with all blocks as full-height boxes; a reset only moves them
    vertically (``model.geom_pos``), so the terrain changes without recompiling and is
    deterministic per seed. (The boxes are compiled with their tops at ``max_height``
    and reach 5 cm below the floor: MuJoCo's bounding volumes of world-body geoms are
    fixed at compile time, and a lowered block stays inside its own near its top face.)
    The blocks are coloured by height.

    Stand posture: each foot is placed flat, at the height of the *highest* block under
    its sole footprint (0.21 m x 0.095 m), so it rests on that block's top at t = 0 and
    is free to tip onto lower neighbours — the support is a sub-region of the sole and
    the foot may rock. The legs are re-posed for the two sole heights (pelvis upright
    at the nominal height above the feet's mean height — lower if the longer leg would
    exceed ``MAX_LEG_LENGTH`` = 0.78 m — each ankle below its hip, the higher foot's leg
    bent more; :mod:`wbc_bench.envs.stance`), on top of the seeded
    ``init_noise``; ``stance_origin`` is the soles' midpoint of the episode. The
    controllers' nominal posture stays the level-ground one (it is fixed at
    construction, the terrain is not). The contact options are MuJoCo's defaults, as in
    ``Stand-v0`` (pyramidal cones; with friction 1 the effective coefficient is >= 0.71
    in any direction, ample for feet tipped onto block edges).

Reference
    EUROBENCH / Torricelli et al. (2015) category "irregular terrain" (static
    environment; thesis Fig. 10.1); the thesis' robot balances on uneven floors with the
    IMU-based estimator of 5.2 (alpha_IMU = 1, Table 5.1).

Arguments (besides those of :class:`~wbc_bench.envs.base.EnvConfig`)
    ================  =====  =======  ===============================================
    name              unit   default  meaning
    ================  =====  =======  ===============================================
    ``max_height``    m      0.04     block top heights ~ U[0, max_height], [0, 0.2]
    ``block_size``    m      0.1      block side length, in [0.02, 0.3]
    ``patch_size``    m      0.6      side of the square block patch, in
                                      [0.4, 2.0] (rounded to whole blocks)
    ================  =====  =======  ===============================================

Info keys added
    ``terrain_heights`` (n, n) block top heights (m; row i along x, column j along y),
    ``terrain_foot_heights`` (2,) the initial sole heights of the left and right foot.

Version history
    v0 — initial version.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from wbc_bench.envs.base import EnvConfig, MultiContactBalanceEnv
from wbc_bench.envs.stance import NOMINAL_LEG_LENGTH, LegPose, sole_poses, stand_posture
from wbc_bench.robots.toro_like import SOLE_PX, SOLE_PY, WORLD_CONAFFINITY, WORLD_CONTYPE

__all__ = ["RoughTerrainConfig", "RoughTerrainEnv"]

#: Longest leg (hip-pitch axis to ankle, m) of the re-posed stance (straight: 0.8 m).
MAX_LEG_LENGTH = 0.78


@dataclass
class RoughTerrainConfig(EnvConfig):
    """Keyword arguments of :class:`RoughTerrainEnv` (see the module docstring)."""

    max_height: float = 0.04
    block_size: float = 0.1
    patch_size: float = 0.6

    def __post_init__(self) -> None:
        super().__post_init__()
        if not (math.isfinite(self.max_height) and 0.0 <= self.max_height <= 0.2):
            raise ValueError(f"max_height={self.max_height} m outside [0, 0.2] m")
        if not (math.isfinite(self.block_size) and 0.02 <= self.block_size <= 0.3):
            raise ValueError(f"block_size={self.block_size} m outside [0.02, 0.3] m")
        if not (math.isfinite(self.patch_size) and 0.4 <= self.patch_size <= 2.0):
            raise ValueError(f"patch_size={self.patch_size} m outside [0.4, 2.0] m")


class RoughTerrainEnv(MultiContactBalanceEnv):
    """Stance on a patch of random-height blocks, resampled at every reset."""

    config_class = RoughTerrainConfig
    description = "stance on seeded random height blocks (EUROBENCH irregular terrain)"

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        m = self.model
        self._block_ids = np.array([[m.geom(f"block_{i}_{j}").id for j in range(self._n)] for i in range(self._n)])
        self._base_fall_height = self.cfg.fall_height
        jn = [f"{s}_{j}" for s in ("left", "right")
              for j in ("hip_yaw", "hip_roll", "hip_pitch", "knee", "ankle_pitch", "ankle_roll")]
        self._leg_joints = jn
        self._leg_qadr = np.array([m.jnt_qposadr[m.joint(n).id] for n in jn])
        r = m.jnt_qposadr[m.joint("root").id]
        self._root_adr = int(r)
        # nominal soles relative to the root (level feet, nominal legs): footprints
        nominal = stand_posture(LegPose(), LegPose())
        soles = sole_poses(nominal)
        self._sole_rel = {s: soles[s][0] for s in ("left", "right")}
        self._heights = np.zeros((self._n, self._n))
        self._foot_h = np.zeros(2)

    # ------------------------------------------------------------------ scene
    def _add_scene_objects(self, spec: mujoco.MjSpec) -> None:
        cfg = self.cfg
        n = max(1, int(round(cfg.patch_size / cfg.block_size)))
        self._n = n
        b = cfg.block_size
        self._edges = -0.5 * n * b + b * np.arange(n + 1)  # cell edges (same along x and y)
        # Box height: tops at h in [0, max_height], bottoms at least 5 cm below the floor.
        # The boxes are compiled with their tops at max_height: MuJoCo's collision
        # bounding volumes of world-body geoms are fixed at compile time, and a block
        # lowered from there stays inside its bounding box near its top face.
        self._H = cfg.max_height + 0.05
        for i in range(n):
            for j in range(n):
                cx, cy = 0.5 * (self._edges[i] + self._edges[i + 1]), 0.5 * (self._edges[j] + self._edges[j + 1])
                g = spec.worldbody.add_geom(name=f"block_{i}_{j}", type=mujoco.mjtGeom.mjGEOM_BOX,
                                            size=[0.5 * b, 0.5 * b, 0.5 * self._H],
                                            pos=[cx, cy, cfg.max_height - 0.5 * self._H], rgba=[0.5, 0.5, 0.5, 1])
                g.contype, g.conaffinity = WORLD_CONTYPE, WORLD_CONAFFINITY
                g.friction = [cfg.ground_friction, 0.005, 0.0001]
                g.priority = 1
        self._stance = np.zeros(3)

    def _stand_offset(self) -> tuple[float, float, float]:
        return tuple(float(v) for v in self._stance)

    # ------------------------------------------------------------------ reset
    def _footprint_height(self, sole: np.ndarray) -> float:
        """Highest block top under the sole rectangle centred at ``sole`` (level foot)."""
        e = self._edges
        x0, x1 = sole[0] + SOLE_PX[0], sole[0] + SOLE_PX[1]
        y0, y1 = sole[1] + SOLE_PY[0] - 0.0025, sole[1] + SOLE_PY[1] + 0.0025  # sole box: 0.095 m wide
        ix = np.flatnonzero((e[1:] > x0) & (e[:-1] < x1))
        iy = np.flatnonzero((e[1:] > y0) & (e[:-1] < y1))
        if ix.size == 0 or iy.size == 0:
            return 0.0  # the floor around the patch
        return max(0.0, float(self._heights[np.ix_(ix, iy)].max()))

    def _on_reset(self, options: dict[str, Any] | None) -> None:
        m, d, cfg = self.model, self.data, self.cfg
        self._heights[:] = self.np_random.uniform(0.0, cfg.max_height, (self._n, self._n))
        ids = self._block_ids.ravel()
        m.geom_pos[ids, 2] = self._heights.ravel() - 0.5 * self._H
        shade = 0.35 + 0.5 * (self._heights.ravel() / max(cfg.max_height, 1e-9))
        m.geom_rgba[ids, 0] = shade
        m.geom_rgba[ids, 1] = 0.8 * shade
        m.geom_rgba[ids, 2] = 0.6 * shade
        # per-foot sole heights and the re-posed legs
        hl = self._footprint_height(self._sole_rel["left"] - 0.5 * (self._sole_rel["left"] + self._sole_rel["right"]))
        hr = self._footprint_height(self._sole_rel["right"] - 0.5 * (self._sole_rel["left"] + self._sole_rel["right"]))
        self._foot_h[:] = (hl, hr)
        hm = 0.5 * (hl + hr)
        # legs: +-half the height difference about the nominal length; lower the pelvis
        # if the longer leg would come closer than MAX_LEG_LENGTH to a straight knee
        ll, lr = NOMINAL_LEG_LENGTH - (hl - hm), NOMINAL_LEG_LENGTH - (hr - hm)
        drop = max(0.0, max(ll, lr) - MAX_LEG_LENGTH)
        ll, lr = ll - drop, lr - drop
        posture = stand_posture(LegPose(ll), LegPose(lr))
        key = m.key_qpos[self._key_stand]
        noise = d.qpos[self._leg_qadr] - key[self._leg_qadr]
        d.qpos[self._leg_qadr] = np.array([posture[n] for n in self._leg_joints]) + noise
        mid = 0.5 * (self._sole_rel["left"] + self._sole_rel["right"])
        self._stance = np.array([0.0, 0.0, hm])
        r = self._root_adr
        d.qpos[r : r + 3] = self._stance - mid - (0.0, 0.0, drop)
        d.qpos[r + 3 : r + 7] = (1.0, 0.0, 0.0, 0.0)
        self.quantities.fall_height = self._base_fall_height + hm

    def _task_info(self) -> dict[str, Any]:
        return {"terrain_heights": self._heights.copy(), "terrain_foot_heights": self._foot_h.copy()}
