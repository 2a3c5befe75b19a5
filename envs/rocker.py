"""``wbc_bench/Rocker-v0``: a board on a hinge under the feet — a seesaw (EUROBENCH; thesis E5).

What it models
    A rigid board (3 cm thick, top surface at ``board_height``) on a horizontal hinge whose axis
    lies ``pivot_depth`` below the board's top. ``axis="pitch"``: the hinge is parallel to
    the world y axis (the board rocks heel/toe); ``axis="roll"``: parallel to x (the board
    rocks sideways). ``pivot_offset`` places the hinge along the rocking direction (x for
    pitch, y for roll) relative to the supported sole site(s) — the left sole site
    (``variant="left_foot"``) or the midpoint of both (``"both_feet"``).

    Passive (default, ``drive="none"``): the hinge is free (viscous ``hinge_damping``),
    the board's weight is ``board_mass``; it moves only when the robot moves it — the
    "passive moving environment" of thesis Fig. 10.1. With ``pivot_offset = 0`` the
    board rocks within +-``max_angle`` (its edges then touch the floor): the supported
    foot cannot exert a moment about the hinge, so its CoP must stay on the hinge line.
    With ``pivot_offset != 0`` the board is a lever resting level on its stop (the foot
    end can only rise, to ``max_angle``): passive, it is a rigid support until the foot
    end is lifted.

    Driven (``drive="flip"``), as the human did in E5: the hinge angle is prescribed
    (before every physics step its position is set to the profile and its velocity to
    the profile's mean velocity over the step; the hinge has an armature of
    :data:`DRIVEN_ARMATURE` so the robot's load changes it by < 1e-6 rad within a step):
    ``flips`` raised-cosine pulses theta(t) = A (1 - cos(2 pi tau / T)) / 2 of amplitude
    A = ``flip_angle`` and duration T = ``flip_duration``, starting at ``flip_start``,
    separated by ``flip_pause``. Each pulse lifts the foot end and lowers it again. The
    vertical motion of the supported sole site is |pivot_offset| sin(A): the E5 setting
    (ladder level ``E5``) is ``pivot_offset = -0.30`` m (hinge 30 cm behind the left sole
    site) and A = 10.8 deg, i.e. 5.6 cm, the thesis' foot amplitude (Fig. 6.10).

    ``variant="left_foot"`` (E5): the board under the left foot, the right foot on a
    rigid pedestal at the board's top height. ``"both_feet"``: one board under both feet
    (a balance board / seesaw; ``axis="roll"`` puts the feet on opposite sides of the
    hinge). The board and the pedestal count as ground for the fall check;
    ``fall_height`` is measured from ``board_height``. MuJoCo runs with elliptic friction cones
    and impratio 100 (:func:`~wbc_bench.envs.stance.use_exact_friction`: a sole on
    the board at its 15 deg stop creeps 4 mm/s with MuJoCo's defaults, 0.04 mm/s so).

What MCB does (measured, seed 0; ``tests/test_rocker.py``, ``tasks/rocker.yaml``)
    Passive default: MCB, which assumes rigid ground, rocks the board onto its 15 deg stop
    (toe down) within 0.25 s and then stands on the tilted board; ``pd_hold`` topples
    forward (the env discriminates at its default). ``variant="both_feet"``: the same, the
    board ends on its stop (pitch 15.9 deg, roll 15.3 deg) and MCB stands. Driven E5
    flips: the board follows the profile to < 0.05 deg; MCB keeps balance up to 20 deg
    flips (10.3 cm of foot motion) and falls at 25 deg; ``pd_hold`` falls from 5 deg.
    Energy int qdot^T tau dt over the two E5 flips (this protocol, both feet estimated):
    about -2 J (thesis hardware: +11.4 J injected by MCB).

Reference
    Thesis 6.4.5, Fig. 6.10 (E5: left foot on a rocker board flipped twice by a human,
    right foot on a pedestal; MCB injects +11.4 J, MCB-PC drains 37 J); EUROBENCH /
    Torricelli et al. (2015) "seesaw" (passive moving environment, thesis Fig. 10.1).

Arguments (besides those of :class:`~wbc_bench.envs.base.EnvConfig`)
    =================  ========  =========  ==============================================
    name               unit      default    meaning
    =================  ========  =========  ==============================================
    ``variant``        -         left_foot  ``"left_foot"`` (E5) or ``"both_feet"``
    ``axis``           -         pitch      hinge direction: ``"pitch"`` (y) or ``"roll"`` (x)
    ``pivot_offset``   m         0.0        hinge position along the rocking direction
                                            relative to the sole site(s), in [-0.5, 0.5]
    ``pivot_depth``    m         0.05       hinge axis below the board top, in [0.0, 0.1]
    ``board_height``   m         0.15       board top above the floor, in [0.05, 0.5]
    ``board_mass``     kg        2.0        mass of the board, in [0.2, 50]
    ``hinge_damping``  N m s/rad 1.0        viscous damping of the hinge, in [0, 500]
    ``max_angle``      deg       15.0       stop of the hinge, in [1, 30]
    ``drive``          -         none       ``"none"`` (passive) or ``"flip"`` (driven)
    ``flip_angle``     deg       10.0       flip amplitude A, in [0, max_angle]
    ``flip_duration``  s         2.0        duration of one flip (up and down), [0.2, 10]
    ``flip_pause``     s         1.0        rest between flips, in [0, 10]
    ``flip_start``     s         1.0        start of the first flip, >= 0
    ``flips``          -         2          number of flips, in [1, 10]
    =================  ========  =========  ==============================================

    ``ground_friction`` (inherited) is the friction of the board and the pedestal.

Info keys added
    ``board_angle`` (rad) hinge angle (positive lifts the foot end for
    ``pivot_offset != 0``), ``board_velocity`` (rad/s), ``board_angle_ref`` (rad) the
    driven profile's angle now (0 when passive), ``board_drive_velocity`` (rad/s) its
    velocity (0 when passive or at rest: the scorers' perturbation window), ``board_axis`` (3,) hinge axis (world),
    ``foot_lift`` (m) height of the supported sole site (left, or the midpoint) above its
    initial height, ``platform_pos`` (3,) / ``platform_quat`` (4,) the board's pose (its
    hinge origin, w x y z) and ``platform_contacts`` (k,) which contact frames stand on it
    (the scorers measure those frames' slip, and the CoP when both feet are on it, in the
    board's frame).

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
from wbc_bench.envs.base import check_range
from wbc_bench.envs.stance import use_exact_friction
from wbc_bench.envs.scene import add_static_box
from wbc_bench.robots.toro_like import FOOT_WIDTH, HIP_Y, SOLE_PX, WORLD_CONAFFINITY, WORLD_CONTYPE

__all__ = ["RockerConfig", "RockerEnv", "FlipProfile", "PrescribedJoint", "DRIVEN_ARMATURE"]

ROCKER_VARIANTS = ("left_foot", "both_feet")
#: Armature of a prescribed (driven) joint (kg m^2 or kg).
DRIVEN_ARMATURE = 1e6
BOARD_THICKNESS = 0.03
#: Board margin beyond the soles along the rocking direction and across it (m).
BOARD_MARGIN_ALONG, BOARD_MARGIN_ACROSS = 0.10, 0.08
BOARD_RGBA = (0.72, 0.55, 0.35, 1.0)


@dataclass(frozen=True)
class FlipProfile:
    """``n`` raised-cosine pulses of amplitude ``amplitude`` (rad), each ``duration`` s,
    from ``start`` s, separated by ``pause`` s: theta = A (1 - cos(2 pi tau / T)) / 2."""

    amplitude: float
    duration: float
    pause: float
    start: float
    n: int

    def __call__(self, t: float) -> float:
        tau = t - self.start
        if tau <= 0.0 or self.amplitude == 0.0:
            return 0.0
        period = self.duration + self.pause
        k = int(tau // period)
        if k >= self.n:
            return 0.0
        u = tau - k * period
        if u >= self.duration:
            return 0.0
        return 0.5 * self.amplitude * (1.0 - math.cos(2.0 * math.pi * u / self.duration))

    @property
    def end(self) -> float:
        return self.start + self.n * self.duration + (self.n - 1) * self.pause


class PrescribedJoint:
    """Drive one joint along ``x(t)`` exactly: before a physics step at time t set its
    position to x(t) and its velocity to (x(t + dt) - x(t)) / dt, so that MuJoCo's
    semi-implicit Euler step lands on x(t + dt); the joint's large armature keeps the
    contact loads from changing that velocity within the step."""

    def __init__(self, model: mujoco.MjModel, joint: str) -> None:
        j = model.joint(joint).id
        self.qadr, self.dadr = int(model.jnt_qposadr[j]), int(model.jnt_dofadr[j])
        self.dt = float(model.opt.timestep)

    def apply(self, data: mujoco.MjData, x0: float, x1: float) -> None:
        if data is not getattr(self, "_data", None):  # views on the data's buffers (hot path)
            self._data, self._qpos, self._qvel = data, data.qpos, data.qvel
        self._qpos[self.qadr] = x0
        self._qvel[self.dadr] = (x1 - x0) / self.dt


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    """Rotation matrix about the unit ``axis`` by ``angle`` (Rodrigues)."""
    k = np.asarray(axis, float)
    K = np.array([[0.0, -k[2], k[1]], [k[2], 0.0, -k[0]], [-k[1], k[0], 0.0]])
    return np.eye(3) + math.sin(angle) * K + (1.0 - math.cos(angle)) * (K @ K)


def _sole_rects(feet: tuple[str, ...]) -> list[tuple[np.ndarray, np.ndarray]]:
    """(site (x, y), (x range, y range)) of the soles in the nominal stance."""
    out = []
    for side in feet:
        y = HIP_Y if side == "left" else -HIP_Y
        out.append((np.array([0.0, y]), np.array([[SOLE_PX[0], SOLE_PX[1]], [y - FOOT_WIDTH / 2, y + FOOT_WIDTH / 2]])))
    return out


@dataclass
class RockerConfig(EnvConfig):
    """Keyword arguments of :class:`RockerEnv` (see the module docstring)."""

    variant: str = "left_foot"
    axis: str = "pitch"
    pivot_offset: float = 0.0
    pivot_depth: float = 0.05
    board_height: float = 0.15
    board_mass: float = 2.0
    hinge_damping: float = 1.0
    max_angle: float = 15.0
    drive: str = "none"
    flip_angle: float = 10.0
    flip_duration: float = 2.0
    flip_pause: float = 1.0
    flip_start: float = 1.0
    flips: int = 2

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.variant not in ROCKER_VARIANTS:
            raise ValueError(f"variant={self.variant!r}; valid: {list(ROCKER_VARIANTS)}")
        if self.axis not in ("pitch", "roll"):
            raise ValueError(f"axis={self.axis!r}; valid: 'pitch', 'roll'")
        if self.drive not in ("none", "flip"):
            raise ValueError(f"drive={self.drive!r}; valid: 'none', 'flip'")
        check_range("pivot_offset", self.pivot_offset, -0.5, 0.5, "m")
        check_range("pivot_depth", self.pivot_depth, 0.0, 0.1, "m")
        check_range("board_height", self.board_height, 0.05, 0.5, "m")
        check_range("board_mass", self.board_mass, 0.2, 50.0, "kg")
        check_range("hinge_damping", self.hinge_damping, 0.0, 500.0, "N m s/rad")
        check_range("max_angle", self.max_angle, 1.0, 30.0, "deg")
        check_range("flip_angle", self.flip_angle, 0.0, self.max_angle, "deg")
        check_range("flip_duration", self.flip_duration, 0.2, 10.0, "s")
        check_range("flip_pause", self.flip_pause, 0.0, 10.0, "s")
        if not (math.isfinite(self.flip_start) and self.flip_start >= 0.0):
            raise ValueError(f"flip_start={self.flip_start} s must be finite and >= 0")
        if self.drive == "flip" and self.flip_start >= self.episode_seconds:
            raise ValueError(f"flip_start={self.flip_start} s outside [0, episode_seconds={self.episode_seconds}) s")
        if int(self.flips) != self.flips or not (1 <= self.flips <= 10):
            raise ValueError(f"flips={self.flips} must be an integer in [1, 10]")


class RockerEnv(MultiContactBalanceEnv):
    """A board on a hinge under the left foot (right foot on a pedestal) or under both feet."""

    config_class = RockerConfig
    description = "seesaw: board on a hinge under the left foot / both feet, passive or flipped (thesis E5)"

    def __init__(self, **kwargs: Any) -> None:
        super().__init__(**kwargs)
        m, c = self.model, self.cfg
        self.hinge = PrescribedJoint(m, "board_hinge")
        self._board = m.body("board").id
        mask = self.quantities.ground_geom.copy()
        mask[m.geom_bodyid == self._board] = True
        self.quantities.set_ground_geoms(mask)
        self.quantities.fall_height = c.fall_height + c.board_height
        use_exact_friction(m)
        self.profile = FlipProfile(math.radians(c.flip_angle) if c.drive == "flip" else 0.0, c.flip_duration,
                                   c.flip_pause, c.flip_start, int(c.flips))
        self._driven = c.drive == "flip"
        feet = ("left_foot",) if c.variant == "left_foot" else ("left_foot", "right_foot")
        self._sup_sites = [m.site(self.robot_spec.contact(n).site).id for n in feet]
        self._on_board = np.array([n in feet for n in self.contact_frame_names])
        self._ref = self._ref_vel = 0.0
        self._z0 = float(c.board_height)

    # ---------------------------------------------------------------- scene
    def _stand_offset(self) -> tuple[float, float, float]:
        return (0.0, 0.0, float(self.cfg.board_height))

    def _add_scene_objects(self, spec: mujoco.MjSpec) -> None:
        c = self.cfg
        feet = ("left",) if c.variant == "left_foot" else ("left", "right")
        rects = _sole_rects(feet)
        site_mid = np.mean([r[0] for r in rects], axis=0)
        ia = 0 if c.axis == "pitch" else 1  # rocking direction: x (pitch) or y (roll)
        ic = 1 - ia
        ext = np.array([[min(r[1][k, 0] for r in rects), max(r[1][k, 1] for r in rects)] for k in (0, 1)])
        ext[ia] += [-BOARD_MARGIN_ALONG, BOARD_MARGIN_ALONG]
        ext[ic] += [-BOARD_MARGIN_ACROSS, BOARD_MARGIN_ACROSS]
        if c.variant == "left_foot":
            ext[1, 0] = max(ext[1, 0], 0.0)  # y < 0 belongs to the right foot's pedestal
        hinge = np.array([site_mid[0], site_mid[1], c.board_height - c.pivot_depth])
        hinge[ia] += c.pivot_offset
        ext[ia, 0] = min(ext[ia, 0], hinge[ia] - 0.05)  # the board covers the hinge
        ext[ia, 1] = max(ext[ia, 1], hinge[ia] + 0.05)
        # hinge axis: with an offset, a positive angle lifts the foot end and 0 is the stop
        e_ax = np.eye(3)[1] if c.axis == "pitch" else np.eye(3)[0]
        if c.pivot_offset != 0.0:
            foot_dir = np.zeros(3)
            foot_dir[ia] = -math.copysign(1.0, c.pivot_offset)  # from the hinge to the foot
            axis = np.cross(foot_dir, [0.0, 0.0, 1.0])  # rotation about it lifts foot_dir
        else:
            axis = e_ax
        lim = math.radians(c.max_angle)
        rng = (0.0, lim) if c.pivot_offset != 0.0 else (-lim, lim)
        half = np.zeros(3)
        center = np.zeros(3)  # board box in the board body frame (origin at the hinge)
        half[:2] = 0.5 * (ext[:, 1] - ext[:, 0])
        center[:2] = 0.5 * (ext[:, 0] + ext[:, 1]) - hinge[:2]
        half[2], center[2] = 0.5 * BOARD_THICKNESS, c.pivot_depth - 0.5 * BOARD_THICKNESS
        corners = center + half * np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)])
        low = min(float((_rotation(axis, q) @ corners.T)[2].min()) for q in rng) + hinge[2]
        if low < 0.0:
            raise ValueError(f"board_height={c.board_height} m: the board would reach {-low:.3f} m into the floor at its "
                             f"stop (max_angle={c.max_angle} deg); raise board_height or lower max_angle")
        body = spec.worldbody.add_body(name="board", pos=hinge.tolist())
        j = body.add_joint(name="board_hinge", type=mujoco.mjtJoint.mjJNT_HINGE, axis=axis.tolist())
        j.range = list(rng)
        j.limited = mujoco.mjtLimited.mjLIMITED_TRUE
        j.damping = [c.hinge_damping, 0.0, 0.0]
        j.armature = DRIVEN_ARMATURE if c.drive == "flip" else 0.0
        g = body.add_geom(name="board_geom", type=mujoco.mjtGeom.mjGEOM_BOX, size=half.tolist(),
                          pos=center.tolist(), rgba=list(BOARD_RGBA), mass=c.board_mass)
        g.contype, g.conaffinity = WORLD_CONTYPE, WORLD_CONAFFINITY
        g.friction = [c.ground_friction, 0.005, 0.0001]
        g.priority = 1
        if c.drive == "flip":
            body.gravcomp = 1.0
        # the fulcrum (visual only): a bar along the hinge axis from the floor to the hinge
        fsize = np.zeros(3)
        fsize[ic], fsize[ia], fsize[2] = half[ic], 0.015, 0.5 * hinge[2]
        fpos = hinge.copy()
        fpos[ic] = hinge[ic] + center[ic]
        fpos[2] = 0.5 * hinge[2]
        f = spec.worldbody.add_geom(name="board_fulcrum", type=mujoco.mjtGeom.mjGEOM_BOX, size=fsize.tolist(),
                                    pos=fpos.tolist(), rgba=[0.3, 0.3, 0.32, 1.0])
        f.contype = f.conaffinity = 0
        self._axis = axis
        if c.variant == "left_foot":
            (_, rr), = _sole_rects(("right",))
            y0, y1 = rr[1, 0] - 0.12, -0.005
            add_static_box(spec, "pedestal", (0.5 * (rr[0, 1] - rr[0, 0]) + 0.12, 0.5 * (y1 - y0), 0.5 * c.board_height),
                           (0.5 * (rr[0, 0] + rr[0, 1]), 0.5 * (y0 + y1), 0.5 * c.board_height),
                           friction=c.ground_friction, rgba=(0.55, 0.5, 0.45, 1))

    # ---------------------------------------------------------------- task
    def _before_substep(self) -> None:
        if self._driven:
            t = self.data.time
            x0 = self.profile(t)
            x1 = self.profile(t + self.dt_physics)
            self.hinge.apply(self.data, x0, x1)
            self._ref = x0
            self._ref_vel = (x1 - x0) / self.dt_physics

    def _on_reset(self, options: dict[str, Any] | None) -> None:
        self._ref = self._ref_vel = 0.0

    def _task_info(self) -> dict[str, Any]:
        d = self.data
        sx = d.site_xpos
        z = sum(float(sx[s, 2]) for s in self._sup_sites) / len(self._sup_sites)
        return {
            "board_angle": float(d.qpos[self.hinge.qadr]),
            "board_velocity": float(d.qvel[self.hinge.dadr]),
            "board_angle_ref": float(self._ref),
            "board_drive_velocity": float(self._ref_vel),
            "board_axis": self._axis.copy(),
            "foot_lift": z - self._z0,
            "platform_pos": d.xpos[self._board].copy(),
            "platform_quat": d.xquat[self._board].copy(),
            "platform_contacts": self._on_board.copy(),
        }
